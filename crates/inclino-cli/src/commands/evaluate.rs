//! `inclino evaluate`: the BROAD inclination metric of a filter on logs with truth.
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use anyhow::{bail, Context, Result};
use clap::Args;
use inclino_core::Calibration;
use inclino_io::{LogReader, Sidecar};
use serde_json::json;

use super::{CalibrationOption, StartOption};
use crate::filter_choice::FilterChoice;
use inclino_runner::log_run::{
    ends_before_switch_on, run_log, switched_on_after, RunMode, Summary,
};
use inclino_runner::scoring::{FileScore, Scorer};

/// Arguments of `inclino evaluate`.
#[derive(Debug, Args)]
pub struct EvaluateArgs {
    /// Logs with truth quaternions (canonical CSV, optionally gzipped; a `name.json` sidecar with
    /// `movement_phases` selects the scored rows).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    #[command(flatten)]
    pub filter: FilterChoice,
    #[command(flatten)]
    pub calibration: CalibrationOption,
    #[command(flatten)]
    pub start: StartOption,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Score one log read by `reader`.
pub fn evaluate_reader(
    name: &str,
    reader: LogReader,
    sidecar: Option<Sidecar>,
    filter: &FilterChoice,
    calibration: &Calibration,
    start_s: f64,
) -> Result<(FileScore, Summary)> {
    if !reader.has_truth() {
        bail!("{name}: no truth columns (qw,qx,qy,qz); evaluate needs them");
    }
    let spec = filter.spec()?;
    let mut scorer = Scorer::new(sidecar);
    // The log's first and last time stamps, and the rows kept after the switch-on.
    let (mut first_t_s, mut last_t_s, mut kept) = (None, f64::NAN, 0u64);
    let rows = reader.inspect(|r| {
        if let Ok(r) = r {
            if r.t_s.is_finite() {
                first_t_s.get_or_insert(r.t_s);
                last_t_s = r.t_s;
            }
        }
    });
    let rows = switched_on_after(rows, start_s).inspect(|_| kept += 1);
    let run = run_log(
        rows,
        &spec,
        calibration,
        RunMode::for_choice(filter),
        |step| scorer.add(step),
    );
    if kept == 0 && start_s > 0.0 {
        if let Some(t0) = first_t_s {
            return Err(ends_before_switch_on(name, last_t_s - t0, start_s));
        }
    }
    let summary = run.with_context(|| name.to_string())?;
    let score = scorer.finish(name.to_string()).with_context(|| {
        format!("{name}: no row with truth to score (after the first 10 s, in movement phases)")
    })?;
    Ok((score, summary))
}

/// Score one log file.
pub fn evaluate_file(
    path: &Path,
    filter: &FilterChoice,
    calibration: &Calibration,
    start_s: f64,
) -> Result<(FileScore, Summary)> {
    let sidecar = Sidecar::load_for(path)?;
    let reader = LogReader::open(path)?;
    evaluate_reader(
        &path.display().to_string(),
        reader,
        sidecar,
        filter,
        calibration,
        start_s,
    )
}

/// Score several files on all cores, keeping the input order.
pub fn evaluate_files(
    paths: &[PathBuf],
    filter: &FilterChoice,
    calibration: &Calibration,
    start_s: f64,
) -> Result<Vec<(FileScore, Summary)>> {
    type Slot = Mutex<Option<Result<(FileScore, Summary)>>>;
    let results: Vec<Slot> = paths.iter().map(|_| Mutex::new(None)).collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(paths.len());
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                if i >= paths.len() {
                    break;
                }
                let r = evaluate_file(&paths[i], filter, calibration, start_s);
                if let Ok(mut slot) = results[i].lock() {
                    *slot = Some(r);
                }
            });
        }
    });
    results
        .into_iter()
        .map(|m| {
            m.into_inner()
                .ok()
                .flatten()
                .unwrap_or_else(|| bail!("a worker thread failed"))
        })
        .collect()
}

/// The markdown table of file scores and their mean.
pub fn table(scores: &[FileScore]) -> String {
    let mut s = String::from(
        "| file | inclination RMSE (°) | p95 (°) | max (°) | roll RMSE (°) | pitch RMSE (°) | samples |\n|---|---:|---:|---:|---:|---:|---:|\n",
    );
    for f in scores {
        s += &format!(
            "| {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {} |\n",
            f.file,
            f.inclination_rmse_deg,
            f.inclination_p95_deg,
            f.inclination_max_deg,
            f.roll_rmse_deg,
            f.pitch_rmse_deg,
            f.scored_samples
        );
    }
    s
}

/// Mean of the per-file inclination RMSEs.
pub fn mean_rmse(scores: &[FileScore]) -> f64 {
    scores.iter().map(|f| f.inclination_rmse_deg).sum::<f64>() / scores.len().max(1) as f64
}

/// Run `inclino evaluate`.
pub fn run(args: &EvaluateArgs) -> Result<()> {
    args.filter.build()?; // refuse bad settings before reading anything
    let start_s = args.start.seconds()?;
    let calibration = args.calibration.load()?;
    let results = evaluate_files(&args.inputs, &args.filter, &calibration, start_s)?;
    for (score, summary) in &results {
        eprint!("{}", summary.report(&score.file));
    }
    let scores: Vec<FileScore> = results.into_iter().map(|(s, _)| s).collect();
    let mean = mean_rmse(&scores);
    if args.json {
        let out = json!({
            "filter": args.filter.describe(),
            "start_s": start_s,
            "files": scores,
            "mean_inclination_rmse_deg": mean,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!("Filter: {}", args.filter.label());
        if start_s > 0.0 {
            println!("Switched on {start_s} s into each log.");
        }
        println!();
        print!("{}", table(&scores));
        println!(
            "\nMean inclination RMSE over {} files: {mean:.3}°",
            scores.len()
        );
    }
    Ok(())
}

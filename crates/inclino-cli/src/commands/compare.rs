//! `inclino compare`: inclination RMSE of several filters on several logs.
use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::Args;
use inclino_plot::BarChart;
use serde_json::json;

use super::{CalibrationOption, StartOption};
use crate::filter_choice::{filter_names, FilterChoice};
use inclino_runner::loaded::{score_all, LoadedLog};

/// Arguments of `inclino compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Logs with truth (canonical CSV, optionally gzipped, with optional sidecars).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Filters to compare (comma-separated; `NAME:offline` runs a filter offline); default: all.
    #[arg(long, value_delimiter = ',', value_name = "NAMES")]
    pub filters: Vec<String>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Write a bar chart (SVG).
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub calibration: CalibrationOption,
    #[command(flatten)]
    pub start: StartOption,
}

fn short(name: &str) -> String {
    let base = std::path::Path::new(name)
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_else(|| name.to_string());
    base.trim_end_matches(".gz")
        .trim_end_matches(".csv")
        .to_string()
}

/// Run `inclino compare`.
pub fn run(args: &CompareArgs) -> Result<()> {
    if let Some(p) = &args.plot {
        let inputs = args
            .inputs
            .iter()
            .map(PathBuf::as_path)
            .chain(args.calibration.calibration.as_deref());
        inclino_io::output_file::refuse_if_input(p, inputs)?;
    }
    let names: Vec<String> = if args.filters.is_empty() {
        filter_names()
            .into_iter()
            .map(String::from)
            .chain(["default:offline".to_string()])
            .collect()
    } else {
        args.filters.clone()
    };
    let mut settings = Vec::new();
    for n in &names {
        let (base, offline) = match n.strip_suffix(":offline") {
            Some(b) => (b, true),
            None => (n.as_str(), false),
        };
        let opts = FilterChoice {
            offline,
            ..FilterChoice::named(base)
        };
        opts.spec()?;
        settings.push((n.clone(), opts));
    }
    if settings.is_empty() {
        bail!("no filter to compare");
    }
    let start_s = args.start.seconds()?;
    let calibration = args.calibration.load()?;
    let logs = LoadedLog::load_all(&args.inputs)?
        .into_iter()
        .map(|l| l.switched_on_after(start_s))
        .collect::<Result<Vec<_>>>()?;
    let mut table: Vec<Vec<f64>> = Vec::new(); // [filter][file]
    for (k, (_, opts)) in settings.iter().enumerate() {
        let scored = score_all(&logs, opts, &calibration)?;
        if k == 0 {
            // What the first filter's run found in each log (skipped rows, gaps, units, the
            // speed input, the mount), as `evaluate` reports it.
            for (log, (_, summary)) in logs.iter().zip(&scored) {
                eprint!("{}", summary.report(&log.name));
            }
        }
        table.push(scored.iter().map(|(s, _)| s.inclination_rmse_deg).collect());
    }
    let means: Vec<f64> = table
        .iter()
        .map(|v| v.iter().sum::<f64>() / v.len().max(1) as f64)
        .collect();
    let files: Vec<String> = logs.iter().map(|l| short(&l.name)).collect();
    if let Some(p) = &args.plot {
        BarChart {
            title: "Inclination RMSE per file and filter".into(),
            y_label: "inclination RMSE (°)".into(),
            categories: files.iter().cloned().chain(["mean".to_string()]).collect(),
            series: settings
                .iter()
                .zip(&table)
                .zip(&means)
                .map(|(((n, _), v), m)| (n.clone(), v.iter().copied().chain([*m]).collect()))
                .collect(),
        }
        .write(p, 1400, 600)?;
    }
    if args.json {
        let out = json!({
            "filters": settings.iter().map(|s| s.0.clone()).collect::<Vec<_>>(),
            "start_s": start_s,
            "files": logs.iter().enumerate().map(|(i, l)| {
                let per: serde_json::Map<String, serde_json::Value> = settings.iter().zip(&table).map(|((n, _), v)| (n.clone(), json!(v[i]))).collect();
                json!({"file": l.name, "inclination_rmse_deg": per})
            }).collect::<Vec<_>>(),
            "mean_inclination_rmse_deg": settings.iter().zip(&means).map(|((n, _), m)| (n.clone(), json!(m))).collect::<serde_json::Map<_, _>>(),
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        if start_s > 0.0 {
            println!("Switched on {start_s} s into each log.\n");
        }
        let mut s = String::from("| file |");
        for (n, _) in &settings {
            s += &format!(" {n} |");
        }
        s += "\n|---|";
        s += &"---:|".repeat(settings.len());
        s.push('\n');
        for (i, f) in files.iter().enumerate() {
            s += &format!("| {f} |");
            for v in &table {
                s += &format!(" {:.3} |", v[i]);
            }
            s.push('\n');
        }
        s += "| **mean** |";
        for m in &means {
            s += &format!(" **{m:.3}** |");
        }
        println!("Inclination RMSE (°), movement phases, t ≥ 10 s.\n\n{s}");
    }
    Ok(())
}

//! `inclino tune`: the parameters of a filter that minimise the mean inclination RMSE over a set
//! of logs — the seed's "series of tests", automated.
//!
//! The search is the runner's ([`inclino_runner::tune`]); this is its arguments and output.
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use serde_json::json;

use super::CalibrationOption;
use crate::filter_choice::FilterChoice;
use crate::progress;
use inclino_runner::loaded::LoadedLog;
use inclino_runner::tune::{check_ranges, coordinate_descent, ParamRange, POINTS};

/// Arguments of `inclino tune`.
#[derive(Debug, Args)]
pub struct TuneArgs {
    /// Logs with truth.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Filter to tune.
    #[arg(long, value_name = "NAME")]
    pub filter: String,
    /// A parameter and its search interval, `NAME=LO:HI` (repeatable).
    #[arg(long = "param", value_name = "NAME=LO:HI", required = true)]
    pub params: Vec<String>,
    /// Tune the offline (forward–backward) mode.
    #[arg(long)]
    pub offline: bool,
    /// Coordinate-descent sweeps.
    #[arg(long, default_value_t = 3)]
    pub sweeps: usize,
    /// Print JSON instead of TOML.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub calibration: CalibrationOption,
}

/// Run `inclino tune`.
pub fn run(args: &TuneArgs) -> Result<()> {
    let ranges: Vec<ParamRange> = args
        .params
        .iter()
        .map(|p| ParamRange::parse(p))
        .collect::<Result<_>>()?;
    let base = FilterChoice {
        offline: args.offline,
        ..FilterChoice::named(&args.filter)
    };
    // Refused now, not after the logs are read and the search has begun.
    check_ranges(&base, &ranges)?;
    let calibration = args.calibration.load()?;
    let logs = LoadedLog::load_all(&args.inputs)?;
    let pb = progress::bar((args.sweeps * ranges.len() * POINTS) as u64 + 1, "tuning");
    let tuned = coordinate_descent(&logs, &base, &calibration, &ranges, args.sweeps, || {
        pb.inc(1)
    })?;
    let (best, start) = (tuned.best_deg, tuned.start_deg);
    pb.finish_and_clear();
    if args.json {
        let params: serde_json::Map<String, serde_json::Value> = tuned
            .values
            .iter()
            .map(|(name, v)| (name.clone(), json!(v)))
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(
                &json!({"filter": args.filter, "offline": args.offline, "params": params, "mean_inclination_rmse_deg": best, "start_mean_inclination_rmse_deg": start, "files": logs.len()})
            )?
        );
    } else {
        println!(
            "# inclino tune: mean inclination RMSE {best:.4}° over {} files (start {start:.4}°)",
            logs.len()
        );
        println!("filter = \"{}\"\n\n[params]", args.filter);
        for (name, v) in &tuned.values {
            println!("{name} = {v}");
        }
    }
    Ok(())
}

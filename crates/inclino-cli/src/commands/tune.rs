//! `inclino tune`: the parameters of a filter that minimise the mean inclination RMSE over a set
//! of logs — the seed's "series of tests", automated.
//!
//! Search: coordinate descent. Each sweep tries, for every parameter in turn, 9 values spread
//! over its current interval (log-spaced when the interval spans more than a decade) with the
//! other parameters held, keeps the best, and halves the interval around it; three sweeps.
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use serde_json::json;

use super::CalibrationOption;
use crate::filter_choice::FilterChoice;
use crate::progress;
use inclino_runner::loaded::{score_all, LoadedLog};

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

struct Range {
    name: String,
    lo: f64,
    hi: f64,
}

fn parse(p: &str) -> Result<Range> {
    let (name, r) = p
        .split_once('=')
        .with_context(|| format!("--param wants NAME=LO:HI, got `{p}`"))?;
    let (lo, hi) = r
        .split_once(':')
        .with_context(|| format!("--param {name}: wants LO:HI, got `{r}`"))?;
    let lo: f64 = lo
        .trim()
        .parse()
        .with_context(|| format!("--param {name}: `{lo}` is not a number"))?;
    let hi: f64 = hi
        .trim()
        .parse()
        .with_context(|| format!("--param {name}: `{hi}` is not a number"))?;
    if !(lo.is_finite() && hi.is_finite() && lo < hi && lo >= 0.0) {
        bail!("--param {name}: the interval must be 0 ≤ LO < HI, got {lo}:{hi}");
    }
    Ok(Range {
        name: name.trim().to_string(),
        lo,
        hi,
    })
}

fn grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let log = lo > 0.0 && hi / lo > 10.0;
    (0..n)
        .map(|i| {
            let f = i as f64 / (n - 1) as f64;
            if log {
                (lo.ln() + f * (hi.ln() - lo.ln())).exp()
            } else {
                lo + f * (hi - lo)
            }
        })
        .collect()
}

/// Run `inclino tune`.
pub fn run(args: &TuneArgs) -> Result<()> {
    let mut ranges: Vec<Range> = args
        .params
        .iter()
        .map(|p| parse(p))
        .collect::<Result<_>>()?;
    let base = FilterChoice {
        offline: args.offline,
        ..FilterChoice::named(&args.filter)
    };
    let defaults = base.spec()?.params;
    for (i, r) in ranges.iter().enumerate() {
        if ranges[..i].iter().any(|earlier| earlier.name == r.name) {
            bail!(
                "--param {} is given twice; give each parameter one interval",
                r.name
            );
        }
        if !defaults.contains_key(&r.name) {
            bail!(
                "filter `{}` has no parameter `{}`; its parameters: {}",
                args.filter,
                r.name,
                defaults.keys().cloned().collect::<Vec<_>>().join(", ")
            );
        }
    }
    // Both ends of every interval must be values the parameter takes: refused now, not after
    // the logs are read and the search has begun.
    for r in &ranges {
        for end in [r.lo, r.hi] {
            FilterChoice {
                params: vec![format!("{}={end}", r.name)],
                ..base.clone()
            }
            .spec()
            .with_context(|| format!("--param {}={}:{}", r.name, r.lo, r.hi))?;
        }
    }
    let calibration = args.calibration.load()?;
    let logs = LoadedLog::load_all(&args.inputs)?;
    let mut current: Vec<f64> = ranges
        .iter()
        .map(|r| defaults[&r.name].clamp(r.lo, r.hi))
        .collect();
    let names: Vec<String> = ranges.iter().map(|r| r.name.clone()).collect();
    let opts = |values: &[f64]| FilterChoice {
        params: names
            .iter()
            .zip(values)
            .map(|(n, v)| format!("{n}={v}"))
            .collect(),
        ..base.clone()
    };
    let mean = |values: &[f64]| -> Result<f64> {
        let s = score_all(&logs, &opts(values), &calibration)?;
        Ok(s.iter().map(|f| f.inclination_rmse_deg).sum::<f64>() / s.len() as f64)
    };
    let points = 9;
    let pb = progress::bar((args.sweeps * ranges.len() * points) as u64 + 1, "tuning");
    let mut best = mean(&current)?;
    let start = best;
    pb.inc(1);
    for _ in 0..args.sweeps {
        for i in 0..ranges.len() {
            let candidates = grid(ranges[i].lo, ranges[i].hi, points);
            for v in candidates {
                let mut trial = current.clone();
                trial[i] = v;
                let m = mean(&trial)?;
                if m < best {
                    best = m;
                    current = trial;
                }
                pb.inc(1);
            }
            let r = &mut ranges[i];
            let width = (r.hi - r.lo) / 4.0;
            let (lo, hi) = (
                (current[i] - width).max(r.lo),
                (current[i] + width).min(r.hi),
            );
            r.lo = lo;
            r.hi = hi.max(lo + 1e-12);
        }
    }
    pb.finish_and_clear();
    if args.json {
        let params: serde_json::Map<String, serde_json::Value> = ranges
            .iter()
            .zip(&current)
            .map(|(r, v)| (r.name.clone(), json!(v)))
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
        for (r, v) in ranges.iter().zip(&current) {
            println!("{} = {}", r.name, v);
        }
    }
    Ok(())
}

//! `inclino calibrate speed-delay`: how old a speed source's fixes are when they arrive (a GNSS
//! receiver's latency), from drives logged with them, without any truth.
//!
//! The `vehicle` filter carries its forward speed on the IMU between fixes and compares each fix
//! with its estimate of the time the fix was measured, `speed_delay_s` ago. Compared with the
//! wrong time, a fix differs from the estimate by the vehicle's acceleration times the error in
//! the age: the mean square of those residuals is smallest at the true age. This runs the filter
//! over the logs once per candidate age and reports the residuals; the best age is what to give
//! `--param speed_delay_s`.
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use inclino_core::filter::SpeedAided;
use inclino_core::sample_clock::{SampleClock, TimeStep};
use inclino_core::vehicle_tilt::{VehicleTilt, SPEED_HISTORY_S};
use inclino_core::{Filter, ImuSample};
use inclino_io::LogReader;
use serde_json::json;

use super::CalibrationOption;
use crate::filter_choice::FilterChoice;

/// Arguments of `inclino calibrate speed-delay`.
#[derive(Debug, Args)]
pub struct SpeedDelayArgs {
    /// Drives logged with the speed source: a `speed_m_s` column holding each fix on the row where
    /// it arrived and NaN between (what `inclino run --gnss --log` writes).
    #[arg(value_name = "FILES", required = true)]
    pub files: Vec<PathBuf>,
    /// Longest age tried, s.
    #[arg(long, default_value_t = 1.0, value_name = "S", value_parser = crate::number_arg::finite, allow_negative_numbers = true)]
    pub max_s: f64,
    /// Step between the ages tried, s.
    #[arg(long, default_value_t = 0.02, value_name = "S", value_parser = crate::number_arg::finite, allow_negative_numbers = true)]
    pub step_s: f64,
    /// `vehicle` filter parameters other than the age (`--param NAME=VALUE`).
    #[arg(long = "param", value_name = "NAME=VALUE")]
    pub params: Vec<String>,
    #[command(flatten)]
    pub calibration: CalibrationOption,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

/// A log's usable samples: the calibrated sample, its time step (none that does not increase),
/// and the speed fix that arrived with it.
struct Drive {
    samples: Vec<(ImuSample, TimeStep, Option<f64>)>,
    fixes: usize,
}

fn read_drive(path: &PathBuf, calibration: &CalibrationOption) -> Result<Drive> {
    let cal = calibration.load()?;
    let reader = LogReader::open(path)?.without_truth();
    if !reader.has_speed() {
        bail!(
            "{}: no `speed_m_s` column: log the drive with its speed source (`inclino run --gnss PORT --log FILE`)",
            path.display()
        );
    }
    let mut clock = SampleClock::default();
    let (mut samples, mut fixes) = (Vec::new(), 0);
    for row in reader {
        let r = row?;
        let step = clock.advance(r.t_s);
        if matches!(step, TimeStep::NotIncreasing { .. }) {
            continue;
        }
        let s = cal.apply(&r.gyro, &r.accel);
        if !s.is_finite() {
            continue;
        }
        let fix = r.speed_m_s.filter(|v| v.is_finite());
        fixes += usize::from(fix.is_some());
        samples.push((s, step, fix));
    }
    Ok(Drive { samples, fixes })
}

/// Mean square speed residual and its count over the drives, with the fixes taken as `age_s`
/// old.
fn residuals(drives: &[Drive], spec: &crate::filter_choice::FilterSpec, age_s: f64) -> (f64, u64) {
    let mut params = spec.vehicle_params();
    params.speed_delay_s = age_s;
    let (mut sum, mut n) = (0.0, 0u64);
    for d in drives {
        // (A reset after a gap keeps the residuals: they are the run's.)
        let mut f = VehicleTilt::new(params);
        for &(s, step, fix) in &d.samples {
            let Some(dt) = step.dt_for(&mut f) else {
                continue;
            };
            if let Some(v) = fix {
                f.set_speed(v);
            }
            f.update(&s, dt);
        }
        let (a, b) = f.state().speed_residuals;
        sum += a;
        n += b;
    }
    (if n > 0 { sum / n as f64 } else { f64::NAN }, n)
}

/// Run `inclino calibrate speed-delay`.
pub fn run(args: &SpeedDelayArgs) -> Result<()> {
    if !(args.step_s > 0.0 && args.max_s >= 0.0 && args.max_s <= SPEED_HISTORY_S + 1e-9) {
        bail!(
            "--step-s must be > 0 and --max-s within 0…{SPEED_HISTORY_S} s (the filter's speed history), got {} and {}",
            args.step_s,
            args.max_s
        );
    }
    // Each candidate age runs the filter over every drive once.
    const MOST_AGES: f64 = 1000.0;
    if args.max_s / args.step_s > MOST_AGES {
        bail!(
            "--max-s / --step-s is {:.0} candidate ages: at most {MOST_AGES} (a step of at least {} s here)",
            args.max_s / args.step_s,
            args.max_s / MOST_AGES
        );
    }
    let spec = FilterChoice {
        params: args.params.clone(),
        ..FilterChoice::named("vehicle")
    }
    .spec()?;
    let drives: Vec<Drive> = args
        .files
        .iter()
        .map(|p| read_drive(p, &args.calibration))
        .collect::<Result<_>>()?;
    let fixes: usize = drives.iter().map(|d| d.fixes).sum();
    if fixes < 20 {
        bail!("only {fixes} speed fixes in the logs: at least 20 are needed (a few minutes of driving with speed changes)");
    }
    let steps = (args.max_s / args.step_s).round() as usize;
    let table: Vec<(f64, f64)> = (0..=steps)
        .map(|k| {
            let age = (k as f64 * args.step_s).min(args.max_s);
            (age, residuals(&drives, &spec, age).0)
        })
        .collect();
    let (best_age, best_ms) = table
        .iter()
        .copied()
        .filter(|(_, r)| r.is_finite())
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .context("no residuals (no fix was used)")?;
    let at_zero = table.first().map_or(f64::NAN, |r| r.1);
    if args.json {
        let rows: Vec<_> = table
            .iter()
            .map(|(a, r)| json!({"age_s": a, "residual_rms_m_s": r.sqrt()}))
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "fixes": fixes,
                "speed_delay_s": best_age,
                "residual_rms_m_s": best_ms.sqrt(),
                "residual_rms_at_zero_m_s": at_zero.sqrt(),
                "ages": rows,
            }))?
        );
    } else {
        println!(
            "{fixes} speed fixes; residual RMS {:.4} m/s taken as current, {:.4} m/s at {best_age:.2} s.",
            at_zero.sqrt(),
            best_ms.sqrt()
        );
        if best_age >= args.max_s - 1e-9 && args.max_s < SPEED_HISTORY_S {
            println!("The best age is the longest tried: try a larger --max-s.");
        }
        println!("\nFor a --filter-config file (`filter = \"vehicle\"`):\n\n[params]\nspeed_delay_s = {best_age:.2}");
    }
    Ok(())
}

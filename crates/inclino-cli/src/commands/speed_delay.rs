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

use anyhow::{bail, Result};
use clap::Args;
use inclino_calib::speed_delay::{check_ages, fit_speed_delay, Drive, SpeedDelayFit};
use inclino_core::filters::vehicle_tilt::SPEED_HISTORY_S;
use inclino_core::sample_clock::SampleClock;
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

/// A drive logged with its speed source, through the time policy of every log.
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
    let mut drive = Drive::default();
    for row in reader {
        let r = row?;
        drive.push(
            cal.apply_at(&r.gyro, &r.accel, r.temp_c),
            clock.advance(r.t_s),
            r.speed_m_s,
        );
    }
    Ok(drive)
}

/// Run `inclino calibrate speed-delay`.
pub fn run(args: &SpeedDelayArgs) -> Result<()> {
    check_ages(args.step_s, args.max_s)?;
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
    let fit = fit_speed_delay(&drives, &spec.vehicle_params(), args.step_s, args.max_s)?;
    let SpeedDelayFit {
        ages: table,
        best_age_s: best_age,
        best_ms,
        at_zero_ms: at_zero,
        fixes,
    } = fit;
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

//! `inclino calibrate thermal`: how the sensor's offsets change with its die temperature, from
//! recordings at rest across a temperature range (the fit is `inclino_calib::thermal_fit`'s).
use std::path::PathBuf;

use anyhow::{anyhow, bail, Context, Result};
use clap::Args;
use inclino_calib::thermal_fit::{fit_thermal, AxisFit, ThermalSeries, Window};
use inclino_core::mount::Mount;
use inclino_core::Calibration;
use inclino_io::profile::ProfileFile;
use inclino_io::LogReader;
use serde_json::json;

use super::CalibrationOption;

/// Arguments of `inclino calibrate thermal`.
#[derive(Debug, Args)]
pub struct ThermalArgs {
    /// Recordings at rest with a `temp_c` column (`inclino run --log` writes one), each at one
    /// pose, together spanning at least 10 °C: a warm-up after power-on, a car's stops through a
    /// day, a freezer-to-room soak.
    #[arg(value_name = "FILES", required = true)]
    pub files: Vec<PathBuf>,
    /// The temperature the main calibration was taken at, where every curve is zero, °C.
    #[arg(long, default_value_t = 25.0, value_name = "C", value_parser = crate::number_arg::finite, allow_negative_numbers = true)]
    pub reference_c: f64,
    /// Write the profile: the `--calibration` profile's tables (or identity ones) with
    /// `[accelerometer.thermal]` and `[gyroscope.thermal]` from this fit.
    #[arg(short = 'o', long = "output", value_name = "FILE.toml")]
    pub output: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub calibration: CalibrationOption,
}

/// The windows at rest of one log, calibrated by `cal`.
fn windows_of(path: &PathBuf, cal: &Calibration) -> Result<(Vec<Window>, usize)> {
    let reader = LogReader::open(path)?.without_truth();
    if !reader.has_temperature() {
        bail!(
            "{}: no `temp_c` column: record with the sensor's temperature (`inclino run --log` \
             writes it)",
            path.display()
        );
    }
    let mut series = ThermalSeries::default();
    for row in reader {
        let r = row?;
        let s = cal.apply(&r.gyro, &r.accel);
        let Some(temp) = r.temp_c else { continue };
        series
            .push(r.t_s, temp, &s.gyro_rad_s, &s.accel_m_s2)
            .map_err(|e| anyhow!("{}: line {}: {e}", path.display(), r.line))?;
    }
    Ok(series.finish())
}

fn axis_json(a: &AxisFit, unit_scale: f64) -> serde_json::Value {
    json!({
        "order": a.order,
        "coefficients": a.coefficients.map(|c| c * unit_scale),
        "sigma": a.sigma * unit_scale,
        "residual_rms": a.residual_rms * unit_scale,
        "held_out_rms": a.held_out_rms * unit_scale,
    })
}

/// Run `inclino calibrate thermal`.
pub fn run(args: &ThermalArgs) -> Result<()> {
    if let Some(out) = &args.output {
        let inputs = args
            .files
            .iter()
            .map(PathBuf::as_path)
            .chain(args.calibration.calibration.as_deref());
        inclino_io::output_file::refuse_if_input(out, inputs)?;
    }
    let base = args.calibration.load()?;
    // Fitted in sensor axes, after eqs. (1)–(2) and before any thermal model the profile has.
    let sensor_axes = Calibration {
        mount: Mount::default(),
        accel_thermal: None,
        gyro_thermal: None,
        ..base
    };
    let (mut windows, mut moving) = (Vec::new(), 0);
    for f in &args.files {
        let (w, m) = windows_of(f, &sensor_axes)?;
        windows.extend(w);
        moving += m;
    }
    let fit = fit_thermal(&windows, args.reference_c)?;
    if let Some(out) = &args.output {
        let cal = fit.calibration(&base);
        let body = format!(
            "# inclino calibrate thermal: the offsets' change with temperature, {:.1}–{:.1} °C\n{}",
            fit.min_c,
            fit.max_c,
            ProfileFile::from_calibration(&cal).to_toml()
        );
        inclino_io::output_file::write_file(out, body)
            .with_context(|| format!("cannot write {}", out.display()))?;
    }
    let mg = 1e3 / inclino_core::STANDARD_GRAVITY_M_S2;
    let deg = 1f64.to_degrees();
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "reference_c": fit.reference_c,
                "min_c": fit.min_c,
                "max_c": fit.max_c,
                "windows": fit.windows,
                "windows_moving": moving,
                "accel_mg": fit.accel.iter().map(|a| axis_json(a, mg)).collect::<Vec<_>>(),
                "gyro_deg_s": fit.gyro.iter().map(|a| axis_json(a, deg)).collect::<Vec<_>>(),
            }))?
        );
        return Ok(());
    }
    println!(
        "Offset change from {:.1} °C, valid over {:.1}–{:.1} °C ({} windows of {} s at rest{}):\n",
        fit.reference_c,
        fit.min_c,
        fit.max_c,
        fit.windows,
        inclino_calib::thermal_fit::WINDOW_S,
        if moving > 0 {
            format!(", {moving} with motion left out")
        } else {
            String::new()
        }
    );
    println!(
        "| axis | order | change at {:.0} °C | at {:.0} °C | 1σ | c1, c2, c3 (per °C, °C², °C³) |",
        fit.min_c, fit.max_c
    );
    println!("|---|---:|---:|---:|---:|---|");
    let (accel, gyro) = (fit.accel_model(), fit.gyro_model());
    let rows = fit
        .accel
        .iter()
        .zip(["ax", "ay", "az"])
        .enumerate()
        .map(|(i, (a, n))| (n, i, a, &accel, mg, "mg"))
        .chain(
            fit.gyro
                .iter()
                .zip(["gx", "gy", "gz"])
                .enumerate()
                .map(|(i, (a, n))| (n, i, a, &gyro, deg, "°/s")),
        );
    for (name, i, a, model, scale, unit) in rows {
        let at = |t: f64| model.change_at(t)[i] * scale;
        println!(
            "| {name} | {} | {:+.3} {unit} | {:+.3} {unit} | {:.3} {unit} | {:.3e}, {:.3e}, {:.3e} |",
            a.order,
            at(fit.min_c),
            at(fit.max_c),
            a.sigma * scale,
            a.coefficients[0] * scale,
            a.coefficients[1] * scale,
            a.coefficients[2] * scale,
        );
    }
    println!(
        "\nThe change is relative to the reference temperature; outside the valid range it holds \
         its value at the nearer end.{}",
        match &args.output {
            Some(p) => format!(
                " Profile written to {}: pass it as --calibration.",
                p.display()
            ),
            None => " Write the profile with -o FILE.toml (with --calibration, its tables too)."
                .to_string(),
        }
    );
    Ok(())
}

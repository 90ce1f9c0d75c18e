//! `inclino calibrate accel|gyro|all`: estimate K, U_a0, R, U_ω0 (eqs. (1)–(2)) from logs and
//! write the profile `--calibration` loads.
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use inclino_calib::accel_fit::{fit_recordings, AccelFit};
use inclino_calib::g_sensitivity_fit::{fit_g_sensitivity, GSensitivityFit};
use inclino_calib::gyro_fit::{fit_rotations, fit_turntable, GyroFit, TurntableRun};
use inclino_calib::series::SeriesUnits;
use inclino_calib::static_detect::static_poses;
use inclino_calib::RawSeries;
use inclino_core::calibration::Sensor;
use inclino_core::nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use inclino_core::{Calibration, SensorModel};
use inclino_io::profile::ProfileFile;
use inclino_io::{LogReader, LogUnits};
use serde_json::json;

/// `inclino calibrate` subcommands.
#[derive(Debug, Subcommand)]
pub enum CalibrateCommand {
    /// Accelerometer K and U_a0 from static poses (known with --poses, else unknown poses).
    Accel(AccelArgs),
    /// Gyroscope R and U_ω0 from turntable runs or hand rotations.
    Gyro(GyroArgs),
    /// Both, merged into one profile.
    All(AllArgs),
    /// The gyro's sensitivity to specific force (3×3, °/s per g) from static poses, with the
    /// `--base` profile's K and R applied; beyond the seed's model.
    Gsens(GSensArgs),
    /// How old a speed source's fixes are when they arrive (a GNSS receiver's latency), from
    /// drives logged with them: the `vehicle` filter's `speed_delay_s`.
    SpeedDelay(super::speed_delay::SpeedDelayArgs),
    /// How the offsets change with the die temperature, from recordings at rest across at least
    /// 10 °C (a `temp_c` column): the change per axis from a reference temperature, with its
    /// polynomial order (chosen on held-out data), 1σ and valid range.
    Thermal(super::thermal::ThermalArgs),
}

/// Arguments of `inclino calibrate gsens`.
#[derive(Debug, Args)]
pub struct GSensArgs {
    /// Logs with static poses, each axis once up and once down (the accelerometer's pose logs
    /// serve), raw or SI columns.
    #[arg(value_name = "FILES", required = true)]
    pub files: Vec<PathBuf>,
    #[command(flatten)]
    pub out: Output,
}

/// Arguments of `inclino calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    #[command(subcommand)]
    pub command: CalibrateCommand,
}

/// Refuse a profile output that is one of the command's inputs (a log, a turntable run, a base
/// or calibration profile), before any work.
fn refuse_overwriting_inputs(command: &CalibrateCommand) -> Result<()> {
    let turntable = |g: &GyroOptions| -> Vec<PathBuf> {
        g.turntable
            .iter()
            .map(|t| PathBuf::from(t.split(':').next().unwrap_or(t)))
            .chain(g.rotations.iter().cloned())
            .collect()
    };
    let (out, mut inputs): (&Output, Vec<PathBuf>) = match command {
        CalibrateCommand::SpeedDelay(_) | CalibrateCommand::Thermal(_) => return Ok(()),
        CalibrateCommand::Accel(a) => (
            &a.out,
            a.accel
                .files
                .iter()
                .chain(&a.accel.poses)
                .cloned()
                .collect(),
        ),
        CalibrateCommand::Gyro(g) => {
            let mut v = turntable(&g.gyro);
            v.extend(g.calibration.iter().cloned());
            (&g.out, v)
        }
        CalibrateCommand::Gsens(a) => (&a.out, a.files.clone()),
        CalibrateCommand::All(a) => {
            let mut v: Vec<PathBuf> = a.accel_files.iter().chain(&a.poses).cloned().collect();
            v.extend(turntable(&a.gyro));
            (&a.out, v)
        }
    };
    inputs.extend(out.base.iter().cloned());
    if let Some(p) = &out.output {
        inclino_io::output_file::refuse_if_input(p, inputs.iter().map(PathBuf::as_path))?;
    }
    Ok(())
}

/// Output options.
#[derive(Debug, Args)]
pub struct Output {
    /// Write the profile (TOML) here; the report goes into its comments too.
    #[arg(short = 'o', long = "output", value_name = "profile.toml")]
    pub output: Option<PathBuf>,
    /// Take the part not calibrated here from this profile (default: identity).
    #[arg(long, value_name = "FILE")]
    pub base: Option<PathBuf>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Accelerometer options.
#[derive(Debug, Args)]
pub struct AccelOptions {
    /// Logs with static poses (raw or SI columns), in order.
    #[arg(value_name = "FILES")]
    pub files: Vec<PathBuf>,
    /// The up direction (body axes) or pose quaternion of each static interval, in order: JSON,
    /// e.g. the sidecar `inclino simulate positions` writes, or `[[0,0,1],[0,0,-1],…]`.
    #[arg(long, value_name = "FILE")]
    pub poses: Option<PathBuf>,
}

/// Gyro options.
#[derive(Debug, Args)]
pub struct GyroOptions {
    /// A turntable run: `FILE:AXIS:RATE_DEG_S` (AXIS x, y or z up on the table; RATE signed).
    #[arg(long, value_name = "FILE:AXIS:RATE_DEG_S")]
    pub turntable: Vec<String>,
    /// A log of hand rotations between static poses (no turntable).
    #[arg(long, value_name = "FILE")]
    pub rotations: Vec<PathBuf>,
}

/// Arguments of `inclino calibrate accel`.
#[derive(Debug, Args)]
pub struct AccelArgs {
    #[command(flatten)]
    pub accel: AccelOptions,
    #[command(flatten)]
    pub out: Output,
}

/// Arguments of `inclino calibrate gyro`.
#[derive(Debug, Args)]
pub struct GyroArgs {
    #[command(flatten)]
    pub gyro: GyroOptions,
    /// Accelerometer calibration for the gravity directions of `--rotations` (default: the
    /// `--base` profile's, else identity).
    #[arg(long, value_name = "FILE")]
    pub calibration: Option<PathBuf>,
    #[command(flatten)]
    pub out: Output,
}

/// Arguments of `inclino calibrate all`.
#[derive(Debug, Args)]
pub struct AllArgs {
    /// Logs with static poses for the accelerometer.
    #[arg(long = "accel", value_name = "FILE", required = true)]
    pub accel_files: Vec<PathBuf>,
    /// Poses of the accelerometer files' static intervals (JSON).
    #[arg(long, value_name = "FILE")]
    pub poses: Option<PathBuf>,
    #[command(flatten)]
    pub gyro: GyroOptions,
    #[command(flatten)]
    pub out: Output,
}

fn load_series(path: &Path) -> Result<RawSeries> {
    let reader = LogReader::open(path)?;
    let units = match reader.units() {
        LogUnits::Si => SeriesUnits::Si,
        LogUnits::Raw => SeriesUnits::Raw,
    };
    // A read error ends the rows and is the answer, naming its line.
    let mut read_error = None;
    let rows = reader.map_while(|r| match r {
        Ok(r) => Some((r.line, r.t_s, r.gyro, r.accel)),
        Err(e) => {
            read_error = Some(e);
            None
        }
    });
    let (s, skipped) = RawSeries::from_rows(path.display().to_string(), rows, units);
    if let Some(e) = read_error {
        return Err(e.into());
    }
    if let Some(line) = skipped.first {
        eprintln!(
            "inclino: warning: {}: {} rows not finite or beyond the sensor's range skipped (the first on line {line})",
            path.display(),
            skipped.count,
        );
    }
    if s.len() < 10 {
        bail!(
            "{}: {} usable rows; record a longer log",
            path.display(),
            s.len()
        );
    }
    Ok(s)
}

fn load_poses(path: &Path) -> Result<Vec<Vector3<f64>>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let v: serde_json::Value = serde_json::from_str(&text)
        .with_context(|| format!("{}: not valid JSON", path.display()))?;
    let list = v
        .pointer("/trajectory/poses")
        .or_else(|| v.get("poses"))
        .or(Some(&v))
        .and_then(|x| x.as_array())
        .with_context(|| {
            format!(
                "{}: expected a list of poses (or a sidecar with trajectory.poses)",
                path.display()
            )
        })?;
    let num = |x: &serde_json::Value| x.as_f64();
    list.iter()
        .enumerate()
        .map(|(i, p)| {
            let bad = || {
                anyhow::anyhow!(
                    "{}: pose {i}: give `up_body` [x,y,z] or `quaternion` [w,x,y,z]",
                    path.display()
                )
            };
            let arr = |x: &serde_json::Value, n: usize| -> Option<Vec<f64>> {
                let a = x.as_array()?;
                (a.len() == n)
                    .then(|| a.iter().filter_map(num).collect::<Vec<f64>>())
                    .filter(|v| v.len() == n)
            };
            if let Some(u) = arr(p, 3).or_else(|| p.get("up_body").and_then(|x| arr(x, 3))) {
                let v = Vector3::new(u[0], u[1], u[2]);
                if v.norm() < 1e-9 {
                    return Err(bad());
                }
                return Ok(v.normalize());
            }
            if let Some(q) = p.get("quaternion").and_then(|x| arr(x, 4)) {
                let q = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]));
                return Ok(q.inverse() * Vector3::z());
            }
            Err(bad())
        })
        .collect()
}

fn accel_fit(o: &AccelOptions) -> Result<(AccelFit, serde_json::Value)> {
    let recordings: Vec<RawSeries> = o
        .files
        .iter()
        .map(|f| load_series(f))
        .collect::<Result<_>>()?;
    let poses = o.poses.as_deref().map(load_poses).transpose()?;
    let (fit, detections) = fit_recordings(&recordings, poses.as_deref())?;
    let detections: Vec<_> = o
        .files
        .iter()
        .zip(&detections)
        .map(|(f, d)| json!({"file": f.display().to_string(), "static_intervals": d.intervals.len(),
            "gyro_variance_threshold": d.gyro_variance_threshold, "accel_variance_threshold": d.accel_variance_threshold,
            "window_s": d.settings.window_s, "min_duration_s": d.settings.min_duration_s}))
        .collect();
    Ok((fit, json!(detections)))
}

fn parse_run(spec: &str) -> Result<TurntableRun> {
    let mut parts = spec.rsplitn(3, ':');
    let (rate, axis, file) = (parts.next(), parts.next(), parts.next());
    let (Some(rate), Some(axis), Some(file)) = (rate, axis, file) else {
        bail!("--turntable wants FILE:AXIS:RATE_DEG_S, got `{spec}`");
    };
    let axis = match axis {
        "x" | "X" => 0,
        "y" | "Y" => 1,
        "z" | "Z" => 2,
        a => bail!("--turntable {spec}: axis `{a}` must be x, y or z"),
    };
    let rate: f64 = rate
        .parse()
        .with_context(|| format!("--turntable {spec}: `{rate}` is not a rate in °/s"))?;
    if !rate.is_finite() || rate == 0.0 {
        bail!("--turntable {spec}: the rate must be a non-zero number of °/s");
    }
    Ok(TurntableRun {
        series: load_series(Path::new(file))?,
        axis,
        rate_deg_s: rate,
    })
}

fn gyro_fit(o: &GyroOptions, accel: &SensorModel) -> Result<GyroFit> {
    match (o.turntable.is_empty(), o.rotations.is_empty()) {
        (false, true) => {
            let runs: Vec<TurntableRun> = o.turntable.iter().map(|s| parse_run(s)).collect::<Result<_>>()?;
            Ok(fit_turntable(&runs)?)
        }
        (true, false) => {
            let series: Vec<RawSeries> = o.rotations.iter().map(|p| load_series(p)).collect::<Result<_>>()?;
            let a = *accel;
            Ok(fit_rotations(&series, &move |u| a.apply(u).normalize())?)
        }
        (true, true) => bail!("give turntable runs (--turntable FILE:AXIS:RATE_DEG_S, about x, y and z) or hand rotations (--rotations FILE)"),
        (false, false) => bail!("give either --turntable runs or --rotations logs, not both"),
    }
}

fn base(out: &Output) -> Result<Calibration> {
    match &out.base {
        Some(p) => inclino_io::load_profile(p).context("cannot use the --base profile"),
        None => Ok(Calibration::default()),
    }
}

fn finish(
    cal: Calibration,
    accel: Option<(&AccelFit, serde_json::Value)>,
    gyro: Option<&GyroFit>,
    gsens: Option<&GSensitivityFit>,
    out: &Output,
) -> Result<()> {
    let report = json!({
        "accelerometer": accel.as_ref().map(|(f, d)| json!({"fit": f, "detection": d})),
        "gyroscope": gyro,
        "gyro_g_sensitivity": gsens,
    });
    let mut text =
        String::from("# Calibration profile written by `inclino calibrate` (eqs. (1)-(2)).\n");
    if let Some((f, _)) = &accel {
        text += &format!(
            "# accelerometer: {} poses, residual RMS {:.4} m/s^2, cond(K) {:.3}; {}\n",
            f.poses, f.residual_rms_m_s2, f.condition_number, f.convention
        );
        text += &format!("#   offset 1-sigma {:?}\n", f.offset_sigma);
        for w in &f.warnings {
            text += &format!("#   warning: {w}\n");
        }
    } else {
        text += "# accelerometer: not calibrated here (from --base or identity)\n";
    }
    if let Some(g) = gyro {
        text += &format!(
            "# gyroscope: {} runs/rotations, cond(R) {:.3}, offset 1-sigma {:?}\n",
            g.residuals.len(),
            g.condition_number,
            g.offset_sigma
        );
        for r in &g.residuals {
            text += &format!("#   residual {:.3e}  {}\n", r.residual, r.source);
        }
        for w in &g.warnings {
            text += &format!("#   warning: {w}\n");
        }
    } else if gsens.is_none() {
        text += "# gyroscope: not calibrated here (from --base or identity)\n";
    }
    if let Some(g) = gsens {
        text += &format!(
            "# gyroscope g-sensitivity: {} poses, residual RMS {:.4} deg/s, 1-sigma per entry up to \
             {:.4} deg/s/g; offset U_w0 moved by R b, b = {:?} deg/s\n",
            g.poses,
            g.residual_rms_deg_s,
            g.sigma_deg_s_per_g.iter().flatten().fold(0.0f64, |a, &b| a.max(b)),
            g.offset_deg_s
        );
    }
    text += &ProfileFile::from_calibration(&cal).to_toml();
    if let Some(p) = &out.output {
        inclino_io::output_file::write_file(p, &text)
            .with_context(|| format!("cannot write {}", p.display()))?;
    }
    if out.json {
        println!(
            "{}",
            serde_json::to_string_pretty(
                &json!({"profile": ProfileFile::from_calibration(&cal), "report": report, "output": out.output.as_ref().map(|p| p.display().to_string())})
            )?
        );
    } else {
        print!("{text}");
    }
    Ok(())
}

/// `inclino calibrate gsens`: the static poses' calibrated means (the base profile without any
/// g-sensitivity or mount), the fit, and the profile with `S` and the offset moved by `R b`.
fn gsens(a: &GSensArgs) -> Result<()> {
    let cal = base(&a.out)?;
    let plain = Calibration {
        gyro_g_sensitivity: Matrix3::zeros(),
        mount: Default::default(),
        ..cal
    };
    let mut means = Vec::new();
    for f in &a.files {
        for i in &static_poses(&load_series(f)?)?.intervals {
            let m = plain.apply(&i.gyro(), &i.accel());
            means.push((m.gyro_rad_s, m.accel_m_s2));
        }
    }
    let fit = fit_g_sensitivity(&means)?;
    let r = *cal.gyroscope.scale();
    let gyroscope = SensorModel::new(
        Sensor::Gyroscope,
        r,
        cal.gyroscope.offset() + r * fit.offset_rad_s,
    )
    .map_err(|e| anyhow::anyhow!("the gyro model was refused: {e}"))?;
    let out = Calibration {
        gyroscope,
        gyro_g_sensitivity: fit.s_rad_s_per_m_s2,
        ..cal
    };
    finish(out, None, None, Some(&fit), &a.out)
}

/// Run `inclino calibrate`.
pub fn run(args: &CalibrateArgs) -> Result<()> {
    refuse_overwriting_inputs(&args.command)?;
    match &args.command {
        CalibrateCommand::SpeedDelay(a) => super::speed_delay::run(a),
        CalibrateCommand::Thermal(a) => super::thermal::run(a),
        CalibrateCommand::Accel(a) => {
            let mut cal = base(&a.out)?;
            let (fit, det) = accel_fit(&a.accel)?;
            cal.accelerometer = fit.model()?;
            finish(cal, Some((&fit, det)), None, None, &a.out)
        }
        CalibrateCommand::Gyro(g) => {
            let mut cal = base(&g.out)?;
            let accel = match &g.calibration {
                Some(p) => inclino_io::load_profile(p)?.accelerometer,
                None => cal.accelerometer,
            };
            let fit = gyro_fit(&g.gyro, &accel)?;
            cal.gyroscope = fit.model()?;
            finish(cal, None, Some(&fit), None, &g.out)
        }
        CalibrateCommand::Gsens(a) => gsens(a),
        CalibrateCommand::All(a) => {
            let mut cal = base(&a.out)?;
            let (afit, det) = accel_fit(&AccelOptions {
                files: a.accel_files.clone(),
                poses: a.poses.clone(),
            })?;
            cal.accelerometer = afit.model()?;
            let gfit = gyro_fit(&a.gyro, &cal.accelerometer)?;
            cal.gyroscope = gfit.model()?;
            finish(cal, Some((&afit, det)), Some(&gfit), None, &a.out)
        }
    }
}

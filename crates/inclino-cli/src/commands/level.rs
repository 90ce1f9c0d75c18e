//! `inclino level`: how the sensor sits in the vehicle, from the accelerometer at rest (once on
//! level ground, or twice on any ground with the vehicle turned round), written as a profile's
//! `[mount]` table.
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::Args;
use inclino_calib::mount_fit::{drive_mount, DriveFit, DriveRow, RestMean, StaticMean};
use inclino_core::mount::Mount;
use inclino_core::Calibration;
use inclino_io::profile::{MountSection, ProfileFile};
use inclino_io::{LogReader, LogUnits};
use serde_json::json;

use super::CalibrationOption;

/// Arguments of `inclino level`.
#[derive(Debug, Args)]
pub struct LevelArgs {
    /// A log recorded with the vehicle at rest (engine running is fine).
    pub first: PathBuf,
    /// A second log at rest, the vehicle turned round (180°) on the same spot: the ground's
    /// slope then cancels. Without it the ground must be level.
    pub second: Option<PathBuf>,
    /// Use only the rows from this time on, s (in each log).
    #[arg(long, value_name = "S", allow_negative_numbers = true, value_parser = crate::number_arg::finite)]
    pub from_s: Option<f64>,
    /// Use only the rows up to this time, s (in each log).
    #[arg(long, value_name = "S", allow_negative_numbers = true, value_parser = crate::number_arg::finite)]
    pub to_s: Option<f64>,
    /// Yaw of the sensor in the vehicle, degrees (not observable at rest). Default: from
    /// `--drive`, else the calibration profile's, else 0.
    #[arg(
        value_parser = crate::number_arg::finite,
        long,
        value_name = "DEG",
        allow_negative_numbers = true,
        conflicts_with = "drive"
    )]
    pub yaw_deg: Option<f64>,
    /// A log of a drive with the same mount (a few turns, some braking and accelerating): the
    /// `vehicle` filter's estimate of the direction of travel gives the yaw.
    #[arg(long, value_name = "FILE.csv")]
    pub drive: Option<PathBuf>,
    /// Write the profile (the calibration's tables and the new `[mount]`) to this file.
    #[arg(short = 'o', long = "output", value_name = "FILE.toml")]
    pub output: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub calibration: CalibrationOption,
}

/// The mean at rest of a static log (within --from-s/--to-s).
fn static_mean(path: &Path, args: &LevelArgs, cal: &Calibration) -> Result<StaticMean> {
    let reader = LogReader::open(path)?;
    if reader.units() == LogUnits::Raw && args.calibration.calibration.is_none() {
        bail!(
            "{}: raw sensor columns; give the sensor's --calibration profile",
            path.display()
        );
    }
    let (from, to) = (
        args.from_s.unwrap_or(f64::NEG_INFINITY),
        args.to_s.unwrap_or(f64::INFINITY),
    );
    let mut mean = RestMean::default();
    for row in reader {
        let r = row?;
        if r.t_s >= from && r.t_s <= to {
            mean.add(&cal.apply_at(&r.gyro, &r.accel, r.temp_c));
        }
    }
    mean.finish()
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

/// The mount's yaw, and the pitch the levelling leaves, from a drive (see [`drive_mount`]).
fn mount_from_drive(path: &Path, cal: &Calibration) -> Result<DriveFit> {
    let rows: Vec<DriveRow> = LogReader::open(path)?
        .map(|r| r.map(|r| (r.t_s, r.gyro, r.accel)))
        .collect::<Result<_, _>>()?;
    drive_mount(&rows, cal).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

/// Run `inclino level`.
pub fn run(args: &LevelArgs) -> Result<()> {
    if let Some(out) = &args.output {
        let inputs = std::iter::once(args.first.as_path())
            .chain(args.second.as_deref())
            .chain(args.drive.as_deref())
            .chain(args.calibration.calibration.as_deref());
        inclino_io::output_file::refuse_if_input(out, inputs)?;
    }
    let profile_cal = args.calibration.load()?;
    // Measure in sensor axes: the profile's own [mount], if any, is what is being replaced.
    let sensor_cal = Calibration {
        mount: Mount::default(),
        ..profile_cal
    };
    let first = static_mean(&args.first, args, &sensor_cal)?;
    let second = match &args.second {
        Some(p) => Some(static_mean(p, args, &sensor_cal)?),
        None => None,
    };
    let levelling = Mount::level(&first.accel_m_s2, second.as_ref().map(|s| &s.accel_m_s2))
        .with_context(|| {
            "the two logs' gravity directions differ by more than 90°: they are not one vehicle \
         turned round on the same spot"
                .to_string()
        })?;
    let from_drive = match &args.drive {
        Some(p) => Some(mount_from_drive(
            p,
            &Calibration {
                mount: levelling.mount,
                ..profile_cal
            },
        )?),
        None => None,
    };
    let yaw = match (args.yaw_deg, from_drive) {
        (Some(y), _) => y.to_radians(),
        (None, Some(d)) => d.yaw_rad,
        (None, None) => profile_cal.mount.angles().yaw_rad,
    };
    if !yaw.is_finite() {
        bail!("--yaw-deg must be a finite angle");
    }
    let mount = levelling.mount.with_yaw(yaw);
    let sigma = match &second {
        Some(s) => 0.5 * first.tilt_sigma_rad.hypot(s.tilt_sigma_rad),
        None => first.tilt_sigma_rad,
    };
    let a = mount.angles();
    let section = MountSection::from_mount(&mount);
    let out_cal = Calibration {
        mount,
        ..profile_cal
    };
    let mut text = String::new();
    if let Some(out) = &args.output {
        let body = format!(
            "# inclino level {}{}: the sensor's attitude in the vehicle\n{}",
            args.first.display(),
            args.second
                .as_ref()
                .map(|p| format!(" {}", p.display()))
                .unwrap_or_default(),
            ProfileFile::from_calibration(&out_cal).to_toml()
        );
        inclino_io::output_file::write_file(out, body)
            .with_context(|| format!("cannot write {}", out.display()))?;
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "mount_roll_deg": section.roll_deg,
                "mount_pitch_deg": section.pitch_deg,
                "mount_yaw_deg": section.yaw_deg,
                "tilt_sigma_deg": sigma.to_degrees(),
                "ground_slope_deg": levelling.ground_slope_rad.map(f64::to_degrees),
                "mount_yaw_sigma_deg": from_drive.map(|d| d.yaw_sigma_rad.to_degrees()),
                "drive_pitch_left_deg": from_drive.map(|d| d.pitch_left_rad.to_degrees()),
                "drive_pitch_left_sigma_deg": from_drive.map(|d| d.pitch_left_sigma_rad.to_degrees()),
                "samples": [Some(first.n), second.as_ref().map(|s| s.n)],
                "output": args.output.as_ref().map(|p| p.display().to_string()),
            }))?
        );
        return Ok(());
    }
    let positions = if second.is_some() {
        "two positions"
    } else {
        "one position, level ground assumed"
    };
    text += &format!(
        "Sensor in the vehicle ({positions}; {} samples at rest):\n",
        first.n + second.as_ref().map_or(0, |s| s.n)
    );
    text += &format!(
        "  roll   {:+.3}° ± {:.3}°\n  pitch  {:+.3}° ± {:.3}°\n  yaw    {:+.3}° ({})\n",
        a.roll_rad.to_degrees(),
        sigma.to_degrees(),
        a.pitch_rad.to_degrees(),
        sigma.to_degrees(),
        a.yaw_rad.to_degrees(),
        match (args.yaw_deg, from_drive) {
            (Some(_), _) => "given".to_string(),
            (None, Some(d)) => format!("± {:.2}°, from the drive", d.yaw_sigma_rad.to_degrees()),
            (None, None) => {
                "not observable at rest: --yaw-deg or --drive, or let the vehicle filter estimate it"
                    .to_string()
            }
        }
    );
    if let Some(s) = levelling.ground_slope_rad {
        text += &format!("Ground slope under the vehicle: {:.3}°\n", s.to_degrees());
    }
    if let Some(d) = from_drive {
        // The drive's direction of travel is a second measure of the pitch: what the levelling
        // left of it (a level taken on a slope shows here; the vehicle filter estimates it
        // while driving anyway).
        text += &format!(
            "Pitch against the direction of travel, levelled: {:+.2}° ± {:.2}° (from the drive)\n",
            d.pitch_left_rad.to_degrees(),
            d.pitch_left_sigma_rad.to_degrees()
        );
    }
    let table = ProfileFile {
        accelerometer: None,
        gyroscope: None,
        mount: Some(section),
    };
    text += &format!("\n{}", table.to_toml());
    match &args.output {
        Some(p) => {
            text += &format!(
                "\nProfile written to {}: pass it as --calibration.\n",
                p.display()
            )
        }
        None => {
            text +=
                "\nAdd this table to the calibration profile (or write one with -o FILE.toml).\n"
        }
    }
    print!("{text}");
    Ok(())
}

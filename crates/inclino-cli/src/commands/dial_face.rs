//! `inclino dial-face`: a printable dial face matching the servo mapping of `inclino run`.
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use inclino_core::servo_dial::DialParams;
use inclino_plot::dial_face::dial_face_svg;

/// Which dial.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum Axis {
    /// The pitch dial (servo on D9 by default).
    Pitch,
    /// The roll dial (servo on D10 by default).
    Roll,
}

/// The servo dial mapping, shared by `inclino run` and `inclino dial-face` so the printed face and
/// the pointer agree.
#[derive(Debug, Args, Clone)]
pub struct DialOptions {
    /// Degrees of tilt at each end of a dial: ±DEG over the servo's 180° of travel.
    #[arg(long, default_value_t = 60.0, value_name = "DEG", value_parser = crate::number_arg::finite, allow_negative_numbers = true)]
    pub range_deg: f64,
    /// Servo angle that shows zero tilt, degrees of travel.
    #[arg(long, default_value_t = 90.0, value_name = "DEG", value_parser = crate::number_arg::finite, allow_negative_numbers = true)]
    pub zero_deg: f64,
    /// Pointer changes smaller than this are not sent, degrees of travel.
    #[arg(long, default_value_t = 0.5, value_name = "DEG", value_parser = crate::number_arg::finite, allow_negative_numbers = true)]
    pub dead_band_deg: f64,
    /// Fastest pointer motion, degrees of travel per second (0: unlimited).
    #[arg(long, default_value_t = 360.0, value_name = "DEG_S", value_parser = crate::number_arg::finite, allow_negative_numbers = true)]
    pub slew_deg_s: f64,
    /// Servo pulse at 0° of travel, µs.
    #[arg(long, default_value_t = 544.0, value_name = "US", value_parser = crate::number_arg::finite, allow_negative_numbers = true)]
    pub min_us: f64,
    /// Servo pulse at 180° of travel, µs.
    #[arg(long, default_value_t = 2400.0, value_name = "US", value_parser = crate::number_arg::finite, allow_negative_numbers = true)]
    pub max_us: f64,
    /// Turn the pitch pointer the other way (positive pitch, nose down, towards 0° of travel).
    #[arg(long)]
    pub reverse_pitch: bool,
    /// Turn the roll pointer the other way.
    #[arg(long)]
    pub reverse_roll: bool,
}

impl DialOptions {
    /// The checked mapping of one dial (its direction as `--reverse-pitch` / `--reverse-roll`
    /// say).
    pub fn params_for(&self, axis: Axis) -> Result<DialParams> {
        let mut p = self.params()?;
        let reversed = match axis {
            Axis::Pitch => self.reverse_pitch,
            Axis::Roll => self.reverse_roll,
        };
        if reversed {
            p.scale = -p.scale;
        }
        Ok(p)
    }

    /// The checked mapping.
    pub fn params(&self) -> Result<DialParams> {
        if !(self.range_deg.is_finite() && (5.0..=180.0).contains(&self.range_deg)) {
            bail!(
                "--range-deg must be between 5 and 180 degrees, got {}",
                self.range_deg
            );
        }
        if !(self.zero_deg.is_finite() && (0.0..=180.0).contains(&self.zero_deg)) {
            bail!(
                "--zero-deg must be between 0 and 180 degrees of servo travel, got {}",
                self.zero_deg
            );
        }
        if !(self.dead_band_deg >= 0.0 && self.slew_deg_s >= 0.0) {
            bail!("--dead-band-deg and --slew-deg-s must not be negative");
        }
        if !(self.min_us >= 400.0 && self.max_us <= 2600.0 && self.min_us < self.max_us) {
            bail!("servo pulse limits must satisfy 400 ≤ --min-us < --max-us ≤ 2600 µs");
        }
        Ok(DialParams {
            zero_deg: self.zero_deg,
            scale: 90.0 / self.range_deg,
            range_deg: 180.0,
            min_us: self.min_us,
            max_us: self.max_us,
            dead_band_deg: self.dead_band_deg,
            max_slew_deg_s: self.slew_deg_s,
        })
    }
}

/// Arguments of `inclino dial-face`.
#[derive(Debug, Args)]
pub struct DialFaceArgs {
    /// Which dial.
    #[arg(long, value_enum)]
    pub axis: Axis,
    #[command(flatten)]
    pub dial: DialOptions,
    /// Diameter of the printed face, mm.
    #[arg(long, default_value_t = 60.0, value_name = "MM", value_parser = crate::number_arg::finite, allow_negative_numbers = true)]
    pub diameter_mm: f64,
    /// Output SVG.
    #[arg(short = 'o', long = "output", value_name = "face.svg")]
    pub output: PathBuf,
}

/// Run `inclino dial-face`.
pub fn run(a: &DialFaceArgs) -> Result<()> {
    if !(a.diameter_mm.is_finite() && a.diameter_mm >= 20.0) {
        bail!("--diameter-mm must be at least 20, got {}", a.diameter_mm);
    }
    let params = a.dial.params_for(a.axis)?;
    let label = match a.axis {
        Axis::Pitch => "PITCH",
        Axis::Roll => "ROLL",
    };
    inclino_io::output_file::write_file(&a.output, dial_face_svg(label, &params, a.diameter_mm))
        .with_context(|| format!("cannot write {}", a.output.display()))?;
    Ok(())
}

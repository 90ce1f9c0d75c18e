//! `inclino dial-face`: a printable dial face matching the servo mapping of `inclino run`.
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use inclino_core::servo_dial::DialParams;
use inclino_io::dial_face::dial_face_svg;

/// Which dial.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum Axis {
    /// The pitch dial (servo on D9 by default).
    Pitch,
    /// The roll dial (servo on D10 by default).
    Roll,
}

/// Arguments of `inclino dial-face`.
#[derive(Debug, Args)]
pub struct DialFaceArgs {
    /// Which dial.
    #[arg(long, value_enum)]
    pub axis: Axis,
    /// Degrees of tilt at each end of the dial (same as `inclino run --range-deg`).
    #[arg(long, default_value_t = 60.0, value_name = "DEG")]
    pub range_deg: f64,
    /// Diameter of the printed face, mm.
    #[arg(long, default_value_t = 60.0, value_name = "MM")]
    pub diameter_mm: f64,
    /// Output SVG.
    #[arg(short = 'o', long = "output", value_name = "face.svg")]
    pub output: PathBuf,
}

/// Run `inclino dial-face`.
pub fn run(a: &DialFaceArgs) -> Result<()> {
    if !(a.range_deg.is_finite() && a.range_deg >= 5.0 && a.range_deg <= 180.0) {
        bail!(
            "--range-deg must be between 5 and 180 degrees, got {}",
            a.range_deg
        );
    }
    if !(a.diameter_mm.is_finite() && a.diameter_mm >= 20.0) {
        bail!("--diameter-mm must be at least 20, got {}", a.diameter_mm);
    }
    let params = DialParams {
        scale: 90.0 / a.range_deg,
        ..DialParams::default()
    };
    let label = match a.axis {
        Axis::Pitch => "PITCH",
        Axis::Roll => "ROLL",
    };
    std::fs::write(&a.output, dial_face_svg(label, &params, a.diameter_mm))
        .with_context(|| format!("cannot write {}", a.output.display()))?;
    Ok(())
}

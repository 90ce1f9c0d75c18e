//! One module per subcommand.
pub mod allan;
pub mod calibrate;
pub mod compare;
pub mod coning;
pub mod demo;
pub mod dial_face;
pub mod evaluate;
pub mod experiment;
pub mod level;
pub mod replay;
pub mod run;
pub mod simulate;
pub mod speed_delay;
pub mod thermal;
pub mod tune;

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use inclino_core::Calibration;

/// `--calibration FILE`, shared by the commands that read sensor data.
#[derive(Debug, Clone, Args, Default)]
pub struct CalibrationOption {
    /// Calibration profile (TOML, eqs. (1)-(2)) applied to the raw sensor columns; default:
    /// identity (the log is already in rad/s and m/s²).
    #[arg(long, value_name = "FILE")]
    pub calibration: Option<PathBuf>,
}

impl CalibrationOption {
    /// The calibration to apply.
    pub fn load(&self) -> Result<Calibration> {
        match &self.calibration {
            None => Ok(Calibration::default()),
            Some(p) => inclino_io::load_profile(p).context("cannot use the calibration profile"),
        }
    }
}

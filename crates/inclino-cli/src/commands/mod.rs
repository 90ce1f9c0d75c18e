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

/// `--start-s S`, shared by the commands that score logs.
#[derive(Debug, Clone, Args, Default)]
pub struct StartOption {
    /// Switch the filter on this many seconds into each log: the rows before are not read, and
    /// the first 10 s after it are not scored, as at a log's start (a log recorded in a moving
    /// car, read as by an instrument switched on while driving).
    #[arg(long = "start-s", value_name = "S", default_value_t = 0.0, allow_negative_numbers = true, value_parser = inclino_runner::number_arg::finite)]
    pub start_s: f64,
}

impl StartOption {
    /// The moment, s after each log's first time stamp; refused below 0.
    pub fn seconds(&self) -> Result<f64> {
        inclino_runner::log_run::switch_on_moment(self.start_s)
    }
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

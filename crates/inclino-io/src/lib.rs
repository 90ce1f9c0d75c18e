//! # inclino-io
//!
//! Everything that touches a file or a device: the canonical log format (CSV, optionally
//! gzipped, read as a stream), BROAD-style JSON sidecars, calibration profiles (TOML) and the
//! attitude output CSV. Errors name the file, the line and the field.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod attitude_csv;
pub mod firmata;
pub mod fixed_decimal;
pub mod gnss_serial;
#[cfg(target_os = "linux")]
pub mod gpio_line;
#[cfg(target_os = "linux")]
pub mod i2c_dev;
pub mod log_csv;
pub mod log_writer;
pub mod nmea;
pub mod output_file;
pub mod plain_decimal;
pub mod profile;
pub mod pwm_sysfs;
pub mod sidecar;

pub use attitude_csv::AttitudeWriter;
pub use log_csv::{LogError, LogReader, LogRecord, LogUnits};
pub use log_writer::LogWriter;
pub use profile::{load_profile, ProfileError};
pub use sidecar::Sidecar;

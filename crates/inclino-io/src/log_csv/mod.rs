//! The canonical IMU log: CSV (or CSV.gz), one sample per row, read as a stream.
//!
//! Header (order free, extra columns ignored):
//! * required: `t_s`, then the gyro `gx_rad_s,gy_rad_s,gz_rad_s` and accelerometer
//!   `ax_m_s2,ay_m_s2,az_m_s2` (SI), **or** the raw triads `gx_raw,gy_raw,gz_raw,ax_raw,ay_raw,az_raw`
//!   (sensor output in a calibration profile's units, see eqs. (1)–(2));
//! * optional truth `qw,qx,qy,qz`: body → level (ENU) unit quaternion, `NaN` where unknown;
//! * optional `speed_m_s`: the vehicle's speed along body X;
//! * optional `temp_c`: the sensor's die temperature, °C.
//!
//! In the optional columns an empty field is NaN ("not known on this row"): a log merged from
//! sources of several rates leaves the slower one's cells empty between its values.
//!
//! Gzip is recognised by its magic bytes, whatever the file name.
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use inclino_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};

mod columns;
mod gzip;
mod reader;
#[cfg(test)]
mod tests;

pub use gzip::decompress_if_gz;
pub use reader::LogReader;

/// The canonical header of an SI log with truth.
pub const CANONICAL_HEADER: &str =
    "t_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2,qw,qx,qy,qz";

const SI_COLUMNS: [&str; 6] = [
    "gx_rad_s", "gy_rad_s", "gz_rad_s", "ax_m_s2", "ay_m_s2", "az_m_s2",
];

const RAW_COLUMNS: [&str; 6] = ["gx_raw", "gy_raw", "gz_raw", "ax_raw", "ay_raw", "az_raw"];

const TRUTH_COLUMNS: [&str; 4] = ["qw", "qx", "qy", "qz"];

/// Whether the six sensor columns are SI values or raw sensor output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogUnits {
    /// `g*_rad_s`, `a*_m_s2`.
    Si,
    /// `g*_raw`, `a*_raw`: apply a calibration profile first.
    Raw,
}

/// One row of a log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogRecord {
    /// 0-based index of the data row (the index BROAD's sidecar ranges use).
    pub index: u64,
    /// 1-based line number in the file (header = line 1).
    pub line: u64,
    /// Time stamp, s.
    pub t_s: f64,
    /// Gyro triad as stored (rad/s for [`LogUnits::Si`], raw units otherwise).
    pub gyro: Vector3<f64>,
    /// Accelerometer triad as stored (m/s² for [`LogUnits::Si`], raw units otherwise).
    pub accel: Vector3<f64>,
    /// True attitude, body → level, where the log has one for this row.
    pub truth: Option<UnitQuaternion<f64>>,
    /// Speed along body X, m/s, where the log has a `speed_m_s` column.
    pub speed_m_s: Option<f64>,
    /// The sensor's die temperature, °C, where the log has a `temp_c` column (NaN: not read).
    pub temp_c: Option<f64>,
}

/// An error reading a log, with the place it happened.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The file could not be opened or read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// The file has no header line.
    #[error("{path}: empty file (expected a header line `{CANONICAL_HEADER}`)")]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// A required column is missing from the header.
    #[error("{path}: missing column `{column}` (the header has: {header})")]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// The column name expected.
        column: String,
        /// The header found.
        header: String,
    },
    /// A field is not a number.
    #[error("{path}:{line}: field `{column}`: `{text}` is not a number")]
    NotANumber {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: u64,
        /// Column name.
        column: String,
        /// The text found.
        text: String,
    },
    /// A row has another number of fields than the header (a decimal comma, a field left out).
    #[error("{path}:{line}: row has {found} fields, the header has {expected}")]
    FieldCount {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: u64,
        /// Fields found.
        found: usize,
        /// Fields in the header.
        expected: usize,
    },
    /// A truth quaternion with some but not all components NaN, or an infinite one.
    #[error("{path}:{line}: truth quaternion is only partly a number; write NaN in all four of qw,qx,qy,qz for \"no truth here\"")]
    PartialTruth {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: u64,
    },
    /// The header is one field holding another separator (a spreadsheet's `;` or a tab).
    #[error("{path}: the header's columns are separated by `{separator}`, not `,`: write the log comma-separated (with decimal points)")]
    WrongSeparator {
        /// The file.
        path: PathBuf,
        /// The separator found, as text (`;`, `\t`).
        separator: String,
    },
    /// Two columns of the header have the same name.
    #[error("{path}: column `{column}` appears twice in the header")]
    DuplicateColumn {
        /// The file.
        path: PathBuf,
        /// The name.
        column: String,
    },
    /// The truth quaternion is far from unit length.
    #[error(
        "{path}:{line}: truth quaternion has norm {norm:.4}, expected 1 (or NaN for no truth)"
    )]
    NotUnitQuaternion {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: u64,
        /// Its norm.
        norm: f64,
    },
    /// A line is longer than any log row could be (binary data, or no line breaks).
    #[error("{path}:{line}: line longer than {MAX_LINE_BYTES} bytes: not a CSV log")]
    LineTooLong {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: u64,
    },
}

/// Longest line accepted, bytes.
pub const MAX_LINE_BYTES: usize = 1 << 20;

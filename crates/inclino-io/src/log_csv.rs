//! The canonical IMU log: CSV (or CSV.gz), one sample per row, read as a stream.
//!
//! Header (order free, extra columns ignored):
//! * required: `t_s`, then the gyro `gx_rad_s,gy_rad_s,gz_rad_s` and accelerometer
//!   `ax_m_s2,ay_m_s2,az_m_s2` (SI), **or** the raw triads `gx_raw,gy_raw,gz_raw,ax_raw,ay_raw,az_raw`
//!   (sensor output in a calibration profile's units, see eqs. (1)–(2));
//! * optional truth `qw,qx,qy,qz`: body → level (ENU) unit quaternion, `NaN` where unknown;
//! * optional `speed_m_s`: the vehicle's speed along body X.
//!
//! Gzip is recognised by its magic bytes, whatever the file name.
use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

use inclino_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};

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
    /// A row has fewer fields than the header.
    #[error("{path}:{line}: row has {found} fields, the header has {expected}")]
    ShortRow {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: u64,
        /// Fields found.
        found: usize,
        /// Fields in the header.
        expected: usize,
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
    /// The CSV layer could not split the row (bad quoting, invalid UTF-8 in a quoted field...).
    #[error("{path}:{line}: {message}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// 1-based line (0 when unknown).
        line: u64,
        /// What the CSV parser said.
        message: String,
    },
}

struct Columns {
    t: usize,
    sensors: [usize; 6],
    truth: Option<[usize; 4]>,
    speed: Option<usize>,
    count: usize,
}

/// A streaming reader of the canonical log: constant memory whatever the file's length.
pub struct LogReader {
    path: PathBuf,
    reader: csv::Reader<Box<dyn Read + Send>>,
    record: csv::ByteRecord,
    columns: Columns,
    units: LogUnits,
    index: u64,
    names: Vec<String>,
    finished: bool,
}

/// Wrap a buffered stream in a gzip decoder when it starts with the gzip magic bytes.
pub fn decompress_if_gz<R: BufRead + Send + 'static>(
    mut inner: R,
) -> std::io::Result<Box<dyn Read + Send>> {
    let buf = inner.fill_buf()?;
    if buf.len() >= 2 && buf[0] == 0x1f && buf[1] == 0x8b {
        Ok(Box::new(BufReader::with_capacity(
            1 << 16,
            flate2::bufread::MultiGzDecoder::new(inner),
        )))
    } else {
        Ok(Box::new(inner))
    }
}

impl LogReader {
    /// Open a log (`.csv` or gzipped) and read its header.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, LogError> {
        let path = path.as_ref();
        let io = |source| LogError::Io {
            path: path.to_path_buf(),
            source,
        };
        let file = BufReader::with_capacity(1 << 16, File::open(path).map_err(io)?);
        Self::from_reader(path, file)
    }

    /// Read a log (plain or gzipped) from any buffered byte stream; `path` is only used in
    /// messages.
    pub fn from_reader<R: BufRead + Send + 'static>(
        path: impl AsRef<Path>,
        inner: R,
    ) -> Result<Self, LogError> {
        let path = path.as_ref().to_path_buf();
        let inner = decompress_if_gz(inner).map_err(|source| LogError::Io {
            path: path.clone(),
            source,
        })?;
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(true)
            .trim(csv::Trim::Headers)
            .buffer_capacity(1 << 16)
            .from_reader(inner);
        let header = match reader.byte_headers() {
            Ok(h) => h.clone(),
            Err(e) => return Err(csv_error(&path, e)),
        };
        let names: Vec<String> = header
            .iter()
            .map(|f| String::from_utf8_lossy(f).trim().to_string())
            .collect();
        if names.iter().all(|n| n.is_empty()) {
            return Err(LogError::Empty { path });
        }
        let find = |name: &str| names.iter().position(|n| n == name);
        let missing = |column: &str| LogError::MissingColumn {
            path: path.clone(),
            column: column.to_string(),
            header: names.join(","),
        };
        let t = find("t_s").ok_or_else(|| missing("t_s"))?;
        let (units, wanted) = if find(RAW_COLUMNS[0]).is_some() && find(SI_COLUMNS[0]).is_none() {
            (LogUnits::Raw, RAW_COLUMNS)
        } else {
            (LogUnits::Si, SI_COLUMNS)
        };
        let mut sensors = [0usize; 6];
        for (slot, name) in sensors.iter_mut().zip(wanted) {
            *slot = find(name).ok_or_else(|| missing(name))?;
        }
        let truth = if TRUTH_COLUMNS.iter().any(|c| find(c).is_some()) {
            let mut idx = [0usize; 4];
            for (slot, name) in idx.iter_mut().zip(TRUTH_COLUMNS) {
                *slot = find(name).ok_or_else(|| missing(name))?;
            }
            Some(idx)
        } else {
            None
        };
        let columns = Columns {
            t,
            sensors,
            truth,
            speed: find("speed_m_s"),
            count: names.len(),
        };
        Ok(Self {
            path,
            reader,
            record: csv::ByteRecord::new(),
            columns,
            units,
            index: 0,
            names,
            finished: false,
        })
    }

    /// Whether the sensor columns are SI or raw.
    pub fn units(&self) -> LogUnits {
        self.units
    }

    /// Whether the log has truth quaternion columns.
    pub fn has_truth(&self) -> bool {
        self.columns.truth.is_some()
    }

    /// Whether the log has a `speed_m_s` column.
    pub fn has_speed(&self) -> bool {
        self.columns.speed.is_some()
    }

    /// The file this reader reads.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn field(&self, idx: usize, line: u64) -> Result<f64, LogError> {
        let bytes = self.record.get(idx).unwrap_or(b"");
        // Fields are not trimmed by the CSV layer (that costs an allocation per row); surrounding
        // spaces are stripped here, only when there are any.
        let bytes = if bytes.first().is_some_and(u8::is_ascii_whitespace)
            || bytes.last().is_some_and(u8::is_ascii_whitespace)
        {
            bytes.trim_ascii()
        } else {
            bytes
        };
        match fast_float2::parse::<f64, _>(bytes) {
            Ok(v) => Ok(v),
            Err(_) => Err(LogError::NotANumber {
                path: self.path.clone(),
                line,
                column: self.names[idx].clone(),
                text: String::from_utf8_lossy(bytes).into_owned(),
            }),
        }
    }

    fn parse_record(&self, line: u64) -> Result<LogRecord, LogError> {
        if self.record.len() < self.columns.count {
            return Err(LogError::ShortRow {
                path: self.path.clone(),
                line,
                found: self.record.len(),
                expected: self.columns.count,
            });
        }
        let c = &self.columns;
        let s = |i: usize| self.field(c.sensors[i], line);
        let gyro = Vector3::new(s(0)?, s(1)?, s(2)?);
        let accel = Vector3::new(s(3)?, s(4)?, s(5)?);
        let t_s = self.field(c.t, line)?;
        let truth = match c.truth {
            None => None,
            Some(q) => {
                let raw = Quaternion::new(
                    self.field(q[0], line)?,
                    self.field(q[1], line)?,
                    self.field(q[2], line)?,
                    self.field(q[3], line)?,
                );
                let norm = raw.norm();
                if !norm.is_finite() {
                    None
                } else if (norm - 1.0).abs() > 0.01 {
                    return Err(LogError::NotUnitQuaternion {
                        path: self.path.clone(),
                        line,
                        norm,
                    });
                } else {
                    Some(UnitQuaternion::from_quaternion(raw))
                }
            }
        };
        let speed_m_s = match c.speed {
            Some(i) => Some(self.field(i, line)?),
            None => None,
        };
        Ok(LogRecord {
            index: self.index,
            line,
            t_s,
            gyro,
            accel,
            truth,
            speed_m_s,
        })
    }
}

fn csv_error(path: &Path, e: csv::Error) -> LogError {
    let line = e.position().map(|p| p.line()).unwrap_or(0);
    match e.into_kind() {
        csv::ErrorKind::Io(source) => LogError::Io {
            path: path.to_path_buf(),
            source,
        },
        kind => LogError::Csv {
            path: path.to_path_buf(),
            line,
            message: format!("{kind:?}"),
        },
    }
}

impl LogReader {
    /// Parse on a second thread, `chunk` rows at a time, while the caller consumes: the rows
    /// come out in order, then the first error (if any), exactly as from the reader itself.
    pub fn read_ahead(self, chunk: usize) -> impl Iterator<Item = Result<LogRecord, LogError>> {
        let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<Result<LogRecord, LogError>>>(4);
        let chunk = chunk.max(1);
        std::thread::spawn(move || {
            let mut buf = Vec::with_capacity(chunk);
            for row in self {
                buf.push(row);
                if buf.len() == chunk
                    && tx
                        .send(std::mem::replace(&mut buf, Vec::with_capacity(chunk)))
                        .is_err()
                {
                    return;
                }
            }
            let _ = tx.send(buf);
        });
        rx.into_iter().flatten()
    }
}

impl Iterator for LogReader {
    type Item = Result<LogRecord, LogError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.finished {
            return None;
        }
        loop {
            match self.reader.read_byte_record(&mut self.record) {
                Ok(false) => {
                    self.finished = true;
                    return None;
                }
                Ok(true) => {
                    let line = self.record.position().map(|p| p.line()).unwrap_or(0);
                    // Blank lines (a trailing newline, an empty last row) are not samples.
                    if self.record.len() == 1 && self.record.get(0).is_some_and(|f| f.is_empty()) {
                        continue;
                    }
                    let out = self.parse_record(line);
                    self.index += 1;
                    if out.is_err() {
                        self.finished = true;
                    }
                    return Some(out);
                }
                Err(e) => {
                    self.finished = true;
                    return Some(Err(csv_error(&self.path, e)));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reader(text: &str) -> Result<LogReader, LogError> {
        LogReader::from_reader("mem.csv", std::io::Cursor::new(text.as_bytes().to_vec()))
    }

    #[test]
    fn reads_canonical_rows_with_and_without_truth() {
        let text = format!(
            "{CANONICAL_HEADER}\n0.0,0.1,0.2,0.3,0.0,0.0,9.81,1,0,0,0\n0.0035,0,0,0,0,0,9.81,NaN,NaN,NaN,NaN\n\n"
        );
        let rows: Vec<_> = reader(&text).unwrap().collect::<Result<_, _>>().unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].gyro, Vector3::new(0.1, 0.2, 0.3));
        assert_eq!(rows[0].line, 2);
        assert!(rows[0].truth.is_some());
        assert!(rows[1].truth.is_none());
        assert_eq!(rows[1].index, 1);
    }

    #[test]
    fn errors_name_the_column_and_the_line() {
        let e = reader("t_s,gx_rad_s,gy_rad_s,ax_m_s2,ay_m_s2,az_m_s2\n")
            .err()
            .unwrap();
        assert!(e.to_string().contains("missing column `gz_rad_s`"), "{e}");
        let mut r = reader("t_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2\n0,0,0,0,0,0,9.8\n0.1,0,x1,0,0,0,9.8\n").unwrap();
        assert!(r.next().unwrap().is_ok());
        let e = r.next().unwrap().err().unwrap().to_string();
        assert!(
            e.contains("mem.csv:3") && e.contains("`gy_rad_s`") && e.contains("`x1`"),
            "{e}"
        );
        assert!(r.next().is_none());
        let e = reader("").err().unwrap();
        assert!(matches!(e, LogError::Empty { .. }), "{e}");
        let mut r =
            reader("t_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2\n0,0,0\n").unwrap();
        assert!(matches!(
            r.next(),
            Some(Err(LogError::ShortRow { line: 2, .. }))
        ));
    }

    #[test]
    fn read_ahead_gives_the_same_rows_and_the_same_error() {
        let mut text = format!("{CANONICAL_HEADER}\n");
        for i in 0..10_000 {
            text += &format!("{},{i},0,0,0,0,9.8,1,0,0,0\n", i as f64 * 0.01);
        }
        text += "x,0,0,0,0,0,0,1,0,0,0\n";
        let direct: Vec<String> = reader(&text).unwrap().map(|r| format!("{r:?}")).collect();
        let ahead: Vec<String> = reader(&text)
            .unwrap()
            .read_ahead(333)
            .map(|r| format!("{r:?}"))
            .collect();
        assert_eq!(direct.len(), 10_001);
        assert_eq!(direct, ahead);
    }

    #[test]
    fn spaces_around_fields_and_names_are_accepted() {
        let r = reader(
            "t_s, gx_rad_s ,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2\n 0.5 , 1 ,2,3,4,5, 6\n",
        )
        .unwrap();
        let rows: Vec<_> = r.collect::<Result<_, _>>().unwrap();
        assert_eq!(rows[0].t_s, 0.5);
        assert_eq!(rows[0].gyro.x, 1.0);
        assert_eq!(rows[0].accel.z, 6.0);
    }

    #[test]
    fn raw_columns_are_recognised() {
        let r = reader("t_s,gx_raw,gy_raw,gz_raw,ax_raw,ay_raw,az_raw\n0,1,2,3,4,5,6\n").unwrap();
        assert_eq!(r.units(), LogUnits::Raw);
        assert!(!r.has_truth());
    }

    #[test]
    fn garbage_never_panics() {
        use proptest::prelude::*;
        proptest!(|(body in proptest::collection::vec(any::<u8>(), 0..400))| {
            let mut text = format!("{CANONICAL_HEADER}\n").into_bytes();
            text.extend(body);
            if let Ok(r) = LogReader::from_reader("fuzz.csv", std::io::Cursor::new(text)) {
                for row in r { let _ = row; }
            }
        });
    }
}

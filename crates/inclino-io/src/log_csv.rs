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
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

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

struct Columns {
    t: usize,
    sensors: [usize; 6],
    truth: Option<[usize; 4]>,
    speed: Option<usize>,
    count: usize,
}

/// Where a parsed field goes in a record's values: `t`, the six sensors, the truth, the speed.
const SLOT_T: usize = 0;
const SLOT_SENSORS: usize = 1;
const SLOT_TRUTH: usize = 7;
const SLOT_SPEED: usize = 11;
const SLOTS: usize = 12;
/// A column no record value needs.
const SKIP: u8 = u8::MAX;

impl Columns {
    /// Each wanted column with its slot.
    fn wanted(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        let sensors = self.sensors.iter().enumerate();
        let truth = self.truth.iter().flat_map(|q| q.iter().enumerate());
        std::iter::once((self.t, SLOT_T))
            .chain(sensors.map(|(i, &c)| (c, SLOT_SENSORS + i)))
            .chain(truth.map(|(i, &c)| (c, SLOT_TRUTH + i)))
            .chain(self.speed.map(|c| (c, SLOT_SPEED)))
    }

    /// The last column with a slot.
    fn last_wanted(&self) -> usize {
        self.wanted().map(|(column, _)| column).max().unwrap_or(0)
    }

    /// The slot of every column (or [`SKIP`]), for the one-pass fast path.
    fn slot_table(&self) -> Vec<u8> {
        let mut table = vec![SKIP; self.count];
        for (column, slot) in self.wanted() {
            if let Some(entry) = table.get_mut(column) {
                *entry = slot as u8;
            }
        }
        table
    }
}

/// A streaming reader of the canonical log: constant memory whatever the file's length.
///
/// Rows are split on commas by hand (numbers never contain one): fields may carry surrounding
/// spaces or double quotes, lines may end in CRLF, blank lines are skipped.
pub struct LogReader {
    path: PathBuf,
    input: Box<dyn BufRead + Send>,
    /// The current line, without its line break.
    line: Vec<u8>,
    /// Field boundaries in `line`, `[start, end)`.
    fields: Vec<(usize, usize)>,
    /// The slot of each column (see [`Columns::slot_table`]).
    slots: Vec<u8>,
    /// The last column that has a slot.
    last_wanted: usize,
    /// 1-based number of the current line.
    line_no: u64,
    columns: Columns,
    units: LogUnits,
    index: u64,
    names: Vec<String>,
    finished: bool,
    /// Set when a compressed stream ended early (see [`decompress_if_gz`]).
    cut: Arc<AtomicBool>,
    /// The last record's time stamp, s.
    last_t_s: f64,
    /// Where warnings go.
    warn: fn(&str),
}

/// Wrap a buffered stream in a gzip decoder when it starts with the gzip magic bytes. A stream
/// that ends early (a log cut by a power cut or a killed writer: everything up to its last
/// flush decodes) or is damaged ends there instead of failing, and sets `cut`.
pub fn decompress_if_gz<R: BufRead + Send + 'static>(
    mut inner: R,
    cut: Arc<AtomicBool>,
) -> std::io::Result<Box<dyn BufRead + Send>> {
    let buf = inner.fill_buf()?;
    if buf.len() >= 2 && buf[0] == 0x1f && buf[1] == 0x8b {
        Ok(Box::new(BufReader::with_capacity(
            1 << 16,
            CutTolerant {
                inner: flate2::bufread::MultiGzDecoder::new(inner),
                cut,
            },
        )))
    } else {
        Ok(Box::new(inner))
    }
}

/// A gzip decoder whose stream may end early: the end of what decodes is the end of the input.
struct CutTolerant<R> {
    inner: flate2::bufread::MultiGzDecoder<R>,
    cut: Arc<AtomicBool>,
}

impl<R: BufRead> std::io::Read for CutTolerant<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if self.cut.load(Ordering::Relaxed) {
            return Ok(0);
        }
        match self.inner.read(buf) {
            Err(e) if e.kind() != std::io::ErrorKind::Interrupted => {
                self.cut.store(true, Ordering::Relaxed);
                Ok(0)
            }
            other => other,
        }
    }
}

/// Where a reader's warnings go (a log that ends early): standard error.
fn warn_on_stderr(message: &str) {
    eprintln!("{message}");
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
        let cut = Arc::new(AtomicBool::new(false));
        let inner = decompress_if_gz(inner, cut.clone()).map_err(|source| LogError::Io {
            path: path.clone(),
            source,
        })?;
        let mut r = Self {
            path,
            input: inner,
            line: Vec::with_capacity(256),
            fields: Vec::with_capacity(16),
            slots: Vec::new(),
            last_wanted: 0,
            line_no: 0,
            columns: Columns {
                t: 0,
                sensors: [0; 6],
                truth: None,
                speed: None,
                count: 0,
            },
            units: LogUnits::Si,
            index: 0,
            names: Vec::new(),
            finished: false,
            cut,
            last_t_s: f64::NAN,
            warn: warn_on_stderr,
        };
        let path = r.path.clone();
        if !r.next_line()? {
            return Err(LogError::Empty { path });
        }
        // A spreadsheet saves CSV with a byte-order mark: no part of the first name.
        if r.line.starts_with(b"\xef\xbb\xbf") {
            if let Some(first) = r.fields.first_mut() {
                first.0 += 3;
            }
        }
        let names: Vec<String> = r
            .fields
            .iter()
            .map(|&(a, b)| String::from_utf8_lossy(unquote(&r.line[a..b])).to_string())
            .collect();
        if names.iter().all(|n| n.is_empty()) {
            return Err(LogError::Empty { path });
        }
        for (i, n) in names.iter().enumerate() {
            if !n.is_empty() && names[..i].contains(n) {
                return Err(LogError::DuplicateColumn {
                    path,
                    column: n.clone(),
                });
            }
        }
        let find = |name: &str| names.iter().position(|n| n == name);
        let missing = |column: &str| LogError::MissingColumn {
            path: path.clone(),
            column: column.to_string(),
            header: header_excerpt(&names.join(",")),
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
        r.columns = Columns {
            t,
            sensors,
            truth,
            speed: find("speed_m_s"),
            count: names.len(),
        };
        r.index_columns();
        r.units = units;
        r.names = names;
        Ok(r)
    }

    /// Read the next non-blank line into `line` and split it; `false` at the end of the input.
    fn next_line(&mut self) -> Result<bool, LogError> {
        loop {
            self.line.clear();
            self.line_no += 1;
            let mut complete = false;
            while !complete {
                let buf = match self.input.fill_buf() {
                    Ok(b) => b,
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                    Err(source) => {
                        return Err(LogError::Io {
                            path: self.path.clone(),
                            source,
                        })
                    }
                };
                if buf.is_empty() {
                    break;
                }
                let (take, found) = match memchr::memchr(b'\n', buf) {
                    Some(i) => (i + 1, true),
                    None => (buf.len(), false),
                };
                if self.line.len() + take > MAX_LINE_BYTES {
                    return Err(LogError::LineTooLong {
                        path: self.path.clone(),
                        line: self.line_no,
                    });
                }
                self.line.extend_from_slice(&buf[..take]);
                self.input.consume(take);
                complete = found;
            }
            if self.line.is_empty() {
                return Ok(false);
            }
            if !complete && self.cut.load(Ordering::Relaxed) {
                // The last line of a cut stream is whatever the writer had flushed of it.
                self.line.clear();
                return Ok(false);
            }
            while matches!(self.line.last(), Some(b'\n' | b'\r')) {
                self.line.pop();
            }
            // Blank lines (a trailing newline, an empty last row) are not samples.
            if self.line.iter().all(u8::is_ascii_whitespace) {
                continue;
            }
            self.fields.clear();
            let mut start = 0;
            for i in memchr::memchr_iter(b',', &self.line) {
                self.fields.push((start, i));
                start = i + 1;
            }
            self.fields.push((start, self.line.len()));
            return Ok(true);
        }
    }

    /// Whether the sensor columns are SI or raw.
    pub fn units(&self) -> LogUnits {
        self.units
    }

    /// Do not read the truth columns (a consumer that has no use for them, such as `replay`,
    /// saves their parsing; the records then carry no truth).
    pub fn without_truth(mut self) -> Self {
        self.columns.truth = None;
        self.index_columns();
        self
    }

    /// Whether the log has truth quaternion columns.
    pub fn has_truth(&self) -> bool {
        self.columns.truth.is_some()
    }

    /// Whether the log has a `speed_m_s` column.
    pub fn has_speed(&self) -> bool {
        self.columns.speed.is_some()
    }

    /// Send warnings (a log that ends early) to `warn` instead of standard error.
    pub fn on_warning(mut self, warn: fn(&str)) -> Self {
        self.warn = warn;
        self
    }

    /// Whether a compressed stream ended early (so far).
    pub fn was_cut(&self) -> bool {
        self.cut.load(Ordering::Relaxed)
    }

    /// The file this reader reads.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn field(&self, idx: usize, line: u64) -> Result<f64, LogError> {
        let bytes = self
            .fields
            .get(idx)
            .map_or(&b""[..], |&(a, b)| &self.line[a..b]);
        // Surrounding spaces and quotes are stripped, only when there are any.
        let bytes = match (bytes.first(), bytes.last()) {
            (Some(f), Some(l)) if f.is_ascii_digit() || *f == b'-' => {
                if l.is_ascii_whitespace() || *l == b'"' {
                    unquote(bytes)
                } else {
                    bytes
                }
            }
            _ => unquote(bytes),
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

    /// Derive the fast path's column tables from `columns` (after any change to it).
    fn index_columns(&mut self) {
        self.slots = self.columns.slot_table();
        self.last_wanted = self.columns.last_wanted();
    }

    /// The general path: the current line, split by [`Self::next_line`], into a record.
    fn parse_record(&self, line: u64) -> Result<LogRecord, LogError> {
        if self.fields.len() != self.columns.count {
            return Err(LogError::FieldCount {
                path: self.path.clone(),
                line,
                found: self.fields.len(),
                expected: self.columns.count,
            });
        }
        let mut values = [0.0; SLOTS];
        for (column, slot) in self.columns.wanted() {
            values[slot] = self.field(column, line)?;
        }
        self.assemble(&values, line)
    }

    /// The fast path: the next line, when it lies whole in the input buffer and every wanted
    /// field is a bare number, parsed in one pass where it lies (no copy, no split): a plain
    /// decimal exactly by [`parse_plain`](crate::plain_decimal::parse_plain), any other field by
    /// the general number parser. `None` (nothing consumed) leaves the line to the general
    /// path, which accepts what this does not (quotes, spaces, blank lines, a line across
    /// buffers) and words the errors; both give bit-identical values.
    fn fast_record(&mut self) -> Option<Result<LogRecord, LogError>> {
        let buf = self.input.fill_buf().ok()?;
        let end = memchr::memchr(b'\n', buf)?;
        let line = match buf[..end].split_last() {
            Some((b'\r', rest)) => rest,
            _ => &buf[..end],
        };
        let mut values = [0.0; SLOTS];
        let mut pos = 0;
        let mut column = 0;
        loop {
            match self.slots.get(column) {
                Some(&slot) if slot != SKIP => {
                    let rest = &line[pos..];
                    let (v, used) = match crate::plain_decimal::parse_plain(rest) {
                        Some((v, used)) if matches!(rest.get(used), None | Some(b',')) => (v, used),
                        // More digits than an exact double holds, or an exponent: the general
                        // parser on this field alone (what the general path would call).
                        _ => {
                            let used = memchr::memchr(b',', rest).unwrap_or(rest.len());
                            (fast_float2::parse::<f64, _>(&rest[..used]).ok()?, used)
                        }
                    };
                    values[usize::from(slot)] = v;
                    pos += used;
                    column += 1;
                    if pos == line.len() {
                        break;
                    }
                    pos += 1;
                }
                _ if column > self.last_wanted => {
                    // Nothing more to parse: only count the fields left (one vectorised pass).
                    column += 1 + line[pos..].iter().filter(|&&b| b == b',').count();
                    break;
                }
                _ => {
                    column += 1;
                    match memchr::memchr(b',', &line[pos..]) {
                        Some(i) => pos += i + 1,
                        None => break,
                    }
                }
            }
        }
        if column != self.columns.count {
            return None;
        }
        self.input.consume(end + 1);
        self.line_no += 1;
        Some(self.assemble(&values, self.line_no))
    }

    /// A record from its slot values (see [`Columns::wanted`]), checking the truth quaternion.
    fn assemble(&self, values: &[f64; SLOTS], line: u64) -> Result<LogRecord, LogError> {
        let c = &self.columns;
        let v = |slot: usize| values[slot];
        let s = SLOT_SENSORS;
        let gyro = Vector3::new(v(s), v(s + 1), v(s + 2));
        let accel = Vector3::new(v(s + 3), v(s + 4), v(s + 5));
        let truth = match c.truth {
            None => None,
            Some(_) => {
                let q = SLOT_TRUTH;
                let raw = Quaternion::new(v(q), v(q + 1), v(q + 2), v(q + 3));
                let norm = raw.norm();
                let parts = [raw.w, raw.i, raw.j, raw.k];
                if parts.iter().all(|v| v.is_nan()) {
                    None
                } else if parts.iter().any(|v| !v.is_finite()) {
                    return Err(LogError::PartialTruth {
                        path: self.path.clone(),
                        line,
                    });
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
        Ok(LogRecord {
            index: self.index,
            line,
            t_s: v(SLOT_T),
            gyro,
            accel,
            truth,
            speed_m_s: c.speed.map(|_| v(SLOT_SPEED)),
        })
    }
}

/// A field without surrounding spaces and double quotes.
fn unquote(bytes: &[u8]) -> &[u8] {
    let b = bytes.trim_ascii();
    match b {
        [b'"', inner @ .., b'"'] => inner.trim_ascii(),
        _ => b,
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
        if let Some(out) = self.fast_record() {
            self.index += 1;
            match &out {
                Ok(r) => self.last_t_s = r.t_s,
                Err(_) => self.finished = true,
            }
            return Some(out);
        }
        match self.next_line() {
            Ok(false) => {
                self.finished = true;
                if self.cut.load(Ordering::Relaxed) {
                    (self.warn)(&format!(
                        "{}: the compressed log ends early (cut off by a power cut or a killed \
                         writer, or damaged): read {} rows, up to t = {} s",
                        self.path.display(),
                        self.index,
                        self.last_t_s
                    ));
                }
                None
            }
            Ok(true) => {
                let out = self.parse_record(self.line_no);
                self.index += 1;
                match &out {
                    Ok(r) => self.last_t_s = r.t_s,
                    Err(_) => self.finished = true,
                }
                Some(out)
            }
            Err(e) => {
                self.finished = true;
                Some(Err(e))
            }
        }
    }
}

/// A header as an error message shows it: at most 200 characters, control characters escaped
/// (a binary file's "header" can be a megabyte of bytes).
fn header_excerpt(header: &str) -> String {
    let mut out: String = header
        .chars()
        .take(200)
        .flat_map(|c| {
            if c.is_control() {
                c.escape_default().collect::<Vec<_>>()
            } else {
                vec![c]
            }
        })
        .collect();
    if header.chars().count() > 200 {
        out.push('…');
    }
    out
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
            Some(Err(LogError::FieldCount { line: 2, .. }))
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
    fn quoted_fields_crlf_and_blank_lines_are_accepted() {
        let r = reader(
            "\"t_s\",\"gx_rad_s\",gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2\r\n\r\n\"0.5\", \"1\" ,2,3,4,5,6\r\n\n0.6,1,2,3,4,5,-6.5e-1\r\n",
        )
        .unwrap();
        let rows: Vec<_> = r.collect::<Result<_, _>>().unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!((rows[0].t_s, rows[0].gyro.x, rows[0].line), (0.5, 1.0, 3));
        assert_eq!((rows[1].accel.z, rows[1].line), (-0.65, 5));
    }

    #[test]
    fn a_line_without_breaks_is_refused_with_its_place() {
        let mut text = format!("{CANONICAL_HEADER}\n0,0,0,0,0,0,9.8,1,0,0,0\n");
        text.extend(std::iter::repeat_n('x', MAX_LINE_BYTES + 10));
        let rows: Vec<_> = reader(&text).unwrap().collect();
        assert_eq!(rows.len(), 2);
        assert!(rows[0].is_ok());
        let e = rows[1].as_ref().unwrap_err().to_string();
        assert!(e.contains(":3: line longer than"), "{e}");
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

    proptest::proptest! {
        /// The one-pass fast path (plain decimals) and the general path (here forced by a space
        /// before every field) read the same rows to the same bits, truth and speed included.
        #[test]
        fn fast_and_general_paths_agree(
            rows in proptest::collection::vec(
                (0u32..1_000_000, proptest::array::uniform6(-200_000i32..200_000), 0u32..4000),
                1..40,
            ),
            long in proptest::collection::vec((-1e3f64..1e3, 0u8..3), 6),
        ) {
            let header = format!("{CANONICAL_HEADER},speed_m_s");
            let mut plain = format!("{header}\n");
            let mut spaced = format!("{header}\n");
            for (t, s, v) in &rows {
                // Short decimals (the exact fast path), shortest round-trip forms of up to 17
                // digits and exponents (the general number parser inside the fast path).
                let sensor = |i: usize, x: i32| match long[i] {
                    (_, 0) => format!("{:.4}", f64::from(x) * 1e-4),
                    (y, 1) => format!("{}", y + f64::from(x) * 1e-9),
                    (y, _) => format!("{:e}", y * f64::from(x)),
                };
                let fields: Vec<String> = [format!("{}.{:06}", t / 1000, t % 1000)]
                    .into_iter()
                    .chain(s.iter().enumerate().map(|(i, x)| sensor(i, *x)))
                    .chain(["0.6".into(), "0".into(), "-0.8".into(), "0".into()])
                    .chain([format!("{}.{:02}", v / 100, v % 100)])
                    .collect();
                plain += &(fields.join(",") + "\n");
                spaced += &(fields.join(", ") + "\r\n");
            }
            let a: Vec<LogRecord> = reader(&plain).unwrap().collect::<Result<_, _>>().unwrap();
            let b: Vec<LogRecord> = reader(&spaced).unwrap().collect::<Result<_, _>>().unwrap();
            proptest::prop_assert_eq!(a.len(), rows.len());
            proptest::prop_assert_eq!(format!("{a:?}"), format!("{b:?}"));
        }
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

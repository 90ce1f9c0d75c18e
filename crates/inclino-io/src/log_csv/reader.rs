//! The reader: rows as a stream, strict about what each field holds.
use super::columns::*;
use super::*;

/// A streaming reader of the canonical log: constant memory whatever the file's length.
///
/// Rows are split on commas by hand (numbers never contain one): fields may carry surrounding
/// spaces or double quotes, lines may end in CRLF, blank lines are skipped.
pub struct LogReader {
    pub(super) path: PathBuf,
    pub(super) input: Box<dyn BufRead + Send>,
    /// The current line, without its line break.
    pub(super) line: Vec<u8>,
    /// Field boundaries in `line`, `[start, end)`.
    pub(super) fields: Vec<(usize, usize)>,
    /// The slot of each column (see [`Columns::slot_table`]).
    pub(super) slots: Vec<u8>,
    /// The last column that has a slot.
    pub(super) last_wanted: usize,
    /// 1-based number of the current line.
    pub(super) line_no: u64,
    pub(super) columns: Columns,
    pub(super) units: LogUnits,
    pub(super) index: u64,
    pub(super) names: Vec<String>,
    pub(super) finished: bool,
    /// Set when a compressed stream ended early (see [`decompress_if_gz`]).
    pub(super) cut: Arc<AtomicBool>,
    /// The last record's time stamp, s.
    pub(super) last_t_s: f64,
    /// Where warnings go.
    pub(super) warn: fn(&str),
}

/// Where a reader's warnings go (a log that ends early): standard error.
pub(super) fn warn_on_stderr(message: &str) {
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
                temp: None,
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
        if let [only] = names.as_slice() {
            // (A tab is shown as `\t`.)
            if let Some((_, shown)) = [(';', ";"), ('\t', "\\t")]
                .into_iter()
                .find(|(c, _)| only.contains(*c))
            {
                return Err(LogError::WrongSeparator {
                    path,
                    separator: shown.to_string(),
                });
            }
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
            temp: find("temp_c"),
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

    /// Whether the log has a `temp_c` column (the sensor's die temperature).
    pub fn has_temperature(&self) -> bool {
        self.columns.temp.is_some()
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

    /// Field `idx` of the current line as a number; an empty field of an `optional` column
    /// (truth, speed, temperature: a source slower than the IMU, merged row by row) is NaN,
    /// "not known on this row".
    fn field(&self, idx: usize, line: u64, optional: bool) -> Result<f64, LogError> {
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
        if optional && bytes.is_empty() {
            return Ok(f64::NAN);
        }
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
            values[slot] = self.field(column, line, is_optional(slot))?;
        }
        self.assemble(&values, line)
    }

    /// The fast path: the next line, when it lies whole in the input buffer and every wanted
    /// field is a bare number, parsed in one pass where it lies (no copy, no split): a plain
    /// decimal exactly by [`parse_plain`](crate::plain_decimal::parse_plain), any other field by
    /// the general number parser, an empty field of an optional column as NaN. `None` (nothing
    /// consumed) leaves the line to the general path, which accepts what this does not (quotes,
    /// spaces, blank lines, a line across buffers) and words the errors; both give bit-identical
    /// values.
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
                        // An empty field of an optional column: not known on this row.
                        _ if is_optional(usize::from(slot))
                            && matches!(rest.first(), None | Some(b',')) =>
                        {
                            (f64::NAN, 0)
                        }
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
            temp_c: c.temp.map(|_| v(SLOT_TEMP)),
        })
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

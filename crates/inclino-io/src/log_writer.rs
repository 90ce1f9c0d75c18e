//! Writes the canonical IMU log (the format [`crate::LogReader`] reads): `t_s`, the six sensor
//! columns (SI or raw names), optional truth `qw,qx,qy,qz`, then any extra columns. Numbers in
//! shortest round-trip form; `.gz` file names are gzipped.
use std::fs::File;
use std::io::{self, Write};
use std::path::Path;

use crate::log_csv::LogUnits;

/// Canonical log writer.
pub struct LogWriter {
    out: Box<dyn Write + Send>,
    ryu: ryu::Buffer,
    extra: usize,
    truth: bool,
}

impl LogWriter {
    /// Create `path` (gzipped when it ends in `.gz`) with the given columns.
    pub fn create(
        path: &Path,
        units: LogUnits,
        truth: bool,
        extra_columns: &[&str],
    ) -> io::Result<Self> {
        Self::on_file(File::create(path)?, path, units, truth, extra_columns)
    }

    /// A writer on an open `file` that will be called `path` (gzipped when that ends in `.gz`):
    /// a temporary file renamed into place when done, say.
    pub fn on_file(
        file: File,
        path: &Path,
        units: LogUnits,
        truth: bool,
        extra_columns: &[&str],
    ) -> io::Result<Self> {
        let out = crate::output_file::compressed_if_gz(file, path);
        Self::new(out, units, truth, extra_columns)
    }

    /// A writer on any sink.
    pub fn new(
        mut out: Box<dyn Write + Send>,
        units: LogUnits,
        truth: bool,
        extra_columns: &[&str],
    ) -> io::Result<Self> {
        let sensors = match units {
            LogUnits::Si => "gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2",
            LogUnits::Raw => "gx_raw,gy_raw,gz_raw,ax_raw,ay_raw,az_raw",
        };
        write!(out, "t_s,{sensors}")?;
        if truth {
            out.write_all(b",qw,qx,qy,qz")?;
        }
        for c in extra_columns {
            write!(out, ",{c}")?;
        }
        out.write_all(b"\n")?;
        Ok(Self {
            out,
            ryu: ryu::Buffer::new(),
            extra: extra_columns.len(),
            truth,
        })
    }

    fn num(&mut self, v: f64) -> io::Result<()> {
        self.out.write_all(self.ryu.format(v).as_bytes())
    }

    /// One row. `truth` is `[w, x, y, z]` (ignored without truth columns; NaN for "unknown"),
    /// `extra` must have one value per extra column (missing ones are written as NaN).
    pub fn row(
        &mut self,
        t_s: f64,
        gyro: [f64; 3],
        accel: [f64; 3],
        truth: Option<[f64; 4]>,
        extra: &[f64],
    ) -> io::Result<()> {
        self.num(t_s)?;
        for v in gyro.into_iter().chain(accel) {
            self.out.write_all(b",")?;
            self.num(v)?;
        }
        if self.truth {
            for v in truth.unwrap_or([f64::NAN; 4]) {
                self.out.write_all(b",")?;
                self.num(v)?;
            }
        }
        for i in 0..self.extra {
            self.out.write_all(b",")?;
            self.num(extra.get(i).copied().unwrap_or(f64::NAN))?;
        }
        self.out.write_all(b"\n")
    }

    /// Flush buffered rows to the file (the gzip stream stays open).
    pub fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }

    /// Flush and close (finishes the gzip stream).
    pub fn finish(mut self) -> io::Result<()> {
        self.out.flush()?;
        drop(self.out);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LogReader;

    #[test]
    fn what_it_writes_reads_back_exactly_plain_and_gzipped() {
        let dir = tempfile::tempdir().unwrap();
        for name in ["a.csv", "a.csv.gz"] {
            let p = dir.path().join(name);
            let mut w = LogWriter::create(&p, LogUnits::Si, true, &["speed_m_s"]).unwrap();
            w.row(
                0.0,
                [0.1, 1.0 / 3.0, -2e-9],
                [0.0, 0.0, 9.80665],
                Some([1.0, 0.0, 0.0, 0.0]),
                &[3.5],
            )
            .unwrap();
            w.row(0.01, [0.0; 3], [0.0; 3], None, &[]).unwrap();
            w.finish().unwrap();
            let rows: Vec<_> = LogReader::open(&p)
                .unwrap()
                .collect::<Result<_, _>>()
                .unwrap();
            assert_eq!(rows.len(), 2);
            assert_eq!(rows[0].gyro.y, 1.0 / 3.0);
            assert_eq!(rows[0].speed_m_s, Some(3.5));
            assert!(rows[1].truth.is_none());
        }
    }
}

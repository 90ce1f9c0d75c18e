//! The attitude output CSV: `t_s,qw,qx,qy,qz,roll_deg,pitch_deg` (then any extra columns), the
//! quaternion body → level (z up, heading arbitrary), numbers in shortest round-trip form.
use std::io::{self, BufWriter, Write};

/// The fixed columns, in order.
pub const ATTITUDE_HEADER: &str = "t_s,qw,qx,qy,qz,roll_deg,pitch_deg";

/// Writes attitude rows through a 64 KiB buffer.
pub struct AttitudeWriter<W: Write> {
    out: BufWriter<W>,
    ryu: ryu::Buffer,
}

impl<W: Write> AttitudeWriter<W> {
    /// A writer that first writes the header, with `extra_columns` after the fixed ones.
    pub fn new(inner: W, extra_columns: &[&str]) -> io::Result<Self> {
        let mut out = BufWriter::with_capacity(1 << 16, inner);
        out.write_all(ATTITUDE_HEADER.as_bytes())?;
        for c in extra_columns {
            out.write_all(b",")?;
            out.write_all(c.as_bytes())?;
        }
        out.write_all(b"\n")?;
        Ok(Self {
            out,
            ryu: ryu::Buffer::new(),
        })
    }

    /// Write one number (shortest form that reads back to the same f64; `NaN` for NaN).
    #[inline]
    pub fn number(&mut self, v: f64) -> io::Result<()> {
        self.out.write_all(self.ryu.format(v).as_bytes())
    }

    /// Write one row: time, quaternion `[w, x, y, z]`, roll and pitch in degrees, then `extra`.
    pub fn row(
        &mut self,
        t_s: f64,
        q: [f64; 4],
        roll_deg: f64,
        pitch_deg: f64,
        extra: &[f64],
    ) -> io::Result<()> {
        self.number(t_s)?;
        for v in q
            .into_iter()
            .chain([roll_deg, pitch_deg])
            .chain(extra.iter().copied())
        {
            self.out.write_all(b",")?;
            self.number(v)?;
        }
        self.out.write_all(b"\n")
    }

    /// Flush the buffer to the underlying writer.
    pub fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_round_trip_exactly() {
        let mut buf = Vec::new();
        {
            let mut w = AttitudeWriter::new(&mut buf, &["at_rest"]).unwrap();
            w.row(0.1, [1.0, 0.0, -0.1 / 3.0, 1e-9], 12.5, -0.333, &[1.0])
                .unwrap();
            w.flush().unwrap();
        }
        let text = String::from_utf8(buf).unwrap();
        let mut lines = text.lines();
        assert_eq!(
            lines.next(),
            Some("t_s,qw,qx,qy,qz,roll_deg,pitch_deg,at_rest")
        );
        let vals: Vec<f64> = lines
            .next()
            .unwrap()
            .split(',')
            .map(|s| s.parse().unwrap())
            .collect();
        assert_eq!(
            vals,
            vec![0.1, 1.0, 0.0, -0.1 / 3.0, 1e-9, 12.5, -0.333, 1.0]
        );
    }
}

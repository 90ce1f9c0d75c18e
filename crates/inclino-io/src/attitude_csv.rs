//! The attitude output CSV: `t_s,qw,qx,qy,qz,roll_deg,pitch_deg` (then any extra columns), the
//! quaternion body → level (z up, heading arbitrary). The time is written in shortest
//! round-trip form (it reads back to the input's value exactly); the quaternion to 1e-10, the
//! angles in degrees and the extra columns to 1e-8 (fixed point, trailing zeros dropped: far
//! below any IMU's resolution, and several times faster to write).
use std::io::{self, Write};

use crate::fixed_decimal::{push_fixed, push_round_trip};

/// The fixed columns, in order.
pub const ATTITUDE_HEADER: &str = "t_s,qw,qx,qy,qz,roll_deg,pitch_deg";

/// Decimals of the quaternion components.
pub const QUATERNION_DECIMALS: usize = 10;
/// Decimals of the angles (degrees) and the extra columns.
pub const ANGLE_DECIMALS: usize = 8;

const CHUNK: usize = 1 << 16;

/// Writes attitude rows through a 64 KiB buffer.
pub struct AttitudeWriter<W: Write> {
    inner: W,
    buf: Vec<u8>,
    ryu: ryu::Buffer,
}

impl<W: Write> AttitudeWriter<W> {
    /// A writer that first writes the header, with `extra_columns` after the fixed ones.
    pub fn new(inner: W, extra_columns: &[&str]) -> io::Result<Self> {
        let mut buf = Vec::with_capacity(CHUNK + 512);
        buf.extend_from_slice(ATTITUDE_HEADER.as_bytes());
        for c in extra_columns {
            buf.push(b',');
            buf.extend_from_slice(c.as_bytes());
        }
        buf.push(b'\n');
        Ok(Self {
            inner,
            buf,
            ryu: ryu::Buffer::new(),
        })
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
        push_round_trip(&mut self.buf, t_s, &mut self.ryu);
        for v in q {
            self.buf.push(b',');
            push_fixed::<QUATERNION_DECIMALS>(&mut self.buf, v, &mut self.ryu);
        }
        for v in [roll_deg, pitch_deg]
            .into_iter()
            .chain(extra.iter().copied())
        {
            self.buf.push(b',');
            push_fixed::<ANGLE_DECIMALS>(&mut self.buf, v, &mut self.ryu);
        }
        self.buf.push(b'\n');
        if self.buf.len() >= CHUNK {
            self.inner.write_all(&self.buf)?;
            self.buf.clear();
        }
        Ok(())
    }

    /// Write out everything buffered and flush the underlying writer.
    pub fn flush(&mut self) -> io::Result<()> {
        self.inner.write_all(&self.buf)?;
        self.buf.clear();
        self.inner.flush()
    }
}

/// One output row as the filter produced it; [`AttitudeThread`] derives the angles and formats it.
#[derive(Debug, Clone, Copy)]
pub struct AttitudeRow {
    /// Time, s.
    pub t_s: f64,
    /// Attitude body → level, `[w, x, y, z]`.
    pub q: [f64; 4],
    /// Extra columns (the first `extra_columns.len()` are written).
    pub extra: [f64; 6],
}

/// Roll and pitch (ZYX, rad) of a unit quaternion `[w, x, y, z]`: the formula of
/// `inclino_core::angles::EulerZyx::roll_pitch_from_quaternion`, with the platform's `atan2`
/// (the core's `libm` one is portable but slower, and this runs for every output row).
#[inline]
pub fn roll_pitch_rad(q: &[f64; 4]) -> (f64, f64) {
    let [w, x, y, z] = *q;
    let c31 = 2.0 * (x * z - w * y);
    let c32 = 2.0 * (y * z + w * x);
    let c33 = w * w - x * x - y * y + z * z;
    let horizontal = (c32 * c32 + c33 * c33).sqrt();
    let roll = if horizontal > 1e-12 {
        c32.atan2(c33)
    } else {
        0.0
    };
    (roll, (-c31).atan2(horizontal))
}

/// Rows handed over per message.
const ROWS_PER_CHUNK: usize = 4096;

/// An [`AttitudeWriter`] on its own thread: the caller pushes rows, the thread computes roll and
/// pitch and formats them, so a long replay uses a second core for its output. Everything
/// pushed is written, also when the caller stops early; a write error is reported by
/// [`AttitudeThread::push`] (at the latest by [`AttitudeThread::finish`]).
pub struct AttitudeThread {
    chunk: Vec<AttitudeRow>,
    tx: Option<std::sync::mpsc::SyncSender<Vec<AttitudeRow>>>,
    handle: Option<std::thread::JoinHandle<io::Result<()>>>,
}

impl AttitudeThread {
    /// Start the thread on `inner`, with `extra_columns` after the fixed ones.
    pub fn spawn<W: Write + Send + 'static>(inner: W, extra_columns: &[&str]) -> io::Result<Self> {
        let mut out = AttitudeWriter::new(inner, extra_columns)?;
        let n_extra = extra_columns.len().min(6);
        let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<AttitudeRow>>(4);
        let handle = std::thread::spawn(move || {
            for chunk in rx {
                for r in chunk {
                    let (roll, pitch) = roll_pitch_rad(&r.q);
                    out.row(
                        r.t_s,
                        r.q,
                        roll.to_degrees(),
                        pitch.to_degrees(),
                        &r.extra[..n_extra],
                    )?;
                }
            }
            out.flush()
        });
        Ok(Self {
            chunk: Vec::with_capacity(ROWS_PER_CHUNK),
            tx: Some(tx),
            handle: Some(handle),
        })
    }

    /// Queue one row.
    pub fn push(&mut self, row: AttitudeRow) -> io::Result<()> {
        self.chunk.push(row);
        if self.chunk.len() >= ROWS_PER_CHUNK {
            self.send()?;
        }
        Ok(())
    }

    fn send(&mut self) -> io::Result<()> {
        let chunk = std::mem::replace(&mut self.chunk, Vec::with_capacity(ROWS_PER_CHUNK));
        let sent = self.tx.as_ref().is_some_and(|tx| tx.send(chunk).is_ok());
        if sent {
            Ok(())
        } else {
            // The thread has stopped: its error says why.
            self.join()
        }
    }

    fn join(&mut self) -> io::Result<()> {
        self.tx = None;
        match self.handle.take() {
            Some(h) => h
                .join()
                .unwrap_or_else(|_| Err(io::Error::other("the output thread panicked"))),
            None => Ok(()),
        }
    }

    /// Write out everything queued, flush, and stop the thread.
    pub fn finish(mut self) -> io::Result<()> {
        if !self.chunk.is_empty() {
            self.send()?;
        }
        self.join()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_read_back_to_the_stated_precision() {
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
        assert_eq!(
            lines.next(),
            Some("0.1,1,0,-0.0333333333,0.000000001,12.5,-0.333,1")
        );
    }

    /// A writer that fails after `ok` bytes.
    struct Failing {
        ok: usize,
    }

    impl Write for Failing {
        fn write(&mut self, b: &[u8]) -> io::Result<usize> {
            if self.ok < b.len() {
                return Err(io::Error::other("disk full"));
            }
            self.ok -= b.len();
            Ok(b.len())
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn roll_and_pitch_agree_with_the_core() {
        use inclino_core::angles::EulerZyx;
        for (r, p, y) in [
            (0.3, -0.2, 1.0),
            (-2.0, 1.2, -0.5),
            (0.0, 1.57, 0.0),
            (3.0, -0.1, 2.0),
        ] {
            let q = EulerZyx::new(r, p, y).to_quaternion();
            let want = EulerZyx::roll_pitch_from_quaternion(&q);
            let got = roll_pitch_rad(&[q.w, q.i, q.j, q.k]);
            assert!((got.0 - want.0).abs() < 1e-12 && (got.1 - want.1).abs() < 1e-12);
        }
    }

    #[test]
    fn the_thread_writes_every_row_and_reports_a_write_error() {
        let (tx, rx) = std::sync::mpsc::channel::<Vec<u8>>();
        struct Collect(std::sync::mpsc::Sender<Vec<u8>>);
        impl Write for Collect {
            fn write(&mut self, b: &[u8]) -> io::Result<usize> {
                let _ = self.0.send(b.to_vec());
                Ok(b.len())
            }
            fn flush(&mut self) -> io::Result<()> {
                Ok(())
            }
        }
        let mut t = AttitudeThread::spawn(Collect(tx), &["at_rest"]).unwrap();
        let half = core::f64::consts::FRAC_1_SQRT_2;
        for i in 0..10_000 {
            t.push(AttitudeRow {
                t_s: f64::from(i) / 100.0,
                // 90° of roll.
                q: [half, half, 0.0, 0.0],
                extra: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            })
            .unwrap();
        }
        t.finish().unwrap();
        let text = String::from_utf8(rx.iter().flatten().collect()).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 10_001);
        assert_eq!(lines[10_000], "99.99,0.7071067812,0.7071067812,0,0,90,0,1");

        let mut t = AttitudeThread::spawn(Failing { ok: 100_000 }, &[]).unwrap();
        let mut failed = None;
        for i in 0..100_000 {
            let r = AttitudeRow {
                t_s: i as f64,
                q: [1.0, 0.0, 0.0, 0.0],
                extra: [0.0; 6],
            };
            if let Err(e) = t.push(r) {
                failed = Some(e);
                break;
            }
        }
        let e = failed.unwrap_or_else(|| t.finish().unwrap_err());
        assert!(e.to_string().contains("disk full"), "{e}");
    }
}

//! A GNSS receiver on a serial line (a NEO-6M on a Raspberry Pi's UART, a USB receiver): a
//! thread reads its NMEA output ([`crate::nmea`]) and hands over each speed fix as it arrives.
//! The line going away (a USB receiver unplugged) is reported and retried with back-off
//! (0.5 s doubling to 5 s); what was received stays received.
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, Sender};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::nmea::{NmeaLines, SpeedSentences};

/// What the reader thread reports.
#[derive(Debug, Clone, PartialEq)]
pub enum GnssEvent {
    /// A speed fix, m/s, read at this instant.
    Fix {
        /// Speed over ground, m/s.
        speed_m_s: f64,
        /// When its line was complete.
        received: Instant,
    },
    /// The line failed; reconnecting.
    Lost(String),
    /// The line is back.
    Reconnected,
}

/// Opening the receiver's line failed.
#[derive(Debug, thiserror::Error)]
#[error("cannot open the GNSS receiver at {path}: {message} (check the port name and that it is a serial line; --gnss-baud sets its rate)")]
pub struct GnssOpenError {
    /// The port.
    pub path: PathBuf,
    /// What the OS said.
    pub message: String,
}

/// Counts of what the reader saw, for a closing line.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct GnssCounts {
    /// Speed fixes handed over.
    pub fixes: u64,
    /// Lines that were not usable sentences (bad checksum, bad field, not NMEA, too long).
    pub rejected: u64,
}

/// The reader: a thread on the line, and the fixes it hands over.
pub struct GnssSpeedReader {
    rx: Receiver<GnssEvent>,
    stop: Arc<AtomicBool>,
    counts: Arc<std::sync::Mutex<GnssCounts>>,
    handle: Option<JoinHandle<()>>,
}

type Connect = Box<dyn FnMut() -> std::io::Result<Box<dyn Read + Send>> + Send>;

impl GnssSpeedReader {
    /// Open the serial port at `baud` and start reading. Fails at once, naming the port, if it
    /// cannot be opened.
    pub fn open(path: &Path, baud: u32) -> Result<Self, GnssOpenError> {
        let name = path.to_string_lossy().to_string();
        let connect = move || -> std::io::Result<Box<dyn Read + Send>> {
            let port = serialport::new(name.clone(), baud)
                .timeout(Duration::from_millis(100))
                .open()
                .map_err(std::io::Error::other)?;
            Ok(Box::new(port))
        };
        Self::from_connect(path, Box::new(connect))
    }

    /// Read from whatever `connect` opens (tests: a pipe or a pty).
    fn from_connect(path: &Path, mut connect: Connect) -> Result<Self, GnssOpenError> {
        let first = connect().map_err(|e| GnssOpenError {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let (tx, rx) = std::sync::mpsc::channel();
        let stop = Arc::new(AtomicBool::new(false));
        let counts = Arc::new(std::sync::Mutex::new(GnssCounts::default()));
        let (s, c) = (stop.clone(), counts.clone());
        let handle = std::thread::spawn(move || read_loop(first, connect, &tx, &s, &c));
        Ok(Self {
            rx,
            stop,
            counts,
            handle: Some(handle),
        })
    }

    /// Everything reported since the last call, oldest first (never blocks).
    pub fn poll(&mut self) -> Vec<GnssEvent> {
        self.rx.try_iter().collect()
    }

    /// What the reader has seen so far.
    pub fn counts(&self) -> GnssCounts {
        self.counts.lock().map(|c| *c).unwrap_or_default()
    }
}

impl Drop for GnssSpeedReader {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

fn read_loop(
    mut port: Box<dyn Read + Send>,
    mut connect: Connect,
    tx: &Sender<GnssEvent>,
    stop: &AtomicBool,
    counts: &std::sync::Mutex<GnssCounts>,
) {
    let (mut lines, mut speeds) = (NmeaLines::default(), SpeedSentences::default());
    let mut buf = [0u8; 512];
    while !stop.load(Ordering::Relaxed) {
        match port.read(&mut buf) {
            Ok(0) => std::thread::sleep(Duration::from_millis(10)),
            Ok(n) => {
                let mut fixes = Vec::new();
                lines.feed(&buf[..n], |l| fixes.extend(speeds.speed(l)));
                let received = Instant::now();
                if let Ok(mut c) = counts.lock() {
                    c.fixes += fixes.len() as u64;
                    c.rejected = speeds.rejected + lines.dropped;
                }
                for speed_m_s in fixes {
                    if tx
                        .send(GnssEvent::Fix {
                            speed_m_s,
                            received,
                        })
                        .is_err()
                    {
                        return;
                    }
                }
            }
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::TimedOut
                        | std::io::ErrorKind::Interrupted
                        | std::io::ErrorKind::WouldBlock
                ) => {}
            Err(e) => {
                if tx.send(GnssEvent::Lost(e.to_string())).is_err() {
                    return;
                }
                let mut wait = Duration::from_millis(500);
                loop {
                    // Sleep in small steps so that a stop is seen at once.
                    let until = Instant::now() + wait;
                    while Instant::now() < until {
                        if stop.load(Ordering::Relaxed) {
                            return;
                        }
                        std::thread::sleep(Duration::from_millis(20));
                    }
                    match connect() {
                        Ok(p) => {
                            port = p;
                            lines = NmeaLines::default();
                            let _ = tx.send(GnssEvent::Reconnected);
                            break;
                        }
                        Err(_) => wait = (wait * 2).min(Duration::from_secs(5)),
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serialport::SerialPort;
    use std::io::Write;

    fn sentence(body: &str) -> String {
        let sum = body.bytes().fold(0u8, |x, b| x ^ b);
        format!("${body}*{sum:02X}\r\n")
    }

    /// A reader over an in-memory pipe that fails after its data, then reconnects to more.
    struct Script {
        data: std::collections::VecDeque<u8>,
        fail_when_empty: bool,
    }

    impl Read for Script {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            if self.data.is_empty() {
                if self.fail_when_empty {
                    return Err(std::io::Error::other("device vanished"));
                }
                std::thread::sleep(Duration::from_millis(5));
                return Err(std::io::ErrorKind::TimedOut.into());
            }
            let n = buf.len().min(self.data.len()).min(9);
            for b in buf.iter_mut().take(n) {
                *b = self.data.pop_front().unwrap_or(b'\n');
            }
            Ok(n)
        }
    }

    fn wait_for(r: &mut GnssSpeedReader, n: usize) -> Vec<GnssEvent> {
        let mut got = Vec::new();
        let until = Instant::now() + Duration::from_secs(10);
        while got.len() < n && Instant::now() < until {
            got.extend(r.poll());
            std::thread::sleep(Duration::from_millis(5));
        }
        got
    }

    #[test]
    fn fixes_arrive_and_a_vanished_line_is_reconnected() {
        let first = format!(
            "{}garbage\n{}",
            sentence("GPRMC,1,A,,,,,010.0,,,,"),
            sentence("GPRMC,2,A,,,,,020.0,,,,")
        );
        let second = sentence("GPRMC,3,A,,,,,030.0,,,,");
        let mut opened = 0;
        let connect: Connect = Box::new(move || {
            opened += 1;
            let (text, fail) = if opened == 1 {
                (first.clone(), true)
            } else {
                (second.clone(), false)
            };
            Ok(Box::new(Script {
                data: text.bytes().collect(),
                fail_when_empty: fail,
            }))
        });
        let mut r = GnssSpeedReader::from_connect(Path::new("test"), connect).unwrap();
        let got = wait_for(&mut r, 4);
        let knots = |k: f64| k * 1852.0 / 3600.0;
        let speeds: Vec<f64> = got
            .iter()
            .filter_map(|e| match e {
                GnssEvent::Fix { speed_m_s, .. } => Some(*speed_m_s),
                _ => None,
            })
            .collect();
        assert_eq!(speeds.len(), 3, "{got:?}");
        for (v, k) in speeds.iter().zip([10.0, 20.0, 30.0]) {
            assert!((v - knots(k)).abs() < 1e-12);
        }
        assert!(matches!(got[2], GnssEvent::Lost(ref m) if m.contains("vanished")));
        assert_eq!(got[3], GnssEvent::Reconnected);
        let c = r.counts();
        assert_eq!((c.fixes, c.rejected), (3, 1));
    }

    #[test]
    fn a_port_that_cannot_be_opened_is_named() {
        let e = GnssSpeedReader::open(Path::new("/dev/no-such-gnss"), 9600)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains("/dev/no-such-gnss"), "{e}");
    }

    #[test]
    fn reads_a_serial_line() {
        let (mut master, slave) = serialport::TTYPort::pair().expect("pty pair");
        let path = slave.name().expect("pty name");
        let mut r = GnssSpeedReader::open(Path::new(&path), 9600).unwrap();
        master
            .write_all(sentence("GNVTG,,T,,M,,N,036.0,K,A").as_bytes())
            .unwrap();
        let got = wait_for(&mut r, 1);
        assert!(
            matches!(got.first(), Some(GnssEvent::Fix { speed_m_s, .. }) if (speed_m_s - 10.0).abs() < 1e-12),
            "{got:?}"
        );
        drop(slave);
    }
}

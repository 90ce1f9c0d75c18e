//! Live outputs for other software: the snapshot as JSON lines, or pitch and roll as NMEA 0183
//! `XDR` sentences ([`inclino_io::nmea::xdr_attitude`]), sent over UDP (`udp://HOST:PORT`) or
//! written to a serial line (a path; 4800 baud, NMEA's rate, or `PATH@BAUD`).
//!
//! An output never stops the instrument: a datagram nobody receives is simply lost, a serial line
//! that vanishes or blocks loses what it could not take, and both are counted ([`LiveOutput::errors`])
//! and reported when the run ends.
use std::io::Write;
use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::time::Duration;

use anyhow::{bail, Context, Result};

use crate::snapshot::LiveSnapshot;
use crate::stamp_interval::StampInterval;

/// What an output sends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputFormat {
    /// [`LiveSnapshot::json_line`].
    JsonLines,
    /// `$IIXDR,A,<pitch>,D,PTCH,A,<roll>,D,ROLL*hh`.
    NmeaXdr,
}

enum Sink {
    Udp(UdpSocket, SocketAddr),
    Serial(Box<dyn serialport::SerialPort>),
}

/// One live output.
pub struct LiveOutput {
    name: String,
    format: OutputFormat,
    sink: Sink,
    interval: StampInterval,
    sent: u64,
    errors: u64,
    last_error: Option<String>,
}

impl LiveOutput {
    /// Open `target` (`udp://HOST:PORT`, or a serial port path, optionally `PATH@BAUD`) for
    /// `format`, sending at most `rate_hz` messages a second of the source's time.
    pub fn open(target: &str, format: OutputFormat, rate_hz: f64) -> Result<Self> {
        if !(rate_hz > 0.0 && rate_hz <= 1000.0) {
            bail!("the output rate must be in (0, 1000] Hz, got {rate_hz}");
        }
        let sink = if let Some(rest) = target.strip_prefix("udp://") {
            let addr = rest
                .to_socket_addrs()
                .with_context(|| format!("`{target}`: not a HOST:PORT address"))?
                .next()
                .with_context(|| format!("`{target}`: the host has no address"))?;
            let bind: SocketAddr = if addr.is_ipv4() {
                "0.0.0.0:0".parse()?
            } else {
                "[::]:0".parse()?
            };
            let socket = UdpSocket::bind(bind).context("cannot open a UDP socket")?;
            socket.set_nonblocking(true)?;
            if addr.ip().is_multicast() || addr.ip() == std::net::Ipv4Addr::BROADCAST {
                socket.set_broadcast(true)?;
            }
            Sink::Udp(socket, addr)
        } else if target.contains("://") {
            bail!("`{target}`: outputs are `udp://HOST:PORT` or a serial port path");
        } else {
            let (path, baud) = match target.rsplit_once('@') {
                Some((p, b)) => (
                    p,
                    b.parse::<u32>()
                        .with_context(|| format!("`{target}`: `{b}` is not a baud rate"))?,
                ),
                None => (target, 4800),
            };
            let port = serialport::new(path, baud)
                .timeout(Duration::from_millis(20))
                .open()
                .with_context(|| format!("cannot open the serial port {path}"))?;
            Sink::Serial(port)
        };
        Ok(Self {
            name: target.to_string(),
            format,
            sink,
            interval: StampInterval::new(1.0 / rate_hz),
            sent: 0,
            errors: 0,
            last_error: None,
        })
    }

    /// Whether [`LiveOutput::send`] would send a state stamped `t_s`.
    pub fn wants(&self, t_s: f64) -> bool {
        self.interval.due(t_s)
    }

    /// Send `snap` if the output's interval has passed since the last one sent (by the
    /// snapshot's time stamp; a stamp that went back restarts the interval).
    pub fn send(&mut self, snap: &LiveSnapshot) {
        if !self.interval.take(snap.t_s) {
            return;
        }
        let text = match self.format {
            OutputFormat::JsonLines => snap.json_line(),
            OutputFormat::NmeaXdr => inclino_io::nmea::xdr_attitude(snap.pitch_deg, snap.roll_deg),
        };
        let result = match &mut self.sink {
            Sink::Udp(socket, addr) => socket.send_to(text.as_bytes(), *addr).map(|_| ()),
            Sink::Serial(port) => port.write_all(text.as_bytes()),
        };
        match result {
            Ok(()) => self.sent += 1,
            Err(e) => {
                self.errors += 1;
                self.last_error = Some(e.to_string());
            }
        }
    }

    /// Messages sent.
    pub fn sent(&self) -> u64 {
        self.sent
    }

    /// Messages lost (the network or the line would not take them).
    pub fn errors(&self) -> u64 {
        self.errors
    }

    /// One line for the end of the run.
    pub fn report(&self) -> String {
        let what = match self.format {
            OutputFormat::JsonLines => "JSON lines",
            OutputFormat::NmeaXdr => "NMEA XDR",
        };
        match &self.last_error {
            Some(e) => format!(
                "{what} to {}: {} sent, {} lost (last: {e})",
                self.name, self.sent, self.errors
            ),
            None => format!("{what} to {}: {} sent", self.name, self.sent),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snap(t_s: f64, roll: f64, pitch: f64) -> LiveSnapshot {
        LiveSnapshot {
            t_s,
            roll_deg: roll,
            pitch_deg: pitch,
            roll_sigma_deg: Some(0.2),
            pitch_sigma_deg: None,
            ..Default::default()
        }
    }

    #[test]
    fn json_lines_and_xdr_over_udp_parse_back_at_the_output_rate() {
        let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
        rx.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
        let target = format!("udp://{}", rx.local_addr().unwrap());
        let mut json = LiveOutput::open(&target, OutputFormat::JsonLines, 10.0).unwrap();
        let mut xdr = LiveOutput::open(&target, OutputFormat::NmeaXdr, 10.0).unwrap();
        // 100 Hz updates for 0.5 s: five of each at 10 Hz.
        for i in 0..50 {
            let s = snap(f64::from(i) * 0.01, 1.5 + f64::from(i), -2.25);
            json.send(&s);
            xdr.send(&s);
        }
        assert_eq!((json.sent(), xdr.sent()), (5, 5));
        let mut buf = [0u8; 2048];
        let (mut jsons, mut sentences) = (Vec::new(), Vec::new());
        for _ in 0..10 {
            let n = rx.recv(&mut buf).unwrap();
            let text = std::str::from_utf8(&buf[..n]).unwrap().to_string();
            if text.starts_with('{') {
                jsons.push(serde_json::from_str::<serde_json::Value>(text.trim_end()).unwrap());
            } else {
                sentences.push(text);
            }
        }
        assert_eq!(jsons.len(), 5);
        assert_eq!(jsons[1]["t_s"], 0.1);
        assert_eq!(jsons[1]["roll_deg"], 11.5);
        assert_eq!(jsons[1]["roll_sigma_deg"], 0.2);
        assert!(jsons[1]["pitch_sigma_deg"].is_null());
        for s in &sentences {
            let (body, sum) = s.trim_end()[1..].rsplit_once('*').unwrap();
            assert_eq!(
                u8::from_str_radix(sum, 16).unwrap(),
                inclino_io::nmea::checksum(body)
            );
            assert!(
                body.starts_with("IIXDR,A,-2.2,D,PTCH,A,")
                    || body.starts_with("IIXDR,A,-2.3,D,PTCH,A,"),
                "{body}"
            );
        }
    }

    #[test]
    fn a_bad_target_is_refused_and_nobody_listening_loses_nothing_else() {
        assert!(LiveOutput::open("tcp://x:1", OutputFormat::JsonLines, 10.0).is_err());
        assert!(LiveOutput::open("udp://no-port", OutputFormat::JsonLines, 10.0).is_err());
        assert!(LiveOutput::open("/dev/does-not-exist", OutputFormat::NmeaXdr, 10.0).is_err());
        assert!(LiveOutput::open("udp://127.0.0.1:9", OutputFormat::JsonLines, 0.0).is_err());
        // A port nobody listens on: datagrams go out (or are counted lost), never an error.
        let mut o = LiveOutput::open("udp://127.0.0.1:9", OutputFormat::JsonLines, 100.0).unwrap();
        for i in 0..10 {
            o.send(&snap(f64::from(i) * 0.01, 0.0, 0.0));
        }
        assert_eq!(o.sent() + o.errors(), 10);
    }

    #[cfg(unix)]
    #[test]
    fn xdr_on_a_serial_line_arrives_whole_and_checks() {
        use serialport::SerialPort;
        use std::io::Read;
        let (mut master, slave) = serialport::TTYPort::pair().unwrap();
        master.set_timeout(Duration::from_secs(2)).unwrap();
        let path = slave.name().unwrap();
        let mut o = LiveOutput::open(&format!("{path}@4800"), OutputFormat::NmeaXdr, 10.0).unwrap();
        for i in 0..3 {
            o.send(&snap(f64::from(i) * 0.1, 2.5, -1.25));
        }
        assert_eq!(o.sent(), 3);
        let mut got = Vec::new();
        let mut buf = [0u8; 256];
        while got.iter().filter(|&&b| b == b'\n').count() < 3 {
            let n = master.read(&mut buf).unwrap();
            got.extend_from_slice(&buf[..n]);
        }
        let text = String::from_utf8(got).unwrap();
        for line in text.lines() {
            let (body, sum) = line.trim_end()[1..].rsplit_once('*').unwrap();
            assert_eq!(
                u8::from_str_radix(sum, 16).unwrap(),
                inclino_io::nmea::checksum(body)
            );
            assert!(
                body.starts_with("IIXDR,A,-1.2,D,PTCH,A,2.5,D,ROLL"),
                "{body}"
            );
        }
        drop(slave);
    }
}

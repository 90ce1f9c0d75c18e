//! A Firmata host on any byte stream (a serial port, a pty): handshake, I2C, sampling interval,
//! servos, and the firmware's own error text.
use std::collections::VecDeque;
use std::io::{self, Read, Write};
use std::time::{Duration, Instant};

use super::codec::{I2cMode, Message, Parser, PinMode, Role};

/// What went wrong talking to the board.
#[derive(Debug, thiserror::Error)]
pub enum FirmataError {
    /// The port failed or vanished.
    #[error("serial port: {0}")]
    Io(#[from] io::Error),
    /// Nothing that speaks Firmata answered.
    #[error("no Firmata answer within {0:.1} s: is StandardFirmata flashed on the board (Arduino IDE: File → Examples → Firmata → StandardFirmata), and is this the board's port?")]
    NotFirmata(f64),
    /// An I2C read got no or a short reply.
    #[error("I2C read from 0x{address:02X} register 0x{register:02X} failed{}", text.as_ref().map(|t| format!(": the board says \"{t}\"")).unwrap_or_default())]
    I2cRead {
        /// Address.
        address: u8,
        /// Register.
        register: u16,
        /// The firmware's message, if it sent one.
        text: Option<String>,
    },
}

/// A Firmata client.
pub struct FirmataClient<P> {
    port: P,
    parser: Parser,
    inbox: VecDeque<Message>,
    texts: Vec<String>,
    out: Vec<u8>,
    /// The levels this client has written to each port's output pins.
    port_levels: [u8; 16],
}

impl<P: Read + Write> FirmataClient<P> {
    /// A client on `port` (its read timeout decides how long a read may block).
    pub fn new(port: P) -> Self {
        Self {
            port,
            parser: Parser::new(Role::FromBoard),
            inbox: VecDeque::new(),
            texts: Vec::new(),
            out: Vec::with_capacity(64),
            port_levels: [0; 16],
        }
    }

    /// Send one message.
    pub fn send(&mut self, m: &Message) -> io::Result<()> {
        self.out.clear();
        m.encode(&mut self.out);
        self.port.write_all(&self.out)?;
        self.port.flush()
    }

    fn pump(&mut self) -> io::Result<usize> {
        let mut buf = [0u8; 256];
        match self.port.read(&mut buf) {
            Ok(0) => Err(io::Error::new(
                io::ErrorKind::UnexpectedEof,
                "the port closed",
            )),
            Ok(n) => {
                for &b in &buf[..n] {
                    if let Some(m) = self.parser.push(b) {
                        if let Message::Text(t) = &m {
                            self.texts.push(t.clone());
                        }
                        self.inbox.push_back(m);
                    }
                }
                Ok(n)
            }
            Err(e) if super::no_data_yet(&e) => Ok(0),
            Err(e) => Err(e),
        }
    }

    /// The next message, waiting at most `timeout`.
    pub fn recv(&mut self, timeout: Duration) -> io::Result<Option<Message>> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(m) = self.inbox.pop_front() {
                return Ok(Some(m));
            }
            if Instant::now() >= deadline {
                return Ok(None);
            }
            self.pump()?;
        }
    }

    /// The firmware's STRING_DATA messages since the last call.
    pub fn take_texts(&mut self) -> Vec<String> {
        std::mem::take(&mut self.texts)
    }

    /// Bytes the parser skipped as garbage so far.
    pub fn garbage_bytes(&self) -> u64 {
        self.parser.skipped()
    }

    /// Ask for the firmware (retrying every second) until it answers or `timeout` passes.
    pub fn handshake(&mut self, timeout: Duration) -> Result<(u8, u8, String), FirmataError> {
        let start = Instant::now();
        while start.elapsed() < timeout {
            self.send(&Message::FirmwareQuery)?;
            let until = Instant::now()
                + Duration::from_secs(1).min(timeout.saturating_sub(start.elapsed()));
            while Instant::now() < until {
                if let Some(Message::Firmware { major, minor, name }) =
                    self.recv(until.saturating_duration_since(Instant::now()))?
                {
                    return Ok((major, minor, name));
                }
            }
        }
        Err(FirmataError::NotFirmata(timeout.as_secs_f64()))
    }

    /// Enable I2C (always before any I2C request).
    pub fn i2c_config(&mut self) -> io::Result<()> {
        self.send(&Message::I2cConfig { delay_us: 0 })
    }

    /// Write bytes to an I2C device (a register write: the register first).
    pub fn i2c_write(&mut self, address: u8, bytes: &[u8]) -> io::Result<()> {
        self.send(&Message::I2cRequest {
            address,
            restart: false,
            mode: I2cMode::Write(bytes.to_vec()),
        })
    }

    /// Read `count` bytes once from `register`, waiting at most `timeout` for the reply.
    pub fn i2c_read_once(
        &mut self,
        address: u8,
        register: Option<u16>,
        count: u16,
        timeout: Duration,
    ) -> Result<Vec<u8>, FirmataError> {
        self.send(&Message::I2cRequest {
            address,
            restart: false,
            mode: I2cMode::ReadOnce { register, count },
        })?;
        let deadline = Instant::now() + timeout;
        let reg = register.unwrap_or(0);
        let mut held = Vec::new();
        let result = loop {
            let Some(m) = self.recv(deadline.saturating_duration_since(Instant::now()))? else {
                break Err(FirmataError::I2cRead {
                    address,
                    register: reg,
                    text: self.texts.last().cloned(),
                });
            };
            match m {
                Message::I2cReply {
                    address: a,
                    register: r,
                    data,
                } if a == address && r == reg => {
                    if data.len() < usize::from(count) {
                        break Err(FirmataError::I2cRead {
                            address,
                            register: reg,
                            text: self.texts.last().cloned(),
                        });
                    }
                    break Ok(data);
                }
                other => held.push(other),
            }
        };
        // Keep what arrived meanwhile (continuous replies, text) for the caller.
        for m in held.into_iter().rev() {
            self.inbox.push_front(m);
        }
        result
    }

    /// Start continuous reads of `count` bytes from `register` every sampling interval.
    pub fn i2c_read_continuous(
        &mut self,
        address: u8,
        register: u16,
        count: u16,
    ) -> io::Result<()> {
        self.send(&Message::I2cRequest {
            address,
            restart: false,
            mode: I2cMode::ReadContinuous {
                register: Some(register),
                count,
            },
        })
    }

    /// Stop continuous reads from `address`.
    pub fn i2c_stop(&mut self, address: u8) -> io::Result<()> {
        self.send(&Message::I2cRequest {
            address,
            restart: false,
            mode: I2cMode::Stop,
        })
    }

    /// How often continuous reads run, ms (StandardFirmata 2.4 clamps to ≥ 10 ms, 2.5 to ≥ 1).
    pub fn sampling_interval(&mut self, ms: u16) -> io::Result<()> {
        self.send(&Message::SamplingInterval { ms })
    }

    /// Attach a servo on `pin` with pulse limits in µs.
    pub fn servo_config(&mut self, pin: u8, min_us: u16, max_us: u16) -> io::Result<()> {
        self.send(&Message::ServoConfig {
            pin,
            min_us,
            max_us,
        })
    }

    /// Command a servo pulse width, µs (≥ 544: the Servo library reads it as microseconds).
    pub fn servo_write_us(&mut self, pin: u8, us: u16) -> io::Result<()> {
        self.send(&Message::Analog {
            pin,
            value: us.max(544),
        })
    }

    /// Drive an output pin high or low: a DIGITAL_MESSAGE for its port with the levels this
    /// client wrote to the port's other pins (every StandardFirmata takes it; 2.4 ignores
    /// SET_DIGITAL_PIN_VALUE). The firmware writes only the port's pins in OUTPUT mode, so a
    /// servo on the same port is not touched.
    pub fn digital_write(&mut self, pin: u8, high: bool) -> io::Result<()> {
        let (port, bit) = (usize::from(pin / 8) & 0x0F, 1u8 << (pin % 8));
        let levels = &mut self.port_levels[port];
        if high {
            *levels |= bit;
        } else {
            *levels &= !bit;
        }
        let value = *levels;
        self.send(&Message::Digital {
            port: port as u8,
            value,
        })
    }

    /// Set a pin's mode (SET_PIN_MODE).
    pub fn set_pin_mode(&mut self, pin: u8, mode: PinMode) -> io::Result<()> {
        self.send(&Message::SetPinMode { pin, mode })
    }

    /// The underlying port.
    pub fn port_mut(&mut self) -> &mut P {
        &mut self.port
    }
}

/// `embedded_hal::i2c::I2c` over Firmata read-once/write requests, so the MPU6050 driver runs
/// unchanged through an Arduino.
pub struct FirmataI2c<'a, P> {
    client: &'a mut FirmataClient<P>,
    timeout: Duration,
}

impl<'a, P: Read + Write> FirmataI2c<'a, P> {
    /// The bus, each read waiting at most `timeout`.
    pub fn new(client: &'a mut FirmataClient<P>, timeout: Duration) -> Self {
        Self { client, timeout }
    }
}

/// A bus error seen through Firmata.
#[derive(Debug)]
pub struct FirmataI2cError(pub String);

impl embedded_hal::i2c::Error for FirmataI2cError {
    fn kind(&self) -> embedded_hal::i2c::ErrorKind {
        embedded_hal::i2c::ErrorKind::Other
    }
}

impl<P> embedded_hal::i2c::ErrorType for FirmataI2c<'_, P> {
    type Error = FirmataI2cError;
}

impl<P: Read + Write> embedded_hal::i2c::I2c for FirmataI2c<'_, P> {
    fn transaction(
        &mut self,
        address: u8,
        operations: &mut [embedded_hal::i2c::Operation<'_>],
    ) -> Result<(), Self::Error> {
        use embedded_hal::i2c::Operation;
        let e = |x: &dyn std::fmt::Display| FirmataI2cError(x.to_string());
        match operations {
            [Operation::Write(bytes)] => self.client.i2c_write(address, bytes).map_err(|x| e(&x)),
            [Operation::Write([register]), Operation::Read(buf)] => {
                let data = self
                    .client
                    .i2c_read_once(
                        address,
                        Some(u16::from(*register)),
                        buf.len() as u16,
                        self.timeout,
                    )
                    .map_err(|x| e(&x))?;
                buf.copy_from_slice(&data[..buf.len()]);
                Ok(())
            }
            [Operation::Read(buf)] => {
                let data = self
                    .client
                    .i2c_read_once(address, None, buf.len() as u16, self.timeout)
                    .map_err(|x| e(&x))?;
                buf.copy_from_slice(&data[..buf.len()]);
                Ok(())
            }
            _ => Err(FirmataI2cError(
                "this I2C transaction shape is not expressible in Firmata".into(),
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::firmata::fake::{run_fake_board, FakeBoard, FakeLog};
    use inclino_mpu6050::{Config, Mpu6050, RawSample};
    use serialport::SerialPort;
    use std::sync::atomic::AtomicBool;
    use std::sync::{Arc, Mutex};

    type Board = (
        FirmataClient<serialport::TTYPort>,
        Arc<AtomicBool>,
        Arc<Mutex<FakeLog>>,
        std::thread::JoinHandle<io::Result<()>>,
    );

    fn board(who: Option<u8>, not_firmata: bool) -> Board {
        let (mut host, mut dev) = serialport::TTYPort::pair().expect("pty pair");
        host.set_timeout(Duration::from_millis(20)).unwrap();
        dev.set_timeout(Duration::from_millis(2)).unwrap();
        let stop = Arc::new(AtomicBool::new(false));
        let log = Arc::new(Mutex::new(FakeLog::default()));
        let (s, l) = (stop.clone(), log.clone());
        let sample = Box::new(|n: u64| {
            RawSample {
                accel: [0, 0, 16384],
                temperature: 0,
                gyro: [n as i16, 0, 0],
            }
            .to_bytes()
        });
        let h = std::thread::spawn(move || {
            run_fake_board(
                dev,
                FakeBoard {
                    who_am_i: who,
                    not_firmata,
                    sample,
                },
                s,
                l,
            )
        });
        (FirmataClient::new(host), stop, log, h)
    }

    #[test]
    fn handshake_driver_stream_and_servos_against_the_fake_board() {
        let (mut c, stop, log, h) = board(Some(0x68), false);
        let (major, minor, name) = c.handshake(Duration::from_secs(3)).unwrap();
        assert_eq!((major, minor), (2, 4));
        assert!(name.starts_with("StandardFirmata"));
        c.i2c_config().unwrap();
        {
            let mut m = Mpu6050::new(FirmataI2c::new(&mut c, Duration::from_millis(500)));
            let id = m.init(Config::default()).unwrap();
            assert!(id.genuine);
            let s = m.read().unwrap();
            assert!((s.accel_m_s2[2] - 9.80665).abs() < 1e-9);
        }
        c.sampling_interval(10).unwrap();
        c.i2c_read_continuous(0x68, 0x3B, 14).unwrap();
        let mut replies = 0;
        let t0 = Instant::now();
        while replies < 20 && t0.elapsed() < Duration::from_secs(3) {
            if let Some(Message::I2cReply { data, .. }) = c.recv(Duration::from_millis(50)).unwrap()
            {
                assert_eq!(data.len(), 14);
                replies += 1;
            }
        }
        assert_eq!(replies, 20);
        c.i2c_stop(0x68).unwrap();
        c.servo_config(9, 544, 2400).unwrap();
        c.servo_write_us(9, 1472).unwrap();
        std::thread::sleep(Duration::from_millis(100));
        stop.store(true, std::sync::atomic::Ordering::Relaxed);
        h.join().unwrap().unwrap();
        let l = log.lock().unwrap();
        assert!(l.register_writes.contains(&(0x6B, 0x01)));
        assert_eq!(l.servo_configs, vec![(9, 544, 2400)]);
        assert_eq!(l.servo_writes, vec![(9, 1472)]);
    }

    #[test]
    fn no_device_and_not_firmata_are_told_apart() {
        let (mut c, stop, _log, h) = board(None, false);
        c.handshake(Duration::from_secs(3)).unwrap();
        c.i2c_config().unwrap();
        let e = Mpu6050::new(FirmataI2c::new(&mut c, Duration::from_millis(500)))
            .init(Config::default())
            .unwrap_err();
        assert!(format!("{e:?}").contains("Too few bytes"), "{e:?}");
        stop.store(true, std::sync::atomic::Ordering::Relaxed);
        h.join().unwrap().unwrap();
        let (mut c, stop, _log, h) = board(Some(0x68), true);
        let t = Instant::now();
        let e = c.handshake(Duration::from_secs(2)).unwrap_err();
        assert!(
            e.to_string().contains("StandardFirmata") && t.elapsed() < Duration::from_secs(5),
            "{e}"
        );
        assert!(c.garbage_bytes() > 0);
        stop.store(true, std::sync::atomic::Ordering::Relaxed);
        h.join().unwrap().unwrap();
    }

    /// A port that keeps what is written to it.
    struct Wire(Vec<u8>);
    impl Read for Wire {
        fn read(&mut self, _: &mut [u8]) -> io::Result<usize> {
            Ok(0)
        }
    }
    impl Write for Wire {
        fn write(&mut self, b: &[u8]) -> io::Result<usize> {
            self.0.extend_from_slice(b);
            Ok(b.len())
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_digital_write_sends_the_port_with_the_other_pins_written_before() {
        let mut c = FirmataClient::new(Wire(Vec::new()));
        c.digital_write(8, true).unwrap();
        c.digital_write(13, true).unwrap();
        c.digital_write(8, false).unwrap();
        c.digital_write(2, true).unwrap();
        // DIGITAL_MESSAGE: 0x90 | port, bits 0–6, bit 7.
        assert_eq!(
            c.port_mut().0,
            [0x91, 0x01, 0x00, 0x91, 0x21, 0x00, 0x91, 0x20, 0x00, 0x90, 0x04, 0x00]
        );
    }
}

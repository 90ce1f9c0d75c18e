//! A fake StandardFirmata board with an MPU6050 at 0x68, for tests without hardware: it answers
//! the firmware query, I2C config, register writes and reads (once and continuous, at the
//! sampling interval in wall time), and records servo commands.
use std::io::{self, Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::codec::{I2cMode, Message, Parser, Role};

/// What the fake board saw, for assertions.
#[derive(Debug, Default, Clone)]
pub struct FakeLog {
    /// Servo commands `(pin, value)` in order.
    pub servo_writes: Vec<(u8, u16)>,
    /// Servo configurations `(pin, min, max)`.
    pub servo_configs: Vec<(u8, u16, u16)>,
    /// MPU6050 register writes `(register, value)`.
    pub register_writes: Vec<(u8, u8)>,
    /// Continuous replies sent.
    pub samples_sent: u64,
    /// The bytes of every 14-byte burst sent, in order (to compare with what the host logged).
    pub bursts: Vec<[u8; 14]>,
}

/// The board's behaviour.
pub struct FakeBoard {
    /// WHO_AM_I answer; `None`: no device on the bus (replies are empty, with the firmware's
    /// "I2C: Too few bytes received").
    pub who_am_i: Option<u8>,
    /// Not Firmata at all: answer every byte with junk.
    pub not_firmata: bool,
    /// The 14 data bytes for the n-th burst.
    pub sample: Box<dyn FnMut(u64) -> [u8; 14] + Send>,
}

/// Run the fake board on `port` until `stop` is set or the port fails; returns what it saw.
pub fn run_fake_board<P: Read + Write>(
    mut port: P,
    mut board: FakeBoard,
    stop: Arc<AtomicBool>,
    log: Arc<Mutex<FakeLog>>,
) -> io::Result<()> {
    let mut parser = Parser::new(Role::FromHost);
    let mut regs = [0u8; 128];
    regs[0x6B] = 0x40;
    regs[0x75] = board.who_am_i.unwrap_or(0);
    let mut pointer = 0usize;
    let mut interval = Duration::from_millis(19);
    let mut continuous: Option<(u8, u16, u16)> = None;
    let mut next = Instant::now();
    let mut n: u64 = 0;
    let mut buf = [0u8; 256];
    let send = |port: &mut P, m: Message| -> io::Result<()> {
        port.write_all(&m.to_bytes())?;
        port.flush()
    };
    while !stop.load(Ordering::Relaxed) {
        let got = match port.read(&mut buf) {
            Ok(0) => return Ok(()),
            Ok(k) => k,
            Err(e) if super::no_data_yet(&e) => 0,
            Err(e) => return Err(e),
        };
        if board.not_firmata && got > 0 {
            port.write_all(b"AT+OK\r\nhello\r\n")?;
            continue;
        }
        for &b in &buf[..got] {
            let Some(m) = parser.push(b) else { continue };
            match m {
                Message::FirmwareQuery => send(
                    &mut port,
                    Message::Firmware {
                        major: 2,
                        minor: 4,
                        name: "StandardFirmata.ino".into(),
                    },
                )?,
                Message::VersionQuery => send(&mut port, Message::Version { major: 2, minor: 4 })?,
                Message::SamplingInterval { ms } => {
                    interval = Duration::from_millis(u64::from(ms.max(10)))
                }
                Message::ServoConfig {
                    pin,
                    min_us,
                    max_us,
                } => log
                    .lock()
                    .map(|mut l| l.servo_configs.push((pin, min_us, max_us)))
                    .unwrap_or(()),
                Message::Analog { pin, value } => log
                    .lock()
                    .map(|mut l| l.servo_writes.push((pin, value)))
                    .unwrap_or(()),
                Message::I2cRequest { address, mode, .. } => {
                    let present = address == 0x68 && board.who_am_i.is_some();
                    match mode {
                        I2cMode::Write(bytes) if present => {
                            if let Some((&r, vals)) = bytes.split_first() {
                                pointer = usize::from(r) & 0x7F;
                                for v in vals {
                                    regs[pointer] = *v;
                                    if let Ok(mut l) = log.lock() {
                                        l.register_writes.push((pointer as u8, *v));
                                    }
                                    pointer = (pointer + 1) & 0x7F;
                                }
                            }
                        }
                        I2cMode::ReadOnce { register, count } => {
                            if !present {
                                send(
                                    &mut port,
                                    Message::Text("I2C: Too few bytes received".into()),
                                )?;
                                send(
                                    &mut port,
                                    Message::I2cReply {
                                        address,
                                        register: register.unwrap_or(0),
                                        data: vec![],
                                    },
                                )?;
                                continue;
                            }
                            if let Some(r) = register {
                                pointer = usize::from(r) & 0x7F;
                            }
                            let data: Vec<u8> = if pointer == 0x3B && count == 14 {
                                let b = (board.sample)(n);
                                n += 1;
                                b.to_vec()
                            } else {
                                (0..count)
                                    .map(|i| regs[(pointer + usize::from(i)) & 0x7F])
                                    .collect()
                            };
                            send(
                                &mut port,
                                Message::I2cReply {
                                    address,
                                    register: register.unwrap_or(0),
                                    data,
                                },
                            )?;
                        }
                        I2cMode::ReadContinuous { register, count } => {
                            continuous = Some((address, register.unwrap_or(0), count));
                            next = Instant::now();
                        }
                        I2cMode::Stop => continuous = None,
                        _ => {}
                    }
                }
                _ => {}
            }
        }
        if let Some((address, register, count)) = continuous {
            let now = Instant::now();
            while next <= now {
                if regs[0x6B] & 0x40 != 0 || count != 14 {
                    send(
                        &mut port,
                        Message::I2cReply {
                            address,
                            register,
                            data: vec![0; usize::from(count)],
                        },
                    )?;
                } else {
                    let b = (board.sample)(n);
                    n += 1;
                    send(
                        &mut port,
                        Message::I2cReply {
                            address,
                            register,
                            data: b.to_vec(),
                        },
                    )?;
                    if let Ok(mut l) = log.lock() {
                        l.samples_sent += 1;
                        l.bursts.push(b);
                    }
                }
                next += interval;
            }
        }
    }
    Ok(())
}

//! The Firmata wire format: [`Message`] encoding and a streaming [`Parser`] that resynchronises
//! after garbage and never panics on any byte sequence.

/// Largest sysex payload kept; longer frames are dropped (StandardFirmata's own buffer is 64).
pub const MAX_SYSEX: usize = 512;

/// Pin modes (SET_PIN_MODE).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PinMode {
    /// Digital input.
    Input,
    /// Digital output.
    Output,
    /// Analog input.
    Analog,
    /// PWM output.
    Pwm,
    /// Servo output.
    Servo,
    /// I2C (A4/A5 on an Uno).
    I2c,
    /// Any other mode number.
    Other(u8),
}

impl PinMode {
    fn code(self) -> u8 {
        match self {
            PinMode::Input => 0,
            PinMode::Output => 1,
            PinMode::Analog => 2,
            PinMode::Pwm => 3,
            PinMode::Servo => 4,
            PinMode::I2c => 6,
            PinMode::Other(c) => c & 0x7F,
        }
    }
    fn from_code(c: u8) -> Self {
        match c {
            0 => PinMode::Input,
            1 => PinMode::Output,
            2 => PinMode::Analog,
            3 => PinMode::Pwm,
            4 => PinMode::Servo,
            6 => PinMode::I2c,
            c => PinMode::Other(c),
        }
    }
}

/// What an I2C_REQUEST asks.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum I2cMode {
    /// Write these bytes (a register write: the register first).
    Write(Vec<u8>),
    /// Read `count` bytes once, from register `register` (or the device's current pointer).
    ReadOnce {
        /// Register to read from.
        register: Option<u16>,
        /// Byte count.
        count: u16,
    },
    /// Read `count` bytes from `register` every sampling interval.
    ReadContinuous {
        /// Register to read from.
        register: Option<u16>,
        /// Byte count.
        count: u16,
    },
    /// Stop continuous reads of this address.
    Stop,
}

/// A Firmata message, in either direction.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Message {
    /// Host → board: REPORT_VERSION query (a bare `F9`).
    VersionQuery,
    /// Board → host: protocol version.
    Version {
        /// Major.
        major: u8,
        /// Minor.
        minor: u8,
    },
    /// Host → board: REPORT_FIRMWARE query.
    FirmwareQuery,
    /// Board → host: firmware version and name.
    Firmware {
        /// Major.
        major: u8,
        /// Minor.
        minor: u8,
        /// Name (the sketch's, e.g. `StandardFirmata.ino`).
        name: String,
    },
    /// SET_PIN_MODE.
    SetPinMode {
        /// Pin.
        pin: u8,
        /// Mode.
        mode: PinMode,
    },
    /// SET_DIGITAL_PIN_VALUE: drive one output pin high or low.
    SetDigitalPinValue {
        /// Pin.
        pin: u8,
        /// High.
        high: bool,
    },
    /// SERVO_CONFIG: attach a servo with pulse limits.
    ServoConfig {
        /// Pin.
        pin: u8,
        /// Shortest pulse, µs.
        min_us: u16,
        /// Longest pulse, µs.
        max_us: u16,
    },
    /// ANALOG_MESSAGE (pins 0–15): a servo write (< 544: degrees, else µs) or an analog report.
    Analog {
        /// Pin / channel.
        pin: u8,
        /// 14-bit value.
        value: u16,
    },
    /// DIGITAL_MESSAGE: a port's 8 pins.
    Digital {
        /// Port.
        port: u8,
        /// Pin levels.
        value: u8,
    },
    /// I2C_CONFIG with the read delay in µs.
    I2cConfig {
        /// Delay between register write and read, µs.
        delay_us: u16,
    },
    /// I2C_REQUEST.
    I2cRequest {
        /// 7-bit address.
        address: u8,
        /// Repeated start between register write and read (protocol 2.5.1).
        restart: bool,
        /// What to do.
        mode: I2cMode,
    },
    /// I2C_REPLY.
    I2cReply {
        /// 7-bit address.
        address: u8,
        /// Register (0 without one).
        register: u16,
        /// The bytes read.
        data: Vec<u8>,
    },
    /// SAMPLING_INTERVAL, ms.
    SamplingInterval {
        /// Interval, ms.
        ms: u16,
    },
    /// STRING_DATA: the firmware's own text (its error messages).
    Text(String),
    /// SYSTEM_RESET.
    SystemReset,
    /// Any other sysex, payload as 7-bit bytes.
    Sysex {
        /// Sysex id.
        id: u8,
        /// Payload.
        payload: Vec<u8>,
    },
}

const START_SYSEX: u8 = 0xF0;
const END_SYSEX: u8 = 0xF7;

fn push14(out: &mut Vec<u8>, v: u16) {
    out.push((v & 0x7F) as u8);
    out.push(((v >> 7) & 0x7F) as u8);
}

fn push_bytes8(out: &mut Vec<u8>, bytes: &[u8]) {
    for &b in bytes {
        out.push(b & 0x7F);
        out.push(b >> 7);
    }
}

fn pairs(payload: &[u8]) -> Vec<u8> {
    payload
        .chunks(2)
        .map(|c| c[0] | (c.get(1).copied().unwrap_or(0) << 7))
        .collect()
}

fn u14(lo: u8, hi: u8) -> u16 {
    u16::from(lo & 0x7F) | (u16::from(hi & 0x7F) << 7)
}

impl Message {
    /// Append this message's bytes to `out`.
    pub fn encode(&self, out: &mut Vec<u8>) {
        match self {
            Message::VersionQuery => out.push(0xF9),
            Message::Version { major, minor } => out.extend([0xF9, major & 0x7F, minor & 0x7F]),
            Message::FirmwareQuery => out.extend([START_SYSEX, 0x79, END_SYSEX]),
            Message::Firmware { major, minor, name } => {
                out.extend([START_SYSEX, 0x79, major & 0x7F, minor & 0x7F]);
                push_bytes8(out, name.as_bytes());
                out.push(END_SYSEX);
            }
            Message::SetPinMode { pin, mode } => out.extend([0xF4, pin & 0x7F, mode.code()]),
            Message::SetDigitalPinValue { pin, high } => {
                out.extend([0xF5, pin & 0x7F, u8::from(*high)])
            }
            Message::ServoConfig {
                pin,
                min_us,
                max_us,
            } => {
                out.extend([START_SYSEX, 0x70, pin & 0x7F]);
                push14(out, *min_us);
                push14(out, *max_us);
                out.push(END_SYSEX);
            }
            Message::Analog { pin, value } => {
                if *pin < 16 {
                    out.push(0xE0 | pin);
                    push14(out, *value);
                } else {
                    out.extend([START_SYSEX, 0x6F, pin & 0x7F]);
                    push14(out, *value);
                    out.push(END_SYSEX);
                }
            }
            Message::Digital { port, value } => {
                out.extend([0x90 | (port & 0x0F), value & 0x7F, value >> 7])
            }
            Message::I2cConfig { delay_us } => {
                out.extend([START_SYSEX, 0x78]);
                push14(out, *delay_us);
                out.push(END_SYSEX);
            }
            Message::I2cRequest {
                address,
                restart,
                mode,
            } => {
                let bits = match mode {
                    I2cMode::Write(_) => 0x00,
                    I2cMode::ReadOnce { .. } => 0x08,
                    I2cMode::ReadContinuous { .. } => 0x10,
                    I2cMode::Stop => 0x18,
                };
                out.extend([
                    START_SYSEX,
                    0x76,
                    address & 0x7F,
                    bits | if *restart { 0x40 } else { 0 },
                ]);
                match mode {
                    I2cMode::Write(bytes) => push_bytes8(out, bytes),
                    I2cMode::ReadOnce { register, count }
                    | I2cMode::ReadContinuous { register, count } => {
                        if let Some(r) = register {
                            push14(out, *r);
                        }
                        push14(out, *count);
                    }
                    I2cMode::Stop => {}
                }
                out.push(END_SYSEX);
            }
            Message::I2cReply {
                address,
                register,
                data,
            } => {
                out.extend([START_SYSEX, 0x77]);
                push14(out, u16::from(*address));
                push14(out, *register);
                push_bytes8(out, data);
                out.push(END_SYSEX);
            }
            Message::SamplingInterval { ms } => {
                out.extend([START_SYSEX, 0x7A]);
                push14(out, *ms);
                out.push(END_SYSEX);
            }
            Message::Text(s) => {
                out.extend([START_SYSEX, 0x71]);
                push_bytes8(out, s.as_bytes());
                out.push(END_SYSEX);
            }
            Message::SystemReset => out.push(0xFF),
            Message::Sysex { id, payload } => {
                out.extend([START_SYSEX, id & 0x7F]);
                out.extend(payload.iter().map(|b| b & 0x7F));
                out.push(END_SYSEX);
            }
        }
    }

    /// This message's bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut v = Vec::new();
        self.encode(&mut v);
        v
    }
}

/// Which side's stream the parser reads (the only difference: a bare `F9` is the host's
/// version query, while the board answers `F9 major minor`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Parse what a board sends (the host's parser).
    FromBoard,
    /// Parse what a host sends (a fake device's parser).
    FromHost,
}

#[derive(Debug)]
enum State {
    Idle,
    Channel {
        command: u8,
        need: usize,
        data: [u8; 2],
        have: usize,
    },
    Sysex(Vec<u8>),
    SysexOverflow,
}

/// A streaming parser: feed bytes, get messages. Bytes that fit no message are counted and
/// skipped; a status byte always starts a new message, so the stream resynchronises by itself.
#[derive(Debug)]
pub struct Parser {
    role: Role,
    state: State,
    skipped: u64,
}

impl Parser {
    /// A parser for the given side's stream.
    pub fn new(role: Role) -> Self {
        Self {
            role,
            state: State::Idle,
            skipped: 0,
        }
    }

    /// Bytes skipped as garbage so far.
    pub fn skipped(&self) -> u64 {
        self.skipped
    }

    /// Feed one byte; returns a message when one completes.
    pub fn push(&mut self, b: u8) -> Option<Message> {
        if b & 0x80 != 0 && b != END_SYSEX {
            // A status byte: whatever was in progress is abandoned.
            match &self.state {
                State::Idle => {}
                State::Channel { have, .. } => self.skipped += 1 + *have as u64,
                State::Sysex(v) => self.skipped += 1 + v.len() as u64,
                State::SysexOverflow => {}
            }
            self.state = State::Idle;
            return self.start(b);
        }
        match &mut self.state {
            State::Idle => {
                self.skipped += 1;
                None
            }
            State::Channel {
                command,
                need,
                data,
                have,
            } => {
                data[*have] = b;
                *have += 1;
                if *have == *need {
                    let (c, d) = (*command, *data);
                    self.state = State::Idle;
                    Some(Self::channel(c, d))
                } else {
                    None
                }
            }
            State::Sysex(v) => {
                if b == END_SYSEX {
                    let v = std::mem::take(v);
                    self.state = State::Idle;
                    Some(self.sysex(v))
                } else if v.len() >= MAX_SYSEX {
                    self.skipped += v.len() as u64 + 1;
                    self.state = State::SysexOverflow;
                    None
                } else {
                    v.push(b);
                    None
                }
            }
            State::SysexOverflow => {
                if b == END_SYSEX {
                    self.state = State::Idle;
                }
                self.skipped += 1;
                None
            }
        }
    }

    /// Feed many bytes, collecting the messages.
    pub fn push_all(&mut self, bytes: &[u8]) -> Vec<Message> {
        bytes.iter().filter_map(|&b| self.push(b)).collect()
    }

    fn start(&mut self, b: u8) -> Option<Message> {
        let need = match b {
            0xF0 => {
                self.state = State::Sysex(Vec::new());
                return None;
            }
            0xF9 if self.role == Role::FromHost => return Some(Message::VersionQuery),
            0xFF => return Some(Message::SystemReset),
            0xF9 | 0xF4 | 0xF5 => 2,
            c if (0x90..=0x9F).contains(&c) || (0xE0..=0xEF).contains(&c) => 2,
            c if (0xC0..=0xDF).contains(&c) => 1,
            _ => {
                self.skipped += 1;
                return None;
            }
        };
        self.state = State::Channel {
            command: b,
            need,
            data: [0; 2],
            have: 0,
        };
        None
    }

    fn channel(c: u8, d: [u8; 2]) -> Message {
        match c {
            0xF9 => Message::Version {
                major: d[0],
                minor: d[1],
            },
            0xF4 => Message::SetPinMode {
                pin: d[0],
                mode: PinMode::from_code(d[1]),
            },
            0xF5 => Message::SetDigitalPinValue {
                pin: d[0],
                high: d[1] != 0,
            },
            c if (0xE0..=0xEF).contains(&c) => Message::Analog {
                pin: c & 0x0F,
                value: u14(d[0], d[1]),
            },
            c if (0x90..=0x9F).contains(&c) => Message::Digital {
                port: c & 0x0F,
                value: d[0] | (d[1] << 7),
            },
            c => Message::Sysex {
                id: c,
                payload: d.to_vec(),
            },
        }
    }

    fn sysex(&self, v: Vec<u8>) -> Message {
        let Some((&id, p)) = v.split_first() else {
            return Message::Sysex {
                id: 0,
                payload: Vec::new(),
            };
        };
        let raw = || Message::Sysex {
            id,
            payload: p.to_vec(),
        };
        match id {
            0x79 if p.is_empty() => Message::FirmwareQuery,
            0x79 if p.len() >= 2 => Message::Firmware {
                major: p[0],
                minor: p[1],
                name: String::from_utf8_lossy(&pairs(&p[2..])).into_owned(),
            },
            0x71 => Message::Text(String::from_utf8_lossy(&pairs(p)).into_owned()),
            0x70 if p.len() == 5 => Message::ServoConfig {
                pin: p[0],
                min_us: u14(p[1], p[2]),
                max_us: u14(p[3], p[4]),
            },
            0x6F if p.len() >= 2 => {
                let mut value: u32 = 0;
                for (i, b) in p[1..].iter().enumerate().take(3) {
                    value |= u32::from(*b & 0x7F) << (7 * i);
                }
                Message::Analog {
                    pin: p[0],
                    value: value.min(u32::from(u16::MAX)) as u16,
                }
            }
            0x78 => Message::I2cConfig {
                delay_us: if p.len() >= 2 { u14(p[0], p[1]) } else { 0 },
            },
            0x7A if p.len() >= 2 => Message::SamplingInterval {
                ms: u14(p[0], p[1]),
            },
            0x77 if p.len() >= 4 => Message::I2cReply {
                address: u14(p[0], p[1]) as u8,
                register: u14(p[2], p[3]),
                data: pairs(&p[4..]),
            },
            0x76 if p.len() >= 2 => {
                let (address, ctl, rest) = (p[0], p[1], &p[2..]);
                let restart = ctl & 0x40 != 0;
                let read = |rest: &[u8]| -> (Option<u16>, u16) {
                    if rest.len() == 4 {
                        (Some(u14(rest[0], rest[1])), u14(rest[2], rest[3]))
                    } else if rest.len() >= 2 {
                        (None, u14(rest[0], rest[1]))
                    } else {
                        (None, 0)
                    }
                };
                let mode = match (ctl >> 3) & 0x03 {
                    0 => I2cMode::Write(pairs(rest)),
                    1 => {
                        let (register, count) = read(rest);
                        I2cMode::ReadOnce { register, count }
                    }
                    2 => {
                        let (register, count) = read(rest);
                        I2cMode::ReadContinuous { register, count }
                    }
                    _ => I2cMode::Stop,
                };
                Message::I2cRequest {
                    address,
                    restart,
                    mode,
                }
            }
            _ => raw(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn documented_frames() {
        // MPU6050 wake: PWR_MGMT_1 = 0.
        let m = Message::I2cRequest {
            address: 0x68,
            restart: false,
            mode: I2cMode::Write(vec![0x6B, 0x00]),
        };
        assert_eq!(
            m.to_bytes(),
            [0xF0, 0x76, 0x68, 0x00, 0x6B, 0x00, 0x00, 0x00, 0xF7]
        );
        // 14-byte burst from 0x3B, continuous.
        let m = Message::I2cRequest {
            address: 0x68,
            restart: false,
            mode: I2cMode::ReadContinuous {
                register: Some(0x3B),
                count: 14,
            },
        };
        assert_eq!(
            m.to_bytes(),
            [0xF0, 0x76, 0x68, 0x10, 0x3B, 0x00, 0x0E, 0x00, 0xF7]
        );
        // Servo pin 9 at 90°.
        assert_eq!(
            Message::Analog { pin: 9, value: 90 }.to_bytes(),
            [0xE9, 0x5A, 0x00]
        );
        // A 14-byte reply is 35 bytes on the wire.
        let r = Message::I2cReply {
            address: 0x68,
            register: 0x3B,
            data: vec![0xAB; 14],
        };
        assert_eq!(r.to_bytes().len(), 35);
        let mut p = Parser::new(Role::FromBoard);
        assert_eq!(p.push_all(&r.to_bytes()), vec![r]);
        // Stop.
        let s = Message::I2cRequest {
            address: 0x68,
            restart: false,
            mode: I2cMode::Stop,
        };
        assert_eq!(s.to_bytes(), [0xF0, 0x76, 0x68, 0x18, 0xF7]);
    }

    #[test]
    fn resynchronises_after_garbage() {
        let mut p = Parser::new(Role::FromBoard);
        let mut bytes = vec![0x01, 0x02, 0xF0, 0x71, 0x41]; // junk, then a sysex cut short
        bytes.extend(Message::Version { major: 2, minor: 4 }.to_bytes());
        bytes.extend([0x55, 0xE3, 0x01]); // junk, then an analog message cut short
        bytes.extend(Message::Text("I2C: Too few bytes received".into()).to_bytes());
        let msgs = p.push_all(&bytes);
        assert_eq!(
            msgs,
            vec![
                Message::Version { major: 2, minor: 4 },
                Message::Text("I2C: Too few bytes received".into())
            ]
        );
        assert!(p.skipped() >= 5);
    }

    fn message() -> impl Strategy<Value = Message> {
        let b7 = 0u8..128;
        let u14 = 0u16..16384;
        prop_oneof![
            (b7.clone(), b7.clone()).prop_map(|(major, minor)| Message::Version { major, minor }),
            Just(Message::FirmwareQuery),
            (b7.clone(), b7.clone(), "[ -~]{0,20}")
                .prop_map(|(major, minor, name)| Message::Firmware { major, minor, name }),
            (
                b7.clone(),
                prop::sample::select(vec![0u8, 1, 2, 3, 4, 6, 11])
            )
                .prop_map(|(pin, m)| Message::SetPinMode {
                    pin,
                    mode: PinMode::from_code(m)
                }),
            (b7.clone(), any::<bool>())
                .prop_map(|(pin, high)| Message::SetDigitalPinValue { pin, high }),
            (b7.clone(), u14.clone(), u14.clone()).prop_map(|(pin, min_us, max_us)| {
                Message::ServoConfig {
                    pin,
                    min_us,
                    max_us,
                }
            }),
            (0u8..16, u14.clone()).prop_map(|(pin, value)| Message::Analog { pin, value }),
            (0u8..16, any::<u8>()).prop_map(|(port, value)| Message::Digital { port, value }),
            u14.clone()
                .prop_map(|delay_us| Message::I2cConfig { delay_us }),
            (
                b7.clone(),
                any::<bool>(),
                prop::collection::vec(any::<u8>(), 0..10)
            )
                .prop_map(|(address, restart, d)| Message::I2cRequest {
                    address,
                    restart,
                    mode: I2cMode::Write(d)
                }),
            (
                b7.clone(),
                any::<bool>(),
                prop::option::of(u14.clone()),
                u14.clone()
            )
                .prop_map(|(address, restart, register, count)| Message::I2cRequest {
                    address,
                    restart,
                    mode: I2cMode::ReadOnce { register, count }
                }),
            (
                b7.clone(),
                any::<bool>(),
                prop::option::of(u14.clone()),
                u14.clone()
            )
                .prop_map(|(address, restart, register, count)| Message::I2cRequest {
                    address,
                    restart,
                    mode: I2cMode::ReadContinuous { register, count }
                }),
            (b7.clone(), any::<bool>()).prop_map(|(address, restart)| Message::I2cRequest {
                address,
                restart,
                mode: I2cMode::Stop
            }),
            (
                b7.clone(),
                u14.clone(),
                prop::collection::vec(any::<u8>(), 0..32)
            )
                .prop_map(|(address, register, data)| Message::I2cReply {
                    address,
                    register,
                    data
                }),
            u14.prop_map(|ms| Message::SamplingInterval { ms }),
            "[ -~]{0,30}".prop_map(Message::Text),
            Just(Message::SystemReset),
        ]
    }

    proptest! {
        #[test]
        fn every_message_round_trips(m in message()) {
            let role = match m { Message::FirmwareQuery | Message::SetPinMode { .. } | Message::SetDigitalPinValue { .. } | Message::ServoConfig { .. } | Message::I2cConfig { .. } | Message::I2cRequest { .. } | Message::SamplingInterval { .. } => Role::FromHost, _ => Role::FromBoard };
            let mut p = Parser::new(role);
            let got = p.push_all(&m.to_bytes());
            prop_assert_eq!(got, vec![m]);
        }

        #[test]
        fn random_bytes_never_panic_and_a_message_after_them_still_parses(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
            let mut p = Parser::new(Role::FromBoard);
            let _ = p.push_all(&bytes);
            let v = Message::Version { major: 2, minor: 5 };
            let got = p.push_all(&v.to_bytes());
            prop_assert_eq!(got.last(), Some(&v));
        }
    }
}

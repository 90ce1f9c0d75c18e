//! # inclino-mpu6050
//!
//! MPU6050 driver, generic over `embedded_hal::i2c::I2c` (1.0), `no_std` and without allocation:
//! typed configuration, WHO_AM_I check, wake, sample-rate divider, digital low-pass filter, full
//! scales, the 14-byte burst, and raw → SI conversion with the datasheet sensitivities and
//! standard gravity. Axes as the chip's (X, Y, Z printed on the board).
#![cfg_attr(not(test), no_std)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod registers;

use embedded_hal::i2c::I2c;

/// Standard gravity (the datasheet's g), m/s².
pub const STANDARD_GRAVITY_M_S2: f64 = 9.80665;

use registers as reg;

/// Gyro full scale (GYRO_CONFIG FS_SEL).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GyroRange {
    /// ±250 °/s, 131 LSB/(°/s).
    #[default]
    Dps250,
    /// ±500 °/s, 65.5 LSB/(°/s).
    Dps500,
    /// ±1000 °/s, 32.8 LSB/(°/s).
    Dps1000,
    /// ±2000 °/s, 16.4 LSB/(°/s).
    Dps2000,
}

impl GyroRange {
    fn bits(self) -> u8 {
        (self as u8) << 3
    }
    /// LSB per °/s.
    pub fn lsb_per_deg_s(self) -> f64 {
        match self {
            GyroRange::Dps250 => 131.0,
            GyroRange::Dps500 => 65.5,
            GyroRange::Dps1000 => 32.8,
            GyroRange::Dps2000 => 16.4,
        }
    }
    /// Full scale, °/s.
    pub fn full_scale_deg_s(self) -> f64 {
        [250.0, 500.0, 1000.0, 2000.0][self as usize]
    }
}

/// Accelerometer full scale (ACCEL_CONFIG AFS_SEL).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AccelRange {
    /// ±2 g, 16384 LSB/g.
    #[default]
    G2,
    /// ±4 g, 8192 LSB/g.
    G4,
    /// ±8 g, 4096 LSB/g.
    G8,
    /// ±16 g, 2048 LSB/g.
    G16,
}

impl AccelRange {
    fn bits(self) -> u8 {
        (self as u8) << 3
    }
    /// LSB per g.
    pub fn lsb_per_g(self) -> f64 {
        [16384.0, 8192.0, 4096.0, 2048.0][self as usize]
    }
    /// Full scale, g.
    pub fn full_scale_g(self) -> f64 {
        [2.0, 4.0, 8.0, 16.0][self as usize]
    }
}

/// Digital low-pass filter (CONFIG DLPF_CFG): accelerometer / gyro bandwidth.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Dlpf {
    /// 260 / 256 Hz, gyro at 8 kHz.
    #[default]
    Hz260,
    /// 184 / 188 Hz.
    Hz184,
    /// 94 / 98 Hz.
    Hz94,
    /// 44 / 42 Hz.
    Hz44,
    /// 21 / 20 Hz.
    Hz21,
    /// 10 / 10 Hz.
    Hz10,
    /// 5 / 5 Hz.
    Hz5,
}

impl Dlpf {
    /// The gyro output rate before the divider, Hz.
    pub fn gyro_rate_hz(self) -> f64 {
        if self == Dlpf::Hz260 {
            8000.0
        } else {
            1000.0
        }
    }
}

/// Driver configuration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Config {
    /// Gyro full scale.
    pub gyro_range: GyroRange,
    /// Accelerometer full scale.
    pub accel_range: AccelRange,
    /// Digital low-pass filter.
    pub dlpf: Dlpf,
    /// Sample-rate divider: output rate = gyro rate / (1 + divider).
    pub sample_rate_divider: u8,
}

impl Default for Config {
    /// ±250 °/s, ±2 g, DLPF 44 Hz, 1 kHz / (1 + 9) = 100 Hz.
    fn default() -> Self {
        Self {
            gyro_range: GyroRange::Dps250,
            accel_range: AccelRange::G2,
            dlpf: Dlpf::Hz44,
            sample_rate_divider: 9,
        }
    }
}

impl Config {
    /// Output data rate, Hz.
    pub fn output_rate_hz(&self) -> f64 {
        self.dlpf.gyro_rate_hz() / (1.0 + f64::from(self.sample_rate_divider))
    }
}

/// One burst of raw readings (LSB).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RawSample {
    /// Accelerometer X, Y, Z.
    pub accel: [i16; 3],
    /// Temperature.
    pub temperature: i16,
    /// Gyro X, Y, Z.
    pub gyro: [i16; 3],
}

impl RawSample {
    /// Decode the 14 data bytes (big-endian) starting at ACCEL_XOUT_H.
    pub fn from_bytes(b: &[u8; 14]) -> Self {
        let w = |i: usize| i16::from_be_bytes([b[i], b[i + 1]]);
        Self {
            accel: [w(0), w(2), w(4)],
            temperature: w(6),
            gyro: [w(8), w(10), w(12)],
        }
    }

    /// The 14 bytes of this sample.
    pub fn to_bytes(&self) -> [u8; 14] {
        let mut out = [0u8; 14];
        let vals = [
            self.accel[0],
            self.accel[1],
            self.accel[2],
            self.temperature,
            self.gyro[0],
            self.gyro[1],
            self.gyro[2],
        ];
        for (i, v) in vals.iter().enumerate() {
            out[2 * i..2 * i + 2].copy_from_slice(&v.to_be_bytes());
        }
        out
    }

    /// Any axis at the end of its range (saturated).
    pub fn saturated(&self) -> bool {
        self.accel
            .iter()
            .chain(self.gyro.iter())
            .any(|&v| v == i16::MAX || v == i16::MIN)
    }
}

/// A sample in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SiSample {
    /// Body rate, rad/s, `[x, y, z]`.
    pub gyro_rad_s: [f64; 3],
    /// Specific force, m/s², `[x, y, z]`.
    pub accel_m_s2: [f64; 3],
    /// Die temperature, °C.
    pub temperature_c: f64,
}

/// Raw → SI with the datasheet sensitivities: `accel = raw / (LSB/g) × 9.80665`,
/// `gyro = raw / (LSB/(°/s))` in rad/s, `T = raw / 340 + 36.53`.
pub fn to_si(raw: &RawSample, config: &Config) -> SiSample {
    let a = config.accel_range.lsb_per_g();
    let g = config.gyro_range.lsb_per_deg_s();
    let v = |x: [i16; 3], s: f64| x.map(|c| f64::from(c) * s);
    SiSample {
        accel_m_s2: v(raw.accel, STANDARD_GRAVITY_M_S2 / a),
        gyro_rad_s: v(raw.gyro, (1.0 / g).to_radians()),
        temperature_c: f64::from(raw.temperature) / 340.0 + 36.53,
    }
}

/// Driver errors.
#[derive(Debug, PartialEq, Eq)]
pub enum Error<E> {
    /// The bus failed.
    I2c(E),
    /// Nothing answers like an MPU6050 (WHO_AM_I read 0x00 or 0xFF).
    NotFound {
        /// What WHO_AM_I read.
        who_am_i: u8,
    },
}

impl<E: core::fmt::Debug> core::fmt::Display for Error<E> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Error::I2c(e) => write!(f, "I2C error talking to the MPU6050: {e:?}"),
            Error::NotFound { who_am_i } => write!(
                f,
                "no MPU6050 at 0x68 (WHO_AM_I read 0x{who_am_i:02X}) — check SDA→A4, SCL→A5, 3.3 V"
            ),
        }
    }
}

/// What the initialisation found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Identity {
    /// WHO_AM_I value.
    pub who_am_i: u8,
    /// True for 0x68; clones (MPU6500, MPU9250, others) answer otherwise and mostly work.
    pub genuine: bool,
}

/// The MPU6050 on an I2C bus.
pub struct Mpu6050<I> {
    i2c: I,
    address: u8,
    config: Config,
}

impl<I: I2c> Mpu6050<I> {
    /// A driver at the default address 0x68.
    pub fn new(i2c: I) -> Self {
        Self {
            i2c,
            address: reg::ADDRESS,
            config: Config::default(),
        }
    }

    /// A driver at another address (0x69 with AD0 high).
    pub fn with_address(i2c: I, address: u8) -> Self {
        Self {
            i2c,
            address,
            config: Config::default(),
        }
    }

    fn write(&mut self, register: u8, value: u8) -> Result<(), Error<I::Error>> {
        self.i2c
            .write(self.address, &[register, value])
            .map_err(Error::I2c)
    }

    fn read_registers(&mut self, register: u8, buf: &mut [u8]) -> Result<(), Error<I::Error>> {
        self.i2c
            .write_read(self.address, &[register], buf)
            .map_err(Error::I2c)
    }

    /// Check WHO_AM_I, wake the chip (PLL with the X gyro as clock), set divider, DLPF and full
    /// scales.
    pub fn init(&mut self, config: Config) -> Result<Identity, Error<I::Error>> {
        let mut who = [0u8];
        self.read_registers(reg::WHO_AM_I, &mut who)?;
        if who[0] == 0x00 || who[0] == 0xFF {
            return Err(Error::NotFound { who_am_i: who[0] });
        }
        self.write(reg::PWR_MGMT_1, 0x01)?;
        self.write(reg::SMPLRT_DIV, config.sample_rate_divider)?;
        self.write(reg::CONFIG, config.dlpf as u8)?;
        self.write(reg::GYRO_CONFIG, config.gyro_range.bits())?;
        self.write(reg::ACCEL_CONFIG, config.accel_range.bits())?;
        self.config = config;
        Ok(Identity {
            who_am_i: who[0],
            genuine: who[0] == reg::WHO_AM_I_MPU6050,
        })
    }

    /// The configuration in force.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// Read the 14 data bytes in one burst.
    pub fn read_raw(&mut self) -> Result<RawSample, Error<I::Error>> {
        let mut b = [0u8; 14];
        self.read_registers(reg::ACCEL_XOUT_H, &mut b)?;
        Ok(RawSample::from_bytes(&b))
    }

    /// Read one sample in SI units.
    pub fn read(&mut self) -> Result<SiSample, Error<I::Error>> {
        let raw = self.read_raw()?;
        Ok(to_si(&raw, &self.config))
    }

    /// Give the bus back.
    pub fn release(self) -> I {
        self.i2c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use embedded_hal_mock::eh1::i2c::{Mock, Transaction as T};

    #[test]
    fn init_configures_the_chip_and_reads_a_burst() {
        let sample = RawSample {
            accel: [0, 0, 16384],
            temperature: -3920,
            gyro: [131, -262, 0],
        };
        let expectations = [
            T::write_read(0x68, vec![0x75], vec![0x68]),
            T::write(0x68, vec![0x6B, 0x01]),
            T::write(0x68, vec![0x19, 9]),
            T::write(0x68, vec![0x1A, 3]),
            T::write(0x68, vec![0x1B, 0x00]),
            T::write(0x68, vec![0x1C, 0x00]),
            T::write_read(0x68, vec![0x3B], sample.to_bytes().to_vec()),
        ];
        let mut i2c = Mock::new(&expectations);
        let mut m = Mpu6050::new(&mut i2c);
        let id = m.init(Config::default()).unwrap();
        assert!(id.genuine);
        assert_eq!(m.config().output_rate_hz(), 100.0);
        let s = m.read().unwrap();
        assert!((s.accel_m_s2[2] - 9.80665).abs() < 1e-12);
        assert!((s.gyro_rad_s[0] - 1f64.to_radians()).abs() < 1e-12);
        assert!((s.gyro_rad_s[1] + 2f64.to_radians()).abs() < 1e-12);
        assert!((s.temperature_c - 25.0).abs() < 0.01);
        i2c.done();
    }

    #[test]
    fn full_scales_and_sensitivities() {
        let c = Config {
            gyro_range: GyroRange::Dps2000,
            accel_range: AccelRange::G16,
            dlpf: Dlpf::Hz260,
            sample_rate_divider: 7,
        };
        let raw = RawSample {
            accel: [2048, 0, 0],
            temperature: 0,
            gyro: [164, 0, 0],
        };
        let s = to_si(&raw, &c);
        assert!((s.accel_m_s2[0] - 9.80665).abs() < 1e-12);
        assert!((s.gyro_rad_s[0] - 10f64.to_radians()).abs() < 1e-12);
        assert_eq!(c.output_rate_hz(), 1000.0);
        let mut i2c = Mock::new(&[
            T::write_read(0x68, vec![0x75], vec![0x68]),
            T::write(0x68, vec![0x6B, 0x01]),
            T::write(0x68, vec![0x19, 7]),
            T::write(0x68, vec![0x1A, 0]),
            T::write(0x68, vec![0x1B, 0x18]),
            T::write(0x68, vec![0x1C, 0x18]),
        ]);
        Mpu6050::new(&mut i2c).init(c).unwrap();
        i2c.done();
        assert!(RawSample {
            accel: [i16::MAX, 0, 0],
            temperature: 0,
            gyro: [0; 3]
        }
        .saturated());
    }

    #[test]
    fn clones_are_named_and_an_empty_bus_is_refused() {
        let mut i2c = Mock::new(&[T::write_read(0x68, vec![0x75], vec![0xFF])]);
        let e = Mpu6050::new(&mut i2c).init(Config::default()).unwrap_err();
        assert!(e.to_string().contains("no MPU6050 at 0x68") && e.to_string().contains("SDA→A4"));
        i2c.done();
        let mut i2c = Mock::new(&[
            T::write_read(0x68, vec![0x75], vec![0x70]),
            T::write(0x68, vec![0x6B, 0x01]),
            T::write(0x68, vec![0x19, 9]),
            T::write(0x68, vec![0x1A, 3]),
            T::write(0x68, vec![0x1B, 0]),
            T::write(0x68, vec![0x1C, 0]),
        ]);
        let id = Mpu6050::new(&mut i2c).init(Config::default()).unwrap();
        assert!(!id.genuine && id.who_am_i == 0x70);
        i2c.done();
    }
}

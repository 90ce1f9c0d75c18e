//! One IMU sample in SI units.
use nalgebra::Vector3;

/// A calibrated IMU sample: body rate in rad/s and specific force in m/s², both in body axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSample {
    /// Body angular rate ω, rad/s.
    pub gyro_rad_s: Vector3<f64>,
    /// Specific force f (gravity reaction minus acceleration), m/s²; `+g` up at rest.
    pub accel_m_s2: Vector3<f64>,
}

impl ImuSample {
    /// A sample from its two triads.
    pub fn new(gyro_rad_s: Vector3<f64>, accel_m_s2: Vector3<f64>) -> Self {
        Self {
            gyro_rad_s,
            accel_m_s2,
        }
    }

    /// Whether every value is within what a MEMS IMU can report: ten times the MPU6050's largest
    /// ranges ([`PLAUSIBLE_GYRO_RAD_S`], [`PLAUSIBLE_ACCEL_M_S2`]). A value beyond (a corrupt
    /// record, `1e200`) is no measurement; every filter skips it like a NaN, since one such
    /// sample would otherwise turn the state into NaN for the rest of the run.
    pub fn is_plausible(&self) -> bool {
        self.gyro_rad_s
            .iter()
            .all(|v| v.abs() <= PLAUSIBLE_GYRO_RAD_S)
            && self
                .accel_m_s2
                .iter()
                .all(|v| v.abs() <= PLAUSIBLE_ACCEL_M_S2)
    }

    /// True when every one of the six values is a finite number.
    pub fn is_finite(&self) -> bool {
        self.gyro_rad_s
            .iter()
            .chain(self.accel_m_s2.iter())
            .all(|v| v.is_finite())
    }
}

/// The largest rate any sample may report, rad/s: ten times the MPU6050's ±2000 °/s.
pub const PLAUSIBLE_GYRO_RAD_S: f64 = 10.0 * 2000.0 * core::f64::consts::PI / 180.0;
/// The largest specific force any sample may report, m/s²: ten times the MPU6050's ±16 g.
pub const PLAUSIBLE_ACCEL_M_S2: f64 = 10.0 * 16.0 * crate::STANDARD_GRAVITY_M_S2;
/// The largest speed a speed input may report, m/s (the speed of sound: no vehicle the
/// instrument is for comes near it).
pub const PLAUSIBLE_SPEED_M_S: f64 = 340.0;

/// Whether a speed input is a speed (finite, within [`PLAUSIBLE_SPEED_M_S`]); the filters ignore
/// any other value, as they ignore a NaN one.
pub fn plausible_speed(speed_m_s: f64) -> bool {
    speed_m_s.abs() <= PLAUSIBLE_SPEED_M_S
}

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

    /// True when every one of the six values is a finite number.
    pub fn is_finite(&self) -> bool {
        self.gyro_rad_s
            .iter()
            .chain(self.accel_m_s2.iter())
            .all(|v| v.is_finite())
    }
}

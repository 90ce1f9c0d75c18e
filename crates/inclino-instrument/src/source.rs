//! A source of samples and the servo outputs the dials need.
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::Result;
use inclino_core::nalgebra::{UnitQuaternion, Vector3};
use inclino_mpu6050 as mpu6050;

/// One sample from a source, as read.
pub struct Reading {
    /// Time stamp, s.
    pub t_s: f64,
    /// Body rate, rad/s (as the sensor gives it).
    pub gyro: Vector3<f64>,
    /// Specific force, m/s² (as the sensor gives it).
    pub accel: Vector3<f64>,
    /// The true attitude, where the source knows it (a simulation, a log with truth).
    pub truth: Option<UnitQuaternion<f64>>,
    /// A speed input of this sample, m/s.
    pub speed_m_s: Option<f64>,
    /// The sensor's die temperature, °C, where the source reads one.
    pub temp_c: Option<f64>,
    /// When the last byte of it arrived (for latency).
    pub arrived: Instant,
    /// Samples missed just before this one.
    pub gap: u64,
    /// Its line in a replayed log (for the reports); live sources have none.
    pub line: Option<u64>,
}

/// Where the samples come from.
pub trait Source {
    /// The next reading; `Ok(None)` at the end.
    fn next(&mut self, stop: &AtomicBool) -> Result<Option<Reading>>;
    /// What it is, for the reports.
    fn name(&self) -> String;
    /// The servo outputs the source carries (a Firmata board's), if any.
    fn servos(&mut self) -> Option<&mut dyn ServoOut> {
        None
    }
    /// The digital outputs the source carries (a Firmata board's pins), if any: the tilt alarm's
    /// buzzer or LED.
    fn digital_out(&mut self) -> Option<&mut dyn DigitalOut> {
        None
    }
    /// The accelerometer's full scale per axis, m/s², where the source knows it (an MPU6050 at
    /// its configured range, or the simulated one); a sample there is clipped.
    fn accel_full_scale_m_s2(&self) -> Option<f64> {
        None
    }
}

/// Full scale of an MPU6050 accelerometer range in m/s², less 0.5 % so that a clipped sample
/// still counts after a calibration's small scale and offset corrections.
pub fn mpu6050_full_scale_m_s2(range: mpu6050::AccelRange) -> f64 {
    0.995 * range.full_scale_g() * inclino_core::STANDARD_GRAVITY_M_S2
}

/// Digital outputs, addressed by pin.
pub trait DigitalOut {
    /// Make `pin` an output, low.
    fn attach_output(&mut self, pin: u8) -> Result<()>;
    /// Drive `pin` high or low.
    fn write_pin(&mut self, pin: u8, high: bool) -> Result<()>;
}

/// Servo pulses out, addressed by pin.
pub trait ServoOut {
    /// Attach a servo with its pulse limits.
    fn attach(&mut self, pin: u8, min_us: u16, max_us: u16) -> Result<()>;
    /// Send a pulse width, µs.
    fn write_us(&mut self, pin: u8, us: u16) -> Result<()>;
}

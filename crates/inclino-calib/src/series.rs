//! A log in memory, raw sensor units.
use nalgebra::Vector3;

/// Time stamps and the raw gyro and accelerometer triads of one log.
#[derive(Debug, Clone, Default)]
pub struct RawSeries {
    /// Name for messages.
    pub name: String,
    /// Time, s.
    pub t_s: Vec<f64>,
    /// Raw gyro.
    pub gyro: Vec<Vector3<f64>>,
    /// Raw accelerometer.
    pub accel: Vec<Vector3<f64>>,
}

impl RawSeries {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// No samples.
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// Mean sample interval, s.
    pub fn dt_s(&self) -> f64 {
        if self.len() < 2 {
            return f64::NAN;
        }
        (self.t_s[self.len() - 1] - self.t_s[0]) / (self.len() - 1) as f64
    }
}

//! Rest detection: the sensor is at rest when both the gyro and the accelerometer have stayed
//! close to their recent means for long enough.
//!
//! Each signal is compared with its own first-order low-pass (time constant 0.5 s); the
//! sensor counts as steady while `|ω − ω̄|` and `|f − f̄|` are below their thresholds, and at
//! rest once it has been steady for `min_s`. The gyro's low-pass is then the estimate of the
//! gyro bias the filters use.
use nalgebra::Vector3;

use crate::lowpass::FirstOrder;
use crate::sq;

/// Time constant of the running means, s.
pub const REST_MEAN_TAU_S: f64 = 0.5;

/// The detector.
#[derive(Debug, Clone, Copy)]
pub struct RestDetector {
    gyro_lp: FirstOrder<3>,
    accel_lp: FirstOrder<3>,
    gyro_sq: f64,
    accel_sq: f64,
    min_s: f64,
    steady_s: f64,
}

impl RestDetector {
    /// A detector with thresholds in human units: gyro deviation, °/s; accelerometer deviation,
    /// m/s²; how long both must hold, s.
    pub fn new(gyro_deg_s: f64, accel_m_s2: f64, min_s: f64) -> Self {
        Self {
            gyro_lp: FirstOrder::new(REST_MEAN_TAU_S),
            accel_lp: FirstOrder::new(REST_MEAN_TAU_S),
            gyro_sq: sq(gyro_deg_s.to_radians()),
            accel_sq: accel_m_s2 * accel_m_s2,
            min_s,
            steady_s: 0.0,
        }
    }

    /// Feed one sample taken `dt_s` after the previous one; `true` when at rest.
    #[inline(always)]
    pub fn update(
        &mut self,
        gyro_rad_s: &Vector3<f64>,
        accel_m_s2: &Vector3<f64>,
        dt_s: f64,
    ) -> bool {
        let g = Vector3::from(self.gyro_lp.step((*gyro_rad_s).into(), dt_s));
        let a = Vector3::from(self.accel_lp.step((*accel_m_s2).into(), dt_s));
        let steady = (gyro_rad_s - g).norm_squared() < self.gyro_sq
            && (accel_m_s2 - a).norm_squared() < self.accel_sq;
        self.steady_s = if steady { self.steady_s + dt_s } else { 0.0 };
        self.at_rest()
    }

    /// Start counting the steady time again (a caller that saw motion the thresholds missed).
    pub fn restart(&mut self) {
        self.steady_s = 0.0;
    }

    /// The running mean of the accelerometer, m/s².
    pub fn mean_accel_m_s2(&self) -> Vector3<f64> {
        Vector3::from(self.accel_lp.value())
    }

    /// At rest after the last sample.
    #[inline]
    pub fn at_rest(&self) -> bool {
        self.steady_s >= self.min_s
    }

    /// How long the sensor has been steady, s.
    pub fn steady_s(&self) -> f64 {
        self.steady_s
    }

    /// The running mean of the gyro, rad/s (the bias estimate while at rest).
    pub fn mean_gyro_rad_s(&self) -> Vector3<f64> {
        Vector3::from(self.gyro_lp.value())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_steady_sensor_is_at_rest_after_the_minimum_time_and_motion_ends_it() {
        let mut d = RestDetector::new(2.0, 0.5, 1.5);
        let w = Vector3::new(0.01, 0.0, -0.01);
        let f = Vector3::new(0.0, 0.0, 9.81);
        let mut first = None;
        for i in 0..300 {
            if d.update(&w, &f, if i == 0 { 0.0 } else { 0.01 }) && first.is_none() {
                first = Some(i);
            }
        }
        assert_eq!(first, Some(150));
        assert!((d.mean_gyro_rad_s() - w).amax() < 1e-12);
        assert!(!d.update(&(w + Vector3::new(0.2, 0.0, 0.0)), &f, 0.01));
        assert_eq!(d.steady_s(), 0.0);
    }
}

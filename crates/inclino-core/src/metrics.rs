//! Accuracy metrics against a reference attitude.
//!
//! **Inclination error**: the angle between the true and the estimated up direction in body
//! coordinates, heading-free (BROAD's inclination error). Roll and pitch errors are ZYX angle
//! differences, wrapped to (−π, π].
use nalgebra::{UnitQuaternion, Vector3};

use crate::angles::{wrap_pi, EulerZyx};

/// Up (level z) in body coordinates for a body → level quaternion: `R(q)ᵀ e_z`.
#[inline]
pub fn up_in_body_from_quaternion(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    Vector3::new(
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        w * w - x * x - y * y + z * z,
    )
}

/// The angle between two directions, rad, accurate at 0 and π (atan2 of |a×b| and a·b).
#[inline]
pub fn angle_between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    libm::atan2(a.cross(b).norm(), a.dot(b))
}

/// Inclination error between a true and an estimated attitude (body → level), rad.
#[inline]
pub fn inclination_error_rad(truth: &UnitQuaternion<f64>, estimate: &UnitQuaternion<f64>) -> f64 {
    angle_between(
        &up_in_body_from_quaternion(truth),
        &up_in_body_from_quaternion(estimate),
    )
}

/// Roll and pitch errors `(estimate − truth)`, rad, wrapped to (−π, π].
pub fn roll_pitch_errors_rad(
    truth: &UnitQuaternion<f64>,
    estimate: &UnitQuaternion<f64>,
) -> (f64, f64) {
    let t = EulerZyx::from_quaternion(truth);
    let e = EulerZyx::from_quaternion(estimate);
    (
        wrap_pi(e.roll_rad - t.roll_rad),
        wrap_pi(e.pitch_rad - t.pitch_rad),
    )
}

/// Streaming RMS / max of an error signal (no storage).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ErrorStats {
    count: u64,
    sum_sq: f64,
    max_abs: f64,
}

impl ErrorStats {
    /// Add one error value; non-finite values are ignored.
    #[inline]
    pub fn add(&mut self, error: f64) {
        if error.is_finite() {
            self.count += 1;
            self.sum_sq += error * error;
            self.max_abs = self.max_abs.max(error.abs());
        }
    }

    /// Number of values added.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Root mean square, NaN when empty.
    pub fn rms(&self) -> f64 {
        if self.count == 0 {
            f64::NAN
        } else {
            libm::sqrt(self.sum_sq / self.count as f64)
        }
    }

    /// Largest absolute value, NaN when empty.
    pub fn max_abs(&self) -> f64 {
        if self.count == 0 {
            f64::NAN
        } else {
            self.max_abs
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::{dcm_from_quaternion, up_in_body};

    #[test]
    fn inclination_ignores_heading_and_measures_tilt() {
        let truth = EulerZyx::new(0.1, 0.2, 0.3).to_quaternion();
        let turned = EulerZyx::new(0.1, 0.2, -2.0).to_quaternion();
        assert!(inclination_error_rad(&truth, &turned) < 1e-12);
        let level = UnitQuaternion::identity();
        let tilted = EulerZyx::new(0.0, 0.25, 1.0).to_quaternion();
        assert!((inclination_error_rad(&level, &tilted) - 0.25).abs() < 1e-12);
        let up = up_in_body_from_quaternion(&truth);
        assert!((up - up_in_body(&dcm_from_quaternion(&truth))).amax() < 1e-15);
    }

    #[test]
    fn stats() {
        let mut s = ErrorStats::default();
        assert!(s.rms().is_nan());
        for e in [3.0, -4.0, f64::NAN] {
            s.add(e);
        }
        assert_eq!(s.count(), 2);
        assert!((s.rms() - 12.5f64.sqrt()).abs() < 1e-15);
        assert_eq!(s.max_abs(), 4.0);
    }
}

//! The accelerometer's attitude: pitch and roll from the specific force, yaw from elsewhere.
use nalgebra::{Matrix3, Vector3};

/// Minimum |f| (m/s²) for the accelerometer to define a direction at all.
pub const MIN_SPECIFIC_FORCE_M_S2: f64 = 1e-6;

/// The DCM `C_a` of the seed's complementary filter: its third row (up in body axes) is the
/// normalised specific force, so pitch and roll come from gravity, and its yaw is the yaw of
/// `c_yaw_source` (normally the gyro DCM), so the blend of eq. (5) does not pull the heading.
///
/// Built without trigonometry: with `u = f/|f| = [−sin θ, cos θ sin φ, cos θ cos φ]`,
/// `C_a = Rz(ψ) Ry(θ) Rx(φ)` where `cos ψ, sin ψ` come from the first column of `c_yaw_source`
/// (or, at its gimbal lock, from its second column).
///
/// Returns `None` when `|f|` is below [`MIN_SPECIFIC_FORCE_M_S2`] or not finite (free fall, a bad
/// sample): there is no gravity direction to use.
pub fn dcm_from_accel(
    accel_m_s2: &Vector3<f64>,
    c_yaw_source: &Matrix3<f64>,
) -> Option<Matrix3<f64>> {
    let norm = accel_m_s2.norm();
    if !norm.is_finite() || norm < MIN_SPECIFIC_FORCE_M_S2 {
        return None;
    }
    let u = accel_m_s2 / norm;
    let (sp, cp) = (-u.x, libm::sqrt(u.y * u.y + u.z * u.z));
    let (sr, cr) = if cp > 1e-12 {
        (u.y / cp, u.z / cp)
    } else {
        (0.0, 1.0)
    };
    let (cy, sy) = yaw_cos_sin(c_yaw_source);
    Some(Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    ))
}

/// `(cos ψ, sin ψ)` of the ZYX yaw of `c`, without trigonometry.
pub fn yaw_cos_sin(c: &Matrix3<f64>) -> (f64, f64) {
    let (x, y) = (c[(0, 0)], c[(1, 0)]);
    let n = libm::sqrt(x * x + y * y);
    if n > 1e-9 {
        return (x / n, y / n);
    }
    // Body X vertical: yaw is the heading of body Y instead (matches EulerZyx's gimbal-lock rule).
    let (x, y) = (c[(1, 1)], -c[(0, 1)]);
    let n = libm::sqrt(x * x + y * y);
    if n > 1e-12 {
        (x / n, y / n)
    } else {
        (1.0, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::angles::EulerZyx;
    use crate::rotation::{orthogonality_error, up_in_body};
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn tilt_comes_from_gravity_and_yaw_from_the_source(
            roll in -3.1f64..3.1, pitch in -1.5f64..1.5, yaw in -3.1f64..3.1, g in 0.5f64..30.0,
            yaw_src in -3.1f64..3.1,
        ) {
            let truth = EulerZyx::new(roll, pitch, yaw).to_dcm();
            let f = up_in_body(&truth) * g;
            let source = EulerZyx::new(0.2, -0.1, yaw_src).to_dcm();
            let c = dcm_from_accel(&f, &source).unwrap();
            prop_assert!(orthogonality_error(&c) < 1e-13);
            let a = EulerZyx::from_dcm(&c);
            prop_assert!((a.roll_rad - roll).abs() < 1e-9);
            prop_assert!((a.pitch_rad - pitch).abs() < 1e-9);
            prop_assert!(crate::angles::wrap_pi(a.yaw_rad - yaw_src).abs() < 1e-9);
        }
    }

    #[test]
    fn free_fall_and_nan_give_none() {
        assert!(dcm_from_accel(&Vector3::zeros(), &Matrix3::identity()).is_none());
        assert!(dcm_from_accel(&Vector3::new(f64::NAN, 0.0, 9.8), &Matrix3::identity()).is_none());
    }

    #[test]
    fn pitch_ninety_is_finite() {
        let c = dcm_from_accel(&Vector3::new(-9.81, 0.0, 0.0), &Matrix3::identity()).unwrap();
        assert!(c.iter().all(|v| v.is_finite()));
        assert!((EulerZyx::from_dcm(&c).pitch_rad - core::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }
}

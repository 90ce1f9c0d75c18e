//! Euler–Krylov angles (yaw–pitch–roll, ZYX).
use nalgebra::{Matrix3, UnitQuaternion};

use crate::rotation::{dcm_from_quaternion, quaternion_from_dcm};

/// Yaw–pitch–roll angles in radians, the seed's Euler–Krylov angles:
/// `C_level_from_body = Rz(yaw) · Ry(pitch) · Rx(roll)`.
///
/// * roll φ: right-handed about the body X axis; a positive roll lifts the body +Y axis above the
///   horizon;
/// * pitch θ: right-handed about the intermediate Y axis; a positive pitch lowers the body +X
///   axis below the horizon (z is up, so this is the mathematically positive sense, not the
///   aviation "nose up" one). In body coordinates `up = [−sin θ, cos θ sin φ, cos θ cos φ]`;
/// * yaw ψ: about the level z axis; unobservable without a magnetometer, kept only for
///   completeness.
///
/// Extraction is by `atan2` on both sides, so pitch near ±90° gives a finite answer (roll is
/// then set to 0 and the remaining rotation goes into yaw).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EulerZyx {
    /// Roll φ about body X, rad.
    pub roll_rad: f64,
    /// Pitch θ about the intermediate Y, rad, in [−π/2, π/2].
    pub pitch_rad: f64,
    /// Yaw ψ about level z, rad.
    pub yaw_rad: f64,
}

impl EulerZyx {
    /// Angles from roll, pitch and yaw in radians.
    pub fn new(roll_rad: f64, pitch_rad: f64, yaw_rad: f64) -> Self {
        Self {
            roll_rad,
            pitch_rad,
            yaw_rad,
        }
    }

    /// Angles of a rotation matrix `C_level_from_body`.
    pub fn from_dcm(c: &Matrix3<f64>) -> Self {
        let (c31, c32, c33) = (c[(2, 0)], c[(2, 1)], c[(2, 2)]);
        let horizontal = libm::hypot(c32, c33);
        let pitch_rad = libm::atan2(-c31, horizontal);
        if horizontal > 1e-12 {
            Self {
                roll_rad: libm::atan2(c32, c33),
                pitch_rad,
                yaw_rad: libm::atan2(c[(1, 0)], c[(0, 0)]),
            }
        } else {
            // Gimbal lock: only yaw − roll (θ = +90°) or yaw + roll (θ = −90°) is defined.
            Self {
                roll_rad: 0.0,
                pitch_rad,
                yaw_rad: libm::atan2(-c[(0, 1)], c[(1, 1)]),
            }
        }
    }

    /// Angles of a unit quaternion (body → level).
    pub fn from_quaternion(q: &UnitQuaternion<f64>) -> Self {
        Self::from_dcm(&dcm_from_quaternion(q))
    }

    /// Roll and pitch only (rad), straight from a unit quaternion: the third row of its DCM is
    /// `[2(xz − wy), 2(yz + wx), w² − x² − y² + z²]` (no yaw, no matrix: the hot path of replay).
    #[inline]
    pub fn roll_pitch_from_quaternion(q: &UnitQuaternion<f64>) -> (f64, f64) {
        let (w, x, y, z) = (q.w, q.i, q.j, q.k);
        let c31 = 2.0 * (x * z - w * y);
        let c32 = 2.0 * (y * z + w * x);
        let c33 = w * w - x * x - y * y + z * z;
        let horizontal = libm::sqrt(c32 * c32 + c33 * c33);
        let roll = if horizontal > 1e-12 {
            libm::atan2(c32, c33)
        } else {
            0.0
        };
        (roll, libm::atan2(-c31, horizontal))
    }

    /// The rotation matrix `Rz(yaw) Ry(pitch) Rx(roll)`.
    pub fn to_dcm(&self) -> Matrix3<f64> {
        let (sr, cr) = (libm::sin(self.roll_rad), libm::cos(self.roll_rad));
        let (sp, cp) = (libm::sin(self.pitch_rad), libm::cos(self.pitch_rad));
        let (sy, cy) = (libm::sin(self.yaw_rad), libm::cos(self.yaw_rad));
        Matrix3::new(
            cy * cp,
            cy * sp * sr - sy * cr,
            cy * sp * cr + sy * sr,
            sy * cp,
            sy * sp * sr + cy * cr,
            sy * sp * cr - cy * sr,
            -sp,
            cp * sr,
            cp * cr,
        )
    }

    /// The unit quaternion of these angles.
    pub fn to_quaternion(&self) -> UnitQuaternion<f64> {
        quaternion_from_dcm(&self.to_dcm())
    }
}

/// Wrap an angle to (−π, π].
pub fn wrap_pi(a: f64) -> f64 {
    let two_pi = 2.0 * core::f64::consts::PI;
    let mut w = a - two_pi * libm::floor((a + core::f64::consts::PI) / two_pi);
    if w <= -core::f64::consts::PI {
        w += two_pi;
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::{orthogonality_error, up_in_body};
    use core::f64::consts::FRAC_PI_2;
    use nalgebra::Vector3;
    use proptest::prelude::*;

    #[test]
    fn elementary_rotations() {
        // 30° roll about body X: up tips toward −Y? up_b = [0, sin φ, cos φ].
        let c = EulerZyx::new(30f64.to_radians(), 0.0, 0.0).to_dcm();
        let up = up_in_body(&c);
        assert!((up - Vector3::new(0.0, 0.5, 0.75f64.sqrt())).amax() < 1e-15);
        // 30° pitch: up_b = [−sin θ, 0, cos θ].
        let c = EulerZyx::new(0.0, 30f64.to_radians(), 0.0).to_dcm();
        assert!((up_in_body(&c) - Vector3::new(-0.5, 0.0, 0.75f64.sqrt())).amax() < 1e-15);
    }

    #[test]
    fn pitch_at_ninety_degrees_is_finite() {
        for pitch in [FRAC_PI_2, -FRAC_PI_2] {
            let a = EulerZyx::new(0.3, pitch, 1.0);
            let b = EulerZyx::from_dcm(&a.to_dcm());
            assert!(b.roll_rad.is_finite() && b.pitch_rad.is_finite() && b.yaw_rad.is_finite());
            assert!((b.pitch_rad - pitch).abs() < 1e-7);
            // Same rotation even though the split between roll and yaw differs.
            assert!((b.to_dcm() - a.to_dcm()).amax() < 1e-7);
        }
    }

    #[test]
    fn wrap() {
        assert!((wrap_pi(3.0 * core::f64::consts::PI) - core::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_pi(-0.5) + 0.5).abs() < 1e-15);
        assert!((wrap_pi(7.0) - (7.0 - 2.0 * core::f64::consts::PI)).abs() < 1e-12);
    }

    proptest! {
        #[test]
        fn angles_dcm_quaternion_round_trip(
            roll in -3.1f64..3.1, pitch in -1.55f64..1.55, yaw in -3.1f64..3.1
        ) {
            let a = EulerZyx::new(roll, pitch, yaw);
            let c = a.to_dcm();
            prop_assert!(orthogonality_error(&c) < 1e-14);
            prop_assert!((c.determinant() - 1.0).abs() < 1e-14);
            let b = EulerZyx::from_dcm(&c);
            prop_assert!(wrap_pi(b.roll_rad - roll).abs() < 1e-9);
            prop_assert!((b.pitch_rad - pitch).abs() < 1e-9);
            prop_assert!(wrap_pi(b.yaw_rad - yaw).abs() < 1e-9);
            let q = a.to_quaternion();
            prop_assert!((q.norm() - 1.0).abs() < 1e-14);
            let c2 = dcm_from_quaternion(&q);
            prop_assert!((c2 - c).amax() < 1e-14);
            let b2 = EulerZyx::from_quaternion(&q);
            prop_assert!((b2.pitch_rad - pitch).abs() < 1e-9);
            let (r3, p3) = EulerZyx::roll_pitch_from_quaternion(&q);
            prop_assert!((r3 - b2.roll_rad).abs() < 1e-9 && (p3 - b2.pitch_rad).abs() < 1e-9);
        }
    }
}

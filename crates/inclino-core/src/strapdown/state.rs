use nalgebra::{Matrix3, Quaternion, UnitQuaternion};

use crate::rotation::{orthogonality_error, orthonormalise, quaternion_from_dcm};

/// The attitude a strapdown algorithm propagates: a quaternion (possibly not unit, when
/// normalisation is off) or a DCM (possibly not orthonormal).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AttitudeState {
    /// Body → reference quaternion.
    Quaternion(Quaternion<f64>),
    /// `C_reference_from_body`.
    Dcm(Matrix3<f64>),
}

impl AttitudeState {
    /// The nearest rotation as a unit quaternion (normalised or orthonormalised copy).
    pub fn rotation(&self) -> UnitQuaternion<f64> {
        match self {
            AttitudeState::Quaternion(q) => UnitQuaternion::from_quaternion(*q),
            AttitudeState::Dcm(c) => {
                let mut c = *c;
                orthonormalise(&mut c);
                quaternion_from_dcm(&c)
            }
        }
    }

    /// How far the state is from a rotation: `| |q| − 1 |` or `max |CᵀC − I|`.
    pub fn orthogonality_error(&self) -> f64 {
        match self {
            AttitudeState::Quaternion(q) => (q.norm() - 1.0).abs(),
            AttitudeState::Dcm(c) => orthogonality_error(c),
        }
    }

    /// Re-normalise in place (quaternion to unit norm, DCM to its polar factor).
    pub fn normalise(&mut self) {
        match self {
            AttitudeState::Quaternion(q) => {
                let n = q.norm();
                if n > 0.0 && n.is_finite() {
                    *q /= n;
                }
            }
            AttitudeState::Dcm(c) => {
                orthonormalise(c);
            }
        }
    }
}

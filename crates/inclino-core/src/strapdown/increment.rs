//! Increment (rotation-vector) algorithms: from the gyro angle increments `Δθ_j` of the `N`
//! samples of one update (plus, for some, the previous update's) to the rotation vector `φ` of
//! the update, applied exactly: `q ← q ⊗ exp(φ)`.
//!
//! `θ = Σ Δθ_j`, `c12 = Δθ1 × Δθ2`. Formulas and sources in `STRAPDOWN-NOTES` §3:
//!
//! | name | N | φ |
//! |---|---|---|
//! | `rv1` | 1 | `θ` |
//! | `rv1p` | 1 | `Δθ_k + (1/12) Δθ_{k−1}×Δθ_k` |
//! | `rv2` | 2 | `θ + ⅔ c12` |
//! | `rv2dc` | 2 | `rv2 + (1/60)(7Δθ1 + 3Δθ2)×c12` (adds the dropped Bortz term only) |
//! | `rv2s3` | 2 | `rv2 + (1/60)(Δθ1 − 11Δθ2)×c12` (simplified equation to degree 3) |
//! | `rv2x3` | 2 | `rv2 + (2/15)(Δθ1 − Δθ2)×c12` (full equation, degree 3) |
//! | `rv2x4` | 2 | `rv2x3 − (1/90) θ×(θ×c12)` (full equation, degree 4) |
//! | `rv2p` | 2 | `θ + (32/45) c12 − (1/180) θ_prev×θ` |
//! | `rv3p` | 3 | `θ + (33/80)Δθ1×Δθ3 + (57/80)Δθ2×(Δθ3 − Δθ1)` |
//! | `rv3` | 3 | `θ + (9/20)Δθ1×Δθ3 + (27/40)(Δθ1×Δθ2 + Δθ2×Δθ3)` |
//! | `rv3y` | 3 | `θ + (9/20 Δθ1 + 27/20 Δθ2)×Δθ3` |
//! | `rv4p` | 4 | four-sample polynomial set (PSINS `conepolyn`) |
//! | `rv4` | 4 | `θ + (54/105 Δθ1 + 92/105 Δθ2 + 214/105 Δθ3)×Δθ4` |
use nalgebra::Vector3;

use super::AttitudeState;
use crate::rotation::quaternion_from_rotation_vector;

/// Every increment algorithm's name, in the study's order.
pub const INCREMENT_NAMES: [&str; 13] = [
    "rv1", "rv1p", "rv2", "rv2dc", "rv2s3", "rv2x3", "rv2x4", "rv2p", "rv3p", "rv3", "rv3y",
    "rv4p", "rv4",
];

/// An increment algorithm, chosen by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IncrementAlgorithm {
    /// One sample, no coning term.
    Rv1,
    /// One sample plus the previous one.
    Rv1p,
    /// Two-sample (Jordan, Miller).
    Rv2,
    /// Two-sample + the dropped Bortz term ("extended").
    Rv2dc,
    /// Two-sample, simplified equation to degree 3.
    Rv2s3,
    /// Two-sample, full equation to degree 3.
    Rv2x3,
    /// Two-sample, full equation to degree 4.
    Rv2x4,
    /// Two-sample plus the previous pair.
    Rv2p,
    /// Three-sample polynomial set.
    Rv3p,
    /// Three-sample coning-optimal.
    Rv3,
    /// Three-sample coning-optimal, compressed form.
    Rv3y,
    /// Four-sample polynomial set.
    Rv4p,
    /// Four-sample coning-optimal.
    Rv4,
}

#[inline]
fn cross(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector3<f64> {
    a.cross(b)
}

impl IncrementAlgorithm {
    /// Parse one of [`INCREMENT_NAMES`].
    pub fn from_name(name: &str) -> Option<Self> {
        use IncrementAlgorithm::*;
        Some(match name {
            "rv1" => Rv1,
            "rv1p" => Rv1p,
            "rv2" => Rv2,
            "rv2dc" => Rv2dc,
            "rv2s3" => Rv2s3,
            "rv2x3" => Rv2x3,
            "rv2x4" => Rv2x4,
            "rv2p" => Rv2p,
            "rv3p" => Rv3p,
            "rv3" => Rv3,
            "rv3y" => Rv3y,
            "rv4p" => Rv4p,
            "rv4" => Rv4,
            _ => return None,
        })
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        use IncrementAlgorithm::*;
        match self {
            Rv1 => "rv1",
            Rv1p => "rv1p",
            Rv2 => "rv2",
            Rv2dc => "rv2dc",
            Rv2s3 => "rv2s3",
            Rv2x3 => "rv2x3",
            Rv2x4 => "rv2x4",
            Rv2p => "rv2p",
            Rv3p => "rv3p",
            Rv3 => "rv3",
            Rv3y => "rv3y",
            Rv4p => "rv4p",
            Rv4 => "rv4",
        }
    }

    /// Gyro samples per attitude update, `N`.
    pub fn samples_per_update(self) -> usize {
        use IncrementAlgorithm::*;
        match self {
            Rv1 | Rv1p => 1,
            Rv2 | Rv2dc | Rv2s3 | Rv2x3 | Rv2x4 | Rv2p => 2,
            Rv3p | Rv3 | Rv3y => 3,
            Rv4p | Rv4 => 4,
        }
    }

    /// Whether the algorithm uses the previous update's increments.
    pub fn uses_previous(self) -> bool {
        matches!(self, IncrementAlgorithm::Rv1p | IncrementAlgorithm::Rv2p)
    }

    /// The rotation vector of one update from its `N` increments `d` (rad) and, for the
    /// algorithms that use it, the previous update's increments `prev` (same length; zeros when
    /// there is none).
    pub fn rotation_vector(self, d: &[Vector3<f64>], prev: &[Vector3<f64>]) -> Vector3<f64> {
        use IncrementAlgorithm::*;
        let n = self.samples_per_update();
        let z = Vector3::zeros();
        let at = |s: &[Vector3<f64>], i: usize| s.get(i).copied().unwrap_or(z);
        let theta: Vector3<f64> = d.iter().take(n).sum();
        match self {
            Rv1 => theta,
            Rv1p => {
                let p = at(prev, 0);
                at(d, 0) + cross(&p, &at(d, 0)) / 12.0
            }
            Rv2 | Rv2dc | Rv2s3 | Rv2x3 | Rv2x4 | Rv2p => {
                let (d1, d2) = (at(d, 0), at(d, 1));
                let c12 = cross(&d1, &d2);
                match self {
                    Rv2 => theta + c12 * (2.0 / 3.0),
                    Rv2dc => theta + c12 * (2.0 / 3.0) + cross(&(d1 * 7.0 + d2 * 3.0), &c12) / 60.0,
                    Rv2s3 => theta + c12 * (2.0 / 3.0) + cross(&(d1 - d2 * 11.0), &c12) / 60.0,
                    Rv2x3 => theta + c12 * (2.0 / 3.0) + cross(&(d1 - d2), &c12) * (2.0 / 15.0),
                    Rv2x4 => {
                        theta + c12 * (2.0 / 3.0) + cross(&(d1 - d2), &c12) * (2.0 / 15.0)
                            - cross(&theta, &cross(&theta, &c12)) / 90.0
                    }
                    _ => {
                        let theta_prev = at(prev, 0) + at(prev, 1);
                        theta + c12 * (32.0 / 45.0) - cross(&theta_prev, &theta) / 180.0
                    }
                }
            }
            Rv3p => {
                let (d1, d2, d3) = (at(d, 0), at(d, 1), at(d, 2));
                theta + cross(&d1, &d3) * (33.0 / 80.0) + cross(&d2, &(d3 - d1)) * (57.0 / 80.0)
            }
            Rv3 => {
                let (d1, d2, d3) = (at(d, 0), at(d, 1), at(d, 2));
                theta
                    + cross(&d1, &d3) * (9.0 / 20.0)
                    + (cross(&d1, &d2) + cross(&d2, &d3)) * (27.0 / 40.0)
            }
            Rv3y => {
                let (d1, d2, d3) = (at(d, 0), at(d, 1), at(d, 2));
                theta + cross(&(d1 * (9.0 / 20.0) + d2 * (27.0 / 20.0)), &d3)
            }
            Rv4p => {
                let (d1, d2, d3, d4) = (at(d, 0), at(d, 1), at(d, 2), at(d, 3));
                theta
                    + (cross(&d1, &d2) + cross(&d3, &d4)) * (736.0 / 945.0)
                    + (cross(&d1, &d3) + cross(&d2, &d4)) * (334.0 / 945.0)
                    + cross(&d1, &d4) * (526.0 / 945.0)
                    + cross(&d2, &d3) * (654.0 / 945.0)
            }
            Rv4 => {
                let (d1, d2, d3, d4) = (at(d, 0), at(d, 1), at(d, 2), at(d, 3));
                theta
                    + cross(
                        &(d1 * (54.0 / 105.0) + d2 * (92.0 / 105.0) + d3 * (214.0 / 105.0)),
                        &d4,
                    )
            }
        }
    }

    /// One update of `state` (a quaternion) with the exact exponential of the rotation vector;
    /// `normalise` re-normalises the quaternion afterwards.
    pub fn update(
        self,
        state: &mut AttitudeState,
        d: &[Vector3<f64>],
        prev: &[Vector3<f64>],
        normalise: bool,
    ) {
        let phi = self.rotation_vector(d, prev);
        match state {
            AttitudeState::Quaternion(q) => {
                *q *= quaternion_from_rotation_vector(&phi).into_inner()
            }
            AttitudeState::Dcm(c) => *c *= crate::rotation::dcm_from_rotation_vector(&phi),
        }
        if normalise {
            state.normalise();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for name in INCREMENT_NAMES {
            assert_eq!(
                IncrementAlgorithm::from_name(name).map(|a| a.name()),
                Some(name)
            );
        }
        assert!(IncrementAlgorithm::from_name("rv9").is_none());
    }

    #[test]
    fn a_constant_rate_gives_the_exact_rotation_vector() {
        // Parallel increments: every cross product vanishes, φ = θ exactly.
        let d = [Vector3::new(0.01, -0.02, 0.03); 4];
        for name in INCREMENT_NAMES {
            let a = IncrementAlgorithm::from_name(name).unwrap();
            let n = a.samples_per_update();
            let phi = a.rotation_vector(&d[..n], &d[..n]);
            assert!((phi - d[0] * n as f64).amax() < 1e-17, "{name}");
        }
    }
}

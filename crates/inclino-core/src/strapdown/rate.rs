//! Integrators of the attitude kinematics on rate samples `ω_k = ω(t_k)` (what an MPU6050
//! delivers), one update of length `T` per step. `W = [ω×]`.
//!
//! | name | state | update |
//! |---|---|---|
//! | `eul` | DCM | `C ← C (I + T W_k)` (Poisson rectangle, left point) |
//! | `expr` | DCM | `C ← C · R(T ω_k)` |
//! | `qeul` | quaternion | `q ← q + (T/2) q ⊗ ω_k` |
//! | `heun` | DCM | `C ← C [I + (T/2)(W_k + W_{k+1}) + (T²/2) W_k W_{k+1}]` |
//! | `cn` | DCM | `C ← C (I + T W_k/2)(I − T W_{k+1}/2)⁻¹` (Crank–Nicolson) |
//! | `expt` | DCM | `C ← C · R(T (ω_k + ω_{k+1})/2)` (the seed's eq. (4) as a trapezoid) |
//! | `exptc` | DCM | `C ← C · R(T ω̄ + (T²/12) ω_k × ω_{k+1})` |
//! | `qrk4` | quaternion | classical RK4 on `q̇ = ½ q ⊗ ω`, rates at `t_k`, `t_k + T/2`, `t_{k+1}` |
//! | `crk4` | DCM | classical RK4 on `Ċ = C W`, same rates |
//!
//! After each step the state is re-normalised (polar factor for a DCM) unless the caller turns it
//! off. The RK4 methods need a sample at mid-step, so they consume two gyro samples per update.
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

use super::AttitudeState;
use crate::rotation::{dcm_from_quaternion, dcm_from_rotation_vector, skew};

/// Every rate integrator's name.
pub const RATE_NAMES: [&str; 9] = [
    "eul", "expr", "qeul", "heun", "cn", "expt", "exptc", "qrk4", "crk4",
];

/// A rate-sample integrator, chosen by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RateIntegrator {
    /// Poisson explicit Euler.
    Eul,
    /// Exact exponential of the left-point rate.
    Expr,
    /// Quaternion explicit Euler.
    Qeul,
    /// Explicit trapezoid (Heun) on Poisson.
    Heun,
    /// Implicit trapezoid (Crank–Nicolson) on Poisson.
    Cn,
    /// Exact exponential of the trapezoid increment.
    Expt,
    /// Trapezoid increment plus a rate-based coning term.
    Exptc,
    /// RK4 on the quaternion.
    Qrk4,
    /// RK4 on the DCM.
    Crk4,
}

#[inline]
fn quat_times_rate(q: &Quaternion<f64>, w: &Vector3<f64>) -> Quaternion<f64> {
    q * Quaternion::new(0.0, w.x, w.y, w.z) * 0.5
}

impl RateIntegrator {
    /// Parse one of [`RATE_NAMES`].
    pub fn from_name(name: &str) -> Option<Self> {
        use RateIntegrator::*;
        Some(match name {
            "eul" => Eul,
            "expr" => Expr,
            "qeul" => Qeul,
            "heun" => Heun,
            "cn" => Cn,
            "expt" => Expt,
            "exptc" => Exptc,
            "qrk4" => Qrk4,
            "crk4" => Crk4,
            _ => return None,
        })
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        use RateIntegrator::*;
        match self {
            Eul => "eul",
            Expr => "expr",
            Qeul => "qeul",
            Heun => "heun",
            Cn => "cn",
            Expt => "expt",
            Exptc => "exptc",
            Qrk4 => "qrk4",
            Crk4 => "crk4",
        }
    }

    /// Gyro samples consumed per update (2 for the RK4 methods, which need a mid-step rate).
    pub fn samples_per_update(self) -> usize {
        match self {
            RateIntegrator::Qrk4 | RateIntegrator::Crk4 => 2,
            _ => 1,
        }
    }

    /// The state this method propagates, starting at `q0`.
    pub fn initial_state(self, q0: &UnitQuaternion<f64>) -> AttitudeState {
        match self {
            RateIntegrator::Qeul | RateIntegrator::Qrk4 => {
                AttitudeState::Quaternion(*q0.quaternion())
            }
            _ => AttitudeState::Dcm(dcm_from_quaternion(q0)),
        }
    }

    /// One update of length `t_s` with the rates at its start `w0`, middle `wm` and end `w1`.
    pub fn update(
        self,
        state: &mut AttitudeState,
        w0: &Vector3<f64>,
        wm: &Vector3<f64>,
        w1: &Vector3<f64>,
        t_s: f64,
        normalise: bool,
    ) {
        use RateIntegrator::*;
        let i = Matrix3::identity();
        match (self, &mut *state) {
            (Qeul, AttitudeState::Quaternion(q)) => *q += quat_times_rate(q, w0) * t_s,
            (Qrk4, AttitudeState::Quaternion(q)) => {
                let k1 = quat_times_rate(q, w0);
                let k2 = quat_times_rate(&(*q + k1 * (0.5 * t_s)), wm);
                let k3 = quat_times_rate(&(*q + k2 * (0.5 * t_s)), wm);
                let k4 = quat_times_rate(&(*q + k3 * t_s), w1);
                *q += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (t_s / 6.0);
            }
            (Crk4, AttitudeState::Dcm(c)) => {
                let (a, m, b) = (skew(w0), skew(wm), skew(w1));
                let k1 = *c * a;
                let k2 = (*c + k1 * (0.5 * t_s)) * m;
                let k3 = (*c + k2 * (0.5 * t_s)) * m;
                let k4 = (*c + k3 * t_s) * b;
                *c += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (t_s / 6.0);
            }
            (_, AttitudeState::Dcm(c)) => {
                let f = match self {
                    Eul => i + skew(w0) * t_s,
                    Expr => dcm_from_rotation_vector(&(w0 * t_s)),
                    Heun => {
                        let (a, b) = (skew(w0), skew(w1));
                        i + (a + b) * (0.5 * t_s) + a * b * (0.5 * t_s * t_s)
                    }
                    Cn => {
                        let right = i - skew(w1) * (0.5 * t_s);
                        // I − T W/2 has determinant 1 + |Tω/2|² > 0: always invertible.
                        (i + skew(w0) * (0.5 * t_s)) * right.try_inverse().unwrap_or(i)
                    }
                    Expt => dcm_from_rotation_vector(&((w0 + w1) * (0.5 * t_s))),
                    _ => dcm_from_rotation_vector(
                        &((w0 + w1) * (0.5 * t_s) + w0.cross(w1) * (t_s * t_s / 12.0)),
                    ),
                };
                *c *= f;
            }
            // A quaternion method handed a DCM state (or the reverse): convert and retry.
            (_, s) => {
                *s = self.initial_state(&s.rotation());
                return self.update(state, w0, wm, w1, t_s, normalise);
            }
        }
        if normalise {
            state.normalise();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::quaternion_from_rotation_vector;

    #[test]
    fn names_round_trip() {
        for name in RATE_NAMES {
            assert_eq!(
                RateIntegrator::from_name(name).map(|a| a.name()),
                Some(name)
            );
        }
    }

    #[test]
    fn exponential_methods_are_exact_for_a_constant_rate() {
        let w = Vector3::new(0.3, -0.2, 0.9);
        let exact = quaternion_from_rotation_vector(&(w * 1.0));
        for m in [
            RateIntegrator::Expr,
            RateIntegrator::Expt,
            RateIntegrator::Exptc,
        ] {
            let mut s = m.initial_state(&UnitQuaternion::identity());
            for _ in 0..100 {
                m.update(&mut s, &w, &w, &w, 0.01, true);
            }
            assert!(s.rotation().angle_to(&exact) < 1e-13, "{}", m.name());
        }
        // Every method converges to it as T → 0.
        for name in RATE_NAMES {
            let m = RateIntegrator::from_name(name).unwrap();
            let mut s = m.initial_state(&UnitQuaternion::identity());
            for _ in 0..10_000 {
                m.update(&mut s, &w, &w, &w, 1e-4, true);
            }
            assert!(s.rotation().angle_to(&exact) < 1e-4, "{name}");
        }
    }

    #[test]
    fn euler_grows_without_normalisation() {
        let w = Vector3::new(0.0, 0.0, 1.0);
        let m = RateIntegrator::Eul;
        let mut s = m.initial_state(&UnitQuaternion::identity());
        for _ in 0..10 {
            m.update(&mut s, &w, &w, &w, 0.1, false);
        }
        // det(I + T[ω×]) = 1 + |ωT|²: about 10 · 0.01 growth of the squared column norms.
        assert!(
            s.orthogonality_error() > 0.09,
            "{}",
            s.orthogonality_error()
        );
    }
}

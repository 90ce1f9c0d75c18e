//! Classical coning motion, exact (STRAPDOWN-NOTES §2.2; PSINS `conesimu` parametrisation, cone
//! axis = reference x):
//!
//! * `q(t) = [cos(a/2), 0, sin(a/2) cos Ωt, sin(a/2) sin Ωt]` (body → reference)
//! * `ω(t) = Ω [−2 sin²(a/2), −sin a sin Ωt, sin a cos Ωt]` (body axes)
//! * `Δθ(t1, t2) = [−2 sin²(a/2) Ω (t2 − t1), sin a (cos Ωt2 − cos Ωt1), sin a (sin Ωt2 − sin Ωt1)]`
//!
//! The true attitude is periodic with period `P = 2π/Ω`: any secular attitude error of an
//! algorithm fed by this motion is the algorithm's own drift.
use std::f64::consts::PI;

use inclino_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Coning of half-angle `a` at angular frequency `Ω`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coning {
    half_angle_rad: f64,
    omega_rad_s: f64,
    sin_a: f64,
    two_sin2_half: f64,
    cos_half: f64,
    sin_half: f64,
}

impl Coning {
    /// Coning of half-angle `half_angle_rad` (0 < a < π/2) at `freq_hz`.
    pub fn new(half_angle_rad: f64, freq_hz: f64) -> Self {
        let (sin_half, cos_half) = (half_angle_rad / 2.0).sin_cos();
        Self {
            half_angle_rad,
            omega_rad_s: 2.0 * PI * freq_hz,
            sin_a: half_angle_rad.sin(),
            two_sin2_half: 2.0 * sin_half * sin_half,
            cos_half,
            sin_half,
        }
    }

    /// The half-angle `a`, rad.
    pub fn half_angle_rad(&self) -> f64 {
        self.half_angle_rad
    }

    /// `Ω`, rad/s.
    pub fn omega_rad_s(&self) -> f64 {
        self.omega_rad_s
    }

    /// The period `P = 2π/Ω`, s.
    pub fn period_s(&self) -> f64 {
        2.0 * PI / self.omega_rad_s
    }

    /// The exact attitude at `t_s`, body → reference.
    pub fn attitude(&self, t_s: f64) -> UnitQuaternion<f64> {
        let (s, c) = (self.omega_rad_s * t_s).sin_cos();
        UnitQuaternion::new_unchecked(Quaternion::new(
            self.cos_half,
            0.0,
            self.sin_half * c,
            self.sin_half * s,
        ))
    }

    /// The exact body rate at `t_s`, rad/s.
    pub fn rate(&self, t_s: f64) -> Vector3<f64> {
        let (s, c) = (self.omega_rad_s * t_s).sin_cos();
        Vector3::new(-self.two_sin2_half, -self.sin_a * s, self.sin_a * c) * self.omega_rad_s
    }

    /// The exact angle increment `∫ ω dt` from `t1_s` to `t2_s`, rad (differences of sines and
    /// cosines in product form, so a short interval loses no precision).
    pub fn increment(&self, t1_s: f64, t2_s: f64) -> Vector3<f64> {
        let om = self.omega_rad_s;
        let (sm, cm) = (0.5 * om * (t1_s + t2_s)).sin_cos();
        let sd = (0.5 * om * (t2_s - t1_s)).sin();
        Vector3::new(
            -self.two_sin2_half * om * (t2_s - t1_s),
            -2.0 * self.sin_a * sm * sd,
            2.0 * self.sin_a * cm * sd,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fine RK4 of q̇ = ½ q ⊗ ω against the closed form.
    #[test]
    fn closed_form_matches_fine_rk4_over_1_7_periods() {
        for (a_deg, f) in [(10.0f64, 1.0), (45.0, 3.0), (1.0, 0.5)] {
            let c = Coning::new(a_deg.to_radians(), f);
            let t_end = 1.7 * c.period_s();
            let n = 20_000;
            let h = t_end / n as f64;
            let d = |q: &Quaternion<f64>, t: f64| {
                let w = c.rate(t);
                q * Quaternion::new(0.0, w.x, w.y, w.z) * 0.5
            };
            let mut q = *c.attitude(0.0).quaternion();
            for i in 0..n {
                let t = i as f64 * h;
                let k1 = d(&q, t);
                let k2 = d(&(q + k1 * (h / 2.0)), t + h / 2.0);
                let k3 = d(&(q + k2 * (h / 2.0)), t + h / 2.0);
                let k4 = d(&(q + k3 * h), t + h);
                q += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
            }
            let exact = c.attitude(t_end);
            let err = (q - exact.quaternion()).norm();
            assert!(
                err <= 1e-11,
                "a = {a_deg}°, f = {f} Hz: |q_rk4 − q| = {err:e}"
            );
        }
    }

    /// Gauss–Legendre nodes and weights on [−1, 1] by Newton on P_n.
    fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
        (1..=n)
            .map(|i| {
                let mut x = (PI * (i as f64 - 0.25) / (n as f64 + 0.5)).cos();
                let mut dp = 0.0;
                for _ in 0..100 {
                    let (mut p0, mut p1) = (1.0, x);
                    for k in 2..=n {
                        let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                        p0 = p1;
                        p1 = p2;
                    }
                    dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                    let dx = p1 / dp;
                    x -= dx;
                    if dx.abs() < 1e-16 {
                        break;
                    }
                }
                (x, 2.0 / ((1.0 - x * x) * dp * dp))
            })
            .collect()
    }

    #[test]
    fn increments_match_gauss_legendre_quadrature() {
        let gl = gauss_legendre(30);
        let c = Coning::new(30f64.to_radians(), 2.0);
        for (t1, t2) in [(0.0, 0.01), (0.123, 0.4), (1.0, 1.0 + 1e-4), (3.0, 2.5)] {
            let (m, r) = (0.5 * (t1 + t2), 0.5 * (t2 - t1));
            let q: Vector3<f64> = gl.iter().map(|&(x, w)| c.rate(m + r * x) * (w * r)).sum();
            let e = (c.increment(t1, t2) - q).amax();
            assert!(e < 1e-14, "[{t1}, {t2}]: {e:e}");
        }
    }

    #[test]
    fn attitude_is_periodic() {
        let c = Coning::new(0.3, 1.7);
        assert!(
            c.attitude(0.2)
                .angle_to(&c.attitude(0.2 + 3.0 * c.period_s()))
                < 1e-13
        );
    }
}

//! Integrators of the Poisson equation `dC/dt = C [ω×]` (seed eq. 3) from rate samples.
//!
//! Each method is its own type; [`Integrator`] selects one at run time. None of them
//! re-orthonormalises: the caller decides (see [`crate::rotation::orthonormalise`]), because the
//! accuracy study needs to see the raw method.
use nalgebra::{Matrix3, Vector3};

use crate::rotation::{dcm_from_rotation_vector, skew};

/// One Poisson integration step from the previous attitude to the next.
pub trait PoissonIntegrator {
    /// Advance `c` by one step of length `dt_s` in which the gyro read `gyro_rad_s` at the end of
    /// the step (the sample just received).
    fn step(&mut self, c: &Matrix3<f64>, gyro_rad_s: &Vector3<f64>, dt_s: f64) -> Matrix3<f64>;
    /// Forget any sample history.
    fn reset(&mut self) {}
}

/// Explicit Euler ("left rectangles"): `C ← C (I + h [ω×])`. First order; grows the matrix by
/// about `|ω h|²/2` per step unless re-orthonormalised.
#[derive(Debug, Clone, Copy, Default)]
pub struct Rectangle;

impl PoissonIntegrator for Rectangle {
    #[inline]
    fn step(&mut self, c: &Matrix3<f64>, w: &Vector3<f64>, dt_s: f64) -> Matrix3<f64> {
        c + c * skew(&(w * dt_s))
    }
}

/// The seed's printed eq. (4), `∫ x dt ≈ h/2 (x_i + x_{i+1})`, applied to the rate:
/// `C ← C (I + h [ω̄×])` with `ω̄` the mean of the previous and the current rate sample.
/// The first step after a reset uses the current rate alone.
#[derive(Debug, Clone, Copy, Default)]
pub struct Trapezoid {
    previous_rad_s: Option<Vector3<f64>>,
}

impl PoissonIntegrator for Trapezoid {
    #[inline]
    fn step(&mut self, c: &Matrix3<f64>, w: &Vector3<f64>, dt_s: f64) -> Matrix3<f64> {
        let mean = match self.previous_rad_s {
            Some(p) => (p + w) * 0.5,
            None => *w,
        };
        self.previous_rad_s = Some(*w);
        c + c * skew(&(mean * dt_s))
    }

    fn reset(&mut self) {
        self.previous_rad_s = None;
    }
}

/// The exact rotation for a rate held constant over the step: `C ← C · exp([ω h ×])`
/// (Rodrigues). Exact for a constant rate; first order in general (the rate is sampled at the
/// end of the step); keeps `C` orthonormal to roundoff.
#[derive(Debug, Clone, Copy, Default)]
pub struct Exponential;

impl PoissonIntegrator for Exponential {
    #[inline]
    fn step(&mut self, c: &Matrix3<f64>, w: &Vector3<f64>, dt_s: f64) -> Matrix3<f64> {
        c * dcm_from_rotation_vector(&(w * dt_s))
    }
}

/// Names of the integrators, for option parsing and error messages.
pub const INTEGRATOR_NAMES: [&str; 3] = ["rectangle", "trapezoid", "exponential"];

/// A run-time choice among the Poisson integrators.
#[derive(Debug, Clone, Copy)]
pub enum Integrator {
    /// [`Rectangle`].
    Rectangle(Rectangle),
    /// [`Trapezoid`].
    Trapezoid(Trapezoid),
    /// [`Exponential`].
    Exponential(Exponential),
}

/// Which integrator, without its state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum IntegratorKind {
    /// Explicit Euler.
    Rectangle,
    /// Seed eq. (4) as printed.
    Trapezoid,
    /// Exact exponential (the default).
    #[default]
    Exponential,
}

impl IntegratorKind {
    /// Parse one of [`INTEGRATOR_NAMES`].
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "rectangle" => Some(Self::Rectangle),
            "trapezoid" => Some(Self::Trapezoid),
            "exponential" => Some(Self::Exponential),
            _ => None,
        }
    }

    /// The name this kind parses from.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rectangle => "rectangle",
            Self::Trapezoid => "trapezoid",
            Self::Exponential => "exponential",
        }
    }

    /// A fresh integrator of this kind.
    pub fn build(self) -> Integrator {
        match self {
            Self::Rectangle => Integrator::Rectangle(Rectangle),
            Self::Trapezoid => Integrator::Trapezoid(Trapezoid::default()),
            Self::Exponential => Integrator::Exponential(Exponential),
        }
    }
}

impl PoissonIntegrator for Integrator {
    #[inline]
    fn step(&mut self, c: &Matrix3<f64>, w: &Vector3<f64>, dt_s: f64) -> Matrix3<f64> {
        match self {
            Integrator::Rectangle(i) => i.step(c, w, dt_s),
            Integrator::Trapezoid(i) => i.step(c, w, dt_s),
            Integrator::Exponential(i) => i.step(c, w, dt_s),
        }
    }

    fn reset(&mut self) {
        match self {
            Integrator::Rectangle(i) => i.reset(),
            Integrator::Trapezoid(i) => i.reset(),
            Integrator::Exponential(i) => i.reset(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::{orthogonality_error, orthonormalise};

    /// Integrate `ω(t)` about the fixed unit axis `axis` from 0 to `t_end` in `n` steps.
    fn integrate(
        kind: IntegratorKind,
        axis: Vector3<f64>,
        rate: impl Fn(f64) -> f64,
        t_end: f64,
        n: usize,
        reorth: bool,
    ) -> Matrix3<f64> {
        let h = t_end / n as f64;
        let mut integ = kind.build();
        let mut c = Matrix3::identity();
        // Prime the trapezoid with the rate at t = 0, as a running filter would have it.
        integ.step(&Matrix3::identity(), &(axis * rate(0.0)), 0.0);
        for i in 1..=n {
            c = integ.step(&c, &(axis * rate(i as f64 * h)), h);
            if reorth {
                orthonormalise(&mut c);
            }
        }
        c
    }

    fn angle_between(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
        let r = a.transpose() * b;
        let cos = ((r.trace() - 1.0) / 2.0).clamp(-1.0, 1.0);
        let sin = 0.5
            * Vector3::new(
                r[(2, 1)] - r[(1, 2)],
                r[(0, 2)] - r[(2, 0)],
                r[(1, 0)] - r[(0, 1)],
            )
            .norm();
        libm::atan2(sin, cos)
    }

    #[test]
    fn exponential_is_exact_for_a_constant_rate() {
        let axis = Vector3::new(1.0, -2.0, 0.5).normalize();
        let c = integrate(
            IntegratorKind::Exponential,
            axis,
            |_| 0.7,
            10.0,
            1000,
            false,
        );
        let exact = dcm_from_rotation_vector(&(axis * 7.0));
        assert!((c - exact).amax() < 1e-12, "{}", (c - exact).amax());
    }

    #[test]
    fn every_method_converges_with_its_order_on_a_sinusoid() {
        // ω(t) = A Ω cos(Ω t) about a fixed axis: the exact angle is A sin(Ω t).
        let axis = Vector3::new(0.3, 0.4, -0.5).normalize();
        let (amp, om, t_end) = (0.8, 2.0, 3.0);
        let rate = move |t: f64| amp * om * libm::cos(om * t);
        let exact = dcm_from_rotation_vector(&(axis * (amp * libm::sin(om * t_end))));
        for (kind, order) in [
            (IntegratorKind::Rectangle, 1.0),
            (IntegratorKind::Exponential, 1.0),
            (IntegratorKind::Trapezoid, 2.0),
        ] {
            let e1 = angle_between(&integrate(kind, axis, rate, t_end, 400, true), &exact);
            let e2 = angle_between(&integrate(kind, axis, rate, t_end, 800, true), &exact);
            let observed = libm::log2(e1 / e2);
            assert!(
                (observed - order).abs() < 0.1,
                "{kind:?}: errors {e1:.3e} → {e2:.3e}, order {observed:.3}"
            );
        }
    }

    #[test]
    fn rectangle_without_reorthonormalisation_grows_the_matrix() {
        let axis = Vector3::z();
        let c = integrate(IntegratorKind::Rectangle, axis, |_| 1.0, 1.0, 100, false);
        // det(I + h[ω×]) = 1 + |ωh|², so after n steps the column norms grow by ≈ n|ωh|²/2.
        assert!(orthogonality_error(&c) > 0.5 * 100.0 * 1e-4 * 0.9);
    }

    #[test]
    fn rectangle_stays_orthonormal_for_a_million_steps_with_reorthonormalisation() {
        let mut integ = Rectangle;
        let mut c = Matrix3::identity();
        let h = 1e-3;
        for i in 0..1_000_000u32 {
            let t = f64::from(i) * h;
            let w = Vector3::new(libm::sin(t), 0.5 * libm::cos(0.3 * t), 0.2);
            c = integ.step(&c, &w, h);
            orthonormalise(&mut c);
        }
        let err = orthogonality_error(&c);
        assert!(err < 1e-12, "orthogonality error after 1e6 steps: {err:e}");
        assert!((c.determinant() - 1.0).abs() < 1e-12);
    }
}

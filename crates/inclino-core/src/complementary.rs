//! The seed's complementary DCM filter, eqs. (3)–(5).
//!
//! Per sample:
//! 1. `C_ω = step(C, ω, h)` — Poisson integration of eq. (3) (integrator selectable);
//! 2. `C_a` — pitch and roll from the specific force, yaw of `C_ω` ([`dcm_from_accel`]);
//! 3. `C_out = (1 − k) C_ω + k C_a` — eq. (5), re-orthonormalised towards the nearest rotation
//!    (one Björck step per sample, which keeps the state orthonormal to roundoff because each
//!    sample's departure is tiny) and fed back as `C` for the next sample (the seed leaves both
//!    open; this is our reading).
//!
//! With the exponential integrator the blend is computed in closed form, exactly: if
//! `C_a = C_ω R(m, α)` (a rotation about the body axis `m` by `α`), then
//! `polar((1 − k) C_ω + k C_a) = C_ω R(m, β)` with `β = atan2(k sin α, 1 − k + k cos α)`, because
//! `(1 − k) I + k R(m, α)` acts on the plane normal to `m` as the complex number
//! `1 − k + k e^{iα}`. Here `C_a` is the accelerometer DCM whose heading is the gyro DCM's in the
//! sense of the smallest tilt: `R(m, α)` is the shortest rotation from the measured up
//! direction to the estimated one. No matrix is blended and none needs re-orthonormalising (a
//! Björck step every 256 samples removes the roundoff), which makes the update cheap.
//!
//! The seed's gain is `k = 0.05` **per step**, so its meaning depends on the sample rate; a time
//! constant `τ` gives `k = h / (τ + h)`, the same filter at 50 Hz and at 1 kHz.
//! The filter starts by aligning to the mean specific force of the first `alignment_s` seconds.
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::accel_dcm::{dcm_from_accel, MIN_SPECIFIC_FORCE_M_S2};
use crate::alignment::Alignment;
use crate::filter::{accel_saturated, reject_sample, Filter, FilterStatus, UpdateOutcome};
use crate::poisson::{Integrator, IntegratorKind, PoissonIntegrator};
use crate::rotation::{
    dcm_from_rotation_vector, orthonormalise_step, quaternion_from_dcm, rodrigues_coefficients,
};
use crate::sample::ImuSample;

/// The blend gain of eq. (5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Gain {
    /// `k` per step, in [0, 1] (the seed: 0.05).
    PerStep(f64),
    /// A time constant in seconds: `k = h / (τ + h)` for a step `h`.
    TimeConstant {
        /// τ, s (> 0).
        tau_s: f64,
    },
}

impl Gain {
    /// The per-step gain for a step of `dt_s` seconds.
    #[inline]
    pub fn per_step(&self, dt_s: f64) -> f64 {
        match *self {
            Gain::PerStep(k) => k,
            Gain::TimeConstant { tau_s } => dt_s / (tau_s + dt_s),
        }
    }
}

/// Settings of the complementary filter. Defaults are the seed's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComplementaryParams {
    /// Blend gain; default `k = 0.05` per step (seed).
    pub gain: Gain,
    /// Poisson integrator; default [`IntegratorKind::Exponential`].
    pub integrator: IntegratorKind,
    /// Initial alignment window, s; default 0.5.
    pub alignment_s: f64,
    /// Accelerometer full scale per axis, m/s²: a sample at or beyond it is not used (the step
    /// is the gyro's alone; default infinite = unknown).
    pub accel_saturation_m_s2: f64,
    /// Re-orthonormalise the blended DCM each step; default on. Off shows eq. (5) literally.
    pub reorthonormalise: bool,
}

impl Default for ComplementaryParams {
    fn default() -> Self {
        Self {
            gain: Gain::PerStep(0.05),
            integrator: IntegratorKind::Exponential,
            alignment_s: 0.5,
            accel_saturation_m_s2: f64::INFINITY,
            reorthonormalise: true,
        }
    }
}

/// The complementary DCM filter; its state is the DCM `C_level_from_body`.
#[derive(Debug, Clone)]
pub struct Complementary {
    params: ComplementaryParams,
    c_level_from_body: Matrix3<f64>,
    integrator: Integrator,
    alignment: Alignment,
    status: FilterStatus,
    steps: u64,
    gain_cache: (f64, f64),
}

impl Complementary {
    /// A filter with the given settings, not yet aligned.
    pub fn new(params: ComplementaryParams) -> Self {
        Self {
            params,
            c_level_from_body: Matrix3::identity(),
            integrator: params.integrator.build(),
            alignment: Alignment::new(params.alignment_s),
            status: FilterStatus::default(),
            steps: 0,
            gain_cache: (f64::NAN, 0.0),
        }
    }

    /// The settings.
    pub fn params(&self) -> &ComplementaryParams {
        &self.params
    }

    /// The state, `C_level_from_body`.
    pub fn dcm(&self) -> &Matrix3<f64> {
        &self.c_level_from_body
    }

    /// Start from a known attitude instead of aligning (for the accuracy study and tests).
    pub fn set_dcm(&mut self, c_level_from_body: Matrix3<f64>) {
        self.c_level_from_body = c_level_from_body;
        self.status.initialising = false;
        self.alignment = Alignment::new(0.0);
        let _ = self.alignment.add(&nalgebra::Vector3::z(), 0.0);
    }
}

impl Complementary {
    /// The per-step gain for `dt_s`, cached: a time constant costs a division only when the
    /// sample time changes.
    #[inline]
    fn gain_for(&mut self, dt_s: f64) -> f64 {
        if !crate::lowpass::same_step(dt_s, self.gain_cache.0) {
            self.gain_cache = (dt_s, self.params.gain.per_step(dt_s));
        }
        self.gain_cache.1
    }

    /// The closed-form update for the exponential integrator (see the module docs).
    ///
    /// With `c = a × up_ω` (`|c| = |a| sin α`) and `d = a · up_ω` (`|a| cos α`), the blend angle
    /// is `β = atan2(k |c|, (1 − k)|a| + k d)` and the correction's rotation vector is
    /// `φ = c β / |c|`. Writing `g = k / ((1 − k)|a| + k d)`, `t = g |c|` is the tangent of `β`
    /// and `φ = c g atan(t)/t`: one square root (of `|a|²`, which depends on the input only) and
    /// one division, with `atan(t)/t` from its series when `t² < 0.01`.
    ///
    /// The correction is applied in the level frame, `C_ω R(φ) = R(C_ω φ) C_ω`, where everything
    /// comes from the specific force in level axes `f_n = C_ω a = C (R(ωh) a)`: `C_ω φ = (f_n ×
    /// e_z) g atan(t)/t` is horizontal, `d = f_n,z`, `|c|² = f_n,x² + f_n,y²`. `R(ωh) a` depends on
    /// the input only, so the chain from one state to the next is short.
    #[inline]
    fn update_exponential(&mut self, sample: &ImuSample, dt_s: f64) {
        let k = self.gain_for(dt_s);
        let r = dcm_from_rotation_vector(&(sample.gyro_rad_s * dt_s));
        let a = &sample.accel_m_s2;
        let na2 = a.norm_squared();
        let c_gyro = self.c_level_from_body * r;
        self.c_level_from_body = c_gyro;
        // (The sample is finite: `update` has checked.)
        if na2 > MIN_SPECIFIC_FORCE_M_S2 * MIN_SPECIFIC_FORCE_M_S2
            && !accel_saturated(a, self.params.accel_saturation_m_s2)
        {
            let f_n = c_gyro * a;
            let den = (1.0 - k) * libm::sqrt(na2) + k * f_n.z;
            let g = k / den;
            let t2 = g * g * (f_n.x * f_n.x + f_n.y * f_n.y);
            if den > 0.0 && t2 < 0.01 {
                let at = atan_over_t(t2);
                let s = g * at;
                // |ψ|² = s² |c|² = t² (atan(t)/t)²
                let rot = dcm_from_horizontal_rotation_vector(f_n.y * s, -f_n.x * s, t2 * at * at);
                self.c_level_from_body = rot * c_gyro;
            } else {
                self.large_correction(&c_gyro, a, na2, k);
            }
            self.status.accel_rejected = false;
            self.status.accel_weight = 1.0;
        } else {
            self.status.accel_rejected = true;
            self.status.accel_weight = 0.0;
        }
        self.steps += 1;
        if self.steps.is_multiple_of(256) && self.params.reorthonormalise {
            orthonormalise_step(&mut self.c_level_from_body);
        }
    }

    /// The blend when one step's correction is not small (a large gain, a large disagreement,
    /// upside down): the same formula with `atan2` in full.
    #[cold]
    fn large_correction(&mut self, c_gyro: &Matrix3<f64>, a: &Vector3<f64>, na2: f64, k: f64) {
        let u = a / libm::sqrt(na2);
        let up_g = Vector3::new(c_gyro[(2, 0)], c_gyro[(2, 1)], c_gyro[(2, 2)]);
        let axis = u.cross(&up_g); // |axis| = sin α
        let (sn, cs) = (axis.norm(), u.dot(&up_g));
        if sn > 1e-15 {
            let beta = libm::atan2(k * sn, 1.0 - k + k * cs);
            self.c_level_from_body = c_gyro * dcm_from_rotation_vector(&(axis * (beta / sn)));
        } else if cs < 0.0 && k > 0.5 {
            // Upside down with a dominant accelerometer: the blend's polar factor is the half turn.
            self.c_level_from_body =
                c_gyro * dcm_from_rotation_vector(&(orthogonal_unit(&u) * core::f64::consts::PI));
        }
    }
}

/// `atan(t)/t` as a function of `t²` for `t² < 0.01`, by its series: through `t⁴` when
/// `t² < 1e-6` (the usual one-step correction; the next term is below 2e-19), else through `t¹²`
/// (next term below 1e-14 relative; Estrin's scheme).
#[inline]
fn atan_over_t(t2: f64) -> f64 {
    let t4 = t2 * t2;
    if t2 < 1e-6 {
        return 1.0 - t2 * (1.0 / 3.0) + t4 * (1.0 / 5.0);
    }
    let t8 = t4 * t4;
    (1.0 - t2 * (1.0 / 3.0))
        + t4 * (1.0 / 5.0 - t2 * (1.0 / 7.0))
        + t8 * ((1.0 / 9.0 - t2 * (1.0 / 11.0)) + t4 * (1.0 / 13.0))
}

/// `exp([ψ×])` for a horizontal rotation vector `ψ = (x, y, 0)` with `t = x² + y²` given (Rodrigues, as
/// [`dcm_from_rotation_vector`]); below `θ² = 1e-6` the coefficients come from their series
/// through `θ⁴` (next terms below 1e-21).
#[inline]
fn dcm_from_horizontal_rotation_vector(x: f64, y: f64, t: f64) -> Matrix3<f64> {
    let (a, b) = if t < 1e-6 {
        (
            1.0 - t * (1.0 / 6.0) + t * t * (1.0 / 120.0),
            0.5 - t * (1.0 / 24.0) + t * t * (1.0 / 720.0),
        )
    } else {
        rodrigues_coefficients(t)
    };
    let d = 1.0 - b * t;
    let bxy = b * x * y;
    Matrix3::new(
        d + b * x * x,
        bxy,
        a * y,
        bxy,
        d + b * y * y,
        -a * x,
        -a * y,
        a * x,
        d,
    )
}

/// Some unit vector orthogonal to `u`.
fn orthogonal_unit(u: &Vector3<f64>) -> Vector3<f64> {
    let t = if u.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    u.cross(&t).normalize()
}

impl Default for Complementary {
    fn default() -> Self {
        Self::new(ComplementaryParams::default())
    }
}

impl Filter for Complementary {
    fn name(&self) -> &'static str {
        "complementary"
    }

    fn update(&mut self, sample: &ImuSample, dt_s: f64) -> UpdateOutcome {
        if let Some(skip) = reject_sample(sample, dt_s) {
            return skip;
        }
        if self.status.initialising {
            let done = self.alignment.add(&sample.accel_m_s2, dt_s);
            if let Some(c) = self.alignment.current() {
                self.c_level_from_body = c;
            }
            self.status.initialising = !done;
            self.integrator
                .step(&self.c_level_from_body, &sample.gyro_rad_s, 0.0);
            return UpdateOutcome::Applied;
        }
        if let Integrator::Exponential(_) = self.integrator {
            self.update_exponential(sample, dt_s);
            return UpdateOutcome::Applied;
        }
        let c_gyro = self
            .integrator
            .step(&self.c_level_from_body, &sample.gyro_rad_s, dt_s);
        let accel = if accel_saturated(&sample.accel_m_s2, self.params.accel_saturation_m_s2) {
            None
        } else {
            dcm_from_accel(&sample.accel_m_s2, &c_gyro)
        };
        let mut c = match accel {
            Some(c_accel) => {
                let k = self.params.gain.per_step(dt_s);
                self.status.accel_rejected = false;
                self.status.accel_weight = 1.0;
                c_gyro * (1.0 - k) + c_accel * k
            }
            None => {
                self.status.accel_rejected = true;
                self.status.accel_weight = 0.0;
                c_gyro
            }
        };
        if self.params.reorthonormalise && !orthonormalise_step(&mut c) {
            // Degenerate blend (cannot happen for k in [0, 1) and rotation inputs): keep the gyro.
            c = c_gyro;
        }
        self.c_level_from_body = c;
        UpdateOutcome::Applied
    }

    fn attitude(&self) -> UnitQuaternion<f64> {
        quaternion_from_dcm(&self.c_level_from_body)
    }

    fn status(&self) -> FilterStatus {
        self.status
    }

    fn reset(&mut self) {
        *self = Self::new(self.params);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::angles::EulerZyx;
    use crate::rotation::{orthogonality_error, up_in_body};
    use nalgebra::Vector3;

    #[test]
    fn aligns_to_a_static_tilt() {
        let truth = EulerZyx::new(0.2, -0.3, 0.0).to_dcm();
        let s = ImuSample::new(Vector3::zeros(), up_in_body(&truth) * 9.81);
        let mut f = Complementary::default();
        for i in 0..200 {
            f.update(&s, if i == 0 { 0.0 } else { 0.01 });
        }
        assert!(!f.status().initialising);
        let a = EulerZyx::from_quaternion(&f.attitude());
        assert!((a.roll_rad - 0.2).abs() < 1e-12 && (a.pitch_rad + 0.3).abs() < 1e-12);
    }

    /// From a level start, a step to a tilted accelerometer is followed with time constant τ.
    #[test]
    fn follows_a_tilt_step_with_the_stated_time_constant() {
        for (tau_s, dt_s) in [(1.0, 0.01), (0.5, 0.001), (3.0, 1.0 / 285.714)] {
            let mut f = Complementary::new(ComplementaryParams {
                gain: Gain::TimeConstant { tau_s },
                ..Default::default()
            });
            f.set_dcm(Matrix3::identity());
            let tilt = 0.05; // rad: small enough for the blend to be linear
            let s = ImuSample::new(
                Vector3::zeros(),
                up_in_body(&EulerZyx::new(tilt, 0.0, 0.0).to_dcm()) * 9.81,
            );
            let mut t = 0.0;
            let target = tilt * (1.0 - libm::exp(-1.0));
            while EulerZyx::from_quaternion(&f.attitude()).roll_rad < target {
                f.update(&s, dt_s);
                t += dt_s;
            }
            assert!(
                (t - tau_s).abs() <= 0.05 * tau_s,
                "τ = {tau_s} s at h = {dt_s}: reached 63 % after {t} s"
            );
        }
    }

    /// The closed form equals the literal eq. (5): blend the matrices, take the polar factor.
    #[test]
    fn closed_form_blend_equals_the_matrix_blend_and_polar_factor() {
        use crate::rotation::{dcm_from_rotation_vector, orthonormalise};
        for (tilt, k) in [(0.3, 0.05), (2.0, 0.5), (0.001, 0.9), (1.2, 0.3)] {
            let c0 = EulerZyx::new(0.4, -0.7, 1.1).to_dcm();
            let w = Vector3::new(0.3, -0.2, 0.5);
            let h = 0.01;
            let c_g = c0 * dcm_from_rotation_vector(&(w * h));
            let up_g = up_in_body(&c_g);
            // A measured up direction `tilt` rad away from the estimate.
            let m = up_g.cross(&Vector3::new(0.2, 0.9, -0.1)).normalize();
            let u = dcm_from_rotation_vector(&(m * tilt)) * up_g;
            // C_a = C_g R(u → up_g): pitch and roll from u, the gyro's heading (smallest tilt).
            let r = nalgebra::Rotation3::rotation_between(&u, &up_g)
                .unwrap()
                .into_inner();
            let c_a = c_g * r;
            assert!((up_in_body(&c_a) - u).amax() < 1e-12);
            let mut literal = c_g * (1.0 - k) + c_a * k;
            assert!(orthonormalise(&mut literal));
            let mut f = Complementary::new(ComplementaryParams {
                gain: Gain::PerStep(k),
                ..Default::default()
            });
            f.set_dcm(c0);
            f.update(&ImuSample::new(w, u * 9.81), h);
            assert!(
                (f.dcm() - literal).amax() < 1e-12,
                "tilt {tilt}, k {k}: {:e}",
                (f.dcm() - literal).amax()
            );
        }
    }

    #[test]
    fn per_step_gain_k_is_what_the_seed_says() {
        // k = 0.05 per step: after one step 5 % of a small tilt is taken up.
        let mut f = Complementary::default();
        f.set_dcm(Matrix3::identity());
        let s = ImuSample::new(
            Vector3::zeros(),
            up_in_body(&EulerZyx::new(1e-4, 0.0, 0.0).to_dcm()) * 9.81,
        );
        f.update(&s, 0.02);
        let roll = EulerZyx::from_quaternion(&f.attitude()).roll_rad;
        assert!((roll / 1e-4 - 0.05).abs() < 1e-6, "{roll}");
    }

    #[test]
    fn nan_and_bad_dt_hold_the_state() {
        let mut f = Complementary::default();
        let good = ImuSample::new(Vector3::new(0.1, 0.0, 0.0), Vector3::new(0.0, 0.0, 9.81));
        for _ in 0..100 {
            f.update(&good, 0.01);
        }
        let before = f.attitude();
        let nan = ImuSample::new(Vector3::new(f64::NAN, 0.0, 0.0), good.accel_m_s2);
        assert_eq!(f.update(&nan, 0.01), UpdateOutcome::SkippedNonFinite);
        assert_eq!(f.update(&good, -0.01), UpdateOutcome::SkippedBadDt);
        assert_eq!(f.update(&good, f64::INFINITY), UpdateOutcome::SkippedBadDt);
        assert_eq!(f.attitude(), before);
        // Free fall: the accelerometer is rejected, the gyro carries on.
        let fall = ImuSample::new(good.gyro_rad_s, Vector3::zeros());
        assert_eq!(f.update(&fall, 0.01), UpdateOutcome::Applied);
        assert!(f.status().accel_rejected);
        assert!(orthogonality_error(f.dcm()) < 1e-14);
    }
}

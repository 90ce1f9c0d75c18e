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
//! direction to the estimated one. No matrix is blended: both steps are rotations, so the state
//! is held as the unit quaternion of `C` (the same rotation; `dcm()` gives the matrix), a Newton
//! step every 16 samples keeps it unit, and the update is cheap.
//!
//! The seed's gain is `k = 0.05` **per step**, so its meaning depends on the sample rate; a time
//! constant `τ` gives `k = h / (τ + h)`, the same filter at 50 Hz and at 1 kHz.
//! The filter starts by aligning to the mean specific force of the first `alignment_s` seconds.
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

use crate::accel_dcm::{dcm_from_accel, MIN_SPECIFIC_FORCE_M_S2};
use crate::alignment::Alignment;
use crate::filters::{
    accel_saturated, reject_sample, Filter, FilterStatus, Restorable, UpdateOutcome,
};
use crate::metrics::up_in_body_from_quaternion;
use crate::param_table::{Param, ParamError, ParamTable};
use crate::poisson::{Integrator, IntegratorKind, PoissonIntegrator};
use crate::rotation::{
    dcm_from_quaternion, orthonormalise_step, product_unit, quaternion_from_dcm,
    quaternion_from_rotation_vector, rotate,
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

/// The parameters of `gyro-only` (the complementary filter at `k = 0`): the alignment alone.
pub const GYRO_ONLY_PARAMS: &[Param] = &[ALIGNMENT_PARAM];

const ALIGNMENT_PARAM: Param = Param::new("alignment_s", "initial alignment window, s");

/// `k` and `tau_s` both name the gain: `tau_s > 0` overrides `k` (`k = dt/(tau + dt)`), so `k`
/// set while a time constant is in force is ignored, and `tau_s = 0` leaves the per-step gain.
impl ParamTable for ComplementaryParams {
    const PARAMS: &'static [Param] = &[
        Param::new("k", "gain per step, 0 ≤ k < 1 (the seed's)").at_most(1.0, true),
        Param::new("tau_s", "time constant, s (> 0 overrides k: k = dt/(tau + dt))"),
        ALIGNMENT_PARAM,
        Param::new(
            "accel_saturation_m_s2",
            "accelerometer full scale per axis, m/s²: samples at or beyond it are not used (inf: unknown)",
        ),
    ];

    fn get(&self, name: &str) -> Option<f64> {
        match (name, self.gain) {
            ("k", Gain::PerStep(k)) => Some(k),
            ("k", Gain::TimeConstant { .. }) => Some(f64::NAN),
            ("tau_s", Gain::TimeConstant { tau_s }) => Some(tau_s),
            ("tau_s", Gain::PerStep(_)) => Some(0.0),
            ("alignment_s", _) => Some(self.alignment_s),
            ("accel_saturation_m_s2", _) => Some(self.accel_saturation_m_s2),
            _ => None,
        }
    }

    fn set(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        let value = Self::param(name).ok_or(ParamError::Unknown)?.check(value)?;
        match name {
            "k" => {
                if let Gain::PerStep(_) = self.gain {
                    self.gain = Gain::PerStep(value);
                }
            }
            "tau_s" if value > 0.0 => self.gain = Gain::TimeConstant { tau_s: value },
            "tau_s" => {}
            "alignment_s" => self.alignment_s = value,
            "accel_saturation_m_s2" => self.accel_saturation_m_s2 = value,
            _ => return Err(ParamError::Unknown),
        }
        Ok(())
    }
}

/// Everything of the complementary filter that evolves: the DCM `C_level_from_body` (held as the
/// unit quaternion of the same rotation with the exponential integrator, whose steps are
/// rotations: the same filter, with cheaper products and no re-orthonormalisation).
#[derive(Debug, Clone, Copy)]
pub struct ComplementaryState {
    /// The attitude with the DCM integrators.
    pub c_level_from_body: Matrix3<f64>,
    /// The attitude with the exponential integrator.
    pub q_level_from_body: UnitQuaternion<f64>,
    /// Updates since the alignment (for the re-orthonormalisation interval).
    pub steps: u32,
    /// The Poisson integrator with what it keeps of the last step.
    pub integrator: Integrator,
    /// The initial alignment (mean accelerometer).
    pub alignment: Alignment,
    /// The flags of the last update.
    pub status: FilterStatus,
}

/// The complementary DCM filter (eqs. 3–5).
#[derive(Debug, Clone)]
pub struct Complementary {
    params: ComplementaryParams,
    /// Whether the integrator is the exponential one (the state is then the quaternion).
    exponential: bool,
    state: ComplementaryState,
    /// The last step's `(dt, gain per step)`, derived from the settings.
    gain_cache: (f64, f64),
}

impl Complementary {
    /// A filter with the given settings, not yet aligned.
    pub fn new(params: ComplementaryParams) -> Self {
        Self {
            params,
            exponential: params.integrator == IntegratorKind::Exponential,
            state: ComplementaryState {
                c_level_from_body: Matrix3::identity(),
                q_level_from_body: UnitQuaternion::identity(),
                steps: 0,
                integrator: params.integrator.build(),
                alignment: Alignment::new(params.alignment_s),
                status: FilterStatus::default(),
            },
            gain_cache: (f64::NAN, 0.0),
        }
    }

    /// The settings.
    pub fn params(&self) -> &ComplementaryParams {
        &self.params
    }

    /// The state, `C_level_from_body`.
    pub fn dcm(&self) -> Matrix3<f64> {
        if self.exponential {
            dcm_from_quaternion(&self.state.q_level_from_body)
        } else {
            self.state.c_level_from_body
        }
    }

    /// Start from a known attitude instead of aligning (for the accuracy study and tests).
    pub fn set_dcm(&mut self, c_level_from_body: Matrix3<f64>) {
        self.state.c_level_from_body = c_level_from_body;
        self.state.q_level_from_body = quaternion_from_dcm(&c_level_from_body);
        self.state.status.initialising = false;
        self.state.alignment = Alignment::new(0.0);
        let _ = self.state.alignment.add(&nalgebra::Vector3::z(), 0.0);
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
    /// comes from the specific force in level axes `f_n = C_ω a`: `C_ω φ = (f_n × e_z) g atan(t)/t`
    /// is horizontal, `d = f_n,z`, `|c|² = f_n,x² + f_n,y²`.
    #[inline]
    fn update_exponential(&mut self, sample: &ImuSample, dt_s: f64) {
        let k = self.gain_for(dt_s);
        let q = self.state.q_level_from_body;
        let dq = quaternion_from_rotation_vector(&(sample.gyro_rad_s * dt_s));
        // Products of unit quaternions stay unit to roundoff: renormalised every 16 steps.
        let q_gyro = UnitQuaternion::new_unchecked(*q.quaternion() * *dq.quaternion());
        self.state.q_level_from_body = q_gyro;
        let a = &sample.accel_m_s2;
        let na2 = a.norm_squared();
        // (The sample is finite: `update` has checked.)
        if na2 > MIN_SPECIFIC_FORCE_M_S2 * MIN_SPECIFIC_FORCE_M_S2
            && !accel_saturated(a, self.params.accel_saturation_m_s2)
        {
            // C_ω a = C (R(ωh) a): the inner rotation needs the input only.
            let f_n = rotate(&q, &rotate(&dq, a));
            let den = (1.0 - k) * libm::sqrt(na2) + k * f_n.z;
            let g = k / den;
            let t2 = g * g * (f_n.x * f_n.x + f_n.y * f_n.y);
            if den > 0.0 && t2 < 1e-6 {
                // The correction ψ = s (f_n,y, −f_n,x, 0), |ψ|² = β² = t² (atan(t)/t)², as the
                // quaternion [cos(β/2), sin(β/2) ψ/β] by its series (next terms below 1e-22).
                let at = atan_over_t(t2);
                let sc = g * at;
                let b2 = t2 * at * at;
                let cw = 1.0 - b2 * (1.0 / 8.0) + b2 * b2 * (1.0 / 384.0);
                let cs = sc * (0.5 - b2 * (1.0 / 48.0) + b2 * b2 * (1.0 / 3840.0));
                let (cx, cy) = (f_n.y * cs, -f_n.x * cs);
                // [cw, cx, cy, 0] ⊗ q_gyro, written out.
                let (w, x, y, z) = (q_gyro.w, q_gyro.i, q_gyro.j, q_gyro.k);
                self.state.q_level_from_body = UnitQuaternion::new_unchecked(Quaternion::new(
                    cw * w - cx * x - cy * y,
                    cw * x + cx * w + cy * z,
                    cw * y - cx * z + cy * w,
                    cw * z + cx * y - cy * x,
                ));
            } else if den > 0.0 && t2 < 0.01 {
                let s = g * atan_over_t(t2);
                let corr =
                    quaternion_from_rotation_vector(&Vector3::new(f_n.y * s, -f_n.x * s, 0.0));
                self.state.q_level_from_body = product_unit(&corr, &q_gyro);
            } else {
                self.large_correction(&q_gyro, a, na2, k);
            }
            self.state.status.accel_rejected = false;
            self.state.status.accel_weight = 1.0;
        } else {
            self.state.status.accel_rejected = true;
            self.state.status.accel_weight = 0.0;
        }
        self.state.steps = self.state.steps.wrapping_add(1);
        if self.state.steps.is_multiple_of(16) {
            self.state.q_level_from_body =
                product_unit(&self.state.q_level_from_body, &UnitQuaternion::identity());
        }
    }

    /// The blend when one step's correction is not small (a large gain, a large disagreement,
    /// upside down): the same formula with `atan2` in full.
    #[cold]
    fn large_correction(
        &mut self,
        q_gyro: &UnitQuaternion<f64>,
        a: &Vector3<f64>,
        na2: f64,
        k: f64,
    ) {
        let u = a / libm::sqrt(na2);
        let up_g = up_in_body_from_quaternion(q_gyro);
        let axis = u.cross(&up_g); // |axis| = sin α
        let (sn, cs) = (axis.norm(), u.dot(&up_g));
        if sn > 1e-15 {
            let beta = libm::atan2(k * sn, 1.0 - k + k * cs);
            let r = quaternion_from_rotation_vector(&(axis * (beta / sn)));
            self.state.q_level_from_body = product_unit(q_gyro, &r);
        } else if cs < 0.0 && k > 0.5 {
            // Upside down with a dominant accelerometer: the blend's polar factor is the half turn.
            let r = quaternion_from_rotation_vector(&(orthogonal_unit(&u) * core::f64::consts::PI));
            self.state.q_level_from_body = product_unit(q_gyro, &r);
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

impl Restorable for Complementary {
    type State = ComplementaryState;
    fn state(&self) -> &ComplementaryState {
        &self.state
    }
    fn restore(&mut self, state: ComplementaryState) {
        self.state = state;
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
        if self.state.status.initialising {
            let (done, c) = self.state.alignment.step_dcm(&sample.accel_m_s2, dt_s);
            if let Some(c) = c {
                self.state.c_level_from_body = c;
                if self.exponential {
                    self.state.q_level_from_body = quaternion_from_dcm(&c);
                }
            }
            self.state.status.initialising = !done;
            self.state
                .integrator
                .step(&self.state.c_level_from_body, &sample.gyro_rad_s, 0.0);
            return UpdateOutcome::Applied;
        }
        if self.exponential {
            self.update_exponential(sample, dt_s);
            return UpdateOutcome::Applied;
        }
        let c_gyro =
            self.state
                .integrator
                .step(&self.state.c_level_from_body, &sample.gyro_rad_s, dt_s);
        let accel = if accel_saturated(&sample.accel_m_s2, self.params.accel_saturation_m_s2) {
            None
        } else {
            dcm_from_accel(&sample.accel_m_s2, &c_gyro)
        };
        let mut c = match accel {
            Some(c_accel) => {
                let k = self.params.gain.per_step(dt_s);
                self.state.status.accel_rejected = false;
                self.state.status.accel_weight = 1.0;
                c_gyro * (1.0 - k) + c_accel * k
            }
            None => {
                self.state.status.accel_rejected = true;
                self.state.status.accel_weight = 0.0;
                c_gyro
            }
        };
        if self.params.reorthonormalise && !orthonormalise_step(&mut c) {
            // Degenerate blend (cannot happen for k in [0, 1) and rotation inputs): keep the gyro.
            c = c_gyro;
        }
        self.state.c_level_from_body = c;
        UpdateOutcome::Applied
    }

    fn attitude(&self) -> UnitQuaternion<f64> {
        if self.exponential {
            self.state.q_level_from_body
        } else {
            quaternion_from_dcm(&self.state.c_level_from_body)
        }
    }

    fn status(&self) -> FilterStatus {
        self.state.status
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
        // Large corrections, then small ones (the series branches: t² below 1e-6 and below 0.01).
        for (tilt, k) in [
            (0.3, 0.05),
            (2.0, 0.5),
            (0.001, 0.9),
            (1.2, 0.3),
            (0.01, 0.001),
            (0.02, 0.04),
            (0.05, 0.0117),
            (0.2, 0.3),
        ] {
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
        let e = orthogonality_error(&f.dcm());
        assert!(e < 1e-14, "{e:e}");
    }
}

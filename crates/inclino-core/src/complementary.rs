//! The seed's complementary DCM filter, eqs. (3)–(5).
//!
//! Per sample:
//! 1. `C_ω = step(C, ω, h)` — Poisson integration of eq. (3) (integrator selectable);
//! 2. `C_a` — pitch and roll from the specific force, yaw of `C_ω` ([`dcm_from_accel`]);
//! 3. `C_out = (1 − k) C_ω + k C_a` — eq. (5), re-orthonormalised to the nearest rotation and
//!    fed back as `C` for the next sample (the seed leaves both open; this is our reading).
//!
//! The seed's gain is `k = 0.05` **per step**, so its meaning depends on the sample rate; a time
//! constant `τ` gives `k = h / (τ + h)`, the same filter at 50 Hz and at 1 kHz.
//! The filter starts by aligning to the mean specific force of the first `alignment_s` seconds.
use nalgebra::{Matrix3, UnitQuaternion};

use crate::accel_dcm::dcm_from_accel;
use crate::alignment::Alignment;
use crate::filter::{reject_sample, Filter, FilterStatus, UpdateOutcome};
use crate::poisson::{Integrator, IntegratorKind, PoissonIntegrator};
use crate::rotation::{orthonormalise, quaternion_from_dcm};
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
    /// Re-orthonormalise the blended DCM each step; default on. Off shows eq. (5) literally.
    pub reorthonormalise: bool,
}

impl Default for ComplementaryParams {
    fn default() -> Self {
        Self {
            gain: Gain::PerStep(0.05),
            integrator: IntegratorKind::Exponential,
            alignment_s: 0.5,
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
        let c_gyro = self
            .integrator
            .step(&self.c_level_from_body, &sample.gyro_rad_s, dt_s);
        let mut c = match dcm_from_accel(&sample.accel_m_s2, &c_gyro) {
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
        if self.params.reorthonormalise && !orthonormalise(&mut c) {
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

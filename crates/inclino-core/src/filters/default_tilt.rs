//! `DefaultTilt`, the project's default filter: tilt from the accelerometer low-passed in an
//! almost-inertial frame, with gyro-bias estimation at rest and in motion.
//!
//! ## The physics
//! The accelerometer measures `f = a − g` in body axes. Expressed in an inertial frame, gravity
//! is constant while the linear acceleration integrates to a change of velocity — bounded for any
//! vehicle or hand-held motion. So a low-pass filter of `f` *in an inertial frame* keeps gravity
//! and removes the acceleration, however large, whereas low-pass filtering (or normalising) `f`
//! in the body frame mixes the two as the body turns. The gyro gives such a frame for free: the
//! strapdown attitude `q_gyr` (body → I) drifts only with the gyro bias, slowly.
//!
//! Per sample (after Laidig & Seel's VQF, written from the physics above):
//! 1. strapdown: `q_gyr ← q_gyr ⊗ exp((ω − b) h)` (exact exponential);
//! 2. `f_I = R(q_gyr) f`, second-order Butterworth low-pass of time constant `tau_acc_s` → `f̄_I`;
//! 3. `f_E = R(q_inc) f̄_I`; the rotation `δ` (horizontal axis) that turns `f_E` onto the vertical is
//!    applied in full to the inclination correction, `q_inc ← δ ⊗ q_inc`;
//! 4. output `q = q_inc ⊗ q_gyr` (body → level; heading is whatever the gyro integrated);
//! 5. gyro bias: at rest (gyro and accelerometer steady for `rest_min_s`) `b` follows the mean
//!    gyro with time constant `rest_bias_tau_s`; in motion the correction rate `δ/h` *is* the
//!    horizontal part of the bias error (in steady state the accelerometer loop cancels exactly the
//!    drift the bias error causes), so `b ← b − (h/motion_bias_tau_s) R(q)ᵀ δ / h`, clipped to
//!    `bias_clip_deg_s`.
//!
//! Health: `initialising` for the first `tau_acc_s`, `at_rest`, `accel_rejected` when a sample
//! is not finite or saturated (the low-pass then holds its input). Confidence: a 1σ tilt
//! uncertainty per angle from the gyro noise over `tau_acc_s`, the bias uncertainty (which rest
//! and motion estimation shrink and time grows), the accelerometer noise and its bias floor, and
//! the recent size of the corrections (what the accelerometer had to fix).
use nalgebra::{UnitQuaternion, Vector3};

use crate::alignment::Alignment;
use crate::bias_thermal_walk::BiasThermalWalk;
use crate::filters::{
    accel_saturated, reject_sample, BiasEstimating, Filter, FilterStatus, Restorable, SpeedAided,
    TimeReversible, UpdateOutcome,
};
use crate::lost_samples::{LostSamples, StepKind};
use crate::lowpass::GyroFrameLowPass;
use crate::param_table::Param;
use crate::rest_detector::RestDetector;
use crate::rotation::{product_unit, quaternion_from_rotation_vector, rotate, rotate_back};
use crate::sample::ImuSample;
use crate::sq;
use crate::STANDARD_GRAVITY_M_S2;

/// Settings, in human units, with the defaults tuned once on the BROAD development trials.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DefaultTiltParams {
    /// Time constant of the inertial-frame accelerometer low-pass, s (default 2.5).
    pub tau_acc_s: f64,
    /// Time constant of the bias estimate at rest, s (default 3).
    pub rest_bias_tau_s: f64,
    /// Time constant of the bias estimate in motion, s (default 100; 0 turns it off).
    pub motion_bias_tau_s: f64,
    /// Rest detection: largest deviation of the gyro from its 0.5 s mean, °/s (default 2).
    pub rest_gyro_deg_s: f64,
    /// Rest detection: largest deviation of the accelerometer from its 0.5 s mean, m/s² (0.5).
    pub rest_accel_m_s2: f64,
    /// Rest detection: how long both must hold, s (default 1.5).
    pub rest_min_s: f64,
    /// Largest bias magnitude per axis accepted, °/s (default 2).
    pub bias_clip_deg_s: f64,
    /// The gyro bias's random walk over the die temperature, °/s/√°C (default 0.05; see
    /// [`crate::bias_thermal_walk`]): where the filter is told the temperature, the bias's
    /// variance (and so the reported 1σ) grows as it moves; 0: never.
    pub bias_thermal_walk_deg_s_rt_c: f64,
    /// Initial alignment window (mean accelerometer), s (default 0.5).
    pub alignment_s: f64,
    /// Accelerometer saturation per axis, m/s² (samples at or above are rejected; default
    /// infinite = unknown).
    pub accel_saturation_m_s2: f64,
    /// Gyro white-noise density used for the confidence, °/s/√Hz (default 0.005, MPU6050).
    pub gyro_noise_deg_s_rt_hz: f64,
    /// Accelerometer bias floor used for the confidence, m/s² (default 0.02).
    pub accel_bias_floor_m_s2: f64,
    /// Speed along body X, m/s, when the caller provides it (see [`DefaultTilt::set_speed`]).
    pub use_speed: bool,
    /// Group delay of the gyro relative to the accelerometer and the true motion, s: the rate
    /// used for a step is extrapolated by this much, `ω + d (ω − ω_prev)/h` (default 2 ms,
    /// tuned on the BROAD development trials; an MPU6050's DLPF has its own, 0 for DLPF off).
    pub gyro_delay_s: f64,
}

impl Default for DefaultTiltParams {
    fn default() -> Self {
        Self {
            tau_acc_s: 2.5,
            rest_bias_tau_s: 3.0,
            motion_bias_tau_s: 100.0,
            rest_gyro_deg_s: 2.0,
            rest_accel_m_s2: 0.5,
            rest_min_s: 1.5,
            bias_clip_deg_s: 2.0,
            bias_thermal_walk_deg_s_rt_c: 0.05,
            alignment_s: 0.5,
            accel_saturation_m_s2: f64::INFINITY,
            gyro_noise_deg_s_rt_hz: 0.005,
            accel_bias_floor_m_s2: 0.02,
            use_speed: true,
            gyro_delay_s: 0.002,
        }
    }
}

/// Everything that evolves, inspectable.
#[derive(Debug, Clone, Copy)]
pub struct DefaultTiltState {
    /// Strapdown attitude, body → almost-inertial frame I.
    pub q_gyr: UnitQuaternion<f64>,
    /// Inclination correction, I → level.
    pub q_inc: UnitQuaternion<f64>,
    /// Gyro bias estimate, rad/s.
    pub bias_rad_s: Vector3<f64>,
    /// Variance of the bias estimate per body axis, (rad/s)².
    pub bias_var: Vector3<f64>,
    /// Time at rest so far, s.
    pub rest_time_s: f64,
    /// Time since the start, s.
    pub time_s: f64,
    /// Mean-square correction rate (rad/s)², smoothed over `tau_acc_s`.
    pub correction_mean_square: f64,
    /// Variance of the initial alignment error still present, rad² (decays with `tau_acc_s`).
    pub alignment_var: f64,
    /// The initial alignment (mean accelerometer).
    pub alignment: Alignment,
    /// Whether the alignment is done.
    pub aligned: bool,
    /// The accelerometer's low-pass, in the frame I.
    pub acc_lp: GyroFrameLowPass,
    /// The rest detector.
    pub rest: RestDetector,
    /// The speed input of this sample and the previous one, m/s (signed by the time direction).
    pub speed_m_s: Option<(f64, f64)>,
    /// The flags of the last update.
    pub status: FilterStatus,
    /// The usual sample interval and the previous sample's rate (for the gyro delay's
    /// extrapolation, and the samples lost on the line).
    pub lost_samples: LostSamples,
    /// +1 forward in time, −1 in the offline smoother's backward pass.
    pub time_sign: f64,
    /// Bias corrections summed since the last bias update, rad/s, and their count.
    pub pending_corr: (Vector3<f64>, u32),
    /// The die temperature's part of the bias's uncertainty.
    pub thermal_walk: BiasThermalWalk,
}

/// The default filter.
#[derive(Debug, Clone)]
pub struct DefaultTilt {
    params: DefaultTiltParams,
    /// Derived from the settings and the sample time.
    coefficients: StepCoefficients,
    state: DefaultTiltState,
}

const INIT_BIAS_SIGMA_RAD_S: f64 = 0.5 * core::f64::consts::PI / 180.0;

impl DefaultTilt {
    /// A filter with the given settings.
    pub fn new(params: DefaultTiltParams) -> Self {
        Self {
            params,
            state: DefaultTiltState {
                q_gyr: UnitQuaternion::identity(),
                q_inc: UnitQuaternion::identity(),
                bias_rad_s: Vector3::zeros(),
                bias_var: Vector3::repeat(INIT_BIAS_SIGMA_RAD_S * INIT_BIAS_SIGMA_RAD_S),
                rest_time_s: 0.0,
                time_s: 0.0,
                correction_mean_square: 0.0,
                alignment_var: 0.0,
                alignment: Alignment::new(params.alignment_s),
                aligned: false,
                acc_lp: GyroFrameLowPass::new(params.tau_acc_s),
                rest: RestDetector::new(
                    params.rest_gyro_deg_s,
                    params.rest_accel_m_s2,
                    params.rest_min_s,
                ),
                speed_m_s: None,
                status: FilterStatus::default(),
                lost_samples: LostSamples::default(),
                time_sign: 1.0,
                pending_corr: (Vector3::zeros(), 0),
                thermal_walk: BiasThermalWalk::default(),
            },
            coefficients: StepCoefficients::empty(),
        }
    }

    /// The settings.
    pub fn params(&self) -> &DefaultTiltParams {
        &self.params
    }

    /// Start with a known gyro bias (rad/s), e.g. from a previous run or the other pass of the
    /// offline smoother, with its 1σ uncertainty.
    pub fn set_bias(&mut self, bias_rad_s: Vector3<f64>, sigma_rad_s: f64) {
        self.state.bias_rad_s = bias_rad_s;
        self.state.bias_var = Vector3::repeat(sigma_rad_s * sigma_rad_s);
    }

    /// Tell the filter the vehicle's speed along body X (m/s) for the next sample: the
    /// longitudinal (`dv/dt`) and centripetal (`ω × v`) accelerations are then removed from the
    /// specific force before it is used. (Played backwards, in the offline smoother's second
    /// pass, the body moves along −X: the input is negated, as in the vehicle filter.)
    pub fn set_speed(&mut self, speed_m_s: f64) {
        if crate::sample::plausible_speed(speed_m_s) && self.params.use_speed {
            let speed_m_s = self.state.time_sign * speed_m_s;
            let prev = self.state.speed_m_s.map_or(speed_m_s, |(v, _)| v);
            self.state.speed_m_s = Some((speed_m_s, prev));
        }
    }

    #[inline(always)]
    fn update_rest(&mut self, s: &ImuSample, dt: f64) -> bool {
        let at_rest = self.state.rest.update(&s.gyro_rad_s, &s.accel_m_s2, dt);
        self.state.rest_time_s = self.state.rest.steady_s();
        at_rest
    }
}

impl Default for DefaultTilt {
    fn default() -> Self {
        Self::new(DefaultTiltParams::default())
    }
}

/// The rotation that turns the direction of `f` (norm `n > 0`, given) onto +z about a horizontal
/// axis, as a unit quaternion, and its rotation vector to first order (exact enough for the
/// small corrections of one step; a half turn when `f` points straight down).
///
/// The half-angle form `[n + f_z, f_y, −f_x, 0]` has norm² `(n + f_z)² + f_x² + f_y² = 2 n w`
/// with `w = n + f_z`, so with `r = 1/√(2 n w)` the quaternion is `r [w, f_y, −f_x, 0]` and the
/// first-order rotation vector `2 (f_y, −f_x)/w = 4 n r² (f_y, −f_x)`: two square roots (`n`
/// and this one) and a single division.
#[inline(always)]
fn tilt_correction(f: &Vector3<f64>, n: f64) -> (UnitQuaternion<f64>, Vector3<f64>) {
    let w = n + f.z;
    if w < 1e-12 * n {
        let v = Vector3::new(core::f64::consts::PI, 0.0, 0.0);
        return (quaternion_from_rotation_vector(&v), v);
    }
    let r = 1.0 / libm::sqrt(2.0 * n * w);
    let q = UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(w * r, f.y * r, -f.x * r, 0.0));
    let r4 = 4.0 * n * r * r;
    (q, Vector3::new(f.y * r4, -f.x * r4, 0.0))
}

/// [`tilt_correction`] for `f` within 45° of the vertical (`f_z > |f_h|`), the case of every
/// step once the filter has converged, without the norm: the quaternion `[2 f_z, f_y, −f_x, 0]`
/// normalised turns `f` by `2 atan(|f_h| / 2 f_z)` instead of `atan(|f_h| / f_z)`, the same to
/// first order (0.25 % less at 0.1 rad, which the next step makes up); one square root and one
/// division. The rotation vector is `2 q_vec`, first order like the general one.
#[inline(always)]
fn small_tilt_correction(f: &Vector3<f64>) -> (UnitQuaternion<f64>, Vector3<f64>) {
    let r = 1.0 / libm::sqrt(4.0 * f.z * f.z + f.x * f.x + f.y * f.y);
    let q = UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(
        2.0 * f.z * r,
        f.y * r,
        -f.x * r,
        0.0,
    ));
    let r2 = 2.0 * r;
    (q, Vector3::new(f.y * r2, -f.x * r2, 0.0))
}

/// The per-step coefficients, derived from the settings and the sample time, recomputed only
/// when the sample time changes (VQF's "coefficients").
#[derive(Debug, Clone, Copy)]
struct StepCoefficients {
    dt_s: f64,
    inv_dt: f64,
    lead: f64,
    k_motion: f64,
    k_confidence: f64,
    k_rest: f64,
    alignment_keep: f64,
    thermal_walk_rad_s_rt_c: f64,
}

impl StepCoefficients {
    const fn empty() -> Self {
        Self {
            dt_s: f64::NAN,
            inv_dt: 0.0,
            lead: 0.0,
            k_motion: 0.0,
            k_confidence: 0.0,
            k_rest: 0.0,
            alignment_keep: 1.0,
            thermal_walk_rad_s_rt_c: 0.0,
        }
    }

    #[inline]
    fn for_dt(&mut self, dt_s: f64, p: &DefaultTiltParams, time_sign: f64) -> &Self {
        if !crate::lowpass::same_step(dt_s, self.dt_s) {
            let inv_dt = if dt_s > 0.0 { 1.0 / dt_s } else { 0.0 };
            *self = Self {
                dt_s,
                inv_dt,
                lead: time_sign * p.gyro_delay_s * inv_dt,
                k_motion: if p.motion_bias_tau_s > 0.0 {
                    dt_s / p.motion_bias_tau_s
                } else {
                    0.0
                },
                k_confidence: (dt_s / p.tau_acc_s).min(1.0),
                k_rest: 1.0 - libm::exp(-dt_s / p.rest_bias_tau_s.max(1e-3)),
                alignment_keep: libm::exp(-2.0 * dt_s / p.tau_acc_s),
                thermal_walk_rad_s_rt_c: p.bias_thermal_walk_deg_s_rt_c.to_radians(),
            };
        }
        self
    }
}

/// Motion-bias updates are applied once per this many samples (see `update`).
const BIAS_DECIMATION: u32 = 4;

impl DefaultTilt {
    /// The confidence ingredients (square roots are taken when the status is asked for) and the
    /// health flags, at the end of every update.
    #[inline(always)]
    fn finish_status(
        &mut self,
        at_rest: bool,
        rejected: bool,
        corr_rate: &Vector3<f64>,
        co: &StepCoefficients,
    ) {
        let st = &mut self.state;
        st.correction_mean_square +=
            (corr_rate.norm_squared() - st.correction_mean_square) * co.k_confidence;
        // Decays to nothing within a minute; flushed to zero once negligible, before it reaches
        // the subnormal range, where `x · keep` rounds back to `x` and every later sample would
        // pay the processor's slow path for subnormal numbers (it made long logs 1.6× slower).
        st.alignment_var = if st.alignment_var > 1e-30 {
            st.alignment_var * co.alignment_keep
        } else {
            0.0
        };
        self.state.status.initialising = st.time_s < self.params.tau_acc_s;
        self.state.status.at_rest = at_rest;
        self.state.status.accel_rejected = rejected;
        self.state.status.accel_weight = if rejected { 0.0 } else { 1.0 };
    }
}

impl Filter for DefaultTilt {
    fn name(&self) -> &'static str {
        "default"
    }

    fn update(&mut self, sample: &ImuSample, dt_s: f64) -> UpdateOutcome {
        if let Some(skip) = reject_sample(sample, dt_s) {
            return skip;
        }
        let p = self.params;
        let rejected = accel_saturated(&sample.accel_m_s2, p.accel_saturation_m_s2);
        let st = &mut self.state;
        let prev = st.lost_samples.prev_gyro_rad_s.unwrap_or(sample.gyro_rad_s);
        let (step, rate) =
            st.lost_samples
                .step(dt_s, &sample.gyro_rad_s, &st.rest.mean_gyro_rad_s());
        if !st.aligned {
            let (done, q) = st.alignment.step(&sample.accel_m_s2, dt_s);
            if let Some(q) = q {
                st.q_gyr = q;
            }
            st.aligned = done;
            st.status.initialising = true;
            if done {
                // Aligning in motion mistakes acceleration for gravity: the error is about the
                // deviation of |f| from g, in radians, plus a 0.5° floor.
                let mean = st.alignment.mean_m_s2().unwrap_or(sample.accel_m_s2);
                let dev = (mean.norm() - STANDARD_GRAVITY_M_S2) / STANDARD_GRAVITY_M_S2;
                st.alignment_var = dev * dev
                    + sq(0.5f64.to_radians())
                    + if st.rest_time_s > 0.0 { 0.0 } else { 0.05 };
                let f_i = st.q_gyr * sample.accel_m_s2;
                st.acc_lp.reset_to(f_i, dt_s);
            }
            let _ = self.update_rest(sample, dt_s);
            return UpdateOutcome::Applied;
        }
        // 1. Strapdown with the bias removed and the gyro's delay compensated; over a gap
        //    (samples lost on the line) on the means before it, see `lost_samples`.
        let co = *self.coefficients.for_dt(dt_s, &p, self.state.time_sign);
        let gap = step == StepKind::Gap;
        let raw = if gap {
            rate
        } else {
            rate + (sample.gyro_rad_s - prev) * co.lead
        };
        let st = &mut self.state;
        st.time_s += dt_s;
        let thermal = st.thermal_walk.step(dt_s, co.thermal_walk_rad_s_rt_c);
        if thermal > 0.0 {
            st.bias_var += Vector3::repeat(thermal);
        }
        let w = raw - st.bias_rad_s;
        let dq = quaternion_from_rotation_vector(&(w * dt_s));
        st.q_gyr = product_unit(&st.q_gyr, &dq);
        // 2. Specific force in the almost-inertial frame, low-passed; a rejected sample repeats
        //    the last accepted one so the filter's memory of the acceleration stays balanced.
        let mut f_b = if gap {
            st.rest.mean_accel_m_s2()
        } else {
            sample.accel_m_s2
        };
        if let Some((v, v_prev)) = st.speed_m_s.take() {
            // Remove the vehicle's own acceleration: f = [v̇, v ω_z, −v ω_y] + g up.
            let v_dot = (v - v_prev) * co.inv_dt;
            f_b -= Vector3::new(v_dot, v * w.z, -v * w.y);
            st.speed_m_s = Some((v, v));
        }
        let q_gyr = st.q_gyr;
        let f_lp = st.acc_lp.step(rejected, || rotate(&q_gyr, &f_b), dt_s);
        // 3. Turn the filtered specific force onto the vertical.
        let f_e = rotate(&st.q_inc, &f_lp);
        let correction = if f_e.z > 0.0 && f_e.x * f_e.x + f_e.y * f_e.y < f_e.z * f_e.z {
            Some(small_tilt_correction(&f_e))
        } else {
            let n = f_e.norm();
            (n > 1e-6).then(|| tilt_correction(&f_e, n))
        };
        let mut corr_rate = Vector3::zeros();
        if let Some((dq_inc, delta)) = correction {
            st.q_inc = product_unit(&dq_inc, &st.q_inc);
            corr_rate = delta * co.inv_dt;
        }
        let corrected = correction.is_some();
        // 5. Bias: at rest from the gyro's mean, in motion from the correction rate.
        let at_rest = self.update_rest(sample, dt_s);
        let st = &mut self.state;
        let clip = p.bias_clip_deg_s.to_radians();
        if at_rest {
            let k = co.k_rest;
            let g = st.rest.mean_gyro_rad_s();
            st.bias_rad_s += (g - st.bias_rad_s) * k;
            // Variance of a mean over rest_bias_tau_s of white noise, floor (0.01 °/s)².
            let noise = p.gyro_noise_deg_s_rt_hz.to_radians();
            let target = noise * noise / (2.0 * p.rest_bias_tau_s) + 3e-8;
            st.bias_var += (Vector3::repeat(target) - st.bias_var) * k;
            st.pending_corr = (Vector3::zeros(), 0);
        } else if p.motion_bias_tau_s > 0.0 && corrected {
            // The bias changes over minutes: the correction is summed and applied every
            // BIAS_DECIMATION samples (one rotation to body axes instead of one per sample).
            st.pending_corr.0 += corr_rate;
            st.pending_corr.1 += 1;
            if st.pending_corr.1 < BIAS_DECIMATION {
                self.finish_status(at_rest, rejected, &corr_rate, &co);
                return UpdateOutcome::Applied;
            }
            let (sum, count) = core::mem::replace(&mut st.pending_corr, (Vector3::zeros(), 0));
            let k = co.k_motion;
            let dt_s = dt_s * f64::from(count);
            let q = product_unit(&st.q_inc, &st.q_gyr);
            let body = rotate_back(&q, &sum);
            st.bias_rad_s -= body * k;
            // Body axes that lie horizontal get information; every axis forgets slowly
            // ((0.1 °/s)² per 100 s, the order of an MPU6050's bias wander).
            let up = crate::metrics::up_in_body_from_quaternion(&q);
            let forget = 3.05e-6 / 100.0;
            for i in 0..3 {
                let observed = 1.0 - up[i] * up[i];
                st.bias_var[i] =
                    st.bias_var[i] * (1.0 - observed * k * f64::from(count)) + forget * dt_s;
            }
        }
        st.bias_rad_s = st.bias_rad_s.map(|b| b.clamp(-clip, clip));
        self.finish_status(at_rest, rejected, &corr_rate, &co);
        UpdateOutcome::Applied
    }

    fn attitude(&self) -> UnitQuaternion<f64> {
        self.state.q_inc * self.state.q_gyr
    }

    fn status(&self) -> FilterStatus {
        let (p, st) = (&self.params, &self.state);
        let arw = p.gyro_noise_deg_s_rt_hz.to_radians();
        let floor = p.accel_bias_floor_m_s2 / STANDARD_GRAVITY_M_S2;
        let t = p.tau_acc_s;
        let common = arw * arw * t / 2.0
            + floor * floor
            + st.correction_mean_square * t * t
            + st.alignment_var;
        FilterStatus {
            roll_sigma_rad: libm::sqrt(common + st.bias_var.x * t * t),
            pitch_sigma_rad: libm::sqrt(common + st.bias_var.y * t * t),
            ..self.state.status
        }
    }

    fn reset(&mut self) {
        let sign = self.state.time_sign;
        let bias = self.state.bias_rad_s;
        let var = self.state.bias_var;
        let thermal_walk = self.state.thermal_walk;
        *self = Self::new(self.params);
        self.state.thermal_walk = thermal_walk;
        // The gyro bias survives a re-alignment: it is a property of the sensor, not the motion.
        self.state.bias_rad_s = bias;
        self.state.bias_var = var;
        self.state.time_sign = sign;
    }

    crate::filters::capabilities!(SpeedAided, BiasEstimating, TimeReversible);
}

impl Restorable for DefaultTilt {
    type State = DefaultTiltState;
    fn state(&self) -> &DefaultTiltState {
        &self.state
    }
    fn restore(&mut self, state: DefaultTiltState) {
        self.state = state;
    }
}

impl SpeedAided for DefaultTilt {
    fn set_speed(&mut self, speed_m_s: f64) {
        DefaultTilt::set_speed(self, speed_m_s);
    }

    fn speed_estimate_m_s(&self) -> Option<f64> {
        None
    }
}

impl BiasEstimating for DefaultTilt {
    fn gyro_bias(&self) -> Vector3<f64> {
        self.state.bias_rad_s
    }

    fn gyro_bias_sigma_rad_s(&self) -> Vector3<f64> {
        self.state.bias_var.map(|v| libm::sqrt(v.max(0.0)))
    }

    fn set_gyro_bias(&mut self, bias_rad_s: Vector3<f64>, sigma_rad_s: f64) {
        self.set_bias(bias_rad_s, sigma_rad_s);
    }

    fn set_temperature_c(&mut self, temp_c: f64) {
        self.state.thermal_walk.set_temperature_c(temp_c);
    }
}

impl TimeReversible for DefaultTilt {
    fn set_time_reversed(&mut self, reversed: bool) {
        self.state.time_sign = if reversed { -1.0 } else { 1.0 };
    }
}

crate::param_table!(DefaultTiltParams {
    tau_acc_s => Param::new("tau_acc_s", "time constant of the inertial-frame accelerometer low-pass, s");
    rest_bias_tau_s => Param::new("rest_bias_tau_s", "time constant of the bias estimate at rest, s");
    motion_bias_tau_s => Param::new("motion_bias_tau_s", "time constant of the bias estimate in motion, s (0: off)");
    rest_gyro_deg_s => Param::new("rest_gyro_deg_s", "rest detection: gyro deviation threshold, °/s");
    rest_accel_m_s2 => Param::new("rest_accel_m_s2", "rest detection: accelerometer deviation threshold, m/s²");
    rest_min_s => Param::new("rest_min_s", "rest detection: minimum duration, s");
    bias_clip_deg_s => Param::new("bias_clip_deg_s", "largest accepted bias per axis, °/s");
    bias_thermal_walk_deg_s_rt_c => Param::new("bias_thermal_walk_deg_s_rt_c", "gyro bias random walk over the die temperature, °/s/√°C (with a log's temp_c; 0: never)");
    alignment_s => Param::new("alignment_s", "initial alignment window, s");
    accel_saturation_m_s2 => Param::new("accel_saturation_m_s2", "accelerometer full scale per axis, m/s²: samples at or beyond it are not used (inf: unknown)");
    gyro_delay_s => Param::new("gyro_delay_s", "gyro group delay compensated by extrapolation, s");
});

#[cfg(test)]
mod tests {
    use super::*;
    use crate::angles::EulerZyx;
    use crate::metrics::inclination_error_rad;
    use crate::rotation::{quaternion_from_dcm, up_in_body};

    #[test]
    fn a_long_run_leaves_no_subnormal_number_in_the_state() {
        // 20 minutes at 285 Hz of rocking motion: the decaying alignment term once stuck at a
        // subnormal value, where every arithmetic operation takes the processor's slow path.
        let dt = 0.0035;
        let mut f = DefaultTilt::default();
        for i in 0..340_000 {
            let t = i as f64 * dt;
            let roll = 0.35 * libm::sin(0.8 * t);
            let c = EulerZyx::new(roll, 0.0, 0.0).to_dcm();
            let w = Vector3::new(0.28 * libm::cos(0.8 * t), 0.0, 0.01);
            f.update(&ImuSample::new(w, up_in_body(&c) * 9.81), dt);
        }
        let st = f.state();
        let values = [
            st.alignment_var,
            st.correction_mean_square,
            st.rest_time_s,
            st.time_s,
        ]
        .into_iter()
        .chain(st.bias_var.iter().copied())
        .chain(st.bias_rad_s.iter().copied());
        for v in values {
            assert!(v == 0.0 || v.is_normal(), "{v:e} in {st:?}");
        }
        assert_eq!(st.alignment_var, 0.0);
    }

    #[test]
    fn estimates_the_gyro_bias_at_rest_and_holds_the_tilt() {
        let truth = EulerZyx::new(0.1, -0.2, 0.0).to_dcm();
        let bias = Vector3::new(0.01, -0.005, 0.007);
        let s = ImuSample::new(bias, up_in_body(&truth) * 9.81);
        let mut f = DefaultTilt::default();
        for i in 0..3000 {
            f.update(&s, if i == 0 { 0.0 } else { 0.01 });
        }
        assert!(f.status().at_rest);
        assert!(
            (f.state().bias_rad_s - bias).amax() < 1e-6,
            "{:?}",
            f.state().bias_rad_s
        );
        let e = inclination_error_rad(&quaternion_from_dcm(&truth), &f.attitude());
        assert!(e < 1e-4, "{e}");
    }

    #[test]
    fn learns_the_bias_in_motion_when_never_at_rest() {
        // A slow rotation about the vertical with a wobble keeps the filter out of rest; the
        // horizontal bias components must still be found.
        let bias = Vector3::new(0.005, -0.004, 0.0);
        let mut f = DefaultTilt::new(DefaultTiltParams {
            rest_gyro_deg_s: 0.0,
            ..Default::default()
        });
        let dt = 0.01;
        let mut c = EulerZyx::new(0.05, 0.0, 0.0).to_dcm();
        let mut worst_late = 0.0f64;
        for i in 0..150_000 {
            let t = i as f64 * dt;
            let w = Vector3::new(0.0, 0.0, 0.3)
                + Vector3::new(0.05 * (0.7 * t).cos(), 0.04 * (0.5 * t).sin(), 0.0);
            c *= crate::rotation::dcm_from_rotation_vector(&(w * dt));
            let s = ImuSample::new(w + bias, up_in_body(&c) * 9.81);
            f.update(&s, if i == 0 { 0.0 } else { dt });
            if t > 1000.0 {
                worst_late = worst_late.max(inclination_error_rad(
                    &quaternion_from_dcm(&c),
                    &f.attitude(),
                ));
            }
        }
        assert!(
            worst_late.to_degrees() < 0.05,
            "late tilt error {}°",
            worst_late.to_degrees()
        );
    }

    #[test]
    fn samples_lost_on_the_line_do_not_tilt_the_estimate() {
        // Tilted and still, the gyro shaken by a vibration of ±3 °/s at 12 Hz (a few hundredths
        // of a degree of attitude): half a second lost. Integrated over the gap, the one sample
        // after it would turn the estimate by up to 1.5°; the low-pass's coefficients for the
        // long step would ring against its state.
        let tilt = EulerZyx::new(0.1, -0.05, 0.0);
        let c = tilt.to_dcm();
        let f = c.transpose() * Vector3::new(0.0, 0.0, STANDARD_GRAVITY_M_S2);
        let mut filt = DefaultTilt::default();
        let mut worst = 0.0f64;
        let mut last_t: Option<f64> = None;
        for i in 0..3000 {
            let t = f64::from(i) * 0.01;
            if (1500..1552).contains(&i) {
                continue;
            }
            let shake = 3f64.to_radians() * libm::sin(2.0 * core::f64::consts::PI * 12.0 * t);
            let s = ImuSample::new(Vector3::new(shake, -shake, 0.0), f);
            filt.update(&s, last_t.map_or(0.0, |l| t - l));
            last_t = Some(t);
            if t > 14.0 {
                let e = crate::metrics::inclination_error_rad(
                    &crate::rotation::quaternion_from_dcm(&c),
                    &filt.attitude(),
                );
                worst = worst.max(e);
            }
        }
        // What the lost samples turned is unknowable: up to 0.11° here.
        assert!(
            worst.to_degrees() < 0.25,
            "tilt error {}°",
            worst.to_degrees()
        );
    }

    #[test]
    fn nan_and_gaps_never_make_the_state_nan() {
        let mut f = DefaultTilt::default();
        let good = ImuSample::new(Vector3::new(0.1, 0.2, -0.1), Vector3::new(0.3, 0.1, 9.7));
        for i in 0..500 {
            f.update(&good, if i == 0 { 0.0 } else { 0.01 });
        }
        f.update(
            &ImuSample::new(Vector3::new(f64::NAN, 0.0, 0.0), good.accel_m_s2),
            0.01,
        );
        f.update(&good, 10.0);
        f.update(&ImuSample::new(good.gyro_rad_s, Vector3::zeros()), 0.01);
        let q = f.attitude();
        assert!(q.coords.iter().all(|v| v.is_finite()));
        assert!(f.status().roll_sigma_rad.is_finite());
    }
}

//! `VehicleTilt`: tilt of a sensor fixed in a wheeled vehicle, without a speed input — the
//! forward speed is estimated from the vehicle's own kinematics.
//!
//! ## The physics
//! A wheeled vehicle moves along its body X (no side slip, no lift), so its velocity in body axes
//! is `[v, 0, 0]` and the specific force is
//! `f = [v̇, v ω_z, −v ω_y] + g u`, `u` the up direction in body axes (`v̇` longitudinal, `v ω_z`
//! centripetal in a turn). A free-platform filter reads a sustained turn (`v ω_z` of 0.3 g for
//! seconds) or a braking (`v̇`) as tilt; no low-pass can tell them apart, because they last as long
//! as the tilts do. Knowing `v` removes both — the speed input of [`DefaultTilt`]. Without it,
//! the constraint itself makes `v` observable:
//! * longitudinally, `v̇ = f_x − g u_x`: the accelerometer's X integrates to the speed, given the
//!   pitch (an error `δθ` in pitch makes the speed drift by `g δθ` per second);
//! * laterally, `f_y − g u_y = v ω_z`: in every turn the lateral accelerometer measures the
//!   speed, which exposes the pitch error that made the speed drift, and out of turns it measures
//!   the roll directly;
//! * vertically, `f_z − g u_z = −v ω_y` over crests and dips, band-passed (0.5–5 s): the
//!   suspension's fast pitching turns the body and not the path, and a constant offset drops out;
//! * at rest `v = 0`, `f = g u` and `ω = b` (zero-velocity update, gravity, gyro bias).
//!
//! A car turns about a point on its rear axle; a sensor `L` ahead of it moves sideways in a turn
//! and sees `L ω̇_z` sideways and `−L ω_z²` along X (with the car's yaw rate, low-passed: the
//! sensor's own vibration is no turn of the car); one `L_y` left of the axle's centre moves
//! slower than the car (`v − L_y ω_z`) and sees `−L_y ω̇_z` along X and `−L_y ω_z²` sideways.
//!
//! ## The estimator
//! An error-state Kalman filter (nominal attitude `q` body → level, signed forward speed `v`, gyro
//! bias `b`, the mount's yaw misalignment `ψ` — the velocity in sensor axes is `v [1, ψ, 0]` to
//! first order — the lever arm `L` and its lateral part `L_y`, the mount's pitch `ϑ`, a speed
//! input's scale `k`, and the sensor's own residual errors after its calibration: the
//! accelerometer's offset `o` along body X and Y, the gyro's g-sensitivity `s` and its
//! misalignment to Z `m` about X and Y (the X and Y gyros read `ω + b + s ⊙ f + m ω_z`); error
//! state `x = [δθ (3, level frame), δv, δb (3, body), δψ, δL, δϑ, δk, δL_y, δo (2), δs (2),
//! δm (2)]`, with `C_true = exp([δθ×]) Ĉ`; `f` below is the accelerometer less `ô`, `ω` the gyro
//! less `b̂ + ŝ ⊙ f + m̂ ω_z`):
//! * propagation: `q ← q ⊗ exp(ω h)`, `v ← v + (f_x + v ω_z ψ + L ω_z² + L_y ω̇_z − g u_x) h`;
//!   `δθ̇ = −Ĉ (δb + f ⊙ δs + ω_z δm)`,
//!   `δv̇ = −g ∂u_x/∂δθ · δθ + ω_z ψ δv + v ω_z δψ + ω_z² δL + ω̇_z δL_y − δo_x`, `δḃ` and `δȯ`
//!   random walks, where `∂u/∂δθ = Ĉᵀ[e_z×]`. The offset is a body vector and a tilt error a
//!   level one: at one heading the two look the same, and a turn tells them apart — if the gyro
//!   carries the tilt through the turn, which is what `s` (a turn's lateral g about Y, a
//!   braking's about X) and `m` (a share of the yaw rate) would spoil;
//! * in motion, one scalar measurement per sample:
//!   `r = f_y − g û_y − v̂ ω̂_z − a_x ψ̂ − L̂ ω̇_z + L̂_y ω̂_z²`
//!   (`a_x` the longitudinal acceleration: a misaligned mount sees part of it sideways), with
//!   `H = [g ∂u_y/∂δθ, ω̂_z, 0, 0, −v̂, a_x, ω̇_z, …, −ω̂_z² (δL_y), 1 (δo_y)]` and noise
//!   `lateral_noise_m_s2` (side slip, vibration), raised to the residuals' own mean square over
//!   `lateral_adapt_s` on rough ground, and, while the speed is unknown, by the side slip's rate
//!   times the speed the car may have, `√(v̂² + σ_v²)` (`unknown_speed_slip_rate_deg_s`);
//!   and every [`VERTICAL_STEP_S`] the band-passed vertical residual, `H[δv] = −ω_y` (band);
//! * at rest: `v = 0` at every sample; gravity `f − g û` along X and Y (`H[δo] = 1`) and the
//!   bias `ω − b̂ − ŝ ⊙ f = 0`
//!   from the means of 0.5 s windows, each used one window late ([`REST_WINDOW_S`]);
//! * with a speed input (see [`SpeedAided::set_speed`]): `k v` measured (`H[δv] = k̂`, and at
//!   speed `H[δk] = v̂`), against the estimate of the input's own time where it is late, signed
//!   by the estimate where it is unsigned; where the estimate has no sign yet (a start in
//!   motion) both signs are run until the measurements tell them apart
//!   ([`SPEED_SIGN_TEST_NATS`]).
//!
//! The filter does not assume it starts at rest: the speed starts unknown and `initialising`
//! stays set until it has been known ([`SPEED_KNOWN_SIGMA_M_S`]). A rest is taken only where the
//! state agrees with standing still (see `rest_gate_m_s2`). Measurements are processed one scalar
//! at a time (no matrix inverse). Health flags: `initialising`, `at_rest`, `accel_rejected` for a
//! saturated sample (the speed then coasts and its variance grows). The 1σ roll and pitch are the
//! covariance's plus the model's own error (see [`MODEL_ERROR_TAU_S`]).
//!
//! [`DefaultTilt`]: crate::filters::default_tilt::DefaultTilt
use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};

use crate::alignment::Alignment;
use crate::bias_thermal_walk::BiasThermalWalk;
use crate::filters::{
    accel_saturated, reject_sample, BiasEstimating, Filter, FilterStatus, Restorable, SpeedAided,
    TimeReversible, UpdateOutcome,
};
use crate::lost_samples::{LostSamples, StepKind};
use crate::lowpass::FirstOrder;
use crate::param_table::Param;
use crate::rest_detector::RestDetector;
use crate::rotation::{dcm_from_quaternion, quaternion_from_rotation_vector};
use crate::sample::ImuSample;
use crate::sq;
use crate::STANDARD_GRAVITY_M_S2 as G;

mod delay_search;
mod held_input;
mod params;
mod rest;
mod speed_history;
mod speed_noise;
#[cfg(test)]
mod tests;

pub use delay_search::DelaySearch;
pub use held_input::{HeldInput, HELD_INPUT_MAX_INTERVAL_S, HELD_INPUT_STALE_M_S};
pub use params::*;
pub use rest::REST_WINDOW_S;
use rest::*;
pub use speed_history::SPEED_HISTORY_S;
use speed_history::*;
pub use speed_noise::{
    SpeedNoise, SPEED_NOISE_MEMORY_S, SPEED_NOISE_SETTLED_S, SPEED_NOISE_SPACING_S,
};

/// Index of the error-state blocks.
const DV: usize = 3;
const DB: usize = 4;
const DM: usize = 7;
const DL: usize = 8;
const DP: usize = 9;
const DK: usize = 10;
const DLY: usize = 11;
const DA: usize = 12;
const DS: usize = 14;
const DZ: usize = 16;
const N: usize = 18;
const _: () = assert!(
    DZ + 2 == N,
    "the sensor's error states are the last block, DA..N"
);
type Cov = SMatrix<f64, N, N>;
type Row = SVector<f64, N>;

/// Everything that evolves, inspectable.
#[derive(Debug, Clone)]
pub struct VehicleTiltState {
    /// Attitude, body → level.
    pub q: UnitQuaternion<f64>,
    /// Forward speed along body X, m/s (negative when reversing, or in a backward pass).
    pub speed_m_s: f64,
    /// Gyro bias, rad/s.
    pub bias_rad_s: Vector3<f64>,
    /// Direction of travel in sensor axes, rad: the velocity is `v [cos ψ, sin ψ, 0]` (a sensor
    /// turned by +α about its Z against the vehicle has ψ = −α).
    pub mount_yaw_rad: f64,
    /// Elevation of the direction of travel in sensor axes, rad: the velocity is
    /// `v [1, ψ, ϑ]` to first order (a sensor whose X points below the vehicle's by α, the
    /// mount's pitch α, has ϑ = α).
    pub mount_pitch_rad: f64,
    /// What a speed input reads for a true speed of 1 (its scale: tyres, a speedometer that
    /// reads high; see `speed_scale_sigma_pct`).
    pub speed_input_scale: f64,
    /// The accelerometer's offset along body X and Y, m/s² (Z is 0: only the band-passed
    /// vertical channel reads it, and there a constant drops out). What the sensor reads is
    /// `f + offset`; see `accel_offset_sigma_m_s2`.
    pub accel_offset_m_s2: Vector3<f64>,
    /// Covariance of `[δθ (rad, level frame), δv (m/s), δb (rad/s), δψ (rad), δL (m), δϑ
    /// (rad), δk (the speed input's scale), δL_y (m), δo (m/s², body X and Y), δs (rad/s per
    /// m/s²), δm (rad/rad)]`.
    pub covariance: Cov,
    /// Mean square of the lateral residual over `lateral_adapt_s`, (m/s²)².
    pub lateral_residual_mean_square: f64,
    /// Sum of the squared speed-input residuals (input − the estimate it was compared with),
    /// (m/s)², and their count: their mean is smallest at the input's true age, which is how
    /// `inclino calibrate speed-delay` finds `speed_delay_s`.
    pub speed_residuals: (f64, u64),
    /// The vertical channel's low-passes (see [`VERTICAL_BAND_S`]): the vertical residual
    /// `f_z − g û_z` fast and slow, m/s², the pitch rate `ω_y − b_y` fast and slow, rad/s, and
    /// the longitudinal acceleration `v̇` fast and slow, m/s². They start at 0, so the first
    /// seconds' band carries the signals themselves, the relation `f_z − g û_z = −v ω_y` whole:
    /// for a filter switched on at speed, the first measure of it (each pair started at its
    /// signal instead, the simulated highway joined at speed without a speed gives 4.0° pitch
    /// RMSE, not 0.76°).
    pub vertical_band: [f64; 6],
    /// Time since the last vertical measurement, s.
    pub vertical_clock_s: f64,
    /// The lateral residual low-passed over [`MODEL_ERROR_TAU_S`] (vibration averaged out),
    /// m/s², and the mean square of that over 10 s, (m/s²)²: the model's own error, which the
    /// reported 1σ of roll and pitch include (the covariance alone knows only the noise the
    /// model admits).
    pub model_error: (f64, f64),
    /// The sensor's distance ahead of the rear axle, m.
    pub lever_arm_m: f64,
    /// The sensor's distance left of the rear axle's centre, m (see `lever_arm_left_m` of the
    /// settings).
    pub lever_arm_left_m: f64,
    /// The yaw acceleration of the lateral channel (its low-passed yaw rate's rate), rad/s²,
    /// of the last sample: the `L_y ω̇_z` along X of the next.
    pub yaw_accel_rad_s2: f64,
    /// The gyro's sensitivity to the specific force about body X and Y, rad/s per m/s²: they
    /// read `s ⊙ f` more (Z's share, under a constant 1 g, is part of the bias); see
    /// `gyro_g_sensitivity_sigma_deg_s_per_g`.
    pub gyro_g_sensitivity: [f64; 2],
    /// How much of the yaw rate the X and Y gyros read (their misalignment to Z), rad/rad; see
    /// `gyro_yaw_coupling_sigma_deg`.
    pub gyro_yaw_coupling: [f64; 2],
    /// The yaw rate low-passed over [`YAW_RATE_TAU_S`], rad/s (the car's turn, not the sensor's
    /// vibration), for the lever arm's `−L ω_z²` along X.
    pub yaw_rate_lp: f64,
    /// The lateral channel's signals low-passed twice over [`LATERAL_LOW_PASS_S`]: `f_y − g û_y`
    /// (m/s²), `ω_z`, `ω_x` (rad/s) and `v̇` (m/s²).
    lateral_low_pass: [FirstOrder<4>; 2],
    /// The initial alignment (mean accelerometer).
    pub alignment: Alignment,
    /// Whether the alignment is done.
    pub aligned: bool,
    /// The rest detector.
    pub rest: RestDetector,
    /// The current rest's mean specific force and exit threshold (see `rest_exit_m_s2`).
    rest_reference: Option<RestReference>,
    /// Sums of squared accelerometer ((m/s²)²) and gyro ((rad/s)²) deviations from their means
    /// while steady, and their count.
    steady_scatter: (f64, f64, u32),
    /// Whether the sensor has been steady from its first sample on (switched on in a parked
    /// vehicle: see [`BIAS_AT_SWITCH_ON_DEG_S`]).
    steady_since_start: bool,
    /// The accelerometer and gyro (m/s², rad/s) low-passed over [`REST_LOW_PASS_S`], and the
    /// gyro low-passed again: what the rest detector, the rest's exit test and its windows see
    /// (see `rest_input`: an idling engine's 30 Hz shaking averages out; a pull-away does not).
    rest_input_lp: (FirstOrder<6>, FirstOrder<3>),
    /// The speed input for the next sample, m/s.
    pub speed_input_m_s: Option<f64>,
    /// Time since the last speed input, s (infinite: none yet).
    pub since_speed_input_s: f64,
    /// Time since the alignment ended, s.
    pub time_s: f64,
    /// The speed the IMU integrates from then (`Σ v̇ dt`, no correction), m/s: what a speed
    /// input's age and a held value's staleness are judged by.
    pub imu_speed_m_s: f64,
    /// The speed input's last reading and the source's pace (a reading held on the rows
    /// between its fixes is skipped).
    pub held_input: HeldInput,
    /// The speed input's noise, where larger than declared.
    pub speed_noise: SpeedNoise,
    /// The speed input's age, measured where none is declared (`speed_delay_max_s`).
    pub delay_search: DelaySearch,
    /// The usual sample interval and the last rate (samples lost on the line).
    pub lost_samples: LostSamples,
    /// The rest's windows, used one late.
    rest_windows: RestWindows,
    /// Whether the speed has been known (1σ below [`SPEED_KNOWN_SIGMA_M_S`]) since the start.
    pub speed_known: bool,
    /// The sign an unsigned speed input takes while the speed is unknown: +1 (forward), or −1
    /// in the filter of the other sign that tests the guess.
    pub speed_sign_guess: f64,
    /// The measurements' log-likelihood since the sign test began, nats (the sum of
    /// `−½ (ν²/S + ln S)` over the innovations `ν` of variance `S`).
    pub log_likelihood: f64,
    /// Time since the sign test began, s (infinite: no test running).
    pub since_sign_test_s: f64,
    /// Recent speed estimates, for a late speed input (`speed_delay_s`).
    speed_history: SpeedHistory,
    /// +1 forward in time, −1 in the offline smoother's backward pass.
    pub time_sign: f64,
    /// The die temperature's part of the bias's uncertainty.
    pub thermal_walk: BiasThermalWalk,
    /// The flags of the last update.
    pub status: FilterStatus,
}

/// Time constant of the low-pass of the lateral residual that measures the model's error, s.
pub const MODEL_ERROR_TAU_S: f64 = 1.0;
/// The reported 1σ of roll and pitch adds this many times the model's error (the low-passed
/// lateral residual over g), squared: 2σ of it, so that the error stays within the reported 2σ
/// for about 95 % of the time on the simulated drives.
const MODEL_ERROR_SCALE_SQ: f64 = 4.0;

/// Time constant of each of the two first-order low-passes of the lateral channel's signals, s
/// (together −37 dB at 13 Hz, −3 dB at 1 Hz, 0.2 s late). A sensor vibrates on its mount about
/// every axis, so its yaw rate carries vibration, which `v ω_z` multiplies; but the velocity
/// stays the car's, and the lateral accelerometer does not see it. Unfiltered, the vibration's
/// square in the measurement's sensitivity pulls the speed estimate towards 0 (a regression on
/// a noisy regressor): on a straight, where nothing else measures the speed, it wins; the lever
/// arm's `L ω̇_z` does the same to `L`. The specific force, the rates and `v̇` are filtered
/// alike, and `ω̇_z` is the filtered rate's derivative, so a turn is compared with itself.
pub const LATERAL_LOW_PASS_S: f64 = 0.1;

/// The mount's pitch is measured only while the vehicle travels at least this fast, m/s: a
/// parked car rocked by its passengers or a door shows longitudinal and vertical accelerations
/// that are no travel.
pub const MOUNT_PITCH_MIN_SPEED_M_S: f64 = 2.0;

/// Time constant of the yaw rate's low-pass for `L ω_z²`, s.
pub const YAW_RATE_TAU_S: f64 = 0.2;

/// The lateral channel's information per time: the lateral model error (side slip, body roll,
/// vibration) changes over seconds, not from one sample to the next, so a faster sensor does not
/// measure it more often. Each sample's variance is the model error's times `LATERAL_STEP_S / dt`
/// (1 at 100 Hz, 2 at 200 Hz), as if one independent measurement arrived every 0.01 s.
pub const LATERAL_STEP_S: f64 = 0.01;

/// The evidence that decides an unsigned speed input's sign after a start in motion, nats. The
/// input takes the forward sign, and a second filter the reverse one; each sums the
/// log-likelihood of its measurements, and the first turn (where `v ω_z` has the one sign or the
/// other) or change of speed (where the accelerometer's `v̇` has) decides: the filter behind by
/// this much is dropped. A stop (the accelerometer then tells the direction), a signed input or
/// [`SPEED_SIGN_TEST_S`] without a decision ends the test for the forward sign.
pub const SPEED_SIGN_TEST_NATS: f64 = 25.0;

/// The time over which the model errors of one channel are taken as correlated in the sign test,
/// s: a lateral residual from slip or a mount lasts a second, and 100 samples of it are one
/// piece of evidence, not 100.
const SIGN_TEST_CORRELATION_S: f64 = 1.0;

/// The most one measurement's normalised squared innovation counts in the sign test (3σ).
const SIGN_TEST_Z2_MAX: f64 = 9.0;

/// The longest a sign test runs, s.
pub const SPEED_SIGN_TEST_S: f64 = 600.0;

/// Whether a speed estimate of this 1σ has no sign yet (a start in motion): an unsigned input
/// then takes its sign as a guess, which the sign test checks.
fn sign_unknown(sigma_v_m_s: f64, estimate_m_s: f64) -> bool {
    sigma_v_m_s > SPEED_KNOWN_SIGMA_M_S && estimate_m_s.abs() < sigma_v_m_s
}

impl VehicleTiltState {
    /// The rate of the speed the state implies, m/s²:
    /// `v̇ = f_x + v (ω_z ψ − ω_y ϑ) + L ω_z² + L_y ω̇_z − g u_x` (the velocity `v [1, ψ, ϑ]`
    /// turning with the body; the sensor `L` ahead of the axle and `L_y` left of its centre,
    /// with the low-passed yaw rate and the lateral channel's yaw acceleration: the car's turn,
    /// not the sensor's vibration; `u` the third row of `c`).
    fn speed_rate_m_s2(&self, f: &Vector3<f64>, w: &Vector3<f64>, c: &Matrix3<f64>) -> f64 {
        let turn = self.speed_m_s * (w.z * self.mount_yaw_rad - w.y * self.mount_pitch_rad);
        f.x + turn
            + self.lever_arm_m * sq(self.yaw_rate_lp)
            + self.lever_arm_left_m * self.yaw_accel_rad_s2
            - G * c[(2, 0)]
    }

    /// `F[δv, ·]` of the tilt (`δθ₀`, `δθ₁`, rad) and the accelerometer's offset along X
    /// (`δo_x`, m/s²): how an error in each changes `speed_rate_m_s2`, `−g ∂u_x/∂δθ` and `−1`.
    fn speed_rate_tilt_offset_jacobian(c: &Matrix3<f64>) -> [f64; 3] {
        [-G * c[(1, 0)], G * c[(0, 0)], -1.0]
    }

    /// The sensor's yaw in the vehicle this estimate implies, rad (the `yaw` of a
    /// [`Mount`](crate::mount::Mount)): `−ψ`.
    pub fn mount_yaw_in_vehicle_rad(&self) -> f64 {
        -self.mount_yaw_rad
    }

    /// 1σ of the mount yaw estimate, rad.
    pub fn mount_yaw_sigma_rad(&self) -> f64 {
        libm::sqrt(self.covariance[(DM, DM)].max(0.0))
    }

    /// The sensor's pitch in the vehicle this estimate implies, rad (the `pitch` of a
    /// [`Mount`](crate::mount::Mount): its X that far below the direction of travel): `ϑ`.
    pub fn mount_pitch_in_vehicle_rad(&self) -> f64 {
        self.mount_pitch_rad
    }

    /// 1σ of the mount pitch estimate, rad.
    pub fn mount_pitch_sigma_rad(&self) -> f64 {
        libm::sqrt(self.covariance[(DP, DP)].max(0.0))
    }
}

/// `Φ P Φᵀ` for a transition `Φ = I + A` whose `A` has few entries (the attitude rows' bias
/// columns and the speed row): `M = P + A P`, then `M + M Aᵀ`, each touching only the entries
/// `A` has.
fn sandwich(phi: &Cov, p: &Cov) -> Cov {
    let mut m = *p;
    add_a_times(&mut m, phi, p, |r, j| (r, j));
    let mut out = m;
    // (M Aᵀ)ᵢᵣ = Σₖ Aᵣₖ Mᵢₖ: the same sum along columns.
    add_a_times(&mut out, phi, &m, |r, i| (i, r));
    out
}

/// `dst[at(r, j)] += Σₖ (Φ − I)ᵣₖ src[at(k, j)]` over the nonzero entries of `Φ − I`: `A src`
/// for `at = (r, j)`, `src Aᵀ` for `at = (j, r)`.
#[inline(always)]
fn add_a_times(dst: &mut Cov, phi: &Cov, src: &Cov, at: impl Fn(usize, usize) -> (usize, usize)) {
    for r in 0..N {
        for k in 0..N {
            let a = phi[(r, k)] - if r == k { 1.0 } else { 0.0 };
            if a != 0.0 {
                for j in 0..N {
                    dst[at(r, j)] += a * src[at(k, j)];
                }
            }
        }
    }
}

/// What the filter derives once from its settings (radians for the degrees of the settings).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleTiltCoefficients {
    /// Gyro white-noise density, rad/s/√Hz.
    pub gyro_noise_rad_s_rt_hz: f64,
    /// Gyro bias random walk, rad/s/√s.
    pub bias_walk_rad_s_rt_s: f64,
    /// Random walk of the bias about body Y, rad/s/√s.
    pub pitch_bias_walk_rad_s_rt_s: f64,
    /// Gyro bias random walk over the die temperature, rad/s/√°C.
    pub bias_thermal_walk_rad_s_rt_c: f64,
    /// The rest's gyro exit threshold, squared, (rad/s)².
    pub rest_exit_gyro_sq: f64,
    /// 1σ of the side slip's rate while the speed is unknown, rad/s.
    pub unknown_speed_slip_rate_rad_s: f64,
    /// How far the speed input's scale estimate may stand from 1 ([`SPEED_SCALE_MOST_SIGMA`]
    /// of its prior; never negative, so that the clamp cannot panic on a nonsense setting).
    pub speed_scale_most: f64,
    /// The prior 1σ of the gyro's g-sensitivity, rad/s per m/s² (the state's unit).
    pub g_sensitivity_sigma: f64,
    /// The prior 1σ of the gyros' misalignment to Z, rad.
    pub yaw_coupling_sigma_rad: f64,
    /// How far the accelerometer offset's estimate may stand from 0, m/s²
    /// ([`SENSOR_ERROR_MOST_SIGMA`] of its prior; never negative).
    pub accel_offset_most_m_s2: f64,
    /// The same for the gyro's g-sensitivity, rad/s per m/s².
    pub g_sensitivity_most: f64,
    /// The same for the gyros' misalignment to Z, rad.
    pub yaw_coupling_most: f64,
}

impl VehicleTiltCoefficients {
    /// From the settings.
    pub fn new(p: &VehicleTiltParams) -> Self {
        let g_sensitivity_sigma = p.gyro_g_sensitivity_sigma_deg_s_per_g.to_radians() / G;
        let yaw_coupling_sigma_rad = p.gyro_yaw_coupling_sigma_deg.to_radians();
        let most = |sigma: f64| (SENSOR_ERROR_MOST_SIGMA * sigma).max(0.0);
        Self {
            gyro_noise_rad_s_rt_hz: p.gyro_noise_deg_s_rt_hz.to_radians(),
            bias_walk_rad_s_rt_s: p.bias_walk_deg_s_rt_s.to_radians(),
            pitch_bias_walk_rad_s_rt_s: p.pitch_bias_walk_deg_s_rt_s.to_radians(),
            bias_thermal_walk_rad_s_rt_c: p.bias_thermal_walk_deg_s_rt_c.to_radians(),
            rest_exit_gyro_sq: sq(p.rest_exit_gyro_deg_s.to_radians()),
            unknown_speed_slip_rate_rad_s: p.unknown_speed_slip_rate_deg_s.to_radians(),
            speed_scale_most: (SPEED_SCALE_MOST_SIGMA * p.speed_scale_sigma_pct / 100.0).max(0.0),
            g_sensitivity_sigma,
            yaw_coupling_sigma_rad,
            accel_offset_most_m_s2: most(p.accel_offset_sigma_m_s2),
            g_sensitivity_most: most(g_sensitivity_sigma),
            yaw_coupling_most: most(yaw_coupling_sigma_rad),
        }
    }
}

/// The filter.
#[derive(Debug, Clone)]
pub struct VehicleTilt {
    params: VehicleTiltParams,
    coefficients: VehicleTiltCoefficients,
    state: VehicleTiltState,
    /// While an unsigned speed input's sign is a guess: the filter of the other sign (see
    /// [`SPEED_SIGN_TEST_NATS`]).
    reversed: Option<VehicleTiltState>,
}

impl VehicleTilt {
    /// A filter with the given settings.
    pub fn new(params: VehicleTiltParams) -> Self {
        let coefficients = VehicleTiltCoefficients::new(&params);
        Self {
            params,
            coefficients,
            state: VehicleTiltState {
                q: UnitQuaternion::identity(),
                speed_m_s: 0.0,
                bias_rad_s: Vector3::zeros(),
                mount_yaw_rad: 0.0,
                mount_pitch_rad: 0.0,
                speed_input_scale: 1.0,
                accel_offset_m_s2: Vector3::zeros(),
                covariance: Self::initial_covariance(&params, &coefficients, None),
                lateral_residual_mean_square: 0.0,
                speed_residuals: (0.0, 0),
                vertical_band: [0.0; 6],
                vertical_clock_s: 0.0,
                model_error: (0.0, 0.0),
                lever_arm_m: params.lever_arm_m,
                lever_arm_left_m: params.lever_arm_left_m,
                yaw_accel_rad_s2: 0.0,
                gyro_g_sensitivity: [0.0; 2],
                gyro_yaw_coupling: [0.0; 2],
                yaw_rate_lp: 0.0,
                lateral_low_pass: [FirstOrder::new(LATERAL_LOW_PASS_S); 2],
                alignment: Alignment::new(params.alignment_s),
                aligned: false,
                rest: RestDetector::new(
                    params.rest_gyro_deg_s,
                    params.rest_accel_m_s2,
                    params.rest_min_s,
                ),
                rest_reference: None,
                steady_scatter: (0.0, 0.0, 0),
                steady_since_start: true,
                rest_input_lp: (
                    FirstOrder::new(REST_LOW_PASS_S),
                    FirstOrder::new(REST_LOW_PASS_S),
                ),
                rest_windows: RestWindows::default(),
                speed_known: false,
                speed_sign_guess: 1.0,
                log_likelihood: 0.0,
                since_sign_test_s: f64::INFINITY,
                speed_input_m_s: None,
                since_speed_input_s: f64::INFINITY,
                time_s: 0.0,
                imu_speed_m_s: 0.0,
                held_input: HeldInput::default(),
                speed_noise: SpeedNoise::default(),
                delay_search: DelaySearch::new(params.speed_delay_s),
                lost_samples: LostSamples::default(),
                speed_history: SpeedHistory::new(),
                time_sign: 1.0,
                thermal_walk: BiasThermalWalk::default(),
                status: FilterStatus::default(),
            },
            reversed: None,
        }
    }

    fn initial_covariance(
        p: &VehicleTiltParams,
        co: &VehicleTiltCoefficients,
        bias_var: Option<f64>,
    ) -> Cov {
        let mut c = Cov::zeros();
        let tilt = sq(p.initial_tilt_sigma_deg.to_radians());
        c[(0, 0)] = tilt;
        c[(1, 1)] = tilt;
        c[(2, 2)] = sq(1f64.to_radians());
        c[(DV, DV)] = sq(p.initial_speed_sigma_m_s).max(1e-4);
        let b = bias_var.unwrap_or(sq(p.initial_bias_sigma_deg_s.to_radians()));
        for i in 0..3 {
            c[(DB + i, DB + i)] = b;
        }
        c[(DM, DM)] = sq(p.mount_yaw_sigma_deg.to_radians());
        c[(DL, DL)] = sq(p.lever_arm_sigma_m);
        c[(DP, DP)] = sq(p.mount_pitch_sigma_deg.to_radians());
        c[(DK, DK)] = sq(p.speed_scale_sigma_pct / 100.0);
        c[(DLY, DLY)] = sq(p.lever_arm_left_sigma_m);
        for i in 0..2 {
            c[(DA + i, DA + i)] = sq(p.accel_offset_sigma_m_s2);
            c[(DS + i, DS + i)] = sq(co.g_sensitivity_sigma);
            c[(DZ + i, DZ + i)] = sq(co.yaw_coupling_sigma_rad);
        }
        c
    }

    /// The settings.
    pub fn params(&self) -> &VehicleTiltParams {
        &self.params
    }

    /// One scalar measurement: residual `r`, sensitivity `h` to the error state, variance `var`.
    /// `dx` accumulates the correction of this step (the residual is taken against it).
    fn measure(&mut self, dx: &mut Row, h: &Row, r: f64, var: f64) {
        self.measure_counted(dx, h, r, var, 0.0);
    }

    /// [`measure`](Self::measure), and while a sign test runs its log-likelihood summed with the
    /// weight `independent` (the share of an independent measurement it is: its errors are
    /// correlated over [`SIGN_TEST_CORRELATION_S`]; see [`VehicleTiltState::log_likelihood`]).
    fn measure_counted(&mut self, dx: &mut Row, h: &Row, r: f64, var: f64, independent: f64) {
        let p = &mut self.state.covariance;
        let ph = *p * h;
        let s = h.dot(&ph) + var;
        if s.is_nan() || s <= 0.0 {
            return;
        }
        let k = ph / s;
        let innovation = r - h.dot(dx);
        *dx += k * innovation;
        // (In place: `P − k (P h)ᵀ` without an N × N temporary.)
        p.ger(-1.0, &k, &ph, 1.0);
        if self.state.since_sign_test_s.is_finite() {
            // Robust: one measurement far off (a transient, an outlier) counts as 3σ.
            let z2 = (innovation * innovation / s).min(SIGN_TEST_Z2_MAX);
            self.state.log_likelihood -= 0.5 * independent * (z2 + libm::log(s));
        }
    }

    fn propagate(
        &mut self,
        w: &Vector3<f64>,
        f: &Vector3<f64>,
        c: &Matrix3<f64>,
        dt: f64,
        use_f: bool,
    ) {
        let p = &self.params;
        let co = &self.coefficients;
        let st = &mut self.state;
        // Φ = I + F h with F[δθ, δb] = −Ĉ, F[δv, δθ] = −g ∂u_x/∂δθ = −g [C₁₀, −C₀₀, 0].
        let mut phi = Cov::identity();
        for i in 0..3 {
            for j in 0..3 {
                phi[(i, DB + j)] = -c[(i, j)] * dt;
            }
            for j in 0..2 {
                phi[(i, DS + j)] = -c[(i, j)] * f[j] * dt;
                phi[(i, DZ + j)] = -c[(i, j)] * w.z * dt;
            }
        }
        let [tilt_0, tilt_1, offset] = VehicleTiltState::speed_rate_tilt_offset_jacobian(c);
        phi[(DV, 0)] = tilt_0 * dt;
        phi[(DV, 1)] = tilt_1 * dt;
        // The Jacobian of `speed_rate_m_s2`.
        let (psi, theta) = (st.mount_yaw_rad, st.mount_pitch_rad);
        phi[(DV, DV)] += (w.z * psi - w.y * theta) * dt;
        phi[(DV, DM)] = st.speed_m_s * w.z * dt;
        phi[(DV, DP)] = -st.speed_m_s * w.y * dt;
        // (The car's yaw, not the sensor's vibration: the low-passed rate.)
        let yaw_sq = sq(st.yaw_rate_lp);
        phi[(DV, DL)] = yaw_sq * dt;
        phi[(DV, DLY)] = st.yaw_accel_rad_s2 * dt;
        phi[(DV, DA)] = offset * dt;
        st.covariance = sandwich(&phi, &st.covariance);
        let offset_walk = sq(p.accel_offset_walk_m_s2_rt_s) * dt;
        for i in 0..2 {
            st.covariance[(DA + i, DA + i)] += offset_walk;
        }
        let (arw, walk) = (co.gyro_noise_rad_s_rt_hz, co.bias_walk_rad_s_rt_s);
        let thermal = st.thermal_walk.step(dt, co.bias_thermal_walk_rad_s_rt_c);
        for i in 0..3 {
            st.covariance[(i, i)] += arw * arw * dt;
            // Without a speed input nothing but a rest observes the pitch axis's bias.
            let walk = if i == 1 && st.since_speed_input_s > SPEED_INPUT_HOLD_S {
                co.pitch_bias_walk_rad_s_rt_s
            } else {
                walk
            };
            st.covariance[(DB + i, DB + i)] += walk * walk * dt + thermal;
        }
        st.time_s += dt;
        if use_f {
            let rate = st.speed_rate_m_s2(f, w, c);
            st.speed_m_s += rate * dt;
            st.imu_speed_m_s += rate * dt;
            let n = p.longitudinal_noise_m_s2_rt_hz;
            st.covariance[(DV, DV)] += n * n * dt;
        } else {
            // A saturated sample: the speed coasts, with the full range as its uncertainty.
            let n = p.accel_saturation_m_s2.min(16.0 * G) * dt;
            st.covariance[(DV, DV)] += n * n;
        }
        st.delay_search.record((st.time_s, st.imu_speed_m_s));
        st.q *= quaternion_from_rotation_vector(&(w * dt));
        let k = (dt / YAW_RATE_TAU_S).min(1.0);
        st.yaw_rate_lp += (w.z - st.yaw_rate_lp) * k;
    }

    /// The vertical channel: `f_z − g u_z = −v ω_y + ϑ v̇` over the road's crests and dips and
    /// through every change of speed (`a_x` is `v̇`), band-passed (the suspension's fast pitching
    /// turns the body, not the path; a constant offset of the accelerometer or the gyro is
    /// removed), one scalar measurement every [`VERTICAL_STEP_S`].
    fn measure_vertical(
        &mut self,
        dx: &mut Row,
        (f, w, a_x): (&Vector3<f64>, &Vector3<f64>, f64),
        c: &Matrix3<f64>,
        dt_s: f64,
    ) {
        let sigma = self.params.vertical_noise_m_s2;
        if !sigma.is_finite() {
            return;
        }
        let st = &mut self.state;
        let e = f.z - G * c[(2, 2)];
        let (kf, ks) = (
            (dt_s / VERTICAL_BAND_S.0).min(1.0),
            (dt_s / VERTICAL_BAND_S.1).min(1.0),
        );
        let b = &mut st.vertical_band;
        b[0] += (e - b[0]) * kf;
        b[1] += (e - b[1]) * ks;
        b[2] += (w.y - b[2]) * kf;
        b[3] += (w.y - b[3]) * ks;
        b[4] += (a_x - b[4]) * kf;
        b[5] += (a_x - b[5]) * ks;
        st.vertical_clock_s += dt_s;
        if st.vertical_clock_s < VERTICAL_STEP_S {
            return;
        }
        st.vertical_clock_s = 0.0;
        let (band_e, band_w, band_a) = (b[0] - b[1], b[2] - b[3], b[4] - b[5]);
        let mut h = Row::zeros();
        h[DV] = -band_w;
        if st.speed_m_s.abs() >= MOUNT_PITCH_MIN_SPEED_M_S {
            h[DP] = band_a;
        }
        let r = band_e + st.speed_m_s * band_w - st.mount_pitch_rad * band_a;
        // The body's own pitching in the band (suspension, load transfer) makes the measured
        // `ω_y` larger than the path's turn rate: a scale error, so part of the model error is
        // proportional to the signal.
        let scale = VERTICAL_SCALE_ERROR * st.speed_m_s * band_w;
        let independent = VERTICAL_STEP_S / SIGN_TEST_CORRELATION_S;
        self.measure_counted(dx, &h, r, sigma * sigma + scale * scale, independent);
    }

    /// The prior that a vehicle stands or drives near level (`level_prior_sigma_deg`), once,
    /// at the end of the alignment: u_x = 0 and u_y = 0 in the body frame.
    fn apply_level_prior(&mut self) {
        let sigma = self.params.level_prior_sigma_deg.to_radians();
        if !(sigma.is_finite() && sigma > 0.0) {
            return;
        }
        let c = dcm_from_quaternion(&self.state.q);
        let mut dx = Row::zeros();
        for j in 0..2 {
            let mut h = Row::zeros();
            h[0] = c[(1, j)];
            h[1] = -c[(0, j)];
            self.measure(&mut dx, &h, -c[(2, j)], sigma * sigma);
        }
        self.inject(&dx);
    }

    fn inject(&mut self, dx: &Row) {
        let st = &mut self.state;
        let dtheta = Vector3::new(dx[0], dx[1], dx[2]);
        let up = dcm_from_quaternion(&st.q).row(2).into_owned();
        st.q = quaternion_from_rotation_vector(&dtheta) * st.q;
        st.q.renormalize_fast();
        // The sensor's own errors, like the speed input's scale, are held within
        // `SENSOR_ERROR_MOST_SIGMA` of their priors: beyond, the disagreement is the model's (a
        // motion that is no vehicle's), not the sensor's.
        let co = &self.coefficients;
        let before = st.accel_offset_m_s2;
        for i in 0..2 {
            st.accel_offset_m_s2[i] = (before[i] + dx[DA + i])
                .clamp(-co.accel_offset_most_m_s2, co.accel_offset_most_m_s2);
            st.gyro_g_sensitivity[i] = (st.gyro_g_sensitivity[i] + dx[DS + i])
                .clamp(-co.g_sensitivity_most, co.g_sensitivity_most);
            st.gyro_yaw_coupling[i] = (st.gyro_yaw_coupling[i] + dx[DZ + i])
                .clamp(-co.yaw_coupling_most, co.yaw_coupling_most);
        }
        let offset = st.accel_offset_m_s2 - before;
        // A correction of the attitude is no vertical or longitudinal acceleration: both
        // low-passes of each residual move with it, so the band does not see it. So is a
        // correction of the offset (the signals are the accelerometer less it).
        let shift = -G * (dcm_from_quaternion(&st.q).row(2) - up) - offset.transpose();
        let b = &mut st.vertical_band;
        for (i, j) in [(0, 2), (1, 2), (4, 0), (5, 0)] {
            b[i] += shift[j];
        }
        for lp in &mut st.lateral_low_pass {
            lp.shift([shift[1], 0.0, 0.0, shift[0]]);
        }
        st.speed_m_s += dx[DV];
        st.bias_rad_s += Vector3::new(dx[DB], dx[DB + 1], dx[DB + 2]);
        st.mount_yaw_rad += dx[DM];
        st.mount_pitch_rad += dx[DP];
        st.lever_arm_m += dx[DL];
        st.lever_arm_left_m += dx[DLY];
        // (No source is off by more than 3σ of the prior: beyond, the disagreement is the
        // input's, not its scale's.)
        let most = self.coefficients.speed_scale_most;
        st.speed_input_scale = (st.speed_input_scale + dx[DK]).clamp(1.0 - most, 1.0 + most);
        // Symmetric again, in place.
        let p = &mut st.covariance;
        for i in 0..N {
            for j in 0..i {
                let m = (p[(i, j)] + p[(j, i)]) * 0.5;
                p[(i, j)] = m;
                p[(j, i)] = m;
            }
        }
    }
}

impl Default for VehicleTilt {
    fn default() -> Self {
        Self::new(VehicleTiltParams::default())
    }
}

impl VehicleTilt {
    /// While the sign of an unsigned speed input is being tested: by how much the filter of the
    /// other sign explains the measurements better, nats (see [`SPEED_SIGN_TEST_NATS`]).
    pub fn speed_sign_test_nats(&self) -> Option<f64> {
        self.reversed
            .as_ref()
            .map(|other| other.log_likelihood - self.state.log_likelihood)
    }

    /// Whether the pending speed input will take its sign as a guess (see
    /// [`SPEED_SIGN_TEST_NATS`]).
    fn sign_is_a_guess(&self) -> bool {
        let st = &self.state;
        let Some(speed) = st.speed_input_m_s else {
            return false;
        };
        let sigma_v = libm::sqrt(st.covariance[(DV, DV)].max(0.0));
        st.aligned
            && !self.params.speed_signed
            && speed >= UNSIGNED_SPEED_FLOOR_M_S
            && sign_unknown(sigma_v, st.speed_m_s)
    }

    /// The sign test: run the filter of the other sign beside this one on the same sample, and
    /// keep the one whose measurements are the more likely once the evidence is clear.
    fn test_sign(&mut self, sample: &ImuSample, dt_s: f64, input: Option<f64>) {
        let signed_input = input.is_some_and(|v| self.params.speed_signed || v < 0.0);
        let Some(mut other) = self.reversed.take() else {
            return;
        };
        // The other filter takes the same sample and input.
        other.speed_input_m_s = input;
        core::mem::swap(&mut self.state, &mut other);
        let _ = self.step(sample, dt_s);
        core::mem::swap(&mut self.state, &mut other);
        let lead = other.log_likelihood - self.state.log_likelihood;
        let ended = signed_input
            || self.state.status.at_rest
            || self.state.since_sign_test_s > SPEED_SIGN_TEST_S;
        if lead > SPEED_SIGN_TEST_NATS {
            // The car drives the other way.
            self.state = other;
        } else if !(ended || lead < -SPEED_SIGN_TEST_NATS) {
            self.reversed = Some(other);
            return;
        }
        self.state.since_sign_test_s = f64::INFINITY;
        self.state.speed_sign_guess = 1.0;
    }

    /// One sample through the filter (see [`Filter::update`], which adds the sign test).
    fn step(&mut self, sample: &ImuSample, dt_s: f64) -> UpdateOutcome {
        if let Some(skip) = reject_sample(sample, dt_s) {
            return skip;
        }
        let p = self.params;
        // Where no age is declared, the filter measures it (`speed_delay_max_s`).
        let search = p.speed_delay_s == 0.0 && p.speed_delay_max_s > 0.0;
        let saturated = accel_saturated(&sample.accel_m_s2, p.accel_saturation_m_s2);
        // Over a gap the best rate and specific force are their means over the last half
        // second (see `lost_samples`); the rest detector's are those before this sample.
        let (step, rate) = self.state.lost_samples.step(
            dt_s,
            &sample.gyro_rad_s,
            &self.state.rest.mean_gyro_rad_s(),
        );
        let gap = step == StepKind::Gap;
        let offset = self.state.accel_offset_m_s2;
        let f_step = if gap {
            self.state.rest.mean_accel_m_s2()
        } else {
            sample.accel_m_s2
        } - offset;
        let at_rest = self.update_rest(sample, dt_s);
        if !at_rest {
            self.state.rest_windows.clear();
        }
        self.state.status.at_rest = at_rest;
        self.state.status.accel_rejected = saturated;
        self.state.status.accel_weight = if saturated { 0.0 } else { 1.0 };
        if !self.state.aligned {
            let (done, q) = self
                .state
                .alignment
                .step(&(sample.accel_m_s2 - offset), dt_s);
            if let Some(q) = q {
                self.state.q = q;
            }
            self.state.aligned = done;
            if done {
                self.apply_level_prior();
            }
            self.state.status.initialising = true;
            return UpdateOutcome::Applied;
        }
        // Initialising until the speed has once been known (its 1σ tells the rest).
        self.state.speed_known |= self.state.covariance[(DV, DV)] <= sq(SPEED_KNOWN_SIGMA_M_S);
        self.state.status.initialising = !self.state.speed_known;
        let f = sample.accel_m_s2 - offset;
        let c = dcm_from_quaternion(&self.state.q);
        let gs = self.state.gyro_g_sensitivity;
        let mz = self.state.gyro_yaw_coupling;
        let g_rate = |f: &Vector3<f64>, w: &Vector3<f64>| {
            Vector3::new(gs[0] * f.x + mz[0] * w.z, gs[1] * f.y + mz[1] * w.z, 0.0)
        };
        let w = sample.gyro_rad_s - self.state.bias_rad_s;
        let w = w - g_rate(&f, &w);
        let w_step = rate - self.state.bias_rad_s;
        let w_step = w_step - g_rate(&f_step, &w_step);
        self.propagate(&w_step, &f_step, &c, dt_s, !saturated);
        if gap {
            // The means carried the state over the gap: what the rates and the acceleration
            // did meanwhile is unknown. (The lateral and vertical channels skip this sample:
            // it stands for none of the time before it.)
            let st = &mut self.state;
            let rate = GAP_RATE_SIGMA_DEG_S.to_radians() * dt_s;
            for i in 0..3 {
                st.covariance[(i, i)] += rate * rate;
            }
            st.covariance[(DV, DV)] += sq(GAP_ACCEL_SIGMA_M_S2 * dt_s);
        }
        let c = dcm_from_quaternion(&self.state.q);
        // ∂u/∂δθ = Ĉᵀ[e_z×]: row j is [C₁ⱼ, −C₀ⱼ, 0]; û_j = C₂ⱼ.
        let du = |j: usize| (c[(1, j)], -c[(0, j)]);
        let mut dx = Row::zeros();
        let v = self.state.speed_m_s;
        // f_y = v̇ ψ + v (ω_z − ω_x ϑ) + L ω̇_z + g u_y.
        let (psi, theta) = (self.state.mount_yaw_rad, self.state.mount_pitch_rad);
        let lever = self.state.lever_arm_m;
        let a_x = self.state.speed_rate_m_s2(&f, &w, &c);
        // (What a gap or a saturated sample gives is no signal.)
        let [lp0, lp1] = &mut self.state.lateral_low_pass;
        // (Before its first sample the low-pass has no rate to differentiate against.)
        let w_z_before = lp1.is_initialised().then(|| lp1.value()[1]);
        let [e_y, w_z, w_x, a_x_lp] = if saturated || gap {
            lp1.value()
        } else {
            lp1.step(lp0.step([f.y - G * c[(2, 1)], w.z, w.x, a_x], dt_s), dt_s)
        };
        // The yaw acceleration of the lever arm's `L ω̇_z`, from the same low-passed yaw rate (a
        // raw one carries the mount's vibration, which would pull `L` as it pulls the speed).
        let yaw_accel = match w_z_before {
            Some(before) if dt_s > 0.0 => (w_z - before) / dt_s,
            _ => 0.0,
        };
        self.state.yaw_accel_rad_s2 = yaw_accel;
        if at_rest {
            if self.state.speed_input_m_s.is_none() {
                // Zero-velocity update (a speed input, where there is one, knows better).
                let mut h = Row::zeros();
                h[DV] = 1.0;
                self.measure(&mut dx, &h, -v, 1e-4);
            }
            // Gravity and the bias from the rest's windows, one window late (see `RestWindows`).
            // (The windows average what the rest detector saw: an idling engine's shaking left
            // in a raw 0.5 s mean — 29 Hz does not fit it whole — would read as bias and tilt.)
            let seen = self.state.rest_input();
            if let Some(w) = self.state.rest_windows.add(&seen, saturated, dt_s) {
                let var = sq(p.rest_accel_noise_m_s2) * w.sample_s / w.length_s;
                // The window's specific force, the accelerometer less the offset (`None`: all
                // its samples saturated).
                let window_f = w.accel_m_s2.map(|a| a - offset);
                // (X and Y: at a vehicle's tilts Z's gravity says next to nothing of the tilt,
                // and Z's own offset and scale, which the model leaves out, would pull the
                // tilt, and with it the offset, by a little at every window.)
                if let Some(mean_f) = window_f {
                    for j in 0..2 {
                        let (a, b) = du(j);
                        let mut h = Row::zeros();
                        h[0] = G * a;
                        h[1] = G * b;
                        h[DA + j] = 1.0;
                        self.measure(&mut dx, &h, mean_f[j] - G * c[(2, j)], var);
                    }
                }
                let var = sq(p.gyro_noise_deg_s_rt_hz.to_radians()) / w.length_s;
                // (The rate at rest is the bias and the g-sensitivity's share of gravity; this
                // sample's `f` where the window has none.)
                let mean_f = window_f.unwrap_or(f);
                for j in 0..3 {
                    let mut h = Row::zeros();
                    h[DB + j] = 1.0;
                    let mut r = w.gyro_rad_s[j] - self.state.bias_rad_s[j];
                    if j < 2 {
                        h[DS + j] = mean_f[j];
                        r -= gs[j] * mean_f[j];
                    }
                    self.measure(&mut dx, &h, r, var);
                }
            }
        } else if !saturated && !gap {
            let (a, b) = du(1);
            let mut h = Row::zeros();
            h[0] = G * a;
            h[1] = G * b;
            let w_z = w_z - w_x * theta;
            h[DV] = w_z;
            h[DB + 2] = -v;
            h[DM] = a_x_lp;
            h[DL] = yaw_accel;
            h[DLY] = -sq(w_z);
            h[DP] = -v * w_x;
            h[DA + 1] = 1.0;
            let r = e_y - v * w_z - a_x_lp * psi - lever * yaw_accel
                + self.state.lever_arm_left_m * sq(w_z);
            // The model error is what the residuals show, where they show more than the setting
            // (rough ground: bounce and body roll).
            let mut var = p.lateral_noise_m_s2 * p.lateral_noise_m_s2;
            if !self.state.speed_known {
                // The slip of the speed the car may have: the estimate's, or within its 1σ
                // (switched on at speed, the estimate starts at 0 and the car does not).
                let v_sq = v * v + self.state.covariance[(DV, DV)].max(0.0);
                var += sq(self.coefficients.unknown_speed_slip_rate_rad_s) * v_sq;
            }
            if p.lateral_adapt_s > 0.0 {
                let k = (dt_s / p.lateral_adapt_s).min(1.0);
                self.state.lateral_residual_mean_square +=
                    (r * r - self.state.lateral_residual_mean_square) * k;
                var = var.max(self.state.lateral_residual_mean_square);
            }
            // The model error is correlated over far longer than a sample: the channel is worth
            // one measurement of that variance per `LATERAL_STEP_S`, at any sample rate.
            let var = var * (LATERAL_STEP_S / dt_s.max(1e-6));
            self.measure_counted(&mut dx, &h, r, var, dt_s / SIGN_TEST_CORRELATION_S);
            let me = &mut self.state.model_error;
            me.0 += (r - me.0) * (dt_s / MODEL_ERROR_TAU_S).min(1.0);
            me.1 += (me.0 * me.0 - me.1) * (dt_s / 10.0).min(1.0);
            self.measure_vertical(&mut dx, (&f, &w, a_x), &c, dt_s);
        }
        self.state.since_speed_input_s += dt_s;
        let input = self.state.speed_input_m_s.take();
        let now = (self.state.time_s, self.state.imu_speed_m_s);
        if let Some(speed) = input.filter(|s| !self.state.held_input.is_held(*s, dt_s, now)) {
            let since = self.state.since_speed_input_s;
            let independent = (since / SIGN_TEST_CORRELATION_S).min(1.0);
            self.state.since_speed_input_s = 0.0;
            // The input reads `k v` (its scale `k`, see `speed_scale_sigma_pct`).
            let k = self.state.speed_input_scale;
            // (Inputs faster than one per `SPEED_STEP_S` share their errors: together they are
            // worth one.)
            let var =
                p.speed_noise_m_s * p.speed_noise_m_s * (SPEED_STEP_S / since.max(1e-6)).max(1.0);
            // A late input against the estimate of its own time (the history, moved with every
            // correction since), its error that of now less what the tilt and the offset made
            // of the acceleration in between. Its age is the declared one, or where none is,
            // the one measured (`DelaySearch`).
            let delay_s = if search {
                self.state.delay_search.age_s
            } else {
                p.speed_delay_s
            };
            let late = delay_s > 0.0 && self.state.time_sign > 0.0;
            let (then, uncovered_s) = if late {
                let history = &self.state.speed_history;
                (history.at_age(delay_s, v), history.uncovered_s(delay_s))
            } else {
                (v, 0.0)
            };
            // An unsigned input takes the sign of the estimate it is compared with; while the
            // speed is unknown (a start in motion) and its sign with it, forward.
            // Below a walking pace an unsigned input says only that: the sign is left to the
            // accelerometer, which tells a departure forward from one in reverse.
            let sigma_v = libm::sqrt(self.state.covariance[(DV, DV)].max(0.0));
            let unsigned = !(p.speed_signed || speed < 0.0);
            let (signed, var) = if unsigned && speed < UNSIGNED_SPEED_FLOOR_M_S {
                (0.0, var.max(sq(UNSIGNED_SPEED_FLOOR_M_S) / 3.0))
            } else if !unsigned {
                (self.state.time_sign * speed, var)
            } else if sign_unknown(sigma_v, then) {
                // A guess, forward; the filter of the other sign tests it.
                (
                    self.state.time_sign * self.state.speed_sign_guess * speed,
                    var,
                )
            } else {
                (libm::copysign(speed, then), var)
            };
            let mut h = Row::zeros();
            h[DV] = k;
            h[DK] = then;
            if late {
                // The speed of then is the speed of now less what the tilt and the offset
                // made of the acceleration since (`F[δv, ·]` over the input's age).
                let age = delay_s;
                let f_v = VehicleTiltState::speed_rate_tilt_offset_jacobian(&c);
                for (i, f) in [0, 1, DA].into_iter().zip(f_v) {
                    h[i] = -k * f * age;
                }
            }
            let r = signed - k * then;
            if search && self.state.time_sign > 0.0 && speed >= SPEED_SCALE_MIN_SPEED_M_S {
                let max_s = p.speed_delay_max_s;
                self.state.delay_search.observe(now, signed, k, max_s);
            }
            // The scale is measured only at speed: slower, the input's noise and resolution
            // (OBD-II's whole km/h) are much of it. Nor where the history does not reach back
            // to the input's time: the estimate of then is not known there.
            if then.abs() < SPEED_SCALE_MIN_SPEED_M_S || uncovered_s > 0.0 {
                h[DK] = 0.0;
            }
            let var = var + sq(LATE_INPUT_UNCOVERED_ACCEL_M_S2 * uncovered_s);
            self.state.speed_residuals.0 += r * r;
            self.state.speed_residuals.1 += 1;
            // The input's own noise, where larger than declared (`SpeedNoise`).
            let innovation = r - h.dot(&dx);
            let hph = h.dot(&(self.state.covariance * h));
            let counted = self.state.speed_known && !self.state.held_input.repeat;
            let var = self
                .state
                .speed_noise
                .observe(innovation, hph, dx[DV], since, counted, var);
            self.measure_counted(&mut dx, &h, r, var, independent);
            self.state.speed_noise.updated(dx[DV]);
        }
        self.inject(&dx);
        self.state.speed_noise.corrected(dx[DV]);
        if p.speed_delay_s > 0.0 || (search && self.state.since_speed_input_s.is_finite()) {
            // (The speed of `τ` ago is that of now less `τ F[δv, ·] δx` of the tilt and offset.)
            let f_v = VehicleTiltState::speed_rate_tilt_offset_jacobian(&c);
            let rate = -(f_v[0] * dx[0] + f_v[1] * dx[1] + f_v[2] * dx[DA]);
            self.state.speed_history.shift(dx[DV], rate);
            self.state.speed_history.push(dt_s, self.state.speed_m_s);
        }
        UpdateOutcome::Applied
    }
}

impl Filter for VehicleTilt {
    fn name(&self) -> &'static str {
        "vehicle"
    }

    fn update(&mut self, sample: &ImuSample, dt_s: f64) -> UpdateOutcome {
        if self.reversed.is_none() && self.sign_is_a_guess() {
            self.state.since_sign_test_s = 0.0;
            self.state.log_likelihood = 0.0;
            let mut other = self.state.clone();
            other.speed_sign_guess = -1.0;
            self.reversed = Some(other);
        }
        // (`step` takes the input; the other filter needs it too.)
        let input = self.state.speed_input_m_s;
        let outcome = self.step(sample, dt_s);
        if self.reversed.is_some() {
            self.state.since_sign_test_s += dt_s;
            self.test_sign(sample, dt_s, input);
            // Until the sign is known, neither is the speed.
            self.state.status.initialising |= self.reversed.is_some();
        }
        outcome
    }

    fn attitude(&self) -> UnitQuaternion<f64> {
        self.state.q
    }

    fn status(&self) -> FilterStatus {
        // Roll and pitch errors are the level-frame tilt errors seen in the heading frame.
        let c = dcm_from_quaternion(&self.state.q);
        let psi = libm::atan2(c[(1, 0)], c[(0, 0)]);
        let (s, co) = (libm::sin(psi), libm::cos(psi));
        let p = &self.state.covariance;
        let (xx, xy, yy) = (p[(0, 0)], p[(0, 1)], p[(1, 1)]);
        let model = MODEL_ERROR_SCALE_SQ * self.state.model_error.1 / (G * G);
        let roll = co * co * xx + 2.0 * co * s * xy + s * s * yy + model;
        let pitch = s * s * xx - 2.0 * co * s * xy + co * co * yy + model;
        FilterStatus {
            roll_sigma_rad: libm::sqrt(roll.max(0.0)),
            pitch_sigma_rad: libm::sqrt(pitch.max(0.0)),
            ..self.state.status
        }
    }

    fn reset(&mut self) {
        let params = self.params;
        let old = core::mem::replace(self, Self::new(params)).state;
        let st = &mut self.state;
        // Statistics of the whole run, not of the motion, and the direction of time.
        st.thermal_walk = old.thermal_walk;
        st.speed_residuals = old.speed_residuals;
        st.time_sign = old.time_sign;
        // The gyro bias survives a re-alignment: it belongs to the sensor, not the motion.
        st.bias_rad_s = old.bias_rad_s;
        let p = &old.covariance;
        let bias_var = p[(DB, DB)]
            .max(p[(DB + 1, DB + 1)])
            .max(p[(DB + 2, DB + 2)]);
        st.covariance = Self::initial_covariance(&params, &self.coefficients, Some(bias_var));
        // So do the mount's misalignment and the lever arm (the installation's), the speed
        // input's scale (the vehicle's), with their variances,
        st.mount_yaw_rad = old.mount_yaw_rad;
        st.mount_pitch_rad = old.mount_pitch_rad;
        st.lever_arm_m = old.lever_arm_m;
        st.lever_arm_left_m = old.lever_arm_left_m;
        st.speed_input_scale = old.speed_input_scale;
        for i in [DM, DP, DL, DLY, DK] {
            st.covariance[(i, i)] = p[(i, i)];
        }
        // and the accelerometer's offset and the gyro's g-sensitivity and misalignment (the
        // sensor's), with their covariance (the last block, `DA..N`).
        st.accel_offset_m_s2 = old.accel_offset_m_s2;
        st.gyro_g_sensitivity = old.gyro_g_sensitivity;
        st.gyro_yaw_coupling = old.gyro_yaw_coupling;
        st.covariance
            .fixed_view_mut::<{ N - DA }, { N - DA }>(DA, DA)
            .copy_from(&p.fixed_view::<{ N - DA }, { N - DA }>(DA, DA));
    }

    crate::filters::capabilities!(SpeedAided, BiasEstimating, TimeReversible);
}

impl Restorable for VehicleTilt {
    type State = VehicleTiltState;
    fn state(&self) -> &VehicleTiltState {
        &self.state
    }
    fn restore(&mut self, state: VehicleTiltState) {
        // (A sign test in progress is not part of the state: the restored filter keeps its sign.)
        self.reversed = None;
        self.state = state;
    }
}

impl SpeedAided for VehicleTilt {
    fn set_speed(&mut self, speed_m_s: f64) {
        if crate::sample::plausible_speed(speed_m_s) {
            self.state.speed_input_m_s = Some(speed_m_s);
        }
    }

    fn speed_estimate_m_s(&self) -> Option<f64> {
        Some(self.state.time_sign * self.state.speed_m_s)
    }

    fn speed_input_scale(&self) -> Option<(f64, f64)> {
        let st = &self.state;
        (st.speed_residuals.1 > 0).then(|| {
            (
                st.speed_input_scale,
                libm::sqrt(st.covariance[(DK, DK)].max(0.0)),
            )
        })
    }
}

impl BiasEstimating for VehicleTilt {
    fn gyro_bias(&self) -> Vector3<f64> {
        self.state.bias_rad_s
    }

    fn gyro_bias_sigma_rad_s(&self) -> Vector3<f64> {
        Vector3::from_fn(|i, _| libm::sqrt(self.state.covariance[(DB + i, DB + i)].max(0.0)))
    }

    fn set_gyro_bias(&mut self, bias_rad_s: Vector3<f64>, sigma_rad_s: f64) {
        self.state.bias_rad_s = bias_rad_s;
        for i in 0..3 {
            for j in 0..N {
                self.state.covariance[(DB + i, j)] = 0.0;
                self.state.covariance[(j, DB + i)] = 0.0;
            }
            self.state.covariance[(DB + i, DB + i)] = sigma_rad_s * sigma_rad_s;
        }
    }

    fn set_temperature_c(&mut self, temp_c: f64) {
        self.state.thermal_walk.set_temperature_c(temp_c);
    }
}

impl TimeReversible for VehicleTilt {
    fn set_time_reversed(&mut self, reversed: bool) {
        // Played backwards the body moves along −X: the same equations hold with −v.
        self.state.time_sign = if reversed { -1.0 } else { 1.0 };
    }
}

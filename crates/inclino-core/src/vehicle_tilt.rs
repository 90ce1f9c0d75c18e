//! `VehicleTilt`: tilt of a sensor fixed in a wheeled vehicle, without a speed input — the
//! forward speed is estimated from the vehicle's own kinematics.
//!
//! ## The physics
//! A wheeled vehicle moves along its body X (no side slip, no lift), so its velocity in body axes
//! is `[v, 0, 0]` and the specific force is
//! `f = [v̇, v ω_z, −v ω_y] + g u`, `u` the up direction in body axes (`v̇` longitudinal, `v ω_z`
//! centripetal in a turn). A free-platform filter reads a sustained turn (`v ω_z` of 0.3 g for
//! seconds) or a braking (`v̇`) as tilt; no low-pass can tell them apart, because they last as long
//! as the tilts do. Knowing `v` removes both — the speed input of [`InertialTilt`]. Without it,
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
//! sensor's own vibration is no turn of the car).
//!
//! ## The estimator
//! An error-state Kalman filter (nominal attitude `q` body → level, signed forward speed `v`, gyro
//! bias `b`, the mount's yaw misalignment `ψ` — the velocity in sensor axes is `v [1, ψ, 0]` to
//! first order — and the lever arm `L`; error state
//! `x = [δθ (3, level frame), δv, δb (3, body), δψ, δL]`, with `C_true = exp([δθ×]) Ĉ`):
//! * propagation: `q ← q ⊗ exp((ω − b) h)`, `v ← v + (f_x + v ω_z ψ + L ω_z² − g u_x) h`;
//!   `δθ̇ = −Ĉ δb`, `δv̇ = −g ∂u_x/∂δθ · δθ + ω_z ψ δv + v ω_z δψ + ω_z² δL`, `δḃ` a random
//!   walk, where `∂u/∂δθ = Ĉᵀ[e_z×]`;
//! * in motion, one scalar measurement per sample: `r = f_y − g û_y − v̂ ω̂_z − a_x ψ̂ − L̂ ω̇_z`
//!   (`a_x` the longitudinal acceleration: a misaligned mount sees part of it sideways), with
//!   `H = [g ∂u_y/∂δθ, ω̂_z, 0, 0, −v̂, a_x, ω̇_z]` and noise `lateral_noise_m_s2` (side slip,
//!   vibration), raised to the residuals' own mean square over `lateral_adapt_s` on rough ground;
//!   and every [`VERTICAL_STEP_S`] the band-passed vertical residual, `H[δv] = −ω_y` (band);
//! * at rest: `v = 0` at every sample; gravity `f − g û` (3 measurements) and the bias `ω − b̂ = 0`
//!   from the means of 0.5 s windows, each used one window late ([`REST_WINDOW_S`]);
//! * with a speed input (see [`SpeedAided::set_speed`]): `v` measured directly, against the estimate
//!   of the input's own time where it is late, signed by the estimate where it is unsigned.
//!
//! The filter does not assume it starts at rest: the speed starts unknown and `initialising`
//! stays set until it has been known ([`SPEED_KNOWN_SIGMA_M_S`]). A rest is taken only where the
//! state agrees with standing still (see `rest_gate_m_s2`). Measurements are processed one scalar
//! at a time (no matrix inverse). Health flags: `initialising`, `at_rest`, `accel_rejected` for a
//! saturated sample (the speed then coasts and its variance grows). The 1σ roll and pitch are the
//! covariance's plus the model's own error (see [`MODEL_ERROR_TAU_S`]).
//!
//! [`InertialTilt`]: crate::inertial_tilt::InertialTilt
use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};

use crate::alignment::Alignment;
use crate::filter::{
    accel_saturated, reject_sample, BiasEstimating, Filter, FilterStatus, Restorable, SpeedAided,
    TimeReversible, UpdateOutcome,
};
use crate::param_table::Param;
use crate::rest_detector::RestDetector;
use crate::rotation::{dcm_from_quaternion, quaternion_from_rotation_vector};
use crate::sample::ImuSample;
use crate::sq;
use crate::STANDARD_GRAVITY_M_S2 as G;

/// Settings, in human units. The noise defaults describe an MPU6050 in a car or off-road
/// vehicle; they were chosen once on the simulated drives (`inclino experiment vehicle`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleTiltParams {
    /// Gyro white-noise density, °/s/√Hz (default 0.005, MPU6050).
    pub gyro_noise_deg_s_rt_hz: f64,
    /// Gyro bias random walk, °/s/√s (default 0.006).
    pub bias_walk_deg_s_rt_s: f64,
    /// Longitudinal acceleration noise (accelerometer noise and model error on `v̇`),
    /// m/s²/√Hz (default 0.05).
    pub longitudinal_noise_m_s2_rt_hz: f64,
    /// Lateral model error (side slip, lever arm, body roll vibration), 1σ, m/s² (default 0.3):
    /// the least the filter assumes.
    pub lateral_noise_m_s2: f64,
    /// Time over which the lateral residuals' mean square is taken as the model error where it
    /// exceeds `lateral_noise_m_s2²`, s (default 5; 0: a fixed `lateral_noise_m_s2`).
    pub lateral_adapt_s: f64,
    /// Accelerometer noise at rest, 1σ per axis, m/s² (default 0.05).
    pub rest_accel_noise_m_s2: f64,
    /// 1σ of a speed input, m/s (default 0.05).
    pub speed_noise_m_s: f64,
    /// Age of a speed input when it arrives, s (default 0: current). A GNSS receiver's speed is
    /// 0.1–0.5 s old when it is read; compared with the filter's speed of now it reads every
    /// acceleration as a speed error. Up to [`SPEED_HISTORY_S`]; ignored in a time-reversed pass.
    pub speed_delay_s: f64,
    /// Rest detection: largest deviation of the gyro from its 0.5 s mean, °/s (default 2).
    pub rest_gyro_deg_s: f64,
    /// Rest detection: largest deviation of the accelerometer from its 0.5 s mean, m/s² (0.5).
    pub rest_accel_m_s2: f64,
    /// Rest detection: how long both must hold, s (default 1.5).
    pub rest_min_s: f64,
    /// Rest ends as soon as the accelerometer, low-passed over [`REST_EXIT_TAU_S`], departs by
    /// this much from its mean over the rest, m/s², or by 4σ of its scatter at rest where a
    /// running engine shakes it more, at most twice this (default 0.2; infinite: only the
    /// detector decides). A vehicle pulling away accelerates smoothly, and the
    /// detector, which compares each sample with a 0.5 s mean, notices it late or not at all:
    /// meanwhile the zero-velocity update holds the speed at 0 and the rest measurement takes the
    /// acceleration for tilt.
    pub rest_exit_m_s2: f64,
    /// Initial alignment window (mean accelerometer), s (default 0.5).
    pub alignment_s: f64,
    /// Initial 1σ of the gyro bias, °/s (default 0.1: a calibrated MPU6050's residual offset,
    /// ±0.05 °/s; an uncalibrated one needs about 3, and a rest to find it). In a start in
    /// motion the bias in pitch is seen only through the speed it drifts, so a loose prior here
    /// costs degrees of pitch for the first minute.
    pub initial_bias_sigma_deg_s: f64,
    /// Accelerometer saturation per axis, m/s² (samples at or above are not used; default
    /// infinite = unknown).
    pub accel_saturation_m_s2: f64,
    /// Initial 1σ of the mount's yaw misalignment (sensor X against the direction of travel),
    /// degrees (default 5; 0 assumes a perfectly aligned mount).
    pub mount_yaw_sigma_deg: f64,
    /// Initial 1σ of the forward speed, m/s (default 20: the filter may be switched on, or
    /// restarted, while the vehicle drives; 0 assumes it starts at rest). The speed becomes known
    /// at the first rest (zero-velocity update), from a speed input, from the turns (the lateral
    /// accelerometer measures `v ω_z`) and from the road's crests and dips (the vertical one
    /// measures `−v ω_y`); `initialising` stays set until its 1σ is below
    /// [`SPEED_KNOWN_SIGMA_M_S`].
    pub initial_speed_sigma_m_s: f64,
    /// Initial 1σ of roll and pitch after the alignment, degrees (default 10: the alignment takes
    /// the mean accelerometer for gravity, which a vehicle that is already moving makes wrong by
    /// its acceleration over g).
    pub initial_tilt_sigma_deg: f64,
    /// 1σ of a vehicle's roll and pitch against the level before the sensor is read, degrees
    /// (default 4: road grades and cross-falls of a few percent, and a mount that `level` has
    /// not squared). Applied once, at the end of the alignment: where the vehicle was already
    /// moving, it keeps an alignment spoilt by the acceleration from being believed; at rest the
    /// first rest's gravity overrides it within a second. 0 or infinite: not used.
    pub level_prior_sigma_deg: f64,
    /// A rest is accepted only where the accelerometer's mean agrees with the gravity that the
    /// attitude predicts, within 3σ of the tilt plus this margin, m/s² (default 0.2), and the
    /// speed estimate is within 3σ (+[`REST_SPEED_MARGIN_M_S`]) of 0. A vehicle braking smoothly to a stop looks
    /// steady to the detector for seconds; taken for rest, its deceleration reads as a pitch
    /// (2 m/s² is 11.5°). A rest that holds 3 s beyond `rest_min_s` with the speed near 0 is
    /// accepted whatever the gravity check says (no braking lasts that long at a standstill).
    pub rest_gate_m_s2: f64,
    /// Whether a speed input carries its sign (default false): an unsigned one (GNSS speed over
    /// ground, OBD-II, most CAN speeds) takes the sign of the filter's own estimate, so that
    /// reversing is not fed as driving forward. A negative input is always taken as signed.
    pub speed_signed: bool,
    /// Model error of the vertical channel, 1σ of its band-passed residual, m/s² (default 0.1;
    /// infinite: not used). Over a crest or a dip the path turns in pitch and the vertical
    /// accelerometer reads `−v ω_y`; band-passed (0.5–5 s) it measures the speed without the
    /// suspension's fast pitching and without any constant offset (see [`VERTICAL_STEP_S`]).
    pub vertical_noise_m_s2: f64,
    /// The sensor's distance ahead of the rear axle, m (default 0; the estimate starts here). A
    /// car turns about a point on its rear axle; a sensor ahead of it moves sideways in a turn
    /// and sees `L ω̇_z` sideways and `−L ω_z²` along X (at full lock and 1.2 m, 0.5 m/s² each
    /// way: 3° of tilt).
    pub lever_arm_m: f64,
    /// Initial 1σ of that distance, m (default 1.5; 0: `lever_arm_m` is known). Turns make it
    /// observable.
    pub lever_arm_sigma_m: f64,
    /// Rest also ends as soon as the gyro departs by this much from its mean over the rest, °/s,
    /// or by 4σ of its scatter at rest (default 0.3; infinite: only the detector decides). A
    /// car pulling away squats before it has moved far; the rest's bias measurement would take
    /// that pitch rate for gyro bias.
    pub rest_exit_gyro_deg_s: f64,
    /// The accelerometer's offset that its calibration left, 1σ per axis, m/s² (default 0.05:
    /// an MPU6050's zero-g drift of 0.5 mg/°C over 10 °C). At one heading no filter can tell it
    /// from a tilt, so it is part of the reported 1σ (it does not change the estimate).
    pub accel_offset_sigma_m_s2: f64,
}

/// An unsigned speed input below this is taken as "slower than this", not as a speed, m/s: its
/// sign would follow the estimate's, and the estimate's the input's, through every stop.
pub const UNSIGNED_SPEED_FLOOR_M_S: f64 = 0.3;

/// A rest is accepted only where the speed estimate is within 3σ plus this of 0, m/s.
pub const REST_SPEED_MARGIN_M_S: f64 = 0.2;

/// The scatter at rest raises the exit thresholds by at most this factor, squared (2×): the
/// steady time before a rest can hold the last of the braking, which is no shaking to ignore.
const REST_EXIT_MOST: f64 = 4.0;

/// Time constant of the low-pass that the rest's exit test looks at, s.
pub const REST_EXIT_TAU_S: f64 = 0.05;

/// The speed's 1σ below which it counts as known (`initialising` clears, for good), m/s.
pub const SPEED_KNOWN_SIGMA_M_S: f64 = 1.0;

/// The vertical channel's band: the fast and slow first-order low-passes whose difference it
/// uses, s.
pub const VERTICAL_BAND_S: (f64, f64) = (0.5, 5.0);
/// Interval of the vertical measurement, s: the band-passed residual is correlated over about
/// the fast time constant, so it is taken twice per time constant, not at every sample.
pub const VERTICAL_STEP_S: f64 = 0.25;
/// Relative error of the vertical channel's `−v ω_y`, 1σ (see `measure_vertical`).
pub const VERTICAL_SCALE_ERROR: f64 = 0.2;

impl Default for VehicleTiltParams {
    fn default() -> Self {
        Self {
            gyro_noise_deg_s_rt_hz: 0.005,
            bias_walk_deg_s_rt_s: 0.006,
            longitudinal_noise_m_s2_rt_hz: 0.05,
            lateral_noise_m_s2: 0.3,
            lateral_adapt_s: 5.0,
            rest_accel_noise_m_s2: 0.05,
            speed_noise_m_s: 0.05,
            speed_delay_s: 0.0,
            rest_gyro_deg_s: 2.0,
            rest_accel_m_s2: 0.5,
            rest_min_s: 1.5,
            rest_exit_m_s2: 0.2,
            alignment_s: 0.5,
            initial_bias_sigma_deg_s: 0.1,
            accel_saturation_m_s2: f64::INFINITY,
            mount_yaw_sigma_deg: 5.0,
            initial_speed_sigma_m_s: 20.0,
            initial_tilt_sigma_deg: 10.0,
            level_prior_sigma_deg: 4.0,
            rest_gate_m_s2: 0.2,
            speed_signed: false,
            vertical_noise_m_s2: 0.1,
            lever_arm_m: 0.0,
            lever_arm_sigma_m: 1.5,
            rest_exit_gyro_deg_s: 0.3,
            accel_offset_sigma_m_s2: 0.05,
        }
    }
}

/// Index of the error-state blocks.
const DV: usize = 3;
const DB: usize = 4;
const DM: usize = 7;
const DL: usize = 8;
const N: usize = 9;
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
    /// Covariance of `[δθ (rad, level frame), δv (m/s), δb (rad/s), δψ (rad)]`.
    pub covariance: Cov,
    /// Mean square of the lateral residual over `lateral_adapt_s`, (m/s²)².
    pub lateral_residual_mean_square: f64,
    /// Sum of the squared speed-input residuals (input − the estimate it was compared with),
    /// (m/s)², and their count: their mean is smallest at the input's true age, which is how
    /// `inclino calibrate speed-delay` finds `speed_delay_s`.
    pub speed_residuals: (f64, u64),
    /// The vertical channel's low-passes (see [`VERTICAL_BAND_S`]): the vertical residual
    /// `f_z − g û_z` fast and slow, m/s², and the pitch rate `ω_y − b_y` fast and slow, rad/s.
    pub vertical_band: [f64; 4],
    /// Time since the last vertical measurement, s.
    pub vertical_clock_s: f64,
    /// The lateral residual low-passed over [`MODEL_ERROR_TAU_S`] (vibration averaged out),
    /// m/s², and the mean square of that over 10 s, (m/s²)²: the model's own error, which the
    /// reported 1σ of roll and pitch include (the covariance alone knows only the noise the
    /// model admits).
    pub model_error: (f64, f64),
    /// The sensor's distance ahead of the rear axle, m.
    pub lever_arm_m: f64,
    /// The yaw rate low-passed over [`YAW_RATE_TAU_S`], rad/s (the car's turn, not the sensor's
    /// vibration), and the last raw one: their difference over the time constant is the yaw
    /// acceleration `ω̇_z`, low-passed, 90° late at high frequencies (so the sensor's vibration,
    /// which the gyro sees a sample late, does not correlate with it).
    pub yaw_rate_lp: [f64; 2],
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
    /// The accelerometer and gyro low-passed over [`REST_EXIT_TAU_S`], for the rest's exit
    /// test (an idling engine's 30 Hz shaking averages out; a pull-away does not).
    exit_lp: (Vector3<f64>, Vector3<f64>),
    /// The speed input for the next sample, m/s.
    pub speed_input_m_s: Option<f64>,
    /// The rest's windows, used one late.
    rest_windows: RestWindows,
    /// Whether the speed has been known (1σ below [`SPEED_KNOWN_SIGMA_M_S`]) since the start.
    pub speed_known: bool,
    /// Recent speed estimates, for a late speed input (`speed_delay_s`).
    speed_history: SpeedHistory,
    /// +1 forward in time, −1 in the offline smoother's backward pass.
    pub time_sign: f64,
    /// The flags of the last update.
    pub status: FilterStatus,
}

/// Time constant of the low-pass of the lateral residual that measures the model's error, s.
pub const MODEL_ERROR_TAU_S: f64 = 1.0;
/// The reported 1σ of roll and pitch adds this many times the model's error (the low-passed
/// lateral residual over g), squared: 2σ of it, so that the error stays within the reported 2σ
/// for about 95 % of the time on the simulated drives.
const MODEL_ERROR_SCALE_SQ: f64 = 4.0;

/// Time constant of the yaw acceleration's differentiator, s.
pub const YAW_RATE_TAU_S: f64 = 0.2;

impl VehicleTiltState {
    /// The yaw acceleration, rad/s².
    fn yaw_accel_rad_s2(&self) -> f64 {
        (self.yaw_rate_lp[1] - self.yaw_rate_lp[0]) / YAW_RATE_TAU_S
    }
}

impl VehicleTiltState {
    /// The sensor's yaw in the vehicle this estimate implies, rad (the `yaw` of a
    /// [`Mount`](crate::mount::Mount)): `−ψ`.
    pub fn mount_yaw_in_vehicle_rad(&self) -> f64 {
        -self.mount_yaw_rad
    }

    /// 1σ of the mount yaw estimate, rad.
    pub fn mount_yaw_sigma_rad(&self) -> f64 {
        libm::sqrt(self.covariance[(DM, DM)].max(0.0))
    }
}

/// Length of a rest window, s: longer than the rest's exit takes to notice a pull-away.
pub const REST_WINDOW_S: f64 = 0.5;

/// A window of a rest: the means it measured.
#[derive(Debug, Clone, Copy)]
struct RestWindow {
    /// Mean specific force over the unsaturated samples, m/s² (`None`: all saturated).
    accel_m_s2: Option<Vector3<f64>>,
    /// Mean rate, rad/s.
    gyro_rad_s: Vector3<f64>,
    /// Length, s.
    length_s: f64,
    /// Mean sample interval, s.
    sample_s: f64,
}

/// The rest's measurements, taken one window late: a window's means are used only once the
/// next window is complete and still at rest. The last moments of a rest — a car that has just
/// begun to pull away, before the exit test sees it — never reach the state: at rest every
/// sample is a confident measurement of tilt and bias, and a pull-away's first 0.1 m/s² read as
/// 0.6° of pitch and its squat as gyro bias.
#[derive(Debug, Clone, Copy, Default)]
struct RestWindows {
    accel_sum: Vector3<f64>,
    accel_n: u32,
    gyro_sum: Vector3<f64>,
    n: u32,
    length_s: f64,
    pending: Option<RestWindow>,
}

impl RestWindows {
    /// Add a sample at rest; a window to measure with when one is due.
    fn add(&mut self, sample: &ImuSample, saturated: bool, dt_s: f64) -> Option<RestWindow> {
        if !saturated {
            self.accel_sum += sample.accel_m_s2;
            self.accel_n += 1;
        }
        self.gyro_sum += sample.gyro_rad_s;
        self.n += 1;
        self.length_s += dt_s;
        if self.length_s < REST_WINDOW_S {
            return None;
        }
        let done = RestWindow {
            accel_m_s2: (self.accel_n > 0).then(|| self.accel_sum / f64::from(self.accel_n)),
            gyro_rad_s: self.gyro_sum / f64::from(self.n),
            length_s: self.length_s,
            sample_s: self.length_s / f64::from(self.n),
        };
        let pending = self.pending.replace(done);
        *self = Self {
            pending: self.pending,
            ..Self::default()
        };
        pending
    }

    /// The rest ended: what was not yet used is dropped.
    fn clear(&mut self) {
        *self = Self::default();
    }
}

/// What a rest is compared with to see it end.
#[derive(Debug, Clone, Copy)]
struct RestReference {
    /// Mean specific force over the rest, m/s².
    accel_m_s2: Vector3<f64>,
    /// Squared departure from it that ends the rest: `rest_exit_m_s2²`, or 16× the scatter seen
    /// while steady (4σ) where the vehicle shakes more, (m/s²)².
    exit_sq: f64,
    /// Mean rate over the rest, rad/s.
    gyro_rad_s: Vector3<f64>,
    /// Squared departure of the gyro from it that ends the rest, (rad/s)².
    gyro_exit_sq: f64,
}

/// Spacing of the speed history, s.
const SPEED_HISTORY_STEP_S: f64 = 0.01;
const SPEED_HISTORY_LEN: usize = 128;
/// The longest `speed_delay_s` the history is sure to cover, s (entries are at least a step
/// apart, so at rates that do not divide it the history reaches further back).
pub const SPEED_HISTORY_S: f64 = SPEED_HISTORY_STEP_S * (SPEED_HISTORY_LEN - 1) as f64;

/// The filter's recent speed estimates, one every [`SPEED_HISTORY_STEP_S`], so that a late
/// speed input is compared with the estimate of the time it was measured.
#[derive(Debug, Clone)]
struct SpeedHistory {
    /// `(time since start, s; speed, m/s)`, a ring; `len` entries valid, `next` is written next.
    entries: [(f64, f64); SPEED_HISTORY_LEN],
    len: usize,
    next: usize,
    /// Time since start, s.
    time_s: f64,
}

impl SpeedHistory {
    fn new() -> Self {
        Self {
            entries: [(0.0, 0.0); SPEED_HISTORY_LEN],
            len: 0,
            next: 0,
            time_s: 0.0,
        }
    }

    /// Advance the clock by `dt_s` and record `speed_m_s` if the last entry is a step old.
    fn push(&mut self, dt_s: f64, speed_m_s: f64) {
        self.time_s += dt_s;
        let newest = (self.next + SPEED_HISTORY_LEN - 1) % SPEED_HISTORY_LEN;
        // (The tolerance keeps a rate that divides the step, 100 Hz, from skipping a sample
        // now and then by the clock's rounding.)
        if self.len == 0 || self.time_s - self.entries[newest].0 >= SPEED_HISTORY_STEP_S - 1e-9 {
            self.entries[self.next] = (self.time_s, speed_m_s);
            self.next = (self.next + 1) % SPEED_HISTORY_LEN;
            self.len = (self.len + 1).min(SPEED_HISTORY_LEN);
        }
    }

    /// The speed estimate `age_s` ago (linear between entries; `now_m_s` where the history is
    /// newer, the oldest entry where it does not reach back so far).
    fn at_age(&self, age_s: f64, now_m_s: f64) -> f64 {
        let t = self.time_s - age_s;
        let (mut later_t, mut later_v) = (self.time_s, now_m_s);
        for k in 1..=self.len {
            let (et, ev) = self.entries[(self.next + SPEED_HISTORY_LEN - k) % SPEED_HISTORY_LEN];
            if et <= t {
                let span = later_t - et;
                return if span > 0.0 {
                    ev + (later_v - ev) * (t - et) / span
                } else {
                    ev
                };
            }
            (later_t, later_v) = (et, ev);
        }
        later_v
    }
}

/// What the filter derives once from its settings (radians for the degrees of the settings).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleTiltCoefficients {
    /// Gyro white-noise density, rad/s/√Hz.
    pub gyro_noise_rad_s_rt_hz: f64,
    /// Gyro bias random walk, rad/s/√s.
    pub bias_walk_rad_s_rt_s: f64,
    /// The rest's gyro exit threshold, squared, (rad/s)².
    pub rest_exit_gyro_sq: f64,
}

impl VehicleTiltCoefficients {
    /// From the settings.
    pub fn new(p: &VehicleTiltParams) -> Self {
        Self {
            gyro_noise_rad_s_rt_hz: p.gyro_noise_deg_s_rt_hz.to_radians(),
            bias_walk_rad_s_rt_s: p.bias_walk_deg_s_rt_s.to_radians(),
            rest_exit_gyro_sq: sq(p.rest_exit_gyro_deg_s.to_radians()),
        }
    }
}

/// The filter.
#[derive(Debug, Clone)]
pub struct VehicleTilt {
    params: VehicleTiltParams,
    coefficients: VehicleTiltCoefficients,
    state: VehicleTiltState,
}

impl VehicleTilt {
    /// A filter with the given settings.
    pub fn new(params: VehicleTiltParams) -> Self {
        Self {
            params,
            coefficients: VehicleTiltCoefficients::new(&params),
            state: VehicleTiltState {
                q: UnitQuaternion::identity(),
                speed_m_s: 0.0,
                bias_rad_s: Vector3::zeros(),
                mount_yaw_rad: 0.0,
                covariance: Self::initial_covariance(&params, None),
                lateral_residual_mean_square: 0.0,
                speed_residuals: (0.0, 0),
                vertical_band: [0.0; 4],
                vertical_clock_s: 0.0,
                model_error: (0.0, 0.0),
                lever_arm_m: params.lever_arm_m,
                yaw_rate_lp: [0.0; 2],
                alignment: Alignment::new(params.alignment_s),
                aligned: false,
                rest: RestDetector::new(
                    params.rest_gyro_deg_s,
                    params.rest_accel_m_s2,
                    params.rest_min_s,
                ),
                rest_reference: None,
                steady_scatter: (0.0, 0.0, 0),
                exit_lp: (Vector3::zeros(), Vector3::zeros()),
                rest_windows: RestWindows::default(),
                speed_known: false,
                speed_input_m_s: None,
                speed_history: SpeedHistory::new(),
                time_sign: 1.0,
                status: FilterStatus::default(),
            },
        }
    }

    fn initial_covariance(p: &VehicleTiltParams, bias_var: Option<f64>) -> Cov {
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
        c
    }

    /// The settings.
    pub fn params(&self) -> &VehicleTiltParams {
        &self.params
    }

    /// One scalar measurement: residual `r`, sensitivity `h` to the error state, variance `var`.
    /// `dx` accumulates the correction of this step (the residual is taken against it).
    fn measure(&mut self, dx: &mut Row, h: &Row, r: f64, var: f64) {
        let p = &mut self.state.covariance;
        let ph = *p * h;
        let s = h.dot(&ph) + var;
        if s.is_nan() || s <= 0.0 {
            return;
        }
        let k = ph / s;
        *dx += k * (r - h.dot(dx));
        *p -= k * ph.transpose();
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
        }
        phi[(DV, 0)] = -G * c[(1, 0)] * dt;
        phi[(DV, 1)] = G * c[(0, 0)] * dt;
        // v̇ = f_x + v ω_z ψ + L ω_z² − g u_x (the velocity v [1, ψ, 0] turning with the body;
        // the sensor L ahead of the axle).
        let psi = st.mount_yaw_rad;
        phi[(DV, DV)] += w.z * psi * dt;
        phi[(DV, DM)] = st.speed_m_s * w.z * dt;
        // (The car's yaw, not the sensor's vibration: the low-passed rate.)
        let yaw_sq = sq(st.yaw_rate_lp[0]);
        phi[(DV, DL)] = yaw_sq * dt;
        let cov = phi * st.covariance * phi.transpose();
        st.covariance = cov;
        let (arw, walk) = (co.gyro_noise_rad_s_rt_hz, co.bias_walk_rad_s_rt_s);
        for i in 0..3 {
            st.covariance[(i, i)] += arw * arw * dt;
            st.covariance[(DB + i, DB + i)] += walk * walk * dt;
        }
        if use_f {
            // u is the third row of C.
            st.speed_m_s +=
                (f.x + st.speed_m_s * w.z * psi + st.lever_arm_m * yaw_sq - G * c[(2, 0)]) * dt;
            let n = p.longitudinal_noise_m_s2_rt_hz;
            st.covariance[(DV, DV)] += n * n * dt;
        } else {
            // A saturated sample: the speed coasts, with the full range as its uncertainty.
            let n = p.accel_saturation_m_s2.min(16.0 * G) * dt;
            st.covariance[(DV, DV)] += n * n;
        }
        st.q *= quaternion_from_rotation_vector(&(w * dt));
        let k = (dt / YAW_RATE_TAU_S).min(1.0);
        let lp = &mut st.yaw_rate_lp;
        lp[0] += (w.z - lp[0]) * k;
        lp[1] = w.z;
    }

    /// The rest detector, and the early end of a rest when the specific force leaves its mean
    /// over the rest (`rest_exit_m_s2`).
    fn update_rest(&mut self, sample: &ImuSample, dt_s: f64) -> bool {
        let at_rest = self
            .state
            .rest
            .update(&sample.gyro_rad_s, &sample.accel_m_s2, dt_s);
        // (The first sample starts the low-pass.)
        let k = if dt_s == 0.0 {
            1.0
        } else {
            (dt_s / REST_EXIT_TAU_S).min(1.0)
        };
        self.state.exit_lp.0 += (sample.accel_m_s2 - self.state.exit_lp.0) * k;
        self.state.exit_lp.1 += (sample.gyro_rad_s - self.state.exit_lp.1) * k;
        let (f, gyro) = self.state.exit_lp;
        // The scatter of the accelerometer about its mean while steady (an idling engine's
        // shaking), so that the exit test looks for a departure well beyond it.
        let scatter = &mut self.state.steady_scatter;
        if self.state.rest.steady_s() == 0.0 {
            *scatter = (0.0, 0.0, 0);
        } else {
            scatter.0 += (f - self.state.rest.mean_accel_m_s2()).norm_squared();
            scatter.1 += (gyro - self.state.rest.mean_gyro_rad_s()).norm_squared();
            scatter.2 += 1;
        }
        if !at_rest {
            self.state.rest_reference = None;
            return false;
        }
        let (sum, sum_gyro, n) = *scatter;
        if self.state.rest_reference.is_none() && self.state.aligned && !self.rest_is_plausible() {
            // Steady, but not standing still: braking smoothly, or cruising on a smooth road.
            return false;
        }
        let exit_sq = sq(self.params.rest_exit_m_s2);
        let gyro_exit_sq = self.coefficients.rest_exit_gyro_sq;
        let n = f64::from(n.max(1));
        let reference = self
            .state
            .rest_reference
            .get_or_insert_with(|| RestReference {
                accel_m_s2: self.state.rest.mean_accel_m_s2(),
                exit_sq: exit_sq.max((16.0 * sum / n).min(REST_EXIT_MOST * exit_sq)),
                gyro_rad_s: self.state.rest.mean_gyro_rad_s(),
                gyro_exit_sq: gyro_exit_sq
                    .max((16.0 * sum_gyro / n).min(REST_EXIT_MOST * gyro_exit_sq)),
            });
        // A speed input that says the vehicle moves ends the rest too.
        let moving = self
            .state
            .speed_input_m_s
            .is_some_and(|v| v.abs() > REST_SPEED_MARGIN_M_S);
        if moving
            || (f - reference.accel_m_s2).norm_squared() >= reference.exit_sq
            || (gyro - reference.gyro_rad_s).norm_squared() >= reference.gyro_exit_sq
        {
            self.state.rest.restart();
            self.state.rest_reference = None;
            self.state.steady_scatter = (0.0, 0.0, 0);
            return false;
        }
        // Slow means (10 s): they follow the sensor's drift at rest, not a motion.
        let k = (dt_s / 10.0).min(1.0);
        reference.accel_m_s2 += (f - reference.accel_m_s2) * k;
        reference.gyro_rad_s += (gyro - reference.gyro_rad_s) * k;
        true
    }

    /// The vertical channel: `f_z − g u_z = −v ω_y` over the road's crests and dips, band-passed
    /// (the suspension's fast pitching turns the body, not the path; a constant offset of the
    /// accelerometer or the gyro is removed), one scalar measurement every [`VERTICAL_STEP_S`].
    fn measure_vertical(
        &mut self,
        dx: &mut Row,
        f: &Vector3<f64>,
        w: &Vector3<f64>,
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
        st.vertical_clock_s += dt_s;
        if st.vertical_clock_s < VERTICAL_STEP_S {
            return;
        }
        st.vertical_clock_s = 0.0;
        let (band_e, band_w) = (b[0] - b[1], b[2] - b[3]);
        let mut h = Row::zeros();
        h[DV] = -band_w;
        let r = band_e + st.speed_m_s * band_w;
        // The body's own pitching in the band (suspension, load transfer) makes the measured
        // `ω_y` larger than the path's turn rate: a scale error, so part of the model error is
        // proportional to the signal.
        let scale = VERTICAL_SCALE_ERROR * st.speed_m_s * band_w;
        self.measure(dx, &h, r, sigma * sigma + scale * scale);
    }

    /// Whether a rest the detector reports agrees with the state (see `rest_gate_m_s2`): the
    /// speed estimate near 0, the gyro's mean near the bias (a car at rest does not turn; the
    /// detector lets a slow 1 °/s through), and the accelerometer's mean near the gravity of the
    /// attitude.
    fn rest_is_plausible(&self) -> bool {
        let p = &self.state.covariance;
        let v = self.state.speed_m_s;
        if v.abs() > 3.0 * libm::sqrt(p[(DV, DV)].max(0.0)) + REST_SPEED_MARGIN_M_S {
            return false;
        }
        let turn = self.state.rest.mean_gyro_rad_s() - self.state.bias_rad_s;
        let bias_var = p[(DB, DB)]
            .max(p[(DB + 1, DB + 1)])
            .max(p[(DB + 2, DB + 2)]);
        if turn.norm_squared() > 9.0 * bias_var + self.coefficients.rest_exit_gyro_sq {
            return false;
        }
        if self.state.rest.steady_s() >= self.params.rest_min_s + 3.0 {
            return true;
        }
        let c = dcm_from_quaternion(&self.state.q);
        let gravity = Vector3::new(c[(2, 0)], c[(2, 1)], c[(2, 2)]) * G;
        let miss_sq = (self.state.rest.mean_accel_m_s2() - gravity).norm_squared();
        miss_sq <= 9.0 * G * G * (p[(0, 0)] + p[(1, 1)]) + sq(self.params.rest_gate_m_s2)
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
        let up_z = dcm_from_quaternion(&st.q)[(2, 2)];
        st.q = quaternion_from_rotation_vector(&dtheta) * st.q;
        st.q.renormalize_fast();
        // A correction of the attitude is no vertical acceleration: both low-passes of the
        // vertical residual move with it, so the band does not see it.
        let shift = -G * (dcm_from_quaternion(&st.q)[(2, 2)] - up_z);
        st.vertical_band[0] += shift;
        st.vertical_band[1] += shift;
        st.speed_m_s += dx[DV];
        st.bias_rad_s += Vector3::new(dx[DB], dx[DB + 1], dx[DB + 2]);
        st.mount_yaw_rad += dx[DM];
        st.lever_arm_m += dx[DL];
        let sym = (st.covariance + st.covariance.transpose()) * 0.5;
        st.covariance = sym;
    }
}

impl Default for VehicleTilt {
    fn default() -> Self {
        Self::new(VehicleTiltParams::default())
    }
}

impl Filter for VehicleTilt {
    fn name(&self) -> &'static str {
        "vehicle"
    }

    fn update(&mut self, sample: &ImuSample, dt_s: f64) -> UpdateOutcome {
        if let Some(skip) = reject_sample(sample, dt_s) {
            return skip;
        }
        let p = self.params;
        let saturated = accel_saturated(&sample.accel_m_s2, p.accel_saturation_m_s2);
        let at_rest = self.update_rest(sample, dt_s);
        if !at_rest {
            self.state.rest_windows.clear();
        }
        self.state.status.at_rest = at_rest;
        self.state.status.accel_rejected = saturated;
        self.state.status.accel_weight = if saturated { 0.0 } else { 1.0 };
        if !self.state.aligned {
            let (done, q) = self.state.alignment.step(&sample.accel_m_s2, dt_s);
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
        let f = sample.accel_m_s2;
        let c = dcm_from_quaternion(&self.state.q);
        let w = sample.gyro_rad_s - self.state.bias_rad_s;
        self.propagate(&w, &f, &c, dt_s, !saturated);
        let c = dcm_from_quaternion(&self.state.q);
        // ∂u/∂δθ = Ĉᵀ[e_z×]: row j is [C₁ⱼ, −C₀ⱼ, 0]; û_j = C₂ⱼ.
        let du = |j: usize| (c[(1, j)], -c[(0, j)]);
        let mut dx = Row::zeros();
        let v = self.state.speed_m_s;
        if at_rest {
            if self.state.speed_input_m_s.is_none() {
                // Zero-velocity update (a speed input, where there is one, knows better).
                let mut h = Row::zeros();
                h[DV] = 1.0;
                self.measure(&mut dx, &h, -v, 1e-4);
            }
            // Gravity and the bias from the rest's windows, one window late (see `RestWindows`).
            if let Some(w) = self.state.rest_windows.add(sample, saturated, dt_s) {
                let var = sq(p.rest_accel_noise_m_s2) * w.sample_s / w.length_s;
                if let Some(mean_f) = w.accel_m_s2 {
                    for j in 0..3 {
                        let (a, b) = du(j);
                        let mut h = Row::zeros();
                        h[0] = G * a;
                        h[1] = G * b;
                        self.measure(&mut dx, &h, mean_f[j] - G * c[(2, j)], var);
                    }
                }
                let var = sq(p.gyro_noise_deg_s_rt_hz.to_radians()) / w.length_s;
                for j in 0..3 {
                    let mut h = Row::zeros();
                    h[DB + j] = 1.0;
                    self.measure(&mut dx, &h, w.gyro_rad_s[j] - self.state.bias_rad_s[j], var);
                }
            }
        } else if !saturated {
            let (a, b) = du(1);
            let mut h = Row::zeros();
            h[0] = G * a;
            h[1] = G * b;
            // f_y = v̇ ψ + v ω_z + L ω̇_z + g u_y, with v̇ = f_x + v ω_z ψ + L ω_z² − g u_x.
            let psi = self.state.mount_yaw_rad;
            let lever = self.state.lever_arm_m;
            let a_x = f.x + v * w.z * psi + lever * sq(self.state.yaw_rate_lp[0]) - G * c[(2, 0)];
            let yaw_accel = self.state.yaw_accel_rad_s2();
            h[DV] = w.z;
            h[DB + 2] = -v;
            h[DM] = a_x;
            h[DL] = yaw_accel;
            let r = f.y - G * c[(2, 1)] - v * w.z - a_x * psi - lever * yaw_accel;
            // The model error is what the residuals show, where they show more than the setting
            // (rough ground: bounce and body roll).
            let mut var = p.lateral_noise_m_s2 * p.lateral_noise_m_s2;
            if p.lateral_adapt_s > 0.0 {
                let k = (dt_s / p.lateral_adapt_s).min(1.0);
                self.state.lateral_residual_mean_square +=
                    (r * r - self.state.lateral_residual_mean_square) * k;
                var = var.max(self.state.lateral_residual_mean_square);
            }
            self.measure(&mut dx, &h, r, var);
            let me = &mut self.state.model_error;
            me.0 += (r - me.0) * (dt_s / MODEL_ERROR_TAU_S).min(1.0);
            me.1 += (me.0 * me.0 - me.1) * (dt_s / 10.0).min(1.0);
            self.measure_vertical(&mut dx, &f, &w, &c, dt_s);
        }
        if let Some(speed) = self.state.speed_input_m_s.take() {
            let mut h = Row::zeros();
            h[DV] = 1.0;
            let var = p.speed_noise_m_s * p.speed_noise_m_s;
            // A late input against the estimate of its own time; the error it shows is taken
            // as the error of now (it changes little within a second).
            let then = if p.speed_delay_s > 0.0 && self.state.time_sign > 0.0 {
                self.state.speed_history.at_age(p.speed_delay_s, v)
            } else {
                v
            };
            // An unsigned input takes the sign of the estimate it is compared with; while the
            // speed is unknown (a start in motion) and its sign with it, forward.
            // Below a walking pace an unsigned input says only that: the sign is left to the
            // accelerometer, which tells a departure forward from one in reverse.
            let sigma_v = libm::sqrt(self.state.covariance[(DV, DV)].max(0.0));
            let unsigned = !(p.speed_signed || speed < 0.0);
            let (signed, var) = if unsigned && speed < UNSIGNED_SPEED_FLOOR_M_S {
                (0.0, var.max(sq(UNSIGNED_SPEED_FLOOR_M_S) / 3.0))
            } else if !unsigned || (sigma_v > SPEED_KNOWN_SIGMA_M_S && then.abs() < sigma_v) {
                (self.state.time_sign * speed, var)
            } else {
                (libm::copysign(speed, then), var)
            };
            let r = signed - then;
            self.state.speed_residuals.0 += r * r;
            self.state.speed_residuals.1 += 1;
            self.measure(&mut dx, &h, r, var);
        }
        self.inject(&dx);
        if p.speed_delay_s > 0.0 {
            self.state.speed_history.push(dt_s, self.state.speed_m_s);
        }
        UpdateOutcome::Applied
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
        let model = (MODEL_ERROR_SCALE_SQ * self.state.model_error.1
            + sq(self.params.accel_offset_sigma_m_s2))
            / (G * G);
        let roll = co * co * xx + 2.0 * co * s * xy + s * s * yy + model;
        let pitch = s * s * xx - 2.0 * co * s * xy + co * co * yy + model;
        FilterStatus {
            roll_sigma_rad: libm::sqrt(roll.max(0.0)),
            pitch_sigma_rad: libm::sqrt(pitch.max(0.0)),
            ..self.state.status
        }
    }

    fn reset(&mut self) {
        let (sign, bias, yaw) = (
            self.state.time_sign,
            self.state.bias_rad_s,
            self.state.mount_yaw_rad,
        );
        let yaw_var = self.state.covariance[(DM, DM)];
        let (lever, lever_var) = (self.state.lever_arm_m, self.state.covariance[(DL, DL)]);
        let bias_var = self.state.covariance[(DB, DB)]
            .max(self.state.covariance[(DB + 1, DB + 1)])
            .max(self.state.covariance[(DB + 2, DB + 2)]);
        let residuals = self.state.speed_residuals;
        *self = Self::new(self.params);
        // Statistics of the whole run, not of the motion.
        self.state.speed_residuals = residuals;
        // The gyro bias survives a re-alignment: it belongs to the sensor, not the motion.
        self.state.bias_rad_s = bias;
        self.state.covariance = Self::initial_covariance(&self.params, Some(bias_var));
        // So does the mount's misalignment: it belongs to the installation.
        self.state.mount_yaw_rad = yaw;
        self.state.covariance[(DM, DM)] = yaw_var;
        self.state.lever_arm_m = lever;
        self.state.covariance[(DL, DL)] = lever_var;
        self.state.time_sign = sign;
    }

    fn speed_aided(&self) -> Option<&dyn SpeedAided> {
        Some(self)
    }

    fn speed_aided_mut(&mut self) -> Option<&mut dyn SpeedAided> {
        Some(self)
    }

    fn bias_estimating(&self) -> Option<&dyn BiasEstimating> {
        Some(self)
    }

    fn bias_estimating_mut(&mut self) -> Option<&mut dyn BiasEstimating> {
        Some(self)
    }

    fn time_reversible_mut(&mut self) -> Option<&mut dyn TimeReversible> {
        Some(self)
    }
}

impl Restorable for VehicleTilt {
    type State = VehicleTiltState;
    fn state(&self) -> &VehicleTiltState {
        &self.state
    }
    fn restore(&mut self, state: VehicleTiltState) {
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
}

impl BiasEstimating for VehicleTilt {
    fn gyro_bias(&self) -> Vector3<f64> {
        self.state.bias_rad_s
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
}

impl TimeReversible for VehicleTilt {
    fn set_time_reversed(&mut self, reversed: bool) {
        // Played backwards the body moves along −X: the same equations hold with −v.
        self.state.time_sign = if reversed { -1.0 } else { 1.0 };
    }
}

crate::param_table!(VehicleTiltParams {
    lateral_noise_m_s2 => Param::new("lateral_noise_m_s2", "lateral model error (side slip, lever arm, vibration), 1σ, m/s²: the least assumed");
    lateral_adapt_s => Param::new("lateral_adapt_s", "the residuals' mean square over this time is the lateral model error where larger, s (0: fixed)");
    longitudinal_noise_m_s2_rt_hz => Param::new("longitudinal_noise_m_s2_rt_hz", "longitudinal acceleration noise, m/s²/√Hz");
    gyro_noise_deg_s_rt_hz => Param::new("gyro_noise_deg_s_rt_hz", "gyro white-noise density, °/s/√Hz");
    bias_walk_deg_s_rt_s => Param::new("bias_walk_deg_s_rt_s", "gyro bias random walk, °/s/√s");
    rest_accel_noise_m_s2 => Param::new("rest_accel_noise_m_s2", "accelerometer noise at rest, 1σ per axis, m/s²");
    speed_noise_m_s => Param::new("speed_noise_m_s", "1σ of a speed input, m/s");
    speed_delay_s => Param::new("speed_delay_s", "age of a speed input when it arrives, s (GNSS: 0.1–0.5; at most 1.27)").at_most(SPEED_HISTORY_S, false);
    mount_yaw_sigma_deg => Param::new("mount_yaw_sigma_deg", "initial 1σ of the mount's yaw misalignment, ° (0: aligned)");
    initial_bias_sigma_deg_s => Param::new("initial_bias_sigma_deg_s", "initial 1σ of the gyro bias, °/s (calibrated MPU6050; uncalibrated: 3)");
    initial_speed_sigma_m_s => Param::new("initial_speed_sigma_m_s", "initial 1σ of the speed, m/s (switched on while driving; 0: starts at rest)");
    initial_tilt_sigma_deg => Param::new("initial_tilt_sigma_deg", "initial 1σ of roll and pitch after the alignment, °");
    level_prior_sigma_deg => Param::new("level_prior_sigma_deg", "1σ of a vehicle's roll and pitch against the level before the sensor is read (grade, cross-fall, mount), ° (0: not used)");
    rest_gate_m_s2 => Param::new("rest_gate_m_s2", "a rest is accepted where the mean accelerometer is within 3σ of the tilt plus this of the predicted gravity, m/s²");
    vertical_noise_m_s2 => Param::new("vertical_noise_m_s2", "vertical channel's model error (band-passed −v ω_y over crests and dips), 1σ, m/s² (inf: not used)");
    lever_arm_m => Param::new("lever_arm_m", "the sensor's distance ahead of the rear axle, m (the estimate's start)");
    lever_arm_sigma_m => Param::new("lever_arm_sigma_m", "initial 1σ of that distance, m (0: known)");
    rest_exit_gyro_deg_s => Param::new("rest_exit_gyro_deg_s", "rest ends when the gyro leaves its mean over the rest by this much, °/s (inf: off)");
    accel_offset_sigma_m_s2 => Param::new("accel_offset_sigma_m_s2", "the accelerometer offset its calibration left, 1σ, m/s²: part of the reported tilt 1σ");
    speed_signed as flag => Param::new("speed_signed", "1: a speed input carries its sign; 0: unsigned (GNSS, OBD), signed by the estimate").at_most(1.0, false);
    rest_gyro_deg_s => Param::new("rest_gyro_deg_s", "rest detection: gyro deviation threshold, °/s");
    rest_accel_m_s2 => Param::new("rest_accel_m_s2", "rest detection: accelerometer deviation threshold, m/s²");
    rest_min_s => Param::new("rest_min_s", "rest detection: minimum duration, s");
    rest_exit_m_s2 => Param::new("rest_exit_m_s2", "rest ends when the accelerometer leaves its mean over the rest by this much, m/s² (inf: off)");
    alignment_s => Param::new("alignment_s", "initial alignment window, s");
    accel_saturation_m_s2 => Param::new("accel_saturation_m_s2", "accelerometer full scale per axis, m/s²: samples at or beyond it are not used (inf: unknown)");
});

#[cfg(test)]
mod tests {
    use super::*;
    use crate::angles::EulerZyx;
    use crate::metrics::inclination_error_rad;
    use crate::rotation::{dcm_from_rotation_vector, quaternion_from_dcm, up_in_body};

    const DT: f64 = 0.01;

    /// A drive: accelerate, a long constant-rate turn, brake; the specific force is exactly
    /// `[v̇, v ω_z, −v ω_y] + g u`, plus the road's vertical vibration (growing with speed; a
    /// vibration-free drive at constant speed is indistinguishable from rest for any IMU).
    fn drive(
        bias: Vector3<f64>,
        tilt: (f64, f64),
    ) -> impl Iterator<Item = (f64, ImuSample, Matrix3<f64>, f64)> {
        let c0 = EulerZyx::new(tilt.0, tilt.1, 0.0).to_dcm();
        let mut c = c0;
        let mut v = 0.0;
        (0..12_000).map(move |i| {
            let t = i as f64 * DT;
            let v_dot = if (10.0..15.0).contains(&t) {
                2.0
            } else if (100.0..105.0).contains(&t) {
                -2.0
            } else {
                0.0
            };
            // Turning about the level vertical: the body rate is Cᵀ e_z ω.
            let yaw_rate = if (30.0..60.0).contains(&t) { 0.3 } else { 0.0 };
            let w = c.transpose() * Vector3::z() * yaw_rate;
            let road = 1.5 * v / (v + 2.0) * (2.0 * core::f64::consts::PI * 9.0 * t).sin();
            let f = Vector3::new(v_dot, v * w.z, -v * w.y) + up_in_body(&c) * (G + road);
            let s = ImuSample::new(w + bias, f);
            let out = (t, s, c, v);
            c *= dcm_from_rotation_vector(&(w * DT));
            v += v_dot * DT;
            out
        })
    }

    /// A drive on a road tilted by `tilt` (roll, pitch) with the speed `v(t)` and yaw rate
    /// `r(t)` given as functions (value, derivative), the sensor `lever_m` ahead of the rear
    /// axle: `f = [v̇ − L r², v r + L ṙ, 0] + g u` plus the road's vertical vibration.
    fn road_drive(
        n: usize,
        tilt: (f64, f64),
        lever_m: f64,
        v: impl Fn(f64) -> (f64, f64),
        r: impl Fn(f64) -> (f64, f64),
    ) -> impl Iterator<Item = (f64, ImuSample, Matrix3<f64>, f64)> {
        let mut c = EulerZyx::new(tilt.0, tilt.1, 0.0).to_dcm();
        (0..n).map(move |i| {
            let t = i as f64 * DT;
            let ((speed, accel), (yaw, yaw_dot)) = (v(t), r(t));
            let w = c.transpose() * Vector3::z() * yaw;
            let road = 1.5 * speed.abs() / (speed.abs() + 2.0)
                * (2.0 * core::f64::consts::PI * 9.0 * t).sin();
            let f = Vector3::new(
                accel - lever_m * w.z * w.z,
                speed * w.z + lever_m * yaw_dot * (c.transpose() * Vector3::z()).z,
                -speed * w.y,
            ) + up_in_body(&c) * (G + road);
            let out = (t, ImuSample::new(w, f), c, speed);
            c *= dcm_from_rotation_vector(&(w * DT));
            out
        })
    }

    /// A smooth pulse of `peak` over `[t0, t0 + len]` (value, derivative).
    fn pulse(t: f64, t0: f64, len: f64, peak: f64) -> (f64, f64) {
        let x = (t - t0) / len;
        if !(0.0..1.0).contains(&x) {
            return (0.0, 0.0);
        }
        let s = libm::sin(core::f64::consts::PI * x);
        let c = libm::cos(core::f64::consts::PI * x);
        (
            peak * s * s,
            peak * 2.0 * s * c * core::f64::consts::PI / len,
        )
    }

    #[test]
    fn switched_on_at_speed_it_finds_the_speed_in_the_turns_and_says_so_until_then() {
        // The log starts at 10 m/s on a road pitched 3° (no rest to align on), turns left and
        // right from 20 s; the speed is unknown at first and `initialising` says so.
        let turns = |t: f64| {
            let (a, da) = pulse(t, 20.0, 8.0, 0.25);
            let (b, db) = pulse(t, 35.0, 8.0, -0.25);
            (a + b, da + db)
        };
        let mut f = VehicleTilt::default();
        let (mut init_before, mut init_after, mut worst_late) = (0, 0, 0.0f64);
        for (t, s, c, v) in road_drive(6000, (0.0, 3f64.to_radians()), 0.0, |_| (10.0, 0.0), turns)
        {
            f.update(&s, if t == 0.0 { 0.0 } else { DT });
            if t > 1.0 && t < 15.0 {
                init_before += usize::from(f.status().initialising);
            }
            if t > 50.0 {
                init_after += usize::from(f.status().initialising);
                worst_late = worst_late.max(inclination_error_rad(
                    &quaternion_from_dcm(&c),
                    &f.attitude(),
                ));
                assert!(
                    (f.state().speed_m_s - v).abs() < 0.5,
                    "speed {} at {t}",
                    f.state().speed_m_s
                );
            }
        }
        assert!(
            init_before > 1300,
            "initialising for {init_before} samples before the turns"
        );
        assert_eq!(init_after, 0, "still initialising after the turns");
        assert!(
            worst_late.to_degrees() < 0.5,
            "tilt error after the turns {}°",
            worst_late.to_degrees()
        );
    }

    #[test]
    fn braking_steadily_to_a_stop_is_not_taken_for_a_rest_on_a_slope() {
        // 10 m/s, then 2 m/s² of steady braking from 20 s to a standstill at 25 s (smooth, no
        // vibration at low speed to speak of): the detector sees a steady sensor for seconds;
        // taken for rest, the deceleration would read as 11.5° of pitch.
        let speed = |t: f64| match t {
            t if t < 20.0 => (10.0, 0.0),
            t if t < 25.0 => (10.0 - 2.0 * (t - 20.0), -2.0),
            _ => (0.0, 0.0),
        };
        let mut f = VehicleTilt::default();
        let mut worst = 0.0f64;
        let turns = |t: f64| pulse(t, 5.0, 8.0, 0.2);
        for (t, s, c, _) in road_drive(3500, (0.0, 0.0), 0.0, speed, turns) {
            f.update(&s, if t == 0.0 { 0.0 } else { DT });
            if t > 15.0 {
                worst = worst.max(inclination_error_rad(
                    &quaternion_from_dcm(&c),
                    &f.attitude(),
                ));
            }
        }
        assert!(
            worst.to_degrees() < 0.5,
            "tilt error while stopping {}°",
            worst.to_degrees()
        );
        assert!(f.status().at_rest, "the standstill is a rest");
    }

    #[test]
    fn an_unsigned_speed_while_reversing_takes_the_sign_of_the_estimate() {
        // At rest, then reversing at 2 m/s for 20 s with a turn, then forward: the speed input
        // is the magnitude only, as GNSS and OBD-II give it.
        let speed = |t: f64| {
            let (a, da) = pulse(t, 10.0, 30.0, -2.0);
            let (b, db) = pulse(t, 45.0, 30.0, 4.0);
            (a + b, da + db)
        };
        let turns = |t: f64| pulse(t, 18.0, 10.0, 0.15);
        let mut f = VehicleTilt::default();
        let (mut worst, mut sign_ok) = (0.0f64, true);
        for (t, s, c, v) in road_drive(8000, (0.02, -0.03), 0.0, speed, turns) {
            if t > 0.0 && (t * 5.0).fract() < 1e-6 {
                f.set_speed(v.abs());
            }
            f.update(&s, if t == 0.0 { 0.0 } else { DT });
            if v.abs() > 0.5 {
                sign_ok &= f.state().speed_m_s.signum() == v.signum();
            }
            if t > 5.0 {
                worst = worst.max(inclination_error_rad(
                    &quaternion_from_dcm(&c),
                    &f.attitude(),
                ));
            }
        }
        assert!(sign_ok, "the speed estimate took the wrong sign");
        assert!(
            worst.to_degrees() < 0.5,
            "tilt error {}°",
            worst.to_degrees()
        );
    }

    #[test]
    fn a_sensor_ahead_of_the_rear_axle_is_found_in_the_turns() {
        // 1.5 m ahead of the rear axle, 6 m/s through three sharp turns (0.5 rad/s).
        let turns = |t: f64| {
            let (a, da) = pulse(t, 15.0, 6.0, 0.5);
            let (b, db) = pulse(t, 30.0, 6.0, -0.5);
            let (c, dc) = pulse(t, 45.0, 6.0, 0.5);
            (a + b + c, da + db + dc)
        };
        let speed = |t: f64| pulse(t, 8.0, 60.0, 6.0);
        let run = |sigma_m: f64| {
            let mut f = VehicleTilt::new(VehicleTiltParams {
                lever_arm_sigma_m: sigma_m,
                ..VehicleTiltParams::default()
            });
            let mut err = crate::metrics::ErrorStats::default();
            for (t, s, c, _) in road_drive(7500, (0.0, 0.0), 1.5, speed, turns) {
                f.update(&s, if t == 0.0 { 0.0 } else { DT });
                if t > 10.0 {
                    err.add(inclination_error_rad(
                        &quaternion_from_dcm(&c),
                        &f.attitude(),
                    ));
                }
            }
            (err.rms().to_degrees(), f.state().lever_arm_m)
        };
        let ((estimated, lever), (ignored, _)) = (run(1.5), run(0.0));
        assert!((lever - 1.5).abs() < 0.3, "lever arm {lever} m");
        assert!(
            estimated < 0.5 * ignored,
            "{estimated}° estimated, {ignored}° ignored"
        );
    }

    #[test]
    fn a_long_turn_on_a_flat_road_does_not_read_as_tilt() {
        // 10 m/s in a 0.3 rad/s turn: 3 m/s² sideways for 30 s, which a free-platform filter
        // reads as 17° of roll.
        let bias = Vector3::new(0.002, -0.003, 0.004);
        let mut f = VehicleTilt::default();
        let mut worst = 0.0f64;
        let mut speed_err = 0.0f64;
        for (t, s, c, v) in drive(bias, (0.0, 0.0)) {
            f.update(&s, if t == 0.0 { 0.0 } else { DT });
            if t > 9.0 {
                worst = worst.max(inclination_error_rad(
                    &quaternion_from_dcm(&c),
                    &f.attitude(),
                ));
            }
            if (40.0..60.0).contains(&t) {
                speed_err = speed_err.max((f.state().speed_m_s - v).abs());
            }
        }
        assert!(
            worst.to_degrees() < 0.3,
            "worst tilt error {}°",
            worst.to_degrees()
        );
        assert!(speed_err < 0.2, "speed error in the turn {speed_err} m/s");
        assert!((f.state().bias_rad_s - bias).amax() < 2e-4);
        assert!(f.status().at_rest);
    }

    #[test]
    fn pulling_away_smoothly_ends_the_rest_at_once_and_is_not_read_as_tilt() {
        // Level road, 5 s at rest, then the acceleration ramps up over 1.5 s to 1.2 m/s²; no
        // rotation (and no vibration yet: a running vehicle's would end the rest later on). The
        // rest detector alone does not notice this start at all; meanwhile the rest measurement
        // takes the acceleration for a pitch.
        let run = |exit: f64| {
            let mut f = VehicleTilt::new(VehicleTiltParams {
                rest_exit_m_s2: exit,
                ..VehicleTiltParams::default()
            });
            let (mut worst, mut left_rest_s) = (0.0f64, None);
            for i in 0..640 {
                let t = i as f64 * DT;
                let a = 1.2 * ((t - 5.0) / 1.5).clamp(0.0, 1.0);
                let s = ImuSample::new(Vector3::zeros(), Vector3::new(a, 0.0, G));
                f.update(&s, if i == 0 { 0.0 } else { DT });
                if t > 5.0 && left_rest_s.is_none() && !f.status().at_rest {
                    left_rest_s = Some(t - 5.0);
                }
                let up = crate::metrics::up_in_body_from_quaternion(&f.attitude());
                worst = worst.max(libm::acos(up.z.min(1.0)));
            }
            (worst.to_degrees(), left_rest_s.unwrap_or(f64::NAN))
        };
        let (with_exit, after) = run(0.2);
        let (detector_only, late) = run(f64::INFINITY);
        assert!(after < 0.3, "rest left {after} s after pulling away");
        // (The detector alone never notices this start: NaN.)
        assert!(
            late.is_nan() || late > 0.5,
            "the detector alone left rest after {late} s"
        );
        assert!(with_exit < 0.1, "tilt error {with_exit}°");
        // Without the exit test the rest goes on while the vehicle accelerates (the detector
        // alone never ends it here), and the error is several times larger.
        assert!(
            detector_only > 3.0 * with_exit,
            "tilt error {with_exit}° with the exit, {detector_only}° without"
        );
    }

    #[test]
    fn an_idling_engine_shaking_the_sensor_does_not_end_the_rest() {
        // Standing still, the accelerometer shaken by up to 0.35 m/s² (three tones, 23–37 Hz):
        // more than the exit threshold, less than the detector's; the rest must hold.
        let mut f = VehicleTilt::default();
        let (mut at_rest, mut counted) = (0, 0);
        for i in 0..2000 {
            let t = i as f64 * DT;
            let tone =
                |hz: f64, phase: f64| 0.2 * libm::sin(2.0 * core::f64::consts::PI * hz * t + phase);
            let shake = Vector3::new(tone(23.0, 0.0), tone(31.0, 1.0), tone(37.0, 2.0));
            let s = ImuSample::new(Vector3::zeros(), Vector3::new(0.0, 0.0, G) + shake);
            f.update(&s, if i == 0 { 0.0 } else { DT });
            if t > 3.0 {
                counted += 1;
                at_rest += usize::from(f.status().at_rest);
            }
        }
        assert_eq!(at_rest, counted, "at rest {at_rest} of {counted} samples");
        assert!(f.state().speed_m_s.abs() < 1e-3);
    }

    #[test]
    fn on_rough_ground_the_lateral_noise_follows_the_residuals() {
        // The drive with a sideways shake of 1.5 m/s² at 1.3 Hz (body roll on the suspension,
        // not modelled): the fixed 0.3 m/s² reads it as roll; the residuals' own mean square
        // weighs it down.
        let run = |adapt_s: f64| {
            let mut f = VehicleTilt::new(VehicleTiltParams {
                lateral_adapt_s: adapt_s,
                ..VehicleTiltParams::default()
            });
            let mut err = crate::metrics::ErrorStats::default();
            for (t, mut s, c, v) in drive(Vector3::zeros(), (0.0, 0.0)) {
                let shake = 1.5 * v / (v + 2.0) * libm::sin(2.0 * core::f64::consts::PI * 1.3 * t);
                s.accel_m_s2.y += shake;
                f.update(&s, if t == 0.0 { 0.0 } else { DT });
                if t > 10.0 {
                    err.add(inclination_error_rad(
                        &quaternion_from_dcm(&c),
                        &f.attitude(),
                    ));
                }
            }
            (
                err.rms().to_degrees(),
                f.state().lateral_residual_mean_square,
            )
        };
        let ((adaptive, ms), (fixed, _)) = (run(5.0), run(0.0));
        assert!(ms > 0.3 * 0.3, "mean square residual {ms}");
        assert!(
            adaptive < 0.5 * fixed,
            "adaptive {adaptive}°, fixed {fixed}°"
        );
    }

    #[test]
    fn a_mount_turned_in_yaw_is_estimated_from_the_braking_and_the_turns() {
        // The sensor sits turned by 8° about its Z against the direction of travel.
        let yaw = 8f64.to_radians();
        let r = EulerZyx::new(0.0, 0.0, yaw).to_dcm();
        let mut f = VehicleTilt::default();
        let mut worst = 0.0f64;
        for (t, s, c, _) in drive(Vector3::zeros(), (0.0, 0.0)) {
            let sensor = ImuSample::new(r.transpose() * s.gyro_rad_s, r.transpose() * s.accel_m_s2);
            f.update(&sensor, if t == 0.0 { 0.0 } else { DT });
            if t > 9.0 {
                let truth = quaternion_from_dcm(&(c * r));
                worst = worst.max(inclination_error_rad(&truth, &f.attitude()));
            }
        }
        // The travel direction, in sensor axes, is at −8°.
        let est = f.state().mount_yaw_rad.to_degrees();
        assert!((est + 8.0).abs() < 0.5, "mount yaw {est}°");
        assert!(
            worst.to_degrees() < 0.3,
            "worst tilt error {}°",
            worst.to_degrees()
        );
    }

    #[test]
    fn a_tilted_mount_is_measured_at_rest_and_kept_through_the_drive() {
        let mut f = VehicleTilt::default();
        let mut worst = 0.0f64;
        for (t, s, c, _) in drive(Vector3::zeros(), (0.05, -0.08)) {
            f.update(&s, if t == 0.0 { 0.0 } else { DT });
            if t > 9.0 {
                worst = worst.max(inclination_error_rad(
                    &quaternion_from_dcm(&c),
                    &f.attitude(),
                ));
            }
        }
        assert!(
            worst.to_degrees() < 0.3,
            "worst tilt error {}°",
            worst.to_degrees()
        );
        let st = f.status();
        assert!(st.roll_sigma_rad > 0.0 && st.roll_sigma_rad.to_degrees() < 0.5);
    }

    #[test]
    fn a_late_speed_input_is_compared_with_the_estimate_of_its_own_time() {
        // A level straight road: 5 s at rest, then ±2 m/s² for 4 s at a time. Speed fixes at
        // 5 Hz, each 0.3 s old when it arrives: compared with the speed of now they differ by
        // 0.6 m/s whenever the vehicle accelerates, which the filter can only explain as a pitch.
        let run = |delay_s: f64| {
            let mut f = VehicleTilt::new(VehicleTiltParams {
                speed_delay_s: delay_s,
                ..VehicleTiltParams::default()
            });
            let accel = |t: f64| match t {
                t if t < 5.0 => 0.0,
                t => [2.0, 0.0, -2.0, 0.0][((t - 5.0) / 4.0) as usize % 4],
            };
            let (mut speed, mut worst) = (0.0f64, 0.0f64);
            let mut past = [0.0f64; 30];
            for i in 0..6000 {
                let t = i as f64 * DT;
                let a = accel(t);
                speed += a * DT;
                past[i % 30] = speed;
                if i % 20 == 0 && t > 5.0 {
                    // The speed of 0.3 s (30 samples) ago.
                    f.set_speed(past[(i + 1) % 30]);
                }
                // The road's vertical vibration while moving (without it a steady acceleration
                // looks like rest to any IMU).
                let bump = if t > 5.0 {
                    0.8 * libm::sin(2.0 * core::f64::consts::PI * 11.0 * t)
                } else {
                    0.0
                };
                f.update(
                    &ImuSample::new(Vector3::zeros(), Vector3::new(a, 0.0, G + bump)),
                    if i == 0 { 0.0 } else { DT },
                );
                let up = crate::metrics::up_in_body_from_quaternion(&f.attitude());
                worst = worst.max(libm::acos(up.z.min(1.0)).to_degrees());
            }
            worst
        };
        // Measured: 0.77° taken as current, 0.063° with the delay.
        let (as_current, compensated) = (run(0.0), run(0.3));
        assert!(
            compensated < 0.1,
            "tilt error with the delay {compensated}°"
        );
        assert!(
            as_current > 3.0 * compensated,
            "tilt error without {as_current}°"
        );
    }

    #[test]
    fn the_speed_history_interpolates_and_holds_at_its_ends() {
        let mut h = SpeedHistory::new();
        for i in 1..=500 {
            // 1 m/s per second for 5 s.
            h.push(DT, i as f64 * DT);
        }
        assert!(
            (h.at_age(0.5, 5.0) - 4.5).abs() < 1e-9,
            "{}",
            h.at_age(0.5, 5.0)
        );
        assert!(
            (h.at_age(0.255, 5.0) - 4.745).abs() < 1e-9,
            "{}",
            h.at_age(0.255, 5.0)
        );
        assert_eq!(h.at_age(0.0, 5.0), 5.0);
        // Beyond the history: its oldest entry.
        let oldest = 5.0 - SPEED_HISTORY_S;
        assert!((h.at_age(3.0, 5.0) - oldest).abs() < 1e-6);
    }

    #[test]
    fn a_speed_input_is_used_and_nan_or_saturation_never_breaks_the_state() {
        let mut f = VehicleTilt::new(VehicleTiltParams {
            accel_saturation_m_s2: 15.0,
            ..Default::default()
        });
        let up = Vector3::new(0.0, 0.0, G);
        for i in 0..200 {
            f.update(
                &ImuSample::new(Vector3::zeros(), up),
                if i == 0 { 0.0 } else { DT },
            );
        }
        // A speed input of 3 m/s while the accelerometer says nothing happened.
        for _ in 0..300 {
            f.set_speed(3.0);
            f.update(&ImuSample::new(Vector3::new(0.0, 0.0, 0.2), up), DT);
        }
        assert!(
            (f.state().speed_m_s - 3.0).abs() < 0.1,
            "{}",
            f.state().speed_m_s
        );
        f.update(&ImuSample::new(Vector3::new(f64::NAN, 0.0, 0.0), up), DT);
        f.update(
            &ImuSample::new(Vector3::zeros(), Vector3::new(20.0, 0.0, G)),
            DT,
        );
        assert!(f.status().accel_rejected);
        f.update(&ImuSample::new(Vector3::zeros(), up), 10.0);
        assert!(f.attitude().coords.iter().all(|x| x.is_finite()));
        assert!(f.status().pitch_sigma_rad.is_finite());
    }
}

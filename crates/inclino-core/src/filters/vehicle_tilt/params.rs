//! The vehicle filter's settings, with their documented defaults and parameter table, and the
//! constants they refer to.
use super::*;

/// Settings, in human units. The noise defaults describe an MPU6050 in a car or off-road
/// vehicle; they were chosen once on the simulated drives (`inclino experiment vehicle`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleTiltParams {
    /// Gyro white-noise density, °/s/√Hz (default 0.005, MPU6050).
    pub gyro_noise_deg_s_rt_hz: f64,
    /// Gyro bias random walk about body X and Z, °/s/√s (default 0.006).
    pub bias_walk_deg_s_rt_s: f64,
    /// Gyro bias random walk about body Y, the pitch axis, while there is no speed input, °/s/√s
    /// (default 0.002, an MPU6050's wander: about its 0.005 °/s bias instability over minutes).
    /// Turns and the lateral channel show the other axes' bias while driving; without a speed
    /// input nothing but a rest shows this one, and a looser walk lets a pitch error hide in it,
    /// which the speed then follows: on a long drive without stops the error grows without
    /// bound. With a speed input (one within [`SPEED_INPUT_HOLD_S`]) it walks as the others.
    pub pitch_bias_walk_deg_s_rt_s: f64,
    /// The gyro bias's random walk over the die temperature, °/s/√°C (default 0: off; see
    /// [`crate::bias_thermal_walk`]): each °C the temperature moves makes the bias this much less
    /// known, so that a warming sensor's bias is learnt from the motion rather than at the next
    /// rest. Off by default: the pitch axis's bias is the one a drive does not observe, and a
    /// looser bias there costs more pitch than the warming does. Acts only where the filter is
    /// told the temperature (a log's `temp_c`).
    pub bias_thermal_walk_deg_s_rt_c: f64,
    /// Longitudinal acceleration noise (accelerometer noise and model error on `v̇`),
    /// m/s²/√Hz (default 0.05).
    pub longitudinal_noise_m_s2_rt_hz: f64,
    /// Lateral model error (side slip, lever arm, body roll vibration), 1σ, m/s² (default 0.3):
    /// the least the filter assumes, as one measurement per 0.01 s whatever the sample rate
    /// (see [`LATERAL_STEP_S`](super::LATERAL_STEP_S)).
    pub lateral_noise_m_s2: f64,
    /// Time over which the lateral residuals' mean square is taken as the model error where it
    /// exceeds `lateral_noise_m_s2²`, s (default 5; 0: a fixed `lateral_noise_m_s2`).
    pub lateral_adapt_s: f64,
    /// 1σ of the rate of the side-slip angle `β̇`, °/s, taken as lateral model error while the
    /// speed is unknown (default 1; 0: not used). With slip the lateral specific force is
    /// `v (ω_z + β̇)`: the no-slip model is off by `v β̇`, which grows with the speed, and the
    /// speed is the one the car may have: its variance `β̇² (v̂² + σ_v²)` (switched on at speed
    /// the estimate `v̂` starts at 0 and the car does not). Until the speed is known
    /// (`initialising`) the lateral channel is its one measurement, and a gentle curve of a
    /// switched-on-at-speed highway drive (`v ω_z` of 0.2 m/s²) would commit the speed — and
    /// through it the pitch — to whatever slip the car had then (that curve's pitch error: 4.9°
    /// at 0, 3.2° at 1, 1.3° at 2). Chosen on the real highway minute switched on at 0, 5, …
    /// 30 s into it and the simulated highway drives joined at speed (without a speed: 0, 0.7,
    /// 1, 1.5, 2, 3 °/s give 1.92°, 1.69°, 1.59°, 1.50°, 1.46°, 1.47° mean inclination RMSE
    /// over the real starts, 0.696°, 0.731°, 0.759°, 0.806°, 0.836°, 0.890° from the minute's
    /// start, and 0.758°, 0.745°, 0.762°, 0.839°, 0.845°, 0.933° pitch RMSE on the simulated
    /// drives): the least that takes most of the real starts' gain.
    pub unknown_speed_slip_rate_deg_s: f64,
    /// Accelerometer noise at rest, 1σ per axis, m/s² (default 0.05).
    pub rest_accel_noise_m_s2: f64,
    /// 1σ of a speed input, m/s (default 0.05): the least assumed; a larger scatter is measured
    /// from the innovations (see [`SpeedNoise`](super::SpeedNoise)).
    pub speed_noise_m_s: f64,
    /// Age of a speed input when it arrives, s (default 0: current). A GNSS receiver's speed is
    /// 0.1–0.5 s old when it is read; compared with the filter's speed of now it reads every
    /// acceleration as a speed error. Up to [`SPEED_HISTORY_S`]; ignored in a time-reversed pass.
    pub speed_delay_s: f64,
    /// Where `speed_delay_s` is 0, the longest age the filter looks for, s (default 0.5; 0: a
    /// speed input is taken as current). See [`DelaySearch`](super::DelaySearch).
    pub speed_delay_max_s: f64,
    /// Rest detection: largest deviation of the gyro, low-passed twice over
    /// [`REST_LOW_PASS_S`], from its 0.5 s mean, °/s (default 2).
    pub rest_gyro_deg_s: f64,
    /// Rest detection: largest deviation of the accelerometer, low-passed over
    /// [`REST_LOW_PASS_S`], from its 0.5 s mean, m/s² (default 0.25). The low-pass leaves an
    /// idling engine's shaking out of it (up to about 1 m/s² per axis at 30 Hz), so it can be
    /// small enough to see a car that creeps or brakes gently.
    pub rest_accel_m_s2: f64,
    /// Rest detection: how long both must hold, s (default 1.5).
    pub rest_min_s: f64,
    /// Rest ends as soon as the accelerometer, low-passed over [`REST_LOW_PASS_S`], departs by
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
    /// Initial 1σ of the mount's pitch misalignment (sensor X against the direction of travel),
    /// degrees (default 5: a windscreen bracket; 0 assumes a square mount). The vertical
    /// accelerometer sees that share of every acceleration and braking, which makes it
    /// observable.
    pub mount_pitch_sigma_deg: f64,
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
    /// The accelerometer's offset that its calibration left, initial 1σ per axis (body X and
    /// Y), m/s² (default 0.05: an MPU6050's zero-g drift of 0.5 mg/°C over 10 °C). At one
    /// heading no filter can tell it from a tilt, and the reported 1σ includes it; the turns of
    /// a drive tell the two apart (a tilt error stays with the level, an offset turns with the
    /// body), and the filter estimates it (`accel_offset_m_s2`, kept through a `reset`).
    pub accel_offset_sigma_m_s2: f64,
    /// Random walk of that offset, m/s²/√s (default 1e-4: 0.6 mg in an hour, the zero-g drift
    /// of a die that warms by about a degree).
    pub accel_offset_walk_m_s2_rt_s: f64,
    /// Initial 1σ of the gyro's g-sensitivity about body X and Y, °/s per g (default 0.1: the
    /// MPU6050's datasheet figure; 0: none). A gyro reads part of the specific force as rate:
    /// under a turn's 0.3 g a rate error of 0.03 °/s about Y for as long as the turn lasts, a
    /// tenth of a degree of pitch in every corner. The filter estimates it
    /// (`gyro_g_sensitivity`, kept through a `reset`); Z's share under the constant 1 g is part of
    /// the bias.
    pub gyro_g_sensitivity_sigma_deg_s_per_g: f64,
    /// Initial 1σ of the X and Y gyros' misalignment to Z, degrees (default 0.2: what a
    /// calibration leaves): each then reads that share of the yaw rate, 0.3° of tilt error in
    /// a 90° turn at 0.2°. The filter estimates it (`gyro_yaw_coupling`, kept through a
    /// `reset`). To a car on the level it is one error with the accelerometer offset (an X
    /// gyro's share `m` turns the tilt as an offset of `g m` along Y would), so each is found
    /// only as far as the two priors share it: set this to the misalignment the sensor's
    /// calibration leaves.
    pub gyro_yaw_coupling_sigma_deg: f64,
    /// Initial 1σ of a speed input's scale error, % (default 5; 0: the input is exact). A wheel
    /// speed is off by the tyres' wear, pressure and size (a few per cent), a speedometer's
    /// reading may be up to 10 % high; taken as exact, 3 % reads as 0.2° of pitch in every
    /// braking of 3 m/s². The filter estimates the scale (`speed_input_scale`) from the turns
    /// (`v ω_z`) and the changes of speed, and keeps it through a `reset`.
    pub speed_scale_sigma_pct: f64,
    /// The sensor's distance left of the rear axle's centre, m (default 0: on the centreline;
    /// the estimate starts here). A sensor off the centreline moves faster than the car on the
    /// outside of a turn and slower on the inside: it sees `−L_y ω_z²` sideways through the turn
    /// and `−L_y ω̇_z` along X at its entry and exit, which with a speed input would read as
    /// pitch (a box 0.3 m right of the centre at a town corner's 0.5 rad/s² shows 0.15 m/s², 0.9°).
    pub lever_arm_left_m: f64,
    /// Initial 1σ of that distance, m (default 0.3: a box in the cabin, within a seat of the
    /// centreline; 0: `lever_arm_left_m` is known). Turns make it observable, with a speed input.
    pub lever_arm_left_sigma_m: f64,
}

/// An unsigned speed input below this is taken as "slower than this", not as a speed, m/s: its
/// sign would follow the estimate's, and the estimate's the input's, through every stop.
pub const UNSIGNED_SPEED_FLOOR_M_S: f64 = 0.3;

/// A rest is accepted only where the speed estimate is within 3σ plus this of 0, m/s.
pub const REST_SPEED_MARGIN_M_S: f64 = 0.2;

/// Switched on in a parked vehicle (steady from the first sample on), a rest may show a mean
/// rate up to this far from the bias whatever the bias's 1σ, °/s: a vehicle does not turn
/// before it has moved, so that is the bias — one that moved since the calibration (an MPU6050's
/// zero-rate output moves by tenths of a °/s with the temperature), which the rest measures.
pub const BIAS_AT_SWITCH_ON_DEG_S: f64 = 1.0;

/// The scatter at rest raises the exit thresholds by at most this factor, squared (2×): the
/// steady time before a rest can hold the last of the braking, which is no shaking to ignore.
pub(super) const REST_EXIT_MOST: f64 = 4.0;

/// Time constant of the first-order low-pass through which the rest detector and the rest's
/// exit test see the accelerometer, s; the gyro goes through it twice (see
/// `VehicleTiltState::rest_input`). An idling engine shakes the sensor at 20–60 Hz, which one
/// pass takes down six- to nineteenfold and two 40- to 350-fold, while what a vehicle does when
/// it moves — pulling away, braking, creeping, turning — is slower than 3 Hz and passes nearly
/// whole.
pub const REST_LOW_PASS_S: f64 = 0.05;

/// The speed input's scale (`speed_scale_sigma_pct`) is measured only where the estimate is at
/// least this fast, m/s.
pub const SPEED_SCALE_MIN_SPEED_M_S: f64 = 1.0;

/// 1σ of the vehicle's acceleration, m/s², over the part of a late input's age that the
/// speed history does not reach back to (the first `speed_delay_s` after the switch-on or a
/// re-alignment): the estimate of that time is not known, and the input there measures the
/// speed to that much, not its scale.
pub const LATE_INPUT_UNCOVERED_ACCEL_M_S2: f64 = 2.0;

/// A speed input's information per time: a wheel speed's errors (its resolution, the tyres'
/// deformation, the bus's timing) last tens of milliseconds, so inputs faster than one per this
/// are not independent; each counts with its noise times `SPEED_STEP_S / interval`, s.
pub const SPEED_STEP_S: f64 = 0.05;

/// The scale estimate stays within this many σ of its prior (`speed_scale_sigma_pct`) of 1: a
/// `k v` fed an input far from what the IMU shows (a stale or wrong source) would otherwise fit
/// it by any scale.
pub const SPEED_SCALE_MOST_SIGMA: f64 = 3.0;

/// The estimates of the sensor's own errors (the accelerometer's offset, the gyro's
/// g-sensitivity and its misalignment to Z) stay within this many σ of their priors of 0: a
/// motion that breaks the vehicle's constraint (a sensor carried by hand) would otherwise fit
/// any of them, and its errors would outlast it.
pub const SENSOR_ERROR_MOST_SIGMA: f64 = 3.0;

/// A speed input counts as present this long after the last one, s (GNSS dropouts of a few
/// seconds included).
pub const SPEED_INPUT_HOLD_S: f64 = 10.0;

/// Over a gap (samples lost on the line, see [`crate::lost_samples`]) the attitude and the speed
/// are carried by the means before it: what a vehicle's rates and accelerations do meanwhile is
/// unknown, 1σ of the rate, °/s, and of the acceleration, m/s².
pub const GAP_RATE_SIGMA_DEG_S: f64 = 0.5;

/// See [`GAP_RATE_SIGMA_DEG_S`], m/s².
pub const GAP_ACCEL_SIGMA_M_S2: f64 = 0.3;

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
            pitch_bias_walk_deg_s_rt_s: 0.002,
            bias_thermal_walk_deg_s_rt_c: 0.0,
            longitudinal_noise_m_s2_rt_hz: 0.05,
            lateral_noise_m_s2: 0.3,
            lateral_adapt_s: 5.0,
            unknown_speed_slip_rate_deg_s: 1.0,
            rest_accel_noise_m_s2: 0.05,
            speed_noise_m_s: 0.05,
            speed_delay_s: 0.0,
            speed_delay_max_s: 0.5,
            rest_gyro_deg_s: 2.0,
            rest_accel_m_s2: 0.25,
            rest_min_s: 1.5,
            rest_exit_m_s2: 0.2,
            alignment_s: 0.5,
            initial_bias_sigma_deg_s: 0.1,
            accel_saturation_m_s2: f64::INFINITY,
            mount_yaw_sigma_deg: 5.0,
            mount_pitch_sigma_deg: 5.0,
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
            accel_offset_walk_m_s2_rt_s: 1e-4,
            gyro_g_sensitivity_sigma_deg_s_per_g: 0.1,
            gyro_yaw_coupling_sigma_deg: 0.2,
            speed_scale_sigma_pct: 5.0,
            lever_arm_left_m: 0.0,
            lever_arm_left_sigma_m: 0.3,
        }
    }
}

crate::param_table!(VehicleTiltParams {
    lateral_noise_m_s2 => Param::new("lateral_noise_m_s2", "lateral model error (side slip, lever arm, vibration), 1σ, m/s²: the least assumed");
    lateral_adapt_s => Param::new("lateral_adapt_s", "the residuals' mean square over this time is the lateral model error where larger, s (0: fixed)");
    unknown_speed_slip_rate_deg_s => Param::new("unknown_speed_slip_rate_deg_s", "side slip's rate, 1σ, °/s: times the speed the car may have (the estimate and its 1σ), lateral model error while the speed is unknown (0: not used)");
    longitudinal_noise_m_s2_rt_hz => Param::new("longitudinal_noise_m_s2_rt_hz", "longitudinal acceleration noise, m/s²/√Hz");
    gyro_noise_deg_s_rt_hz => Param::new("gyro_noise_deg_s_rt_hz", "gyro white-noise density, °/s/√Hz");
    bias_walk_deg_s_rt_s => Param::new("bias_walk_deg_s_rt_s", "gyro bias random walk about body X and Z, °/s/√s");
    pitch_bias_walk_deg_s_rt_s => Param::new("pitch_bias_walk_deg_s_rt_s", "gyro bias random walk about body Y (pitch) without a speed input, °/s/√s");
    bias_thermal_walk_deg_s_rt_c => Param::new("bias_thermal_walk_deg_s_rt_c", "gyro bias random walk over the die temperature, °/s/√°C (with a log's temp_c; 0: never)");
    rest_accel_noise_m_s2 => Param::new("rest_accel_noise_m_s2", "accelerometer noise at rest, 1σ per axis, m/s²");
    speed_noise_m_s => Param::new("speed_noise_m_s", "1σ of a speed input, m/s: the least (a larger scatter is measured from inputs at most 0.5 s apart)");
    speed_delay_s => Param::new("speed_delay_s", "age of a speed input when it arrives, s (GNSS: 0.1–0.5; at most 1.27; 0: measured, see speed_delay_max_s)").at_most(SPEED_HISTORY_S, false);
    speed_delay_max_s => Param::new("speed_delay_max_s", "where speed_delay_s is 0, the longest age of a speed input the filter looks for, s (0: taken as current)").at_most(0.5, false);
    mount_yaw_sigma_deg => Param::new("mount_yaw_sigma_deg", "initial 1σ of the mount's yaw misalignment, ° (0: aligned)");
    mount_pitch_sigma_deg => Param::new("mount_pitch_sigma_deg", "initial 1σ of the mount's pitch misalignment, ° (0: square)");
    initial_bias_sigma_deg_s => Param::new("initial_bias_sigma_deg_s", "initial 1σ of the gyro bias, °/s (calibrated MPU6050; uncalibrated: 3)");
    initial_speed_sigma_m_s => Param::new("initial_speed_sigma_m_s", "initial 1σ of the speed, m/s (switched on while driving; 0: starts at rest)");
    initial_tilt_sigma_deg => Param::new("initial_tilt_sigma_deg", "initial 1σ of roll and pitch after the alignment, °");
    level_prior_sigma_deg => Param::new("level_prior_sigma_deg", "1σ of a vehicle's roll and pitch against the level before the sensor is read (grade, cross-fall, mount), ° (0: not used)");
    rest_gate_m_s2 => Param::new("rest_gate_m_s2", "a rest is accepted where the mean accelerometer is within 3σ of the tilt plus this of the predicted gravity, m/s²");
    vertical_noise_m_s2 => Param::new("vertical_noise_m_s2", "vertical channel's model error (band-passed −v ω_y over crests and dips), 1σ, m/s² (inf: not used)");
    lever_arm_m => Param::new("lever_arm_m", "the sensor's distance ahead of the rear axle, m (the estimate's start)");
    lever_arm_sigma_m => Param::new("lever_arm_sigma_m", "initial 1σ of that distance, m (0: known)");
    lever_arm_left_m => Param::new("lever_arm_left_m", "the sensor's distance left of the rear axle's centre, m (the estimate's start)");
    lever_arm_left_sigma_m => Param::new("lever_arm_left_sigma_m", "initial 1σ of that distance, m (0: known)");
    rest_exit_gyro_deg_s => Param::new("rest_exit_gyro_deg_s", "rest ends when the gyro leaves its mean over the rest by this much, °/s (inf: off)");
    accel_offset_sigma_m_s2 => Param::new("accel_offset_sigma_m_s2", "initial 1σ of the accelerometer offset its calibration left (body X, Y), m/s²; estimated through turns (0: none)");
    accel_offset_walk_m_s2_rt_s => Param::new("accel_offset_walk_m_s2_rt_s", "random walk of that offset, m/s²/√s");
    gyro_g_sensitivity_sigma_deg_s_per_g => Param::new("gyro_g_sensitivity_sigma_deg_s_per_g", "initial 1σ of the gyro's g-sensitivity about body X and Y, °/s per g; estimated (0: none)");
    gyro_yaw_coupling_sigma_deg => Param::new("gyro_yaw_coupling_sigma_deg", "initial 1σ of the X and Y gyros' misalignment to Z, °; estimated through turns (0: none)");
    speed_scale_sigma_pct => Param::new("speed_scale_sigma_pct", "initial 1σ of a speed input's scale error (tyres, a speedometer reading high), % (0: exact)");
    speed_signed as flag => Param::new("speed_signed", "1: a speed input carries its sign; 0: unsigned (GNSS, OBD), signed by the estimate").at_most(1.0, false);
    rest_gyro_deg_s => Param::new("rest_gyro_deg_s", "rest detection: deviation of the gyro (low-passed twice over 0.05 s) from its 0.5 s mean, °/s");
    rest_accel_m_s2 => Param::new("rest_accel_m_s2", "rest detection: deviation of the accelerometer (low-passed over 0.05 s) from its 0.5 s mean, m/s²");
    rest_min_s => Param::new("rest_min_s", "rest detection: minimum duration, s");
    rest_exit_m_s2 => Param::new("rest_exit_m_s2", "rest ends when the accelerometer leaves its mean over the rest by this much, m/s² (inf: off)");
    alignment_s => Param::new("alignment_s", "initial alignment window, s");
    accel_saturation_m_s2 => Param::new("accel_saturation_m_s2", "accelerometer full scale per axis, m/s²: samples at or beyond it are not used (inf: unknown)");
});

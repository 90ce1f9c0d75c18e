//! Trajectories: true attitude, body rate and specific force, consistent by construction.
//!
//! Frames as in `inclino-core`: `C = C_level_from_body`, level z up, `g = 9.80665 m/s²`. The
//! specific force is `f_b = Cᵀ (a_n + g e_z)` with `a_n` the acceleration of the sensor.
use std::f64::consts::PI;

use inclino_core::angles::EulerZyx;
use inclino_core::mount::Mount;
use inclino_core::nalgebra::{Matrix3, Vector3};
use inclino_core::rotation::{dcm_from_quaternion, dcm_from_rotation_vector, up_in_body};
use inclino_core::ImuSample;
use inclino_core::STANDARD_GRAVITY_M_S2 as G;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use serde_json::json;

use crate::coning::Coning;
use crate::shapes::{bump, smoothstep, Channel};

/// The true state at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrueState {
    /// Attitude, `C_level_from_body`.
    pub c_level_from_body: Matrix3<f64>,
    /// Body rate, rad/s.
    pub gyro_rad_s: Vector3<f64>,
    /// Specific force in body axes, m/s².
    pub accel_m_s2: Vector3<f64>,
    /// Speed along body X, m/s (vehicles only).
    pub speed_m_s: Option<f64>,
}

/// A motion with exact kinematics.
pub trait Trajectory: Send + Sync {
    /// Scenario name.
    fn name(&self) -> &str;
    /// Length, s.
    fn duration_s(&self) -> f64;
    /// The true state at `t_s`.
    fn state(&self, t_s: f64) -> TrueState;
    /// The exact angle increment `∫ω dt` over `[t1, t2]`, rad. Default: 5-point Gauss–Legendre
    /// on the (smooth) rate, exact to degree 9 — far beyond what a 1 ms interval needs.
    fn increment(&self, t1_s: f64, t2_s: f64) -> Vector3<f64> {
        const X: [f64; 5] = [
            0.0,
            -0.538_469_310_105_683_1,
            0.538_469_310_105_683_1,
            -0.906_179_845_938_664,
            0.906_179_845_938_664,
        ];
        const W: [f64; 5] = [
            0.568_888_888_888_888_9,
            0.478_628_670_499_366_5,
            0.478_628_670_499_366_5,
            0.236_926_885_056_189_1,
            0.236_926_885_056_189_1,
        ];
        let (m, r) = (0.5 * (t1_s + t2_s), 0.5 * (t2_s - t1_s));
        X.iter()
            .zip(W)
            .map(|(&x, w)| self.state(m + r * x).gyro_rad_s * (w * r))
            .sum()
    }
    /// What the sidecar should say about this motion (poses, intervals, parameters).
    fn metadata(&self) -> serde_json::Value {
        json!({})
    }
    /// Whether the gyro should be the mean rate over each sample interval (default) or the
    /// instantaneous one.
    fn exact_increments_column(&self) -> bool {
        false
    }
}

/// Body rate from ZYX Euler angles and their rates (rad, rad/s).
pub fn body_rate_from_euler(
    e: &EulerZyx,
    roll_dot: f64,
    pitch_dot: f64,
    yaw_dot: f64,
) -> Vector3<f64> {
    let (sr, cr) = e.roll_rad.sin_cos();
    let (sp, cp) = e.pitch_rad.sin_cos();
    Vector3::new(
        roll_dot - yaw_dot * sp,
        pitch_dot * cr + yaw_dot * cp * sr,
        -pitch_dot * sr + yaw_dot * cp * cr,
    )
}

// ---------------------------------------------------------------------------------------------
/// The instrument on a table tilted by a small, constant pitch and roll (the seed's static test).
#[derive(Debug, Clone, Serialize)]
pub struct StaticTable {
    /// Length, s (default 600).
    pub duration_s: f64,
    /// Table roll, degrees (default −0.2).
    pub roll_deg: f64,
    /// Table pitch, degrees (default 0.3).
    pub pitch_deg: f64,
}

impl Default for StaticTable {
    fn default() -> Self {
        Self {
            duration_s: 600.0,
            roll_deg: -0.2,
            pitch_deg: 0.3,
        }
    }
}

impl Trajectory for StaticTable {
    fn name(&self) -> &str {
        "static"
    }
    fn duration_s(&self) -> f64 {
        self.duration_s
    }
    fn state(&self, _t_s: f64) -> TrueState {
        let c =
            EulerZyx::new(self.roll_deg.to_radians(), self.pitch_deg.to_radians(), 0.0).to_dcm();
        TrueState {
            c_level_from_body: c,
            gyro_rad_s: Vector3::zeros(),
            accel_m_s2: up_in_body(&c) * G,
            speed_m_s: None,
        }
    }
    fn increment(&self, _t1: f64, _t2: f64) -> Vector3<f64> {
        Vector3::zeros()
    }
    fn metadata(&self) -> serde_json::Value {
        json!({"static": self})
    }
}

// ---------------------------------------------------------------------------------------------
/// Parameters of an off-road drive. X along travel, Y across; the vehicle moves along its body X
/// at speed `v(t)`, so `f_b = [v̇, v ω_z, −v ω_y] + g up_b + Cᵀ[0, 0, z̈]` (longitudinal,
/// centripetal, gravity, suspension bounce).
#[derive(Debug, Clone, Serialize)]
pub struct VehicleParams {
    /// Variant name.
    pub variant: String,
    /// Length, s.
    pub duration_s: f64,
    /// Rest at the start and at the end, s.
    pub rest_s: f64,
    /// Speed range while driving, m/s.
    pub speed_range_m_s: [f64; 2],
    /// Largest slope (pitch), degrees; one climb and one descent reach it.
    pub max_pitch_deg: f64,
    /// Largest side slope (roll), degrees; reached once each way.
    pub max_roll_deg: f64,
    /// Largest heading change of one turn, degrees.
    pub max_turn_deg: f64,
    /// Bumps: peak pitch, degrees, and length, s.
    pub bump_deg: f64,
    /// Length of a bump, s.
    pub bump_s: f64,
    /// Bumps per minute of driving.
    pub bumps_per_min: f64,
    /// Body vibration amplitude (roll at 11.3 Hz, pitch at 13.7 Hz), degrees, at full speed.
    pub vibration_deg: f64,
    /// Suspension bounce (vertical acceleration at 2.1 Hz), m/s², at full speed.
    pub bounce_m_s2: f64,
}

/// Names of the vehicle variants.
pub const VEHICLE_VARIANTS: [&str; 3] = ["vehicle", "vehicle-gentle", "vehicle-rough"];

impl VehicleParams {
    /// The documented parameters of a variant.
    pub fn variant(name: &str) -> Option<Self> {
        let base = Self {
            variant: name.to_string(),
            duration_s: 300.0,
            rest_s: 10.0,
            speed_range_m_s: [2.0, 10.0],
            max_pitch_deg: 60.0,
            max_roll_deg: 45.0,
            max_turn_deg: 120.0,
            bump_deg: 3.0,
            bump_s: 0.6,
            bumps_per_min: 6.0,
            vibration_deg: 0.2,
            bounce_m_s2: 0.8,
        };
        Some(match name {
            "vehicle" => base,
            "vehicle-gentle" => Self {
                speed_range_m_s: [5.0, 20.0],
                max_pitch_deg: 10.0,
                max_roll_deg: 6.0,
                max_turn_deg: 90.0,
                bump_deg: 1.0,
                bumps_per_min: 3.0,
                vibration_deg: 0.05,
                bounce_m_s2: 0.3,
                ..base
            },
            "vehicle-rough" => Self {
                speed_range_m_s: [1.0, 8.0],
                max_pitch_deg: 60.0,
                max_roll_deg: 60.0,
                max_turn_deg: 150.0,
                bump_deg: 6.0,
                bump_s: 0.4,
                bumps_per_min: 15.0,
                vibration_deg: 0.5,
                bounce_m_s2: 2.0,
                ..base
            },
            _ => return None,
        })
    }
}

/// An off-road drive generated from [`VehicleParams`] and a seed.
#[derive(Debug, Clone)]
pub struct Vehicle {
    params: VehicleParams,
    seed: u64,
    speed: Channel,
    pitch: Channel,
    roll: Channel,
    heading: Channel,
    bumps: Vec<(f64, f64)>,
}

impl Vehicle {
    /// Generate the drive.
    pub fn new(params: VehicleParams, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x0056_4548_4943_4c45);
        let (mut speed, mut pitch, mut roll, mut heading) = (
            Channel::new(0.0),
            Channel::new(0.0),
            Channel::new(0.0),
            Channel::new(0.0),
        );
        let end = params.duration_s - params.rest_s;
        let mut t = params.rest_s;
        let mut seg = 0usize;
        let (pmax, rmax) = (
            params.max_pitch_deg.to_radians(),
            params.max_roll_deg.to_radians(),
        );
        while t < end - 12.0 {
            let len = rng.gen_range(12.0..24.0f64).min(end - t);
            // Speed: a new target early in the segment (accelerate or brake).
            let v = rng.gen_range(params.speed_range_m_s[0]..=params.speed_range_m_s[1]);
            speed.go_to(t, rng.gen_range(2.0..5.0), v);
            // Slope and side slope: up, hold, back to level within the segment. The first
            // segments reach the extremes, so every drive has them.
            let p = match seg {
                0 => pmax,
                2 => -pmax,
                _ => rng.gen_range(-0.6..0.6) * pmax,
            };
            let r = match seg {
                1 => rmax,
                3 => -rmax,
                _ => rng.gen_range(-0.6..0.6) * rmax,
            };
            let ramp = rng.gen_range(2.5..4.0);
            pitch.go_to(t + 1.0, ramp, p);
            pitch.go_to(t + len - ramp - 1.0, ramp, 0.0);
            let ramp_r = rng.gen_range(2.5..4.0);
            roll.go_to(t + 2.0, ramp_r, r);
            roll.go_to(t + len - ramp_r - 0.5, ramp_r, 0.0);
            // A turn in the middle of the segment.
            let turn = rng.gen_range(-1.0..1.0) * params.max_turn_deg.to_radians();
            heading.go_to(t + 0.3 * len, 0.4 * len, heading.last() + turn);
            t += len;
            seg += 1;
        }
        speed.go_to(t.max(end - 6.0), 5.0, 0.0);
        let n_bumps = (params.bumps_per_min * (end - params.rest_s) / 60.0).round() as usize;
        let mut bumps: Vec<(f64, f64)> = (0..n_bumps)
            .map(|_| {
                let tb = rng.gen_range(params.rest_s + 5.0..(end - 8.0).max(params.rest_s + 5.1));
                let sign = if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
                (
                    tb,
                    sign * params.bump_deg.to_radians() * rng.gen_range(0.5..1.0),
                )
            })
            .collect();
        bumps.sort_by(|a, b| a.0.total_cmp(&b.0));
        Self {
            params,
            seed,
            speed,
            pitch,
            roll,
            heading,
            bumps,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &VehicleParams {
        &self.params
    }

    /// Speed weighting of vibration and bounce, `v/(v + 2)`, and its time derivative factor.
    fn envelope(v: f64, v_dot: f64) -> (f64, f64) {
        let v = v.max(0.0);
        (v / (v + 2.0), 2.0 / ((v + 2.0) * (v + 2.0)) * v_dot)
    }
}

impl Trajectory for Vehicle {
    fn name(&self) -> &str {
        &self.params.variant
    }
    fn duration_s(&self) -> f64 {
        self.params.duration_s
    }
    fn state(&self, t: f64) -> TrueState {
        let (v, v_dot) = self.speed.eval(t);
        let (mut p, mut p_dot) = self.pitch.eval(t);
        let (mut r, mut r_dot) = self.roll.eval(t);
        let (y, y_dot) = self.heading.eval(t);
        // Bumps (nose up then down as the front wheels go over).
        let start = self.bumps.partition_point(|b| b.0 + self.params.bump_s < t);
        for &(tb, amp) in self.bumps[start..].iter().take_while(|b| b.0 <= t) {
            let (b, db) = bump((t - tb) / self.params.bump_s);
            p += amp * b;
            p_dot += amp * db / self.params.bump_s;
        }
        // Body vibration, growing with speed.
        let (env, env_dot) = Self::envelope(v, v_dot);
        let a = self.params.vibration_deg.to_radians();
        let (w1, w2) = (2.0 * PI * 11.3, 2.0 * PI * 13.7);
        r += a * env * (w1 * t).sin();
        r_dot += a * (env_dot * (w1 * t).sin() + env * w1 * (w1 * t).cos());
        p += a * env * (w2 * t + 1.0).sin();
        p_dot += a * (env_dot * (w2 * t + 1.0).sin() + env * w2 * (w2 * t + 1.0).cos());
        let e = EulerZyx::new(r, p, y);
        let c = e.to_dcm();
        let w = body_rate_from_euler(&e, r_dot, p_dot, y_dot);
        let wb = 2.0 * PI * 2.1;
        let z_acc = self.params.bounce_m_s2 * env * (wb * t).sin();
        let f = Vector3::new(v_dot, v * w.z, -v * w.y) + up_in_body(&c) * (G + z_acc);
        TrueState {
            c_level_from_body: c,
            gyro_rad_s: w,
            accel_m_s2: f,
            speed_m_s: Some(v),
        }
    }
    fn metadata(&self) -> serde_json::Value {
        json!({"vehicle": self.params, "seed": self.seed})
    }
}

// ---------------------------------------------------------------------------------------------
/// A single-axis turntable at a constant known rate (the seed's calibration runs): the device
/// stands with body `axis` up on the table, rests, spins up smoothly, turns at `rate_deg_s`,
/// spins down and rests again.
#[derive(Debug, Clone, Serialize)]
pub struct Turntable {
    /// Body axis on the turntable axis, pointing up: 0 = x, 1 = y, 2 = z.
    pub axis: usize,
    /// Table rate, °/s (negative: the other direction).
    pub rate_deg_s: f64,
    /// Length, s.
    pub duration_s: f64,
    /// Rest before and after, s (default 5).
    pub rest_s: f64,
    /// Spin-up and spin-down time, s (default 1).
    pub ramp_s: f64,
}

impl Turntable {
    fn mount(&self) -> Matrix3<f64> {
        // A rotation taking body `axis` onto level z.
        match self.axis {
            0 => EulerZyx::new(0.0, -PI / 2.0, 0.0).to_dcm(),
            1 => EulerZyx::new(PI / 2.0, 0.0, 0.0).to_dcm(),
            _ => Matrix3::identity(),
        }
    }

    fn rate_and_angle(&self, t: f64) -> (f64, f64) {
        let w = self.rate_deg_s.to_radians();
        let (t_up, t_down) = (self.rest_s, self.duration_s - self.rest_s - self.ramp_s);
        let integral_ramp = |x: f64| {
            // ∫₀^x S(u) du for the quintic smoothstep, x in [0, 1].
            let x = x.clamp(0.0, 1.0);
            x.powi(6) - 3.0 * x.powi(5) + 2.5 * x.powi(4)
        };
        let (s_up, _) = smoothstep((t - t_up) / self.ramp_s);
        let (s_dn, _) = smoothstep((t - t_down) / self.ramp_s);
        let rate = w * (s_up - s_dn);
        let angle = w
            * (self.ramp_s * integral_ramp((t - t_up) / self.ramp_s)
                + (t - t_up - self.ramp_s).max(0.0)
                - self.ramp_s * integral_ramp((t - t_down) / self.ramp_s)
                - (t - t_down - self.ramp_s).max(0.0));
        (rate, angle)
    }

    /// `[start, end)` times of the constant-rate part, s.
    pub fn constant_rate_interval_s(&self) -> (f64, f64) {
        (
            self.rest_s + self.ramp_s,
            self.duration_s - self.rest_s - self.ramp_s,
        )
    }
}

impl Trajectory for Turntable {
    fn name(&self) -> &str {
        "turntable"
    }
    fn duration_s(&self) -> f64 {
        self.duration_s
    }
    fn state(&self, t: f64) -> TrueState {
        let (rate, angle) = self.rate_and_angle(t);
        let m = self.mount();
        let c = dcm_from_rotation_vector(&(Vector3::z() * angle)) * m;
        let mut e = Vector3::zeros();
        e[self.axis.min(2)] = 1.0;
        TrueState {
            c_level_from_body: c,
            gyro_rad_s: e * rate,
            accel_m_s2: up_in_body(&c) * G,
            speed_m_s: None,
        }
    }
    fn metadata(&self) -> serde_json::Value {
        let (a, b) = self.constant_rate_interval_s();
        let axis = ["x", "y", "z"][self.axis.min(2)];
        json!({"turntable": {
            "axis": axis, "rate_deg_s": self.rate_deg_s,
            "constant_rate_interval_s": [a, b],
            "rest_intervals_s": [[0.0, self.rest_s], [self.duration_s - self.rest_s, self.duration_s]],
        }})
    }
}

// ---------------------------------------------------------------------------------------------
/// A sequence of static poses joined by smooth rotations about a fixed body axis (for
/// calibration).
#[derive(Debug, Clone)]
pub struct Positions {
    poses: Vec<Matrix3<f64>>,
    hold_s: f64,
    move_s: f64,
    moves: Vec<Vector3<f64>>,
}

impl Positions {
    /// The six-position set (each body axis up, then down), or `n` well-spread random poses.
    pub fn new(n: Option<usize>, seed: u64, hold_s: f64, move_s: f64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x504f_5345);
        let ups: Vec<Vector3<f64>> = match n {
            None => vec![
                Vector3::x(),
                -Vector3::x(),
                Vector3::y(),
                -Vector3::y(),
                Vector3::z(),
                -Vector3::z(),
            ],
            Some(n) => {
                // Fibonacci sphere: well spread over both hemispheres.
                let golden = PI * (3.0 - 5f64.sqrt());
                let offset = rng.gen_range(0.0..2.0 * PI);
                (0..n)
                    .map(|i| {
                        let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
                        let r = (1.0 - z * z).sqrt();
                        let phi = golden * i as f64 + offset;
                        Vector3::new(r * phi.cos(), r * phi.sin(), z)
                    })
                    .collect()
            }
        };
        let poses: Vec<Matrix3<f64>> = ups
            .iter()
            .map(|u| {
                let yaw = EulerZyx::new(0.0, 0.0, rng.gen_range(-PI..PI)).to_dcm();
                inclino_core::accel_dcm::dcm_from_accel(u, &yaw).unwrap_or_else(Matrix3::identity)
            })
            .collect();
        let moves = poses
            .windows(2)
            .map(|w| {
                let rel = w[0].transpose() * w[1];
                let q = inclino_core::rotation::quaternion_from_dcm(&rel);
                inclino_core::rotation::rotation_vector_from_quaternion(&q)
            })
            .collect();
        Self {
            poses,
            hold_s,
            move_s,
            moves,
        }
    }

    /// The poses (C_level_from_body) in order.
    pub fn poses(&self) -> &[Matrix3<f64>] {
        &self.poses
    }

    /// `[start, end)` of each static hold, s.
    pub fn hold_intervals_s(&self) -> Vec<(f64, f64)> {
        (0..self.poses.len())
            .map(|i| {
                let t0 = i as f64 * (self.hold_s + self.move_s);
                (t0, t0 + self.hold_s)
            })
            .collect()
    }
}

impl Trajectory for Positions {
    fn name(&self) -> &str {
        "positions"
    }
    fn duration_s(&self) -> f64 {
        self.poses.len() as f64 * self.hold_s + self.moves.len() as f64 * self.move_s
    }
    fn state(&self, t: f64) -> TrueState {
        let period = self.hold_s + self.move_s;
        let i = ((t / period).floor().max(0.0) as usize).min(self.poses.len() - 1);
        let local = t - i as f64 * period;
        let (c, w) = if local <= self.hold_s || i >= self.moves.len() {
            (self.poses[i], Vector3::zeros())
        } else {
            let (s, ds) = smoothstep((local - self.hold_s) / self.move_s);
            let r = self.moves[i];
            (
                self.poses[i] * dcm_from_rotation_vector(&(r * s)),
                r * (ds / self.move_s),
            )
        };
        TrueState {
            c_level_from_body: c,
            gyro_rad_s: w,
            accel_m_s2: up_in_body(&c) * G,
            speed_m_s: None,
        }
    }
    fn metadata(&self) -> serde_json::Value {
        let poses: Vec<_> = self
            .poses
            .iter()
            .zip(self.hold_intervals_s())
            .map(|(c, (a, b))| {
                let q = inclino_core::rotation::quaternion_from_dcm(c);
                let up = up_in_body(c);
                json!({"up_body": [up.x, up.y, up.z], "quaternion": [q.w, q.i, q.j, q.k], "interval_s": [a, b]})
            })
            .collect();
        json!({"poses": poses, "hold_s": self.hold_s, "move_s": self.move_s})
    }
}

// ---------------------------------------------------------------------------------------------
/// Classical coning (see [`Coning`]) about a horizontal cone axis (level x), sensor at the
/// centre: the specific force is gravity only. Its increments are exact.
#[derive(Debug, Clone)]
pub struct ConingTrajectory {
    /// The motion.
    pub coning: Coning,
    /// Length, s.
    pub duration_s: f64,
}

impl Trajectory for ConingTrajectory {
    fn name(&self) -> &str {
        "coning"
    }
    fn duration_s(&self) -> f64 {
        self.duration_s
    }
    fn state(&self, t: f64) -> TrueState {
        let c = dcm_from_quaternion(&self.coning.attitude(t));
        TrueState {
            c_level_from_body: c,
            gyro_rad_s: self.coning.rate(t),
            accel_m_s2: up_in_body(&c) * G,
            speed_m_s: None,
        }
    }
    fn increment(&self, t1: f64, t2: f64) -> Vector3<f64> {
        self.coning.increment(t1, t2)
    }
    fn metadata(&self) -> serde_json::Value {
        json!({"coning": {"half_angle_deg": self.coning.half_angle_rad().to_degrees(),
                          "freq_hz": self.coning.omega_rad_s() / (2.0 * PI)}})
    }
    fn exact_increments_column(&self) -> bool {
        true
    }
}

// ---------------------------------------------------------------------------------------------
/// Any trajectory of a vehicle, seen by a sensor that sits turned in it ([`Mount`]): the rates
/// and specific forces are turned into sensor axes, while the truth stays the vehicle's attitude
/// (what the dials should show, and what a profile's `[mount]` brings the estimate back to).
pub struct Mounted {
    inner: Box<dyn Trajectory>,
    mount: Mount,
}

impl Mounted {
    /// `inner` seen by a sensor mounted as `mount`.
    pub fn new(inner: Box<dyn Trajectory>, mount: Mount) -> Self {
        Self { inner, mount }
    }
}

impl Trajectory for Mounted {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn duration_s(&self) -> f64 {
        self.inner.duration_s()
    }
    fn state(&self, t_s: f64) -> TrueState {
        let s = self.inner.state(t_s);
        let sensor = self
            .mount
            .to_sensor(&ImuSample::new(s.gyro_rad_s, s.accel_m_s2));
        TrueState {
            gyro_rad_s: sensor.gyro_rad_s,
            accel_m_s2: sensor.accel_m_s2,
            ..s
        }
    }
    fn increment(&self, t1_s: f64, t2_s: f64) -> Vector3<f64> {
        self.mount.c_vehicle_from_sensor().transpose() * self.inner.increment(t1_s, t2_s)
    }
    fn metadata(&self) -> serde_json::Value {
        let a = self.mount.angles();
        let mut m = self.inner.metadata();
        m["mount_deg"] = json!({
            "roll": a.roll_rad.to_degrees(),
            "pitch": a.pitch_rad.to_degrees(),
            "yaw": a.yaw_rad.to_degrees(),
            "truth": "the vehicle's attitude; the sensor axes are turned by the mount",
        });
        m
    }
    fn exact_increments_column(&self) -> bool {
        self.inner.exact_increments_column()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use inclino_core::rotation::orthogonality_error;

    /// `Cᵀ dC/dt = [ω×]` by central differences, for every trajectory.
    fn check_rate_consistency(tr: &dyn Trajectory, times: &[f64]) {
        for &t in times {
            let h = 1e-5;
            let dc =
                (tr.state(t + h).c_level_from_body - tr.state(t - h).c_level_from_body) / (2.0 * h);
            let s = tr.state(t);
            let w = s.c_level_from_body.transpose() * dc;
            let wv = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
            assert!(
                (wv - s.gyro_rad_s).amax() < 1e-5 * (1.0 + s.gyro_rad_s.norm()),
                "{} at {t}: {wv:?} vs {:?}",
                tr.name(),
                s.gyro_rad_s
            );
            assert!(orthogonality_error(&s.c_level_from_body) < 1e-13);
        }
    }

    #[test]
    fn every_trajectory_has_consistent_rates() {
        let times: Vec<f64> = (0..200).map(|i| 0.37 + i as f64 * 1.43).collect();
        for v in VEHICLE_VARIANTS {
            let tr = Vehicle::new(VehicleParams::variant(v).unwrap(), 7);
            check_rate_consistency(&tr, &times);
        }
        check_rate_consistency(
            &Turntable {
                axis: 1,
                rate_deg_s: -90.0,
                duration_s: 40.0,
                rest_s: 5.0,
                ramp_s: 1.0,
            },
            &[0.5, 5.3, 5.9, 10.0, 34.4, 34.9, 39.0],
        );
        let p = Positions::new(Some(12), 3, 4.0, 2.0);
        let tt: Vec<f64> = (0..60).map(|i| 0.1 + i as f64 * 1.17).collect();
        check_rate_consistency(&p, &tt);
    }

    #[test]
    fn vehicle_specific_force_is_the_acceleration_of_the_moving_sensor() {
        // Integrate the level-frame velocity v C e_x + bounce and compare its derivative with
        // C f − g e_z, by central differences of the analytic velocity.
        let tr = Vehicle::new(VehicleParams::variant("vehicle").unwrap(), 1);
        for t in [30.0, 77.7, 123.4, 200.0] {
            let h = 1e-5;
            let vel = |t: f64| {
                let s = tr.state(t);
                s.c_level_from_body * Vector3::x() * s.speed_m_s.unwrap()
            };
            let a_n = (vel(t + h) - vel(t - h)) / (2.0 * h);
            let s = tr.state(t);
            let f_n = s.c_level_from_body * s.accel_m_s2 - Vector3::z() * G;
            // The bounce adds a vertical term not in the horizontal velocity.
            let (v, v_dot) = tr.speed.eval(t);
            let (env, _) = Vehicle::envelope(v, v_dot);
            let z = tr.params.bounce_m_s2 * env * (2.0 * PI * 2.1 * t).sin();
            assert!(
                (a_n + Vector3::z() * z - f_n).amax() < 1e-4,
                "t = {t}: {a_n:?} vs {f_n:?}"
            );
        }
    }

    #[test]
    fn vehicle_reaches_the_documented_tilts() {
        let tr = Vehicle::new(VehicleParams::variant("vehicle").unwrap(), 42);
        let (mut pmax, mut rmax) = (0.0f64, 0.0f64);
        let mut t = 0.0;
        while t < tr.duration_s() {
            let e = EulerZyx::from_dcm(&tr.state(t).c_level_from_body);
            pmax = pmax.max(e.pitch_rad.abs().to_degrees());
            rmax = rmax.max(e.roll_rad.abs().to_degrees());
            t += 0.05;
        }
        assert!(pmax > 58.0 && pmax < 66.0, "{pmax}");
        assert!(rmax > 43.0 && rmax < 50.0, "{rmax}");
    }

    #[test]
    fn turntable_turns_at_the_rate() {
        let tr = Turntable {
            axis: 0,
            rate_deg_s: 30.0,
            duration_s: 30.0,
            rest_s: 5.0,
            ramp_s: 1.0,
        };
        let s = tr.state(15.0);
        assert!((s.gyro_rad_s - Vector3::x() * 30f64.to_radians()).amax() < 1e-15);
        assert!((s.accel_m_s2 - Vector3::x() * G).amax() < 1e-12);
        // Angle continuity: increments of the rate equal the change of attitude.
        let d: Vector3<f64> = (0..22_000)
            .map(|i| tr.increment(4.0 + i as f64 * 1e-3, 4.0 + (i + 1) as f64 * 1e-3))
            .sum();
        let expected = (tr.rate_and_angle(26.0).1 - tr.rate_and_angle(4.0).1).abs();
        assert!((d.norm() - expected).abs() < 1e-9);
    }
}

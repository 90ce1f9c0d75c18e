//! Drives on real roads, as a car does them: town (stop-and-go, waiting with the engine running,
//! parking, a three-point turn with reversing) and highway (a log that starts at speed), with the
//! effects that break the ideal "moves along its X" model.
//!
//! ## The model
//! The path is that of the rear axle's centre, the point of a car that does not slip sideways at
//! low lateral acceleration: heading `ψ`, road grade and bank (the road frame `R`), and a signed
//! speed `v` (negative when reversing). On top of it:
//! * **side slip** in turns: the rear axle's velocity is turned by `β = −k_β a_y` from the body
//!   X (the tyres' slip angle under lateral load: the rear tyres push the car into the turn by
//!   sliding outwards, so the body points further into the turn than its path; to the lateral
//!   accelerometer `v β̇` makes `f_y` lag `v ω_z` by `v k_β`, as on the real drive in
//!   `data/vehicle`);
//! * **body motion on the suspension**: dive and squat `−k_θ a_x` in pitch, body roll `k_φ a_y`
//!   towards the outside of a turn, both turning the body but not the path;
//! * **the lever arm** of the sensor from the rear axle (a box on the floor sits ahead of it):
//!   the sensor sees `ω̇ × r + ω × (ω × r)` too, which in a full-lock turn is a large lateral
//!   velocity;
//! * **a mount not square to the car**: the sensor's axes are turned by a [`Mount`] (windscreen:
//!   pitched; floor box: yawed); the truth is the sensor's own attitude (what the filter
//!   estimates; `inclino level` turns it into the car's);
//! * **vibration**: the road's (the sensor turning on its mount about all three axes at
//!   11–14 Hz — a bracket's resonance is no turn of the car — and a 1.6 Hz bounce, growing with
//!   speed) and the engine's (about 30 Hz, 0.12 m/s², whenever it runs — at a standstill
//!   too).
//!
//! Attitude `C = C_road · C_suspension · C_mount`, the body rate `vee(Cᵀ Ċ)` and the specific
//! force `Cᵀ (p̈ + g e_z)` of the sensor's position `p` are exact up to the central differences
//! they are taken by (step 10 µs for the rate, 200 µs for the acceleration: errors below 1e-8
//! rad/s and 1e-3 m/s² on these smooth channels).
use std::f64::consts::PI;

use inclino_core::angles::EulerZyx;
use inclino_core::mount::Mount;
use inclino_core::nalgebra::{Matrix3, Vector3};
use inclino_core::STANDARD_GRAVITY_M_S2 as G;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use serde_json::json;

use crate::shapes::{bump, Channel};
use crate::trajectory::{Trajectory, TrueState};

/// The yaw part of the sensor's vibration on its mount, as a share of the roll and pitch parts.
/// The real highway drive (`data/vehicle`, a phone on the windscreen) shows 0.13 °/s RMS of yaw
/// rate above 5 Hz against 0.34 and 0.89 °/s in roll and pitch; a tenth of the model's roll and
/// pitch vibration is 0.27 °/s RMS at full speed.
pub const YAW_VIBRATION_SHARE: f64 = 0.1;

/// The engine's tones, Hz: in X, Y and Z of its shaking, and in roll, pitch and yaw of its
/// rotation.
pub const ENGINE_HZ: [f64; 3] = [29.0, 31.0, 33.0];

/// The engine's rotational shaking in roll, pitch and yaw, as shares of its pitch part: the
/// real highway drive's phone shows 0.22, 0.89 and 0.09 °/s RMS of rate above 30 Hz.
pub const ENGINE_ROTATION_SHARES: [f64; 3] = [0.25, 1.0, 0.1];

/// Names of the road drives.
pub const ROAD_VARIANTS: [&str; 3] = ["town", "hills", "highway"];

/// How a car and its installation behave.
#[derive(Debug, Clone, Serialize)]
pub struct RoadParams {
    /// Variant name.
    pub variant: String,
    /// Length, s.
    pub duration_s: f64,
    /// Speed at the start, m/s (0: the log starts at rest, engine running).
    pub start_speed_m_s: f64,
    /// Side slip of the rear axle per lateral acceleration, rad per m/s² (0.3°/(m/s²)).
    pub slip_rad_per_m_s2: f64,
    /// Body pitch per longitudinal acceleration (dive when braking), rad per m/s².
    pub dive_rad_per_m_s2: f64,
    /// Body roll per lateral acceleration (towards the outside), rad per m/s².
    pub body_roll_rad_per_m_s2: f64,
    /// The sensor's position from the rear axle's centre, body axes (X forward, Y left, Z up), m.
    pub lever_arm_m: [f64; 3],
    /// The sensor's mount in the car: roll, pitch, yaw, degrees.
    pub mount_deg: [f64; 3],
    /// The sensor's vibration on its mount (roll, pitch and yaw at 11–14 Hz), degrees, at full
    /// speed.
    pub vibration_deg: f64,
    /// Suspension bounce, m/s², at full speed.
    pub bounce_m_s2: f64,
    /// The body's own pitching on its suspension, which the path does not follow, degrees at
    /// 1.4 Hz, at full speed (with 0.45 of it at 2.4 Hz, and rolling at 1.1 Hz by two thirds of
    /// it; default 0). `0.18` alone gives the real highway drive's phone's pitch rate at 1–3 Hz,
    /// but none of the real drive's agreement of the vertical accelerometer with `−v ω_y` there:
    /// most of a real body's pitch follows the road (`undulation_deg`).
    pub pitching_deg: f64,
    /// The road's waves, degrees of grade (default 0; see [`UNDULATIONS`]): ripples of 12 to
    /// 150 m that the wheels, and so the car's path, follow: the body pitches with them and the
    /// vertical accelerometer sees `−v ω_y`, as over a real road. With `pitching_deg` the other
    /// part of a real body's pitch, which the path does not follow: the real highway drive's
    /// phone (`data/vehicle`) pitches at 0.31, 0.24, 0.65 and 0.53 °/s RMS in 0.1–0.5, 0.5–1,
    /// 1–2 and 2–3 Hz, and its band-passed vertical specific force follows `−v ω_y` with a
    /// slope of 0.91 below 0.3 Hz, 0.62 at 0.5–2 Hz and 0.33 at 2–5 Hz; `undulation_deg = 0.2`
    /// with `pitching_deg = 0.08` gives 0.27, 0.33, 0.66, 0.38 °/s and slopes 0.82, 0.49, 0.12
    /// on the simulated highway.
    pub undulation_deg: f64,
    /// Engine vibration while it runs, m/s² per axis.
    pub engine_m_s2: f64,
    /// The engine's rotational shaking of the sensor while it runs, at the same tones, °/s
    /// about the car's Y (a transverse engine's torque rocks it in pitch), a quarter of it in
    /// roll and a tenth in yaw (see [`ENGINE_ROTATION_SHARES`]).
    pub engine_deg_s: f64,
    /// The road's translational shaking, m/s² per axis, at full speed.
    pub road_shake_m_s2: f64,
}

/// A parameter of the road model that [`RoadParams::set`] changes: name, what it is (with its
/// unit), range, and where it goes.
type RoadParam = (
    &'static str,
    &'static str,
    f64,
    f64,
    fn(&mut RoadParams, f64),
);

/// The road model's parameters that [`RoadParams::set`] changes.
pub const ROAD_PARAMS: [RoadParam; 11] = [
    (
        "slip_deg_per_m_s2",
        "side slip per lateral acceleration, °/(m/s²)",
        0.0,
        5.0,
        |p, v| p.slip_rad_per_m_s2 = v.to_radians(),
    ),
    (
        "dive_deg_per_m_s2",
        "body pitch per longitudinal acceleration, °/(m/s²)",
        0.0,
        5.0,
        |p, v| p.dive_rad_per_m_s2 = v.to_radians(),
    ),
    (
        "body_roll_deg_per_m_s2",
        "body roll per lateral acceleration, °/(m/s²)",
        0.0,
        5.0,
        |p, v| p.body_roll_rad_per_m_s2 = v.to_radians(),
    ),
    (
        "lever_arm_m",
        "the sensor's distance ahead of the rear axle, m",
        -5.0,
        10.0,
        |p, v| p.lever_arm_m[0] = v,
    ),
    (
        "vibration_deg",
        "the sensor's vibration on its mount at full speed, °",
        0.0,
        2.0,
        |p, v| p.vibration_deg = v,
    ),
    (
        "bounce_m_s2",
        "suspension bounce at full speed, m/s²",
        0.0,
        5.0,
        |p, v| p.bounce_m_s2 = v,
    ),
    (
        "pitching_deg",
        "the body's pitching on its suspension at full speed, °",
        0.0,
        5.0,
        |p, v| p.pitching_deg = v,
    ),
    (
        "undulation_deg",
        "the road's waves (12–150 m) that the car follows, ° of grade",
        0.0,
        3.0,
        |p, v| p.undulation_deg = v,
    ),
    (
        "engine_m_s2",
        "engine vibration while it runs, m/s² per axis",
        0.0,
        5.0,
        |p, v| p.engine_m_s2 = v,
    ),
    (
        "engine_deg_s",
        "the engine's rotational shaking while it runs, °/s in pitch",
        0.0,
        20.0,
        |p, v| p.engine_deg_s = v,
    ),
    (
        "road_shake_m_s2",
        "the road's shaking at full speed, m/s² per axis",
        0.0,
        5.0,
        |p, v| p.road_shake_m_s2 = v,
    ),
];

impl RoadParams {
    /// Change one parameter of the road model by its name in [`ROAD_PARAMS`] (a model closer to
    /// another car, or a test of how much the filters depend on it).
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), String> {
        let Some(&(_, what, lo, hi, apply)) = ROAD_PARAMS.iter().find(|p| p.0 == name) else {
            let names: Vec<&str> = ROAD_PARAMS.iter().map(|p| p.0).collect();
            return Err(format!(
                "unknown road parameter `{name}`; valid: {}",
                names.join(", ")
            ));
        };
        if !(value.is_finite() && (lo..=hi).contains(&value)) {
            return Err(format!(
                "road parameter `{name}` ({what}) must be within {lo}–{hi}, got {value}"
            ));
        }
        apply(self, value);
        Ok(())
    }

    /// The documented parameters of a variant (`town`, `highway`).
    pub fn variant(name: &str) -> Option<Self> {
        let base = Self {
            variant: name.to_string(),
            duration_s: 300.0,
            start_speed_m_s: 0.0,
            slip_rad_per_m_s2: 0.3f64.to_radians(),
            dive_rad_per_m_s2: 0.35f64.to_radians(),
            body_roll_rad_per_m_s2: 0.5f64.to_radians(),
            lever_arm_m: [1.2, 0.2, 0.3],
            mount_deg: [0.0, 0.0, 0.0],
            vibration_deg: 0.05,
            bounce_m_s2: 0.5,
            pitching_deg: 0.0,
            undulation_deg: 0.0,
            engine_m_s2: 0.12,
            engine_deg_s: 1.0,
            road_shake_m_s2: 0.4,
        };
        Some(match name {
            // Town's plan on steep roads (grades to ±12°, banks to ±4°: see `grade_bank_deg`).
            "town" | "hills" => base,
            "highway" => Self {
                start_speed_m_s: 22.0,
                ..base
            },
            _ => return None,
        })
    }
}

/// A drive on roads generated from [`RoadParams`] and a seed.
#[derive(Debug, Clone)]
pub struct RoadDrive {
    params: RoadParams,
    seed: u64,
    route: Route,
    mount: Mount,
    /// The distance the rear axle has travelled (signed: reversing takes it back), m, every
    /// [`DISTANCE_STEP_S`] from 0, for the road's waves, which are where the road is (empty on a
    /// road without them).
    distance_m: Vec<f64>,
}

/// The interval of [`RoadDrive`]'s distance table, s.
const DISTANCE_STEP_S: f64 = 0.01;

/// The road's waves: wavelength, m, amplitude relative to `undulation_deg`, phase, rad (at
/// 20 m/s they pass at 1.7, 0.8, 0.33 and 0.13 Hz).
const UNDULATIONS: [(f64, f64, f64); 4] = [
    (12.0, 0.4, 0.0),
    (25.0, 0.5, 1.3),
    (60.0, 0.8, 2.1),
    (150.0, 1.0, 0.7),
];

/// The drive's channels, as the generator schedules them.
#[derive(Debug, Clone)]
struct Route {
    /// Signed speed of the rear axle, m/s.
    speed: Channel,
    heading: Channel,
    grade: Channel,
    bank: Channel,
    /// Scheduled longitudinal and lateral acceleration pulses: `(t0, duration, peak)`, for the
    /// body's dive and roll and the side slip (the same shape as the speed's and heading's
    /// transitions, so the body follows the load).
    dive: Vec<(f64, f64, f64)>,
    sway: Vec<(f64, f64, f64)>,
}

/// The peak of a smoothstep's derivative, relative to its mean: `S'(½) = 15/8`.
const PEAK: f64 = 1.875;
/// A car's smallest turning radius at full lock, m.
const FULL_LOCK_RADIUS_M: f64 = 5.5;

/// A generator's state: its random numbers, its clock and the route so far.
struct Plan {
    rng: ChaCha8Rng,
    t: f64,
    route: Route,
}

impl Plan {
    /// Change the speed to `to` with a peak acceleration of `accel` (m/s²), starting now.
    fn speed_to(&mut self, to: f64, accel: f64) {
        let dv = to - self.route.speed.last();
        if dv == 0.0 {
            return;
        }
        let dur = PEAK * dv.abs() / accel;
        self.route.speed.go_to(self.t, dur, to);
        self.route.dive.push((self.t, dur, PEAK * dv / dur));
        self.t += dur;
    }

    /// Brake to a standstill from the current speed: a steady deceleration of about `decel`
    /// down to a walking pace, then the last 0.6 m/s in 0.4 s (the jerk of a car that stops).
    fn stop(&mut self, decel: f64) {
        let v = self.route.speed.last();
        let crawl = 0.6f64.copysign(v);
        if v.abs() > 0.7 {
            self.speed_to(crawl, decel);
        }
        self.route.speed.go_to(self.t, 0.4, 0.0);
        self.route.dive.push((self.t, 0.4, -PEAK * crawl / 0.4));
        self.t += 0.4;
    }

    /// Turn the heading by `turn` (rad) at the current speed, at radius `radius_m`; the
    /// heading turns the other way when reversing with the same lock (`turn` is the change).
    fn turn(&mut self, turn: f64, radius_m: f64) {
        let v = self.route.speed.last().abs().max(0.5);
        let rate = v / radius_m;
        let dur = PEAK * turn.abs() / rate;
        self.route
            .heading
            .go_to(self.t, dur, self.route.heading.last() + turn);
        // Lateral acceleration v ψ̇ (signed speed: reversing swaps its sign).
        let lat = self.route.speed.last() * PEAK * turn / dur;
        self.route.sway.push((self.t, dur, lat));
        self.t += dur;
    }

    fn hold(&mut self, dur_s: f64) {
        self.t += dur_s;
    }

    /// Change grade and bank (rad) over the next `dur_s`, without advancing the clock.
    fn road(&mut self, grade: f64, bank: f64, dur_s: f64) {
        self.route.grade.go_to(self.t, dur_s, grade);
        self.route.bank.go_to(self.t, dur_s, bank);
    }
}

impl RoadDrive {
    /// Generate the drive.
    pub fn new(params: RoadParams, seed: u64) -> Self {
        let rng = ChaCha8Rng::seed_from_u64(seed ^ 0x524f_4144_5f44_5256);
        // A log that begins while driving begins wherever the road is: on its grade and bank
        // (drawn apart from the plan, which stays the same drive). A drive from rest starts level.
        let (grade, bank) = if params.start_speed_m_s != 0.0 {
            let mut start = ChaCha8Rng::seed_from_u64(seed ^ 0x5354_4152_545f_5244);
            let (g, b) = Self::grade_bank_deg(&params.variant);
            (
                start.gen_range(-g..g).to_radians(),
                start.gen_range(-b..b).to_radians(),
            )
        } else {
            (0.0, 0.0)
        };
        let mut plan = Plan {
            rng,
            t: 0.0,
            route: Route {
                speed: Channel::new(params.start_speed_m_s),
                heading: Channel::new(0.0),
                grade: Channel::new(grade),
                bank: Channel::new(bank),
                dive: Vec::new(),
                sway: Vec::new(),
            },
        };
        if params.variant == "highway" {
            Self::plan_highway(&mut plan, &params);
        } else {
            Self::plan_town(&mut plan, &params);
        }
        let [r, p, y] = params.mount_deg;
        // The distance travelled, by Simpson's rule over each step (only the waves need it).
        let n = if params.undulation_deg == 0.0 {
            0
        } else {
            (params.duration_s / DISTANCE_STEP_S).ceil() as usize + 2
        };
        let mut distance_m = Vec::with_capacity(n);
        let mut s = 0.0;
        for i in 0..n {
            distance_m.push(s);
            let t = i as f64 * DISTANCE_STEP_S;
            let v = |t: f64| plan.route.speed.eval(t).0;
            s += DISTANCE_STEP_S / 6.0
                * (v(t) + 4.0 * v(t + 0.5 * DISTANCE_STEP_S) + v(t + DISTANCE_STEP_S));
        }
        Self {
            mount: Mount::from_degrees(r, p, y),
            seed,
            route: plan.route,
            params,
            distance_m,
        }
    }

    /// The distance travelled at `t`, m: cubic Hermite between the table's entries with the
    /// speed as the slope (smooth, so that the attitude's differences stay smooth).
    fn distance_at(&self, t: f64) -> f64 {
        let x = (t / DISTANCE_STEP_S).max(0.0);
        let i = (x.floor() as usize).min(self.distance_m.len().saturating_sub(2));
        let (Some(&s0), Some(&s1)) = (self.distance_m.get(i), self.distance_m.get(i + 1)) else {
            return 0.0;
        };
        let (t0, h) = (i as f64 * DISTANCE_STEP_S, DISTANCE_STEP_S);
        let u = (t - t0) / h;
        let (v0, v1) = (self.route.speed.eval(t0).0, self.route.speed.eval(t0 + h).0);
        let (u2, u3) = (u * u, u * u * u);
        (2.0 * u3 - 3.0 * u2 + 1.0) * s0
            + (u3 - 2.0 * u2 + u) * h * v0
            + (-2.0 * u3 + 3.0 * u2) * s1
            + (u3 - u2) * h * v1
    }

    /// The road's waves under the car at `t`, rad of grade (see `undulation_deg`).
    fn undulation_rad(&self, t: f64) -> f64 {
        let a = self.params.undulation_deg.to_radians();
        if a == 0.0 {
            return 0.0;
        }
        let s = self.distance_at(t);
        UNDULATIONS
            .iter()
            .map(|&(wavelength, share, phase)| share * (2.0 * PI * s / wavelength + phase).sin())
            .sum::<f64>()
            * a
    }

    /// The largest grade and bank of a variant's roads, degrees.
    fn grade_bank_deg(variant: &str) -> (f64, f64) {
        match variant {
            "highway" => (3.0, 2.0),
            "hills" => (12.0, 4.0),
            _ => (6.0, 2.5),
        }
    }

    /// Town: blocks with a corner at each end, stops at lights and junctions (some long, engine
    /// running), parking manoeuvres and three-point turns that reverse.
    fn plan_town(p: &mut Plan, params: &RoadParams) {
        let end = params.duration_s - 12.0;
        if params.start_speed_m_s == 0.0 {
            p.hold(10.0);
        }
        let mut block = 0usize;
        while p.t < end - 40.0 {
            let (g, b) = Self::grade_bank_deg(&params.variant);
            let g = p.rng.gen_range(-g..g).to_radians();
            let b = p.rng.gen_range(-b..b).to_radians();
            let road_s = p.rng.gen_range(4.0..8.0);
            // Every third block ends in a manoeuvre: parking or a three-point turn.
            let kind = match block % 3 {
                2 if block.is_multiple_of(2) => "three-point",
                2 => "parking",
                _ => "block",
            };
            block += 1;
            if kind == "block" {
                let cruise = p.rng.gen_range(7.0..14.0);
                let a = p.rng.gen_range(1.2..2.5);
                p.speed_to(cruise, a);
                // The road climbs or falls and banks as the car drives on (never at a standstill).
                p.road(g, b, road_s);
                let x0 = p.rng.gen_range(2.0..8.0);
                p.hold(x0);
                // A corner at junction speed.
                let corner = p.rng.gen_range(3.5..6.0);
                let x0 = p.rng.gen_range(1.5..2.5);
                p.speed_to(corner, x0);
                let sign = if p.rng.gen_bool(0.5) { 1.0 } else { -1.0 };
                let x0 = p.rng.gen_range(8.0..15.0);
                p.turn(sign * PI / 2.0, x0);
                let x0 = p.rng.gen_range(7.0..12.0);
                p.speed_to(x0, a);
                let x0 = p.rng.gen_range(1.0..6.0);
                p.hold(x0);
                let x0 = p.rng.gen_range(1.5..3.0);
                p.stop(x0);
                let x0 = p.rng.gen_range(3.0..15.0);
                p.hold(x0);
            } else {
                // Pull away, creep at full lock, stop, reverse, stop (parking) or a three-point
                // turn: forward at full lock, reverse with the opposite lock, forward again.
                let sign = if p.rng.gen_bool(0.5) { 1.0 } else { -1.0 };
                if p.route.speed.last() != 0.0 {
                    p.stop(2.0);
                    p.hold(2.0);
                }
                p.speed_to(1.2, 0.8);
                p.turn(sign * PI / 3.0, FULL_LOCK_RADIUS_M);
                p.stop(1.0);
                p.hold(1.5);
                p.speed_to(-1.0, 0.7);
                if kind == "three-point" {
                    // Opposite lock while reversing turns the heading on the same way.
                    p.turn(sign * PI / 3.0, FULL_LOCK_RADIUS_M);
                } else {
                    p.hold(3.0);
                }
                p.stop(1.0);
                p.hold(1.5);
                p.speed_to(1.5, 0.8);
                if kind == "three-point" {
                    p.turn(sign * PI / 3.0, FULL_LOCK_RADIUS_M);
                }
                p.hold(1.0);
            }
        }
        if p.route.speed.last() != 0.0 {
            p.stop(2.0);
        }
    }

    /// Highway: starts at speed, curves, lane changes, speed changes, crests and dips; no rest.
    fn plan_highway(p: &mut Plan, params: &RoadParams) {
        let end = params.duration_s;
        while p.t < end - 30.0 {
            let (g, b) = Self::grade_bank_deg("highway");
            let g = p.rng.gen_range(-g..g).to_radians();
            let b = p.rng.gen_range(-b..b).to_radians();
            let x0 = p.rng.gen_range(8.0..20.0);
            p.road(g, b, x0);
            match p.rng.gen_range(0..3) {
                0 => {
                    let to = p.rng.gen_range(18.0..30.0);
                    let x0 = p.rng.gen_range(0.5..1.5);
                    p.speed_to(to, x0);
                }
                1 => {
                    // A curve of radius 300–1500 m, 10–40°.
                    let sign = if p.rng.gen_bool(0.5) { 1.0 } else { -1.0 };
                    let turn = sign * p.rng.gen_range(10.0..40.0f64).to_radians();
                    let x0 = p.rng.gen_range(300.0..1500.0);
                    p.turn(turn, x0);
                }
                _ => {
                    // A lane change: 3.5 m sideways over 4 s, as two small heading changes.
                    let sign = if p.rng.gen_bool(0.5) { 1.0 } else { -1.0 };
                    let v = p.route.speed.last().max(5.0);
                    let angle = (2.0 * 3.5 / (v * 4.0)).atan() * sign;
                    let dur = 2.0;
                    p.route
                        .heading
                        .go_to(p.t, dur, p.route.heading.last() + angle);
                    p.route.sway.push((p.t, dur, v * PEAK * angle / dur));
                    p.t += dur;
                    p.route
                        .heading
                        .go_to(p.t, dur, p.route.heading.last() - angle);
                    p.route.sway.push((p.t, dur, -v * PEAK * angle / dur));
                    p.t += dur;
                }
            }
            let x0 = p.rng.gen_range(2.0..8.0);
            p.hold(x0);
        }
    }

    /// The parameters.
    pub fn params(&self) -> &RoadParams {
        &self.params
    }

    /// A pulse train's value and rate: `Σ peak · bump((t − t0)/dur)`.
    fn pulses(list: &[(f64, f64, f64)], t: f64) -> (f64, f64) {
        list.iter()
            .filter(|&&(t0, d, _)| t > t0 && t < t0 + d)
            .fold((0.0, 0.0), |(v, dv), &(t0, d, peak)| {
                let (b, db) = bump((t - t0) / d);
                (v + peak * b, dv + peak * db / d)
            })
    }

    /// Speed weighting of the road's vibration, `|v|/(|v| + 3)`.
    fn envelope(v: f64) -> f64 {
        v.abs() / (v.abs() + 3.0)
    }

    /// Attitude of the car body (`C_road · C_suspension`) and the rear axle's velocity in the
    /// level frame, m/s.
    fn body(&self, t: f64) -> (Matrix3<f64>, Vector3<f64>) {
        let (c, vel) = self.rigid_body(t);
        (c * self.vibration(t), vel)
    }

    /// The sensor's own vibration on its mount (roll, pitch and yaw — the yaw a tenth, see
    /// [`YAW_VIBRATION_SHARE`] — small and fast: it turns the sensor, not the car, so it has no
    /// lever arm, and the car's velocity does not follow it), and the engine's rotational
    /// shaking, which runs at a standstill too.
    fn vibration(&self, t: f64) -> Matrix3<f64> {
        let (v, _) = self.route.speed.eval(t);
        let a = self.params.vibration_deg.to_radians() * Self::envelope(v);
        let e = self.engine_rotation_rad(t);
        EulerZyx::new(
            a * (2.0 * PI * 11.3 * t).sin() + e.x,
            a * (2.0 * PI * 13.7 * t + 1.0).sin() + e.y,
            YAW_VIBRATION_SHARE * a * (2.0 * PI * 12.1 * t + 2.0).sin() + e.z,
        )
        .to_dcm()
    }

    /// The engine's rotational shaking of the sensor (roll, pitch, yaw), rad: at its tones, of
    /// rate `engine_deg_s` in pitch (the angle is the rate over 2π f: thousandths of a degree).
    fn engine_rotation_rad(&self, t: f64) -> Vector3<f64> {
        let rate = self.params.engine_deg_s.to_radians();
        // (Each tone starts at 0: a drive from rest starts level.)
        Vector3::from_fn(|i, _| {
            let hz = ENGINE_HZ[i];
            ENGINE_ROTATION_SHARES[i] * rate / (2.0 * PI * hz) * (2.0 * PI * hz * t).sin()
        })
    }

    /// The car body without the sensor's vibration, and the rear axle's velocity.
    fn rigid_body(&self, t: f64) -> (Matrix3<f64>, Vector3<f64>) {
        let (v, _) = self.route.speed.eval(t);
        let (psi, _) = self.route.heading.eval(t);
        let (grade, _) = self.route.grade.eval(t);
        let grade = grade + self.undulation_rad(t);
        let (bank, _) = self.route.bank.eval(t);
        let (a_x, _) = Self::pulses(&self.route.dive, t);
        let (a_y, _) = Self::pulses(&self.route.sway, t);
        let p = &self.params;
        let c_road = EulerZyx::new(bank, grade, psi).to_dcm();
        let pitching = p.pitching_deg.to_radians() * Self::envelope(v);
        let c_susp = EulerZyx::new(
            p.body_roll_rad_per_m_s2 * a_y + 0.65 * pitching * (2.0 * PI * 1.1 * t + 0.5).sin(),
            -p.dive_rad_per_m_s2 * a_x
                + pitching * ((2.0 * PI * 1.4 * t).sin() + 0.45 * (2.0 * PI * 2.4 * t + 1.0).sin()),
            0.0,
        )
        .to_dcm();
        // Outwards: a left turn (a_y > 0) turns the velocity to the right of the body X.
        let beta = -p.slip_rad_per_m_s2 * a_y;
        let vel = c_road * Vector3::new(v * beta.cos(), v * beta.sin(), 0.0);
        (c_road * c_susp, vel)
    }

    /// The sensor's position relative to where the rear axle was at `t_ref` (the path integral
    /// is replaced by the velocity's Taylor step, exact enough over the ±0.4 ms a difference
    /// spans), m.
    fn sensor_position(&self, t: f64, t_ref: f64) -> Vector3<f64> {
        let (c, _) = self.rigid_body(t);
        let (_, v0) = self.rigid_body(t_ref);
        let h = 1e-5;
        let (_, vp) = self.rigid_body(t_ref + h);
        let (_, vm) = self.rigid_body(t_ref - h);
        let acc = (vp - vm) / (2.0 * h);
        let dt = t - t_ref;
        let r = Vector3::from(self.params.lever_arm_m);
        v0 * dt + acc * (0.5 * dt * dt) + c * r
    }
}

impl Trajectory for RoadDrive {
    fn name(&self) -> &str {
        &self.params.variant
    }
    fn duration_s(&self) -> f64 {
        self.params.duration_s
    }
    fn state(&self, t: f64) -> TrueState {
        let p = &self.params;
        let (c_body, _) = self.body(t);
        let c = c_body * self.mount.c_vehicle_from_sensor();
        // Body rate by a central difference of the attitude.
        let h = 1e-5;
        let (cp, _) = self.body(t + h);
        let (cm, _) = self.body(t - h);
        let m = self.mount.c_vehicle_from_sensor();
        let dc = (cp * m - cm * m) / (2.0 * h);
        let w = c.transpose() * dc;
        let gyro = Vector3::new(
            0.5 * (w[(2, 1)] - w[(1, 2)]),
            0.5 * (w[(0, 2)] - w[(2, 0)]),
            0.5 * (w[(1, 0)] - w[(0, 1)]),
        );
        // The sensor's acceleration by a second difference of its position.
        let ha = 2e-4;
        let acc = (self.sensor_position(t + ha, t) - 2.0 * self.sensor_position(t, t)
            + self.sensor_position(t - ha, t))
            / (ha * ha);
        let (v, _) = self.route.speed.eval(t);
        let env = Self::envelope(v);
        let bounce = p.bounce_m_s2 * env * (2.0 * PI * 1.6 * t).sin();
        // The road's shaking, translational, in body axes (three tones per axis).
        let shake = p.road_shake_m_s2
            * env
            * Vector3::new(
                (2.0 * PI * 7.1 * t).sin() + 0.5 * (2.0 * PI * 17.3 * t + 0.4).sin(),
                (2.0 * PI * 5.3 * t + 1.3).sin() + 0.5 * (2.0 * PI * 19.1 * t + 2.1).sin(),
                (2.0 * PI * 9.7 * t + 0.7).sin() + 0.5 * (2.0 * PI * 23.9 * t + 1.1).sin(),
            );
        // The engine runs all drive long (its rotation is part of `vibration`).
        let engine =
            p.engine_m_s2 * Vector3::from_fn(|i, _| (2.0 * PI * ENGINE_HZ[i] * t + i as f64).sin());
        let f = c.transpose() * (acc + Vector3::new(0.0, 0.0, G + bounce)) + engine + shake;
        TrueState {
            c_level_from_body: c,
            gyro_rad_s: gyro,
            accel_m_s2: f,
            speed_m_s: Some(v),
        }
    }
    fn metadata(&self) -> serde_json::Value {
        json!({"road": self.params, "seed": self.seed,
            "truth": "the sensor's attitude (the car's turned by mount_deg); speed: the rear axle's, signed"})
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_road_does_not_tilt_under_a_standing_car() {
        // Grade and bank are the road's: they change as the car drives on, never while it stands.
        for variant in ["town", "hills"] {
            for seed in 1..=5 {
                let d = RoadDrive::new(RoadParams::variant(variant).unwrap(), seed);
                let mut t = 0.0;
                while t < d.duration_s() {
                    let (v, dv) = d.route.speed.eval(t);
                    if v == 0.0 && dv == 0.0 {
                        let (_, dg) = d.route.grade.eval(t);
                        let (_, db) = d.route.bank.eval(t);
                        assert!(
                            dg == 0.0 && db == 0.0,
                            "{variant} {seed}: at {t} s {dg} {db}"
                        );
                    }
                    t += 0.01;
                }
            }
        }
    }

    #[test]
    fn the_road_waves_are_where_the_road_is_and_the_car_follows_them() {
        // Nothing but the waves: the sensor's vertical specific force less gravity's is the
        // path's `−v ω_y` (and the lever arm's share), and a standing car does not pitch.
        let mut params = RoadParams::variant("town").unwrap();
        for name in [
            "vibration_deg",
            "bounce_m_s2",
            "engine_m_s2",
            "engine_deg_s",
            "road_shake_m_s2",
            "dive_deg_per_m_s2",
            "body_roll_deg_per_m_s2",
        ] {
            params.set(name, 0.0).unwrap();
        }
        params.set("undulation_deg", 0.5).unwrap();
        let d = RoadDrive::new(params, 2);
        let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
        let mut t = 0.0;
        let mut standing: Option<Vector3<f64>> = None;
        while t < d.duration_s() {
            let s = d.state(t);
            let v = s.speed_m_s.unwrap_or(0.0);
            let up = s.c_level_from_body.transpose() * Vector3::z();
            let (x, y) = (-v * s.gyro_rad_s.y, s.accel_m_s2.z - G * up.z);
            if d.route.speed.eval(t) == (0.0, 0.0) {
                // (The same stop: the attitude holds.)
                match standing {
                    Some(u) => assert!((u - up).norm() < 1e-9, "at {t} s"),
                    None => standing = Some(up),
                }
            } else {
                standing = None;
                if v.abs() > 5.0 {
                    (sxy, sxx, syy) = (sxy + x * y, sxx + x * x, syy + y * y);
                }
            }
            t += 0.01;
        }
        let corr = sxy / (sxx * syy).sqrt();
        let slope = sxy / sxx;
        // Measured: corr 0.89 (the turns and the lever arm add their own), slope 1.000.
        assert!(
            corr > 0.85 && (slope - 1.0).abs() < 0.05,
            "corr {corr}, slope {slope}"
        );
    }

    #[test]
    fn a_parked_cars_engine_rocks_the_sensor_mostly_in_pitch() {
        // The first second of a town drive: parked, engine running. The gyro shows the
        // engine's rotational shaking, 1 °/s at most in pitch, a quarter in roll and a tenth in
        // yaw; the attitude it turns through stays within thousandths of a degree.
        let d = RoadDrive::new(RoadParams::variant("town").unwrap(), 1);
        let (mut peak, mut tilt) = (Vector3::<f64>::zeros(), 0.0f64);
        let level = d.state(0.0).c_level_from_body;
        for i in 0..1000 {
            let s = d.state(i as f64 * 0.001);
            peak = peak.zip_map(&s.gyro_rad_s, |p, w| p.max(w.abs().to_degrees()));
            let e = EulerZyx::from_dcm(&(level.transpose() * s.c_level_from_body));
            tilt = tilt.max(e.roll_rad.abs().max(e.pitch_rad.abs()).to_degrees());
        }
        assert!((peak.y - 1.0).abs() < 0.05, "pitch rate {peak:?} °/s");
        assert!(
            (peak.x - 0.25).abs() < 0.02 && (peak.z - 0.1).abs() < 0.01,
            "{peak:?}"
        );
        assert!(tilt < 0.01, "{tilt}°");
    }

    #[test]
    fn a_town_drive_stops_reverses_and_turns_at_full_lock() {
        let d = RoadDrive::new(RoadParams::variant("town").unwrap(), 3);
        let (mut reversing, mut stopped, mut sharp) = (0.0, 0.0, 0.0f64);
        let mut t = 0.0;
        while t < d.duration_s() {
            let s = d.state(t);
            let v = s.speed_m_s.unwrap_or(0.0);
            if v < -0.5 {
                reversing += 0.1;
            }
            if v == 0.0 {
                stopped += 0.1;
            }
            if v.abs() > 0.5 {
                sharp = sharp.max(s.gyro_rad_s.z.abs() / v.abs());
            }
            t += 0.1;
        }
        assert!(reversing > 5.0, "reversing {reversing} s");
        assert!(stopped > 20.0, "stopped {stopped} s");
        // Curvature 1/R near full lock (5.5 m).
        assert!(sharp > 0.12, "sharpest curvature {sharp} 1/m");
    }

    #[test]
    fn in_a_turn_the_rear_axle_slides_outwards() {
        // The rear tyres push the car into the turn by slipping outwards: in a left turn
        // (a_y > 0) the rear axle's velocity points to the right of the body X, by k a_y.
        let d = RoadDrive::new(RoadParams::variant("town").unwrap(), 3);
        let k = d.params.slip_rad_per_m_s2;
        let mut turns = 0;
        let mut t = 0.0;
        while t < d.duration_s() {
            let (a_y, _) = RoadDrive::pulses(&d.route.sway, t);
            let (v, _) = d.route.speed.eval(t);
            if a_y.abs() > 1.0 && v > 2.0 {
                // (The body's roll on its suspension turns its X a little against the road's.)
                let (c, vel) = d.rigid_body(t);
                let v_body = c.transpose() * vel;
                let beta = v_body.y.atan2(v_body.x);
                assert!(
                    (beta + k * a_y).abs() < 0.05 * k * a_y.abs(),
                    "β {beta} at a_y {a_y}"
                );
                assert!(beta * a_y < 0.0);
                turns += 1;
            }
            t += 0.1;
        }
        assert!(turns > 50, "{turns} samples in turns");
    }

    #[test]
    fn braking_dives_the_nose_and_a_highway_starts_at_speed() {
        let d = RoadDrive::new(RoadParams::variant("highway").unwrap(), 1);
        assert!(d.state(0.0).speed_m_s.unwrap() > 20.0);
        let town = RoadDrive::new(RoadParams::variant("town").unwrap(), 2);
        // A braking: the specific force points backwards (the nose dives a little, which takes
        // a tenth of a m/s² off it).
        let mut t = 0.0;
        let mut seen = false;
        while t < 200.0 {
            let (v, dv) = town.route.speed.eval(t);
            if v > 3.0 && dv < -1.4 {
                let s = town.state(t);
                assert!(s.accel_m_s2.x < 0.0, "braking reads as forward force {s:?}");
                seen = true;
                break;
            }
            t += 0.05;
        }
        assert!(seen);
    }

    #[test]
    fn a_drive_switched_on_at_speed_starts_on_the_roads_grade_and_bank_and_one_from_rest_level() {
        let mut grades = Vec::new();
        for seed in 1..=10 {
            let e = |d: &RoadDrive| EulerZyx::from_dcm(&d.state(0.0).c_level_from_body);
            let highway = RoadDrive::new(RoadParams::variant("highway").unwrap(), seed);
            let start = e(&highway);
            assert!(start.pitch_rad.abs() <= 3f64.to_radians() + 1e-9);
            assert!(start.roll_rad.abs() <= 2f64.to_radians() + 1e-9);
            grades.push(start.pitch_rad);
            let from_rest = RoadDrive::new(RoadParams::variant("town").unwrap(), seed);
            let level = e(&from_rest);
            assert!(level.pitch_rad.abs() < 1e-9 && level.roll_rad.abs() < 1e-9);
            let at_speed = RoadDrive::new(
                RoadParams {
                    start_speed_m_s: 8.0,
                    ..RoadParams::variant("town").unwrap()
                },
                seed,
            );
            assert!(e(&at_speed).pitch_rad.abs() <= 6f64.to_radians() + 1e-9);
        }
        let spread = grades.iter().fold(0.0f64, |m, g| m.max(g.abs()));
        assert!(
            spread > 1f64.to_radians(),
            "every start nearly level: {spread}"
        );
    }

    #[test]
    fn hills_is_the_town_drive_on_steeper_roads() {
        let steepest = |variant: &str| {
            let d = RoadDrive::new(RoadParams::variant(variant).unwrap(), 4);
            let mut worst = 0.0f64;
            let mut t = 0.0;
            while t < d.duration_s() {
                worst = worst.max(d.route.grade.eval(t).0.abs());
                t += 0.5;
            }
            (worst.to_degrees(), d.route.speed.eval(100.0).0)
        };
        let ((town, v_town), (hills, v_hills)) = (steepest("town"), steepest("hills"));
        assert!(
            town <= 6.0 && hills > 6.0 && hills <= 12.0,
            "{town}° {hills}°"
        );
        assert_eq!(v_town, v_hills, "the same plan of speeds");
    }
}

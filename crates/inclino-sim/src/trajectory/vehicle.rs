//! The seed's moving vehicle: a drive of tilts, turns and accelerations, in three variants.
use super::*;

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
    pub(super) params: VehicleParams,
    seed: u64,
    pub(super) speed: Channel,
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
    pub(super) fn envelope(v: f64, v_dot: f64) -> (f64, f64) {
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

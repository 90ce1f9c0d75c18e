//! Static poses joined by rotations, for the accelerometer calibration.
use super::*;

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

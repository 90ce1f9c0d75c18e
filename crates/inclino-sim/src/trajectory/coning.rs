//! Coning motion, for the strapdown accuracy study.
use super::*;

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

//! A table at rest: the static drift test.
use super::*;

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

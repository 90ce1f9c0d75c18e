//! Any trajectory seen by a sensor turned in its mount.
use super::*;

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

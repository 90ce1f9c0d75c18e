//! A turntable at a constant rate, for the gyro calibration.
use super::*;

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

    pub(super) fn rate_and_angle(&self, t: f64) -> (f64, f64) {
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

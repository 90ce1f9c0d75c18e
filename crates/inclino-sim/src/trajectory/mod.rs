//! Trajectories: true attitude, body rate and specific force, consistent by construction.
//!
//! Frames as in `inclino-core`: `C = C_level_from_body`, level z up, `g = 9.80665 m/s²`. The
//! specific force is `f_b = Cᵀ (a_n + g e_z)` with `a_n` the acceleration of the sensor.
use crate::coning::Coning;
use crate::shapes::{bump, smoothstep, Channel};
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
use std::f64::consts::PI;

mod coning;
mod mounted;
mod positions;
mod static_table;
#[cfg(test)]
mod tests;
mod turntable;
mod vehicle;

pub use coning::ConingTrajectory;
pub use mounted::Mounted;
pub use positions::Positions;
pub use static_table::StaticTable;
pub use turntable::Turntable;
pub use vehicle::{Vehicle, VehicleParams, VEHICLE_VARIANTS};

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

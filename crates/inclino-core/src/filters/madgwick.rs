//! Madgwick's gradient-descent filter, 6D (gyro + accelerometer), as in his 2010 report and the
//! `ahrs` Python package (`Madgwick.updateIMU`), including its conventions:
//!
//! * `q̇ = ½ q ⊗ ω − β ∇f/|∇f|`, `f(q) = up_body(q) − â` (the objective of the report, eq. 25),
//!   explicit Euler step, normalised;
//! * an update whose gyro reads exactly zero is skipped (as the reference implementation does);
//! * initial attitude: the tilt of the first accelerometer sample, yaw 0.
//!
//! State: the quaternion `q` (body → level).
use nalgebra::{Quaternion, UnitQuaternion, Vector3, Vector4};

use crate::alignment::attitude_from_one_sample;
use crate::filters::{
    accel_saturated, reject_sample, Filter, FilterStatus, Restorable, UpdateOutcome,
};
use crate::param_table::Param;
use crate::sample::ImuSample;

/// Settings of the Madgwick filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MadgwickParams {
    /// Gradient-descent gain β, rad/s (default 0.033, the `ahrs` package's).
    pub beta: f64,
    /// Accelerometer full scale per axis, m/s²: a sample at or beyond it is not used (default
    /// infinite = unknown).
    pub accel_saturation_m_s2: f64,
}

impl Default for MadgwickParams {
    fn default() -> Self {
        Self {
            beta: 0.033,
            accel_saturation_m_s2: f64::INFINITY,
        }
    }
}

/// Everything of the Madgwick filter that evolves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MadgwickState {
    /// Attitude, body → level (kept unit by the update).
    pub q: Quaternion<f64>,
    /// Whether the first accelerometer sample has set the attitude.
    pub initialised: bool,
    /// The flags of the last update.
    pub status: FilterStatus,
}

/// The Madgwick filter.
#[derive(Debug, Clone)]
pub struct Madgwick {
    params: MadgwickParams,
    state: MadgwickState,
}

impl Madgwick {
    /// A filter with the given gain.
    pub fn new(params: MadgwickParams) -> Self {
        Self {
            params,
            state: MadgwickState {
                q: Quaternion::identity(),
                initialised: false,
                status: FilterStatus::default(),
            },
        }
    }
}

impl Restorable for Madgwick {
    type State = MadgwickState;
    fn state(&self) -> &MadgwickState {
        &self.state
    }
    fn restore(&mut self, state: MadgwickState) {
        self.state = state;
    }
}

impl Filter for Madgwick {
    fn name(&self) -> &'static str {
        "madgwick"
    }

    fn update(&mut self, sample: &ImuSample, dt_s: f64) -> UpdateOutcome {
        if let Some(skip) = reject_sample(sample, dt_s) {
            return skip;
        }
        if !self.state.initialised {
            if let Some(q) = attitude_from_one_sample(&sample.accel_m_s2) {
                self.state.q = *q.quaternion();
                self.state.initialised = true;
                self.state.status.initialising = false;
            }
            return UpdateOutcome::Applied;
        }
        let w = &sample.gyro_rad_s;
        if w.norm_squared() == 0.0 {
            return UpdateOutcome::Applied;
        }
        let q = self.state.q;
        let mut q_dot = q * Quaternion::new(0.0, w.x, w.y, w.z) * 0.5;
        let saturated = accel_saturated(&sample.accel_m_s2, self.params.accel_saturation_m_s2);
        let a_norm = if saturated {
            0.0
        } else {
            sample.accel_m_s2.norm()
        };
        self.state.status.accel_rejected = a_norm <= 0.0;
        self.state.status.accel_weight = if a_norm > 0.0 { 1.0 } else { 0.0 };
        if a_norm > 0.0 {
            let a = sample.accel_m_s2 / a_norm;
            let n = q.norm();
            let (qw, qx, qy, qz) = (q.w / n, q.i / n, q.j / n, q.k / n);
            let f = Vector3::new(
                2.0 * (qx * qz - qw * qy) - a.x,
                2.0 * (qw * qx + qy * qz) - a.y,
                2.0 * (0.5 - qx * qx - qy * qy) - a.z,
            );
            if f.norm_squared() > 0.0 {
                // ∇ = Jᵀ f with J the Jacobian of up_body(q) (rows: x, y, z; columns: w, x, y, z).
                let g = Vector4::new(
                    -2.0 * qy * f.x + 2.0 * qx * f.y,
                    2.0 * qz * f.x + 2.0 * qw * f.y - 4.0 * qx * f.z,
                    -2.0 * qw * f.x + 2.0 * qz * f.y - 4.0 * qy * f.z,
                    2.0 * qx * f.x + 2.0 * qy * f.y,
                );
                let gn = g.norm();
                if gn > 0.0 {
                    let g = g * (self.params.beta / gn);
                    q_dot -= Quaternion::new(g[0], g[1], g[2], g[3]);
                }
            }
        }
        let next = q + q_dot * dt_s;
        let n = next.norm();
        if n > 0.0 && n.is_finite() {
            self.state.q = next / n;
        }
        UpdateOutcome::Applied
    }

    fn attitude(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::new_unchecked(self.state.q)
    }

    fn status(&self) -> FilterStatus {
        self.state.status
    }

    fn reset(&mut self) {
        *self = Self::new(self.params);
    }
}

crate::param_table!(MadgwickParams {
    beta => Param::new("beta", "gradient-descent gain, rad/s");
    accel_saturation_m_s2 => Param::new("accel_saturation_m_s2", "accelerometer full scale per axis, m/s²: samples at or beyond it are not used (inf: unknown)");
});

//! Mahony's explicit complementary filter on SO(3) (6D), with an integral term for the gyro
//! bias and anti-windup.
//!
//! `e = â × v̂` with `v̂ = R(q)ᵀ e_z` the estimated up direction in body axes;
//! `b_I ← clamp(b_I + K_i e h)` (frozen while the accelerometer is rejected, clamped to
//! `integral_limit_deg_s` per axis); `q ← q ⊗ exp((ω + K_p e + b_I) h)`.
use nalgebra::{UnitQuaternion, Vector3};

use crate::alignment::attitude_from_one_sample;
use crate::filters::{
    accel_saturated, reject_sample, Filter, FilterStatus, Restorable, UpdateOutcome,
};
use crate::metrics::up_in_body_from_quaternion;
use crate::param_table::Param;
use crate::rotation::quaternion_from_rotation_vector;
use crate::sample::ImuSample;

/// Settings of the Mahony filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MahonyParams {
    /// Proportional gain K_p, rad/s (default 0.74, as in the BROAD peers' table).
    pub kp: f64,
    /// Integral gain K_i, rad/s² (default 0.0012).
    pub ki: f64,
    /// Anti-windup: largest integral (bias) correction per axis, °/s (default 2).
    pub integral_limit_deg_s: f64,
    /// The accelerometer is ignored when |f| differs from g by more than this fraction
    /// (default infinite = never, as the `ahrs` package: on the BROAD trials rejecting samples
    /// beyond 1 g of deviation costs 3.1° on average, 3.85° → 6.92°).
    pub accel_rejection: f64,
    /// Accelerometer full scale per axis, m/s²: a sample at or beyond it is not used (default
    /// infinite = unknown).
    pub accel_saturation_m_s2: f64,
}

impl Default for MahonyParams {
    fn default() -> Self {
        Self {
            kp: 0.74,
            ki: 0.0012,
            integral_limit_deg_s: 2.0,
            accel_rejection: f64::INFINITY,
            accel_saturation_m_s2: f64::INFINITY,
        }
    }
}

/// Everything of the Mahony filter that evolves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MahonyState {
    /// Attitude, body → level.
    pub q: UnitQuaternion<f64>,
    /// The integral feedback, rad/s (minus the gyro bias it has learnt).
    pub integral_rad_s: Vector3<f64>,
    /// Whether the first accelerometer sample has set the attitude.
    pub initialised: bool,
    /// The flags of the last update.
    pub status: FilterStatus,
}

/// What the filter derives once from its settings.
#[derive(Debug, Clone, Copy)]
pub struct MahonyCoefficients {
    /// The integral term's limit, rad/s.
    pub integral_limit_rad_s: f64,
}

impl MahonyCoefficients {
    /// From the settings.
    pub fn new(p: &MahonyParams) -> Self {
        Self {
            integral_limit_rad_s: p.integral_limit_deg_s.to_radians(),
        }
    }
}

/// The Mahony filter.
#[derive(Debug, Clone)]
pub struct Mahony {
    params: MahonyParams,
    coefficients: MahonyCoefficients,
    state: MahonyState,
}

impl Mahony {
    /// A filter with the given gains.
    pub fn new(params: MahonyParams) -> Self {
        Self {
            params,
            coefficients: MahonyCoefficients::new(&params),
            state: MahonyState {
                q: UnitQuaternion::identity(),
                integral_rad_s: Vector3::zeros(),
                initialised: false,
                status: FilterStatus::default(),
            },
        }
    }
}

impl Restorable for Mahony {
    type State = MahonyState;
    fn state(&self) -> &MahonyState {
        &self.state
    }
    fn restore(&mut self, state: MahonyState) {
        self.state = state;
    }
}

impl Filter for Mahony {
    fn name(&self) -> &'static str {
        "mahony"
    }

    fn update(&mut self, sample: &ImuSample, dt_s: f64) -> UpdateOutcome {
        if let Some(skip) = reject_sample(sample, dt_s) {
            return skip;
        }
        if !self.state.initialised {
            if let Some(q) = attitude_from_one_sample(&sample.accel_m_s2) {
                self.state.q = q;
                self.state.initialised = true;
                self.state.status.initialising = false;
            }
            return UpdateOutcome::Applied;
        }
        let n = sample.accel_m_s2.norm();
        let g = crate::STANDARD_GRAVITY_M_S2;
        let use_acc = n > 0.0
            && ((n - g) / g).abs() <= self.params.accel_rejection
            && !accel_saturated(&sample.accel_m_s2, self.params.accel_saturation_m_s2);
        let mut e = Vector3::zeros();
        if use_acc {
            let a = sample.accel_m_s2 / n;
            let v = up_in_body_from_quaternion(&self.state.q);
            e = a.cross(&v);
            let lim = self.coefficients.integral_limit_rad_s;
            self.state.integral_rad_s = (self.state.integral_rad_s + e * (self.params.ki * dt_s))
                .map(|x| x.clamp(-lim, lim));
        }
        self.state.status.accel_rejected = !use_acc;
        self.state.status.accel_weight = if use_acc { 1.0 } else { 0.0 };
        let w = sample.gyro_rad_s + e * self.params.kp + self.state.integral_rad_s;
        self.state.q = UnitQuaternion::new_normalize(
            *self.state.q.quaternion() * *quaternion_from_rotation_vector(&(w * dt_s)).quaternion(),
        );
        UpdateOutcome::Applied
    }

    fn attitude(&self) -> UnitQuaternion<f64> {
        self.state.q
    }

    fn status(&self) -> FilterStatus {
        self.state.status
    }

    fn reset(&mut self) {
        *self = Self::new(self.params);
    }
}

impl Mahony {
    /// The gyro bias that the integral feedback has learnt, rad/s (its negation).
    pub fn gyro_bias(&self) -> Vector3<f64> {
        -self.state.integral_rad_s
    }
}

crate::param_table!(MahonyParams {
    kp => Param::new("kp", "proportional gain, rad/s");
    ki => Param::new("ki", "integral gain, rad/s²");
    integral_limit_deg_s => Param::new("integral_limit_deg_s", "anti-windup: largest integral correction per axis, °/s");
    accel_rejection => Param::new("accel_rejection", "the accelerometer is not used when ||f| − g|/g exceeds this (inf: always used)");
    accel_saturation_m_s2 => Param::new("accel_saturation_m_s2", "accelerometer full scale per axis, m/s²: samples at or beyond it are not used (inf: unknown)");
});

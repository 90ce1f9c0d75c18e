//! A multiplicative (error-state) extended Kalman filter on attitude with gyro-bias states.
//!
//! **What it models.** Nominal state: the attitude `q` (body → level) and the gyro bias `b`.
//! Error state `x = [δθ, δb]` (6), with the true attitude `q ⊗ exp(δθ)` (body-frame error) and
//! the true bias `b + δb`.
//! * Process: the gyro measures `ω + b + n_g` (white noise density `gyro_noise_deg_s_rt_hz`);
//!   the bias is a random walk (`bias_walk_deg_s_rt_s`). `δθ̇ = −[ω̂×] δθ − δb − n_g`,
//!   `δḃ = n_b`, discretised with the exact attitude block `exp(−[ω̂×] h)` and `−h I` for the
//!   bias coupling, `Q = diag(σ_g² h, σ_b² h)`.
//! * Measurement: the direction of the specific force, `z = f/|f|`, predicted as gravity's
//!   direction `v̂ = R(q)ᵀ e_z`, `H = [[v̂×], 0]`. Its noise is `accel_noise` (rad) plus an
//!   inflation for the disturbance `disturbance_gain × | |f| − g | / g`, so a vehicle's or a hand's
//!   acceleration is down-weighted instead of believed; samples whose |f| is off g by more than
//!   `rejection` are not used at all.
//! * With `accel_prefilter_tau_s > 0` (the default) the measurement is not the raw specific force
//!   but the specific force low-passed in an almost-inertial frame (the gyro-integrated one, as in
//!   the `default` filter) and rotated back into body axes: the linear acceleration of a moving
//!   body averages out there, gravity does not. Its noise is then mostly correlated error, which
//!   `accel_noise_rad` stands for.
//! * The update is applied multiplicatively, `q ← q ⊗ exp(δθ̂)`, `b ← b + δb̂`; the covariance in
//!   Joseph form.
use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};

use crate::alignment::Alignment;
use crate::bias_thermal_walk::BiasThermalWalk;
use crate::filters::{
    accel_saturated, reject_sample, BiasEstimating, Filter, FilterStatus, Restorable, UpdateOutcome,
};
use crate::lowpass::GyroFrameLowPass;
use crate::metrics::up_in_body_from_quaternion;
use crate::param_table::Param;
use crate::rotation::{quaternion_from_rotation_vector, skew};
use crate::sample::ImuSample;

type M6 = SMatrix<f64, 6, 6>;
type M36 = SMatrix<f64, 3, 6>;
type M63 = SMatrix<f64, 6, 3>;

/// Settings of the Kalman filter, in human units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalmanParams {
    /// Gyro white-noise density, °/s/√Hz (default 0.2: it also stands for the gyro's scale and
    /// misalignment errors, which a white-noise model cannot represent otherwise).
    pub gyro_noise_deg_s_rt_hz: f64,
    /// Gyro bias random walk, °/s/√s (default 0.0005).
    pub bias_walk_deg_s_rt_s: f64,
    /// The gyro bias's random walk over the die temperature, °/s/√°C (default 0.05; see
    /// [`crate::bias_thermal_walk`]); acts where the filter is told the temperature; 0: never.
    pub bias_thermal_walk_deg_s_rt_c: f64,
    /// Accelerometer direction noise, rad (default 0.01).
    pub accel_noise_rad: f64,
    /// Inflation of the accelerometer noise per unit of | |f| − g | / g (default 1).
    pub disturbance_gain: f64,
    /// Samples with | |f| − g | / g above this are not used (default 0.5).
    pub rejection: f64,
    /// Initial bias uncertainty, °/s (default 0.5).
    pub initial_bias_sigma_deg_s: f64,
    /// Initial alignment window, s (default 0.5).
    pub alignment_s: f64,
    /// Time constant of the inertial-frame prefilter of the accelerometer, s (default 2.75;
    /// 0 = raw samples).
    pub accel_prefilter_tau_s: f64,
    /// Accelerometer full scale per axis, m/s²: a sample at or beyond it is not used, and the
    /// prefilter repeats its last input (default infinite = unknown).
    pub accel_saturation_m_s2: f64,
}

impl Default for KalmanParams {
    fn default() -> Self {
        Self {
            gyro_noise_deg_s_rt_hz: 0.2,
            bias_walk_deg_s_rt_s: 0.0005,
            bias_thermal_walk_deg_s_rt_c: 0.05,
            accel_noise_rad: 0.01,
            disturbance_gain: 1.0,
            rejection: 0.5,
            initial_bias_sigma_deg_s: 0.5,
            alignment_s: 0.5,
            accel_prefilter_tau_s: 2.75,
            accel_saturation_m_s2: f64::INFINITY,
        }
    }
}

/// What the Kalman filter derives once from its settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalmanCoefficients {
    /// Gyro white-noise density, rad/s/√Hz.
    pub gyro_noise_rad_s_rt_hz: f64,
    /// Gyro bias random walk, rad/s/√s.
    pub bias_walk_rad_s_rt_s: f64,
    /// Gyro bias random walk over the die temperature, rad/s/√°C.
    pub bias_thermal_walk_rad_s_rt_c: f64,
}

impl KalmanCoefficients {
    /// From the settings.
    pub fn new(params: &KalmanParams) -> Self {
        Self {
            gyro_noise_rad_s_rt_hz: params.gyro_noise_deg_s_rt_hz.to_radians(),
            bias_walk_rad_s_rt_s: params.bias_walk_deg_s_rt_s.to_radians(),
            bias_thermal_walk_rad_s_rt_c: params.bias_thermal_walk_deg_s_rt_c.to_radians(),
        }
    }
}

/// Everything of the Kalman filter that evolves.
#[derive(Debug, Clone)]
pub struct KalmanState {
    /// Attitude, body → level.
    pub q: UnitQuaternion<f64>,
    /// Gyro bias, rad/s.
    pub bias_rad_s: Vector3<f64>,
    /// Error covariance of `[δθ (body), δb]`.
    pub p: M6,
    /// The initial alignment (mean accelerometer).
    pub alignment: Alignment,
    /// Whether the alignment is done.
    pub aligned: bool,
    /// The flags of the last update.
    pub status: FilterStatus,
    /// The gyro-only attitude the accelerometer prefilter runs in.
    pub q_gyr: UnitQuaternion<f64>,
    /// The accelerometer prefilter (in the gyro frame).
    pub prefilter: GyroFrameLowPass,
    /// The die temperature's part of the bias's uncertainty.
    pub thermal_walk: BiasThermalWalk,
}

/// The Kalman filter.
#[derive(Debug, Clone)]
pub struct Kalman {
    params: KalmanParams,
    coefficients: KalmanCoefficients,
    state: KalmanState,
}

impl Kalman {
    /// A filter with the given settings.
    pub fn new(params: KalmanParams) -> Self {
        let sb = params.initial_bias_sigma_deg_s.to_radians();
        let mut p = M6::zeros();
        let st = 2f64.to_radians();
        for i in 0..3 {
            p[(i, i)] = st * st;
            p[(i + 3, i + 3)] = sb * sb;
        }
        Self {
            params,
            coefficients: KalmanCoefficients::new(&params),
            state: KalmanState {
                q: UnitQuaternion::identity(),
                bias_rad_s: Vector3::zeros(),
                p,
                alignment: Alignment::new(params.alignment_s),
                aligned: false,
                status: FilterStatus::default(),
                q_gyr: UnitQuaternion::identity(),
                prefilter: GyroFrameLowPass::new(params.accel_prefilter_tau_s),
                thermal_walk: BiasThermalWalk::default(),
            },
        }
    }

    /// The error covariance (δθ, δb).
    pub fn covariance(&self) -> &M6 {
        &self.state.p
    }
}

impl Filter for Kalman {
    fn name(&self) -> &'static str {
        "kalman"
    }

    fn update(&mut self, sample: &ImuSample, dt_s: f64) -> UpdateOutcome {
        if let Some(skip) = reject_sample(sample, dt_s) {
            return skip;
        }
        if !self.state.aligned {
            let (done, q) = self.state.alignment.step(&sample.accel_m_s2, dt_s);
            self.state.aligned = done;
            if let Some(q) = q {
                self.state.q = q;
            }
            self.state.status.initialising = !self.state.aligned;
            return UpdateOutcome::Applied;
        }
        let pr = &self.params;
        // Predict.
        let w = sample.gyro_rad_s - self.state.bias_rad_s;
        let dq = *quaternion_from_rotation_vector(&(w * dt_s)).quaternion();
        self.state.q = UnitQuaternion::new_normalize(*self.state.q.quaternion() * dq);
        self.state.q_gyr = UnitQuaternion::new_normalize(*self.state.q_gyr.quaternion() * dq);
        let saturated = accel_saturated(&sample.accel_m_s2, pr.accel_saturation_m_s2);
        let f_body = if pr.accel_prefilter_tau_s > 0.0 {
            let q_gyr = self.state.q_gyr;
            let lp = self
                .state
                .prefilter
                .step(saturated, || q_gyr * sample.accel_m_s2, dt_s);
            q_gyr.inverse() * lp
        } else {
            sample.accel_m_s2
        };
        let mut phi = M6::identity();
        // Exact transition of the body-frame attitude error over the step: exp(−[ω×] h).
        let a = crate::rotation::dcm_from_rotation_vector(&(-w * dt_s));
        phi.fixed_view_mut::<3, 3>(0, 0).copy_from(&a);
        phi.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(-Matrix3::identity() * dt_s));
        let (sg, sb) = (
            self.coefficients.gyro_noise_rad_s_rt_hz,
            self.coefficients.bias_walk_rad_s_rt_s,
        );
        let thermal = self
            .state
            .thermal_walk
            .step(dt_s, self.coefficients.bias_thermal_walk_rad_s_rt_c);
        let mut q = M6::zeros();
        for i in 0..3 {
            q[(i, i)] = sg * sg * dt_s;
            q[(i + 3, i + 3)] = sb * sb * dt_s + thermal;
        }
        self.state.p = phi * self.state.p * phi.transpose() + q;
        // Update with the accelerometer direction.
        let n = f_body.norm();
        let g = crate::STANDARD_GRAVITY_M_S2;
        let dev = if n > 0.0 {
            ((n - g) / g).abs()
        } else {
            f64::INFINITY
        };
        let use_acc = dev <= pr.rejection && !saturated;
        self.state.status.accel_rejected = !use_acc;
        if use_acc {
            let z = f_body / n;
            let v = up_in_body_from_quaternion(&self.state.q);
            let mut h = M36::zeros();
            h.fixed_view_mut::<3, 3>(0, 0).copy_from(&skew(&v));
            let sigma = pr.accel_noise_rad + pr.disturbance_gain * dev;
            let r = Matrix3::identity() * (sigma * sigma);
            let s = h * self.state.p * h.transpose() + r;
            if let Some(s_inv) = s.try_inverse() {
                let k: M63 = self.state.p * h.transpose() * s_inv;
                let dx: SVector<f64, 6> = k * (z - v);
                let dth = Vector3::new(dx[0], dx[1], dx[2]);
                self.state.q = UnitQuaternion::new_normalize(
                    *self.state.q.quaternion()
                        * *quaternion_from_rotation_vector(&dth).quaternion(),
                );
                self.state.bias_rad_s += Vector3::new(dx[3], dx[4], dx[5]);
                let ikh = M6::identity() - k * h;
                self.state.p = ikh * self.state.p * ikh.transpose() + k * r * k.transpose();
            }
            self.state.status.accel_weight = {
                let r = pr.accel_noise_rad / sigma;
                r * r
            };
        } else {
            self.state.status.accel_weight = 0.0;
        }
        self.state.p = (self.state.p + self.state.p.transpose()) * 0.5;
        if !self.state.p.iter().all(|v| v.is_finite()) {
            // Numerical breakdown (absurd input): start the covariance over, keep the estimate.
            self.state.p = Self::new(self.params).state.p;
        }
        // Roll/pitch 1σ: the body-frame error's components about the level x and y axes.
        let c = self.state.q.to_rotation_matrix().into_inner();
        let pt = c * self.state.p.fixed_view::<3, 3>(0, 0) * c.transpose();
        self.state.status.roll_sigma_rad = libm::sqrt(pt[(0, 0)].max(0.0));
        self.state.status.pitch_sigma_rad = libm::sqrt(pt[(1, 1)].max(0.0));
        self.state.status.initialising = false;
        UpdateOutcome::Applied
    }

    fn attitude(&self) -> UnitQuaternion<f64> {
        self.state.q
    }

    fn status(&self) -> FilterStatus {
        self.state.status
    }

    fn reset(&mut self) {
        let (b, thermal_walk) = (self.state.bias_rad_s, self.state.thermal_walk);
        *self = Self::new(self.params);
        self.state.bias_rad_s = b;
        self.state.thermal_walk = thermal_walk;
    }

    crate::filters::capabilities!(BiasEstimating);
}

impl Restorable for Kalman {
    type State = KalmanState;
    fn state(&self) -> &KalmanState {
        &self.state
    }
    fn restore(&mut self, state: KalmanState) {
        self.state = state;
    }
}

impl BiasEstimating for Kalman {
    fn gyro_bias(&self) -> Vector3<f64> {
        self.state.bias_rad_s
    }

    fn gyro_bias_sigma_rad_s(&self) -> Vector3<f64> {
        Vector3::from_fn(|i, _| libm::sqrt(self.state.p[(3 + i, 3 + i)].max(0.0)))
    }

    fn set_gyro_bias(&mut self, bias_rad_s: Vector3<f64>, sigma_rad_s: f64) {
        self.state.bias_rad_s = bias_rad_s;
        for i in 3..6 {
            self.state.p[(i, i)] = sigma_rad_s * sigma_rad_s;
        }
    }

    fn set_temperature_c(&mut self, temp_c: f64) {
        self.state.thermal_walk.set_temperature_c(temp_c);
    }
}

crate::param_table!(KalmanParams {
    gyro_noise_deg_s_rt_hz => Param::new("gyro_noise_deg_s_rt_hz", "gyro white-noise density (also covers scale errors), °/s/√Hz");
    bias_walk_deg_s_rt_s => Param::new("bias_walk_deg_s_rt_s", "gyro bias random walk, °/s/√s");
    bias_thermal_walk_deg_s_rt_c => Param::new("bias_thermal_walk_deg_s_rt_c", "gyro bias random walk over the die temperature, °/s/√°C (with a log's temp_c; 0: never)");
    accel_noise_rad => Param::new("accel_noise_rad", "accelerometer direction noise, rad");
    disturbance_gain => Param::new("disturbance_gain", "noise inflation per unit of ||f| − g|/g");
    rejection => Param::new("rejection", "||f| − g|/g above which a sample is not used");
    accel_prefilter_tau_s => Param::new("accel_prefilter_tau_s", "inertial-frame low-pass of the accelerometer, s (0: raw)");
    accel_saturation_m_s2 => Param::new("accel_saturation_m_s2", "accelerometer full scale per axis, m/s²: samples at or beyond it are not used (inf: unknown)");
});

//! The interface every attitude filter implements.
use nalgebra::UnitQuaternion;

use crate::sample::ImuSample;

/// What a filter did with a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UpdateOutcome {
    /// The sample was used.
    Applied,
    /// The sample had a NaN or infinite value; the state was held.
    SkippedNonFinite,
    /// `dt_s` was negative or not finite; the state was held.
    SkippedBadDt,
    /// A finite value beyond any MEMS IMU's range (see [`ImuSample::is_plausible`]); the state
    /// was held.
    SkippedImplausible,
}

/// Health of a filter after its last update (the flags a user of an AHRS expects, after Fusion).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterStatus {
    /// Still aligning: the output is the accelerometer's tilt, not yet a filtered attitude.
    pub initialising: bool,
    /// The filter judged the sensor to be at rest.
    pub at_rest: bool,
    /// The accelerometer was not used in the last update (free fall, saturation, disturbance).
    pub accel_rejected: bool,
    /// Weight given to the accelerometer in the last update, relative to the nominal gain
    /// (1 = nominal, 0 = ignored).
    pub accel_weight: f64,
    /// 1σ uncertainty of roll, rad (NaN where the filter does not estimate it).
    pub roll_sigma_rad: f64,
    /// 1σ uncertainty of pitch, rad (NaN where the filter does not estimate it).
    pub pitch_sigma_rad: f64,
}

impl Default for FilterStatus {
    fn default() -> Self {
        Self {
            initialising: true,
            at_rest: false,
            accel_rejected: false,
            accel_weight: 1.0,
            roll_sigma_rad: f64::NAN,
            pitch_sigma_rad: f64::NAN,
        }
    }
}

/// An attitude filter: one calibrated sample at a time.
pub trait Filter {
    /// The name the command line knows this filter by.
    fn name(&self) -> &'static str;
    /// Feed one calibrated sample taken `dt_s` seconds after the previous one (0 for the first
    /// sample of a log). A sample with a non-finite value, or a negative or non-finite `dt_s`,
    /// leaves the state unchanged.
    fn update(&mut self, sample: &ImuSample, dt_s: f64) -> UpdateOutcome;
    /// The current attitude, body → level (z up, heading arbitrary).
    fn attitude(&self) -> UnitQuaternion<f64>;
    /// Health flags and confidence after the last update.
    fn status(&self) -> FilterStatus;
    /// Back to the state before the first sample (the next samples re-align).
    fn reset(&mut self);
    /// The gyro bias estimate, rad/s, for filters that estimate one.
    fn gyro_bias(&self) -> Option<nalgebra::Vector3<f64>> {
        None
    }
    /// Start from a known gyro bias (rad/s) with its 1σ uncertainty; ignored by filters without
    /// a bias estimate.
    fn set_gyro_bias(&mut self, _bias_rad_s: nalgebra::Vector3<f64>, _sigma_rad_s: f64) {}
    /// The vehicle's speed along body X for the next sample, m/s; filters that can use it remove
    /// the longitudinal and centripetal accelerations it implies. Ignored by the others.
    fn set_speed(&mut self, _speed_m_s: f64) {}
    /// The filter's own estimate of the speed along body X, m/s, for filters that estimate one
    /// (`vehicle`).
    fn speed_estimate_m_s(&self) -> Option<f64> {
        None
    }
    /// Tell the filter it is fed the samples in reverse time order (the backward pass of the
    /// offline smoother), so that anything it does with the time order (delay compensation)
    /// runs the other way. Ignored by filters that do nothing of the kind.
    fn set_time_reversed(&mut self, _reversed: bool) {}
}

/// True when an accelerometer axis is at or beyond the sensor's full scale `full_scale_m_s2`
/// (infinite: unknown, never): the sample was clipped, so its direction is wrong, and every
/// filter then skips its accelerometer correction for that sample (flagged `accel_rejected`).
#[inline(always)]
pub fn accel_saturated(accel_m_s2: &nalgebra::Vector3<f64>, full_scale_m_s2: f64) -> bool {
    accel_m_s2.iter().any(|v| v.abs() >= full_scale_m_s2)
}

/// The common guard at the top of every `update`: `Some(outcome)` when the sample must be skipped.
#[inline]
pub fn reject_sample(sample: &ImuSample, dt_s: f64) -> Option<UpdateOutcome> {
    if !sample.is_finite() {
        Some(UpdateOutcome::SkippedNonFinite)
    } else if !sample.is_plausible() {
        Some(UpdateOutcome::SkippedImplausible)
    } else if !dt_s.is_finite() || dt_s < 0.0 {
        Some(UpdateOutcome::SkippedBadDt)
    } else {
        None
    }
}

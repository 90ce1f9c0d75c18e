//! The attitude filters (one a module) and the interface every one implements: the small core
//! trait [`Filter`] and the capabilities only some have ([`SpeedAided`], [`BiasEstimating`],
//! [`TimeReversible`]), and [`Restorable`] for a saved state.
pub mod complementary;
pub mod default_tilt;
pub mod kalman;
pub mod madgwick;
pub mod mahony;
pub mod offline;
pub mod vehicle_tilt;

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
    /// The filter as one that takes a speed input (`default`, `vehicle`); `None` for the others,
    /// which cannot use one.
    fn speed_aided(&self) -> Option<&dyn SpeedAided> {
        None
    }
    /// [`Filter::speed_aided`], to give it a speed.
    fn speed_aided_mut(&mut self) -> Option<&mut dyn SpeedAided> {
        None
    }
    /// The filter as one that estimates the gyro bias and can start from a known one.
    fn bias_estimating(&self) -> Option<&dyn BiasEstimating> {
        None
    }
    /// [`Filter::bias_estimating`], to give it a bias.
    fn bias_estimating_mut(&mut self) -> Option<&mut dyn BiasEstimating> {
        None
    }
    /// The filter as one whose equations depend on the time order (a speed's sign, a delay
    /// compensation), which must be told when it is fed the samples backwards; `None` for
    /// filters that run backwards unchanged.
    fn time_reversible_mut(&mut self) -> Option<&mut dyn TimeReversible> {
        None
    }
}

/// The accessors of the capabilities a filter has, written inside its `impl Filter`:
/// `capabilities!(SpeedAided, BiasEstimating, TimeReversible)` (each trait implemented beside).
macro_rules! capabilities {
    ($($capability:ident),*) => { $( $crate::filters::capabilities!(@one $capability); )* };
    (@one SpeedAided) => {
        fn speed_aided(&self) -> Option<&dyn $crate::filters::SpeedAided> {
            Some(self)
        }
        fn speed_aided_mut(&mut self) -> Option<&mut dyn $crate::filters::SpeedAided> {
            Some(self)
        }
    };
    (@one BiasEstimating) => {
        fn bias_estimating(&self) -> Option<&dyn $crate::filters::BiasEstimating> {
            Some(self)
        }
        fn bias_estimating_mut(&mut self) -> Option<&mut dyn $crate::filters::BiasEstimating> {
            Some(self)
        }
    };
    (@one TimeReversible) => {
        fn time_reversible_mut(&mut self) -> Option<&mut dyn $crate::filters::TimeReversible> {
            Some(self)
        }
    };
}
pub(crate) use capabilities;

/// A filter whose whole evolving state is one value (Params → State, after VQF): saved from one
/// filter and restored into a fresh one of the same settings, the run goes on bit for bit as if
/// it had never stopped (an instrument that restarts where it was, a log processed in parts).
pub trait Restorable {
    /// Everything that evolves.
    type State: Clone;
    /// The state now.
    fn state(&self) -> &Self::State;
    /// Continue from a saved state.
    fn restore(&mut self, state: Self::State);
}

/// A filter that takes the vehicle's speed as an input.
pub trait SpeedAided {
    /// The vehicle's speed along body X for the next sample, m/s: the filter removes the
    /// longitudinal and centripetal accelerations it implies. An implausible value is ignored.
    fn set_speed(&mut self, speed_m_s: f64);
    /// The filter's own estimate of the speed along body X, m/s, where it keeps one
    /// (`vehicle`); `None` where it only takes the input.
    fn speed_estimate_m_s(&self) -> Option<f64>;
    /// What the speed input reads for a true speed of 1 as the filter estimates it, and its
    /// 1σ, where it estimates one (`vehicle`, once given a speed input); `None` otherwise.
    fn speed_input_scale(&self) -> Option<(f64, f64)> {
        None
    }
}

/// A filter with a gyro bias estimate.
pub trait BiasEstimating {
    /// The gyro bias estimate, rad/s.
    fn gyro_bias(&self) -> nalgebra::Vector3<f64>;
    /// The 1σ uncertainty of that estimate per axis, rad/s.
    fn gyro_bias_sigma_rad_s(&self) -> nalgebra::Vector3<f64>;
    /// Start from a known gyro bias (rad/s) with its 1σ uncertainty.
    fn set_gyro_bias(&mut self, bias_rad_s: nalgebra::Vector3<f64>, sigma_rad_s: f64);
    /// The die temperature read with the next sample, °C: a bias that follows the temperature
    /// is then known less well as the temperature moves (see [`crate::bias_thermal_walk`]).
    fn set_temperature_c(&mut self, temp_c: f64);
}

/// A filter that must know the direction of time (see [`Filter::time_reversible_mut`]).
pub trait TimeReversible {
    /// Tell the filter it is fed the samples in reverse time order (the backward pass of the
    /// offline smoother), so that what it does with the time order runs the other way.
    fn set_time_reversed(&mut self, reversed: bool);
}

/// Feed `f` one sample with what comes beside it: the vehicle's speed (m/s) to a filter that
/// takes one ([`SpeedAided`]), the die temperature (°C) to one whose gyro bias follows it
/// ([`BiasEstimating`]); the others ignore them. Then the update.
pub fn update_with_inputs(
    f: &mut dyn Filter,
    sample: &ImuSample,
    dt_s: f64,
    speed_m_s: Option<f64>,
    temp_c: Option<f64>,
) -> UpdateOutcome {
    if let (Some(v), Some(s)) = (speed_m_s, f.speed_aided_mut()) {
        s.set_speed(v);
    }
    if let (Some(t), Some(b)) = (temp_c, f.bias_estimating_mut()) {
        b.set_temperature_c(t);
    }
    f.update(sample, dt_s)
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

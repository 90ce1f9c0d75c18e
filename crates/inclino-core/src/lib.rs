//! # inclino-core
//!
//! Attitude and tilt estimation for MEMS IMUs, written for microcontrollers as much as for
//! log processing: `#![no_std]`, no allocation, no I/O, `f64` throughout.
//!
//! ## Frames and conventions (stated once, used everywhere)
//! * **Body frame** `b`: the IMU's own axes (X along travel, Y across, Z completing a right-handed
//!   triad, as in the seed instrument).
//! * **Level frame** `n`: z up along the local vertical; its heading is arbitrary (a 6-axis IMU
//!   cannot observe it). For BROAD logs it plays the role of ENU.
//! * The attitude is `C = C_level_from_body` (the seed's `C^SP`): `v_n = C v_b`. It obeys the
//!   Poisson equation `dC/dt = C [ω×]` (seed eq. 3) with `ω` the body rate in rad/s.
//! * Quaternions are Hamilton, scalar first, and map body to level: `v_n = q v_b q*`.
//! * The accelerometer measures the specific force in m/s²: `+g` along the body axis pointing up
//!   when at rest. The up direction in body coordinates is the third row of `C`.
//! * Angles: yaw–pitch–roll (ZYX, Euler–Krylov) `C = Rz(yaw) Ry(pitch) Rx(roll)`, see
//!   [`angles::EulerZyx`].
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod accel_dcm;
pub mod alignment;
pub mod angles;
pub mod bias_thermal_walk;
pub mod calibration;
pub mod filters;
pub mod lost_samples;
pub mod lowpass;
pub mod metrics;
pub mod mount;
pub mod param_table;
pub mod poisson;
pub mod rest_detector;
pub mod rotation;
pub mod sample;
pub mod sample_clock;
pub mod servo_dial;
pub mod strapdown;
pub mod tilt_alarm;

pub use nalgebra;

pub use calibration::{Calibration, CalibrationError, SensorModel, ThermalModel};
pub use filters::complementary::{Complementary, ComplementaryParams, Gain};
pub use filters::{Filter, FilterStatus, UpdateOutcome};
pub use sample::ImuSample;

/// `x²` (`f64::powi` needs `std`; this crate builds without it).
#[inline(always)]
pub fn sq(x: f64) -> f64 {
    x * x
}

/// Standard gravity in m/s² (the value the MPU6050 datasheet sensitivities are quoted against).
pub const STANDARD_GRAVITY_M_S2: f64 = 9.80665;

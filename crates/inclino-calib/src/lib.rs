//! # inclino-calib
//!
//! Estimates the sensor model of the seed's eqs. (1)–(2) — `A = K⁻¹(U_a − U_a0)`,
//! `W = R⁻¹(U_ω − U_ω0)` — from recordings anyone can make:
//! * [`static_detect`]: the static intervals of a continuous log (variance thresholds that adapt
//!   to the sensor's own noise floor, reported);
//! * [`accel_fit`]: K and U_a0 from static poses — known poses (least squares, the full K with axis
//!   permutation and signs) or unknown poses (Levenberg–Marquardt on `|K⁻¹(U − U_a0)| = g`, K then
//!   fixed up to a rotation by an upper-triangular convention);
//! * [`gyro_fit`]: R and U_ω0 from turntable runs at known rates (least squares), or from hand
//!   rotations between static poses (the integrated rotation must carry one pose's gravity onto
//!   the next);
//! * [`g_sensitivity_fit`]: the gyro's sensitivity to specific force (3×3) from the static poses,
//!   beyond the seed's model;
//! * [`mount_fit`]: how the sensor sits in the vehicle — roll and pitch at rest, yaw from a drive;
//! * [`speed_delay`]: how old a speed source's fixes are when they arrive;
//! * [`thermal_fit`]: the offsets as functions of the die temperature, from recordings at rest
//!   across a temperature range.
//!
//! Every fit returns its residuals, condition numbers, 1σ uncertainties and warnings, and refuses
//! data that cannot determine the answer with a message that says what to record next.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod accel_fit;
pub mod g_sensitivity_fit;
pub mod gyro_fit;
pub mod matrix_report;
pub mod mount_fit;
pub mod series;
pub mod speed_delay;
pub mod static_detect;
pub mod thermal_fit;

pub use series::RawSeries;

/// Why a calibration could not be computed: always says what to record next.
#[derive(Debug, thiserror::Error)]
pub enum CalibError {
    /// Not enough or not the right data.
    #[error("{0}")]
    Data(String),
}

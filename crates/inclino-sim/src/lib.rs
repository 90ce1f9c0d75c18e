//! # inclino-sim
//!
//! Trajectories with exact attitude, rate and specific force, an MPU6050 error model, and the
//! strapdown accuracy study on exact coning — all deterministic from a seed.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod allan;
pub mod coning;
pub mod coning_study;
pub mod road;
pub mod scenario;
pub mod sensor;
pub mod shapes;
pub mod speed_sensor;
pub mod thermal;
pub mod trajectory;

//! # inclino-sim
//!
//! Trajectories with exact attitude, rate and specific force, and sensor error models,
//! deterministic from a seed. This release has the exact coning motion and the strapdown
//! accuracy study built on it.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod coning;
pub mod coning_study;

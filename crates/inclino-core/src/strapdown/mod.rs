//! Strapdown attitude algorithms of the accuracy study (seed document 2): increment
//! (rotation-vector) algorithms on gyro angle increments, and integrators on rate samples.
//!
//! Conventions as in the crate docs: the attitude maps body → reference, `q ← q ⊗ exp(φ)`,
//! `C ← C · R(φ)`. Each algorithm is named as in the study's notes (`rv2`, `expt`, …); both
//! families advance an [`AttitudeState`], which is a quaternion or a DCM depending on the method,
//! so that the effect of (not) normalising shows on the representation the method really uses.
pub mod increment;
pub mod rate;
mod state;

pub use increment::{IncrementAlgorithm, INCREMENT_NAMES};
pub use rate::{RateIntegrator, RATE_NAMES};
pub use state::AttitudeState;

//! The seed's experiments, on the simulator and reproducible from a seed, for every front end
//! (`inclino experiment` prints them; a notebook could run them):
//!
//! * [`static_drift`]: the 10-minute static test — the drift of pitch and roll on a tilted table,
//!   with its 95 % interval under the sensor's correlated noise;
//! * [`moving_vehicle`]: the moving-vehicle test — every filter on simulated drives (off-road,
//!   town, hills, highway; a start in motion, a mount not square to the car, a warming cab), fed no
//!   speed, the exact speed or a speed source as it really comes;
//! * [`rows`]: which filter settings each experiment compares, with their labels;
//! * [`simulated`]: a scenario through the sensor model, the filters over it under the logs'
//!   time policy, and the thermal calibration of a simulated warm-up.
//!
//! Both simulate by default an MPU6050 that went through the seed's calibration (built-in sensor
//! `mpu6050-calibrated`: what remains is the residual error, see that profile's comments). Scores
//! start after the runner's settling time ([`inclino_runner::scoring::SETTLE_S`]).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod moving_vehicle;
pub mod rows;
pub mod simulated;
pub mod static_drift;

pub use simulated::{Run, SimSettings};

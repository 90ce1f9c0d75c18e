//! Runs logs through inclino's filters, for every front end (the `inclino` command, and the
//! Python package and web page that build on it):
//!
//! * [`filter_choice`]: the registry of filters, each by name with its parameters (the core's
//!   parameter tables), and the resolution of what a front end asks for into a checked
//!   [`FilterSpec`] that builds the filter;
//! * [`log_run`]: one log through one filter under one time policy (repeats and NaN skipped, a
//!   gap re-aligns, a corrupt stamp is resumed from), causal or forward–backward, with a summary
//!   of what was skipped;
//! * [`input_checks`]: what a run's samples say of its input (an accelerometer not in m/s², a
//!   sensor far from level in its mount, a speed source that has stopped or reads forward as
//!   negative), one line each in the run's report;
//! * [`scoring`]: the BROAD inclination metric against the log's truth, from one settling time;
//! * [`loaded`]: logs held in memory for the commands that run many filters over them;
//! * [`tune`]: the parameter search of `inclino tune`;
//! * [`drift_fit`]: the drift of an angle over a static test, with its interval under correlated
//!   noise;
//! * [`number_arg`]: the parser of a numeric option (a finite number, or an error that says so);
//! * [`bias_memory`]: the gyro bias kept from one run to the next.
//!
//! With the `clap` feature, [`FilterChoice`] is also the command line's filter options
//! (`--filter`, `--param`, …), declared once for every command that takes them.
pub mod bias_memory;
pub mod drift_fit;
pub mod filter_choice;
pub mod input_checks;
pub mod loaded;
pub mod log_run;
pub mod number_arg;
pub mod scoring;
pub mod tune;

pub use filter_choice::{FilterChoice, FilterSpec, MotionProfile};
pub use log_run::{run_log, switched_on_after, RunMode, SpeedScale, Step, Summary};
pub use scoring::{FileScore, Scorer};

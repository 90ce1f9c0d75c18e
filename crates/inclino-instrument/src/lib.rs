//! # inclino-instrument
//!
//! What `inclino run` reads and drives, for every front end of the instrument: the sources of
//! samples ([`source::Source`]: an MPU6050 behind a StandardFirmata Arduino, on Linux i2c-dev, a
//! simulation or a log, played at the pace of their stamps), the servo outputs
//! ([`source::ServoOut`]: the board's own, or Linux PWM sysfs), a GNSS receiver's speed, and the
//! dials' score against a source's truth.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod firmata_source;
pub mod gnss;
#[cfg(target_os = "linux")]
pub mod i2c_source;
pub mod pacer;
pub mod played;
pub mod pwm_servos;
pub mod source;
pub mod truth_score;

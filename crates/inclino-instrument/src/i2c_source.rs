//! The MPU6050 on a Linux i2c-dev bus.
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::Result;
use inclino_core::nalgebra::Vector3;
use inclino_io::i2c_dev::I2cdev;
use inclino_mpu6050::{self as mpu6050, Mpu6050};

use crate::pacer::Pacer;
use crate::source::{mpu6050_full_scale_m_s2, Reading, Source};

/// The MPU6050 on a Linux i2c-dev bus, read at a pace.
pub struct LinuxI2cSource {
    /// The driver.
    pub dev: Mpu6050<I2cdev>,
    /// The read pace.
    pub pacer: Pacer,
    /// Sample interval, s.
    pub dt: f64,
    /// Samples read.
    pub n: u64,
}

impl Source for LinuxI2cSource {
    fn accel_full_scale_m_s2(&self) -> Option<f64> {
        Some(mpu6050_full_scale_m_s2(
            mpu6050::Config::default().accel_range,
        ))
    }
    fn next(&mut self, stop: &AtomicBool) -> Result<Option<Reading>> {
        if stop.load(Ordering::Relaxed) {
            return Ok(None);
        }
        self.n += 1;
        self.pacer.wait(self.n as f64 * self.dt);
        let s = self.dev.read().map_err(|e| anyhow::anyhow!("{e}"))?;
        Ok(Some(Reading {
            t_s: self.n as f64 * self.dt,
            gyro: Vector3::from(s.gyro_rad_s),
            accel: Vector3::from(s.accel_m_s2),
            truth: None,
            speed_m_s: None,
            temp_c: Some(s.temperature_c),
            arrived: Instant::now(),
            gap: 0,
            line: None,
        }))
    }
    fn name(&self) -> String {
        "i2c".into()
    }
}

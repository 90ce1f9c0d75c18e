//! Sources that play recorded or simulated samples: a simulation and a log.
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::Result;
use inclino_io::LogReader;
use inclino_mpu6050 as mpu6050;
use inclino_sim::scenario::SimSample;

use crate::pacer::Pacer;
use crate::source::{mpu6050_full_scale_m_s2, Reading, Source};

/// A simulated drive or motion, played at a pace.
pub struct SimSource {
    /// The samples still to play.
    pub samples: std::vec::IntoIter<SimSample>,
    /// Their pace.
    pub pacer: Pacer,
    /// What it is, for the reports.
    pub name: String,
}

impl Source for SimSource {
    fn accel_full_scale_m_s2(&self) -> Option<f64> {
        // The simulated sensor is an MPU6050 at its default range.
        Some(mpu6050_full_scale_m_s2(mpu6050::AccelRange::default()))
    }
    fn next(&mut self, _stop: &AtomicBool) -> Result<Option<Reading>> {
        let Some(s) = self.samples.next() else {
            return Ok(None);
        };
        self.pacer.wait(s.t_s);
        Ok(Some(Reading {
            t_s: s.t_s,
            gyro: s.output.gyro,
            accel: s.output.accel,
            truth: Some(s.truth),
            speed_m_s: s.speed_m_s,
            temp_c: None,
            arrived: Instant::now(),
            gap: 0,
            line: None,
        }))
    }
    fn name(&self) -> String {
        self.name.clone()
    }
}

/// A log, played at a pace.
pub struct ReplaySource {
    /// The log.
    pub reader: LogReader,
    /// Their pace.
    pub pacer: Pacer,
    /// What it is, for the reports.
    pub name: String,
}

impl Source for ReplaySource {
    fn next(&mut self, _stop: &AtomicBool) -> Result<Option<Reading>> {
        let Some(r) = self.reader.next() else {
            return Ok(None);
        };
        let r = r?;
        self.pacer.wait(r.t_s);
        Ok(Some(Reading {
            t_s: r.t_s,
            gyro: r.gyro,
            accel: r.accel,
            truth: r.truth,
            speed_m_s: r.speed_m_s,
            temp_c: r.temp_c,
            arrived: Instant::now(),
            gap: 0,
            line: Some(r.line),
        }))
    }
    fn name(&self) -> String {
        self.name.clone()
    }
}

//! The gyro bias kept from one run to the next (`inclino run --keep-bias FILE`).
//!
//! A filter learns the gyro bias at every rest. An instrument switched on (or restarted) while
//! the vehicle drives has no rest to learn it from, and at a constant speed a yaw-rate bias
//! `b_z` and a roll are the same to the lateral accelerometer (`v b_z` against `g φ`): on the
//! real highway minute in `data/vehicle` a 0.3 °/s bias costs 0.36° of roll. The bias of the last
//! run, kept in a small TOML file, starts the next one where the last one ended, with its
//! uncertainty grown by what the bias can have wandered since ([`RESTORED_BIAS_FLOOR_DEG_S`]).
//!
//! The file (written whole or not at all, see [`inclino_io::output_file`]):
//!
//! ```toml
//! # The gyro bias inclino's filter had estimated (body axes, after the calibration), rad/s.
//! gyro_bias_rad_s = [0.0012, -0.0004, 0.0051]
//! gyro_bias_sigma_rad_s = [0.0002, 0.0002, 0.0002]
//! ```
use std::path::Path;

use anyhow::{bail, Context, Result};
use inclino_core::nalgebra::Vector3;
use inclino_core::Filter;
use serde::{Deserialize, Serialize};

/// The least 1σ a kept bias starts the next run with, °/s: an MPU6050's bias moves by about
/// this much from one power-on to the next and over the cab's temperatures once calibrated
/// (the filters' own start, without a kept bias, is 0.1 °/s).
pub const RESTORED_BIAS_FLOOR_DEG_S: f64 = 0.03;

/// A kept bias is saved only while the filter knows it better than this, °/s (a run that has had
/// no rest and started from no kept bias, or drove long after its last rest, leaves the file as
/// it was).
pub const KEEP_BIAS_BELOW_DEG_S: f64 = 0.05;

/// The kept gyro bias, body axes after the calibration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeptBias {
    /// The estimate, rad/s.
    pub gyro_bias_rad_s: [f64; 3],
    /// Its 1σ per axis, rad/s.
    pub gyro_bias_sigma_rad_s: [f64; 3],
}

impl KeptBias {
    /// What `filter` knows of its gyro bias, if it estimates one and knows it better than
    /// [`KEEP_BIAS_BELOW_DEG_S`] on every axis.
    pub fn of(filter: &dyn Filter) -> Option<Self> {
        let f = filter.bias_estimating()?;
        let (b, s) = (f.gyro_bias(), f.gyro_bias_sigma_rad_s());
        let known = s
            .iter()
            .all(|v| v.is_finite() && *v < KEEP_BIAS_BELOW_DEG_S.to_radians());
        (known && b.iter().all(|v| v.is_finite())).then(|| Self {
            gyro_bias_rad_s: b.into(),
            gyro_bias_sigma_rad_s: s.into(),
        })
    }

    /// Start `filter` from this bias, its 1σ the largest of the axes' and at least
    /// [`RESTORED_BIAS_FLOOR_DEG_S`]. Whether the filter took it (one without a bias estimate
    /// does not).
    pub fn restore(&self, filter: &mut dyn Filter) -> bool {
        let Some(f) = filter.bias_estimating_mut() else {
            return false;
        };
        let sigma = self
            .gyro_bias_sigma_rad_s
            .iter()
            .fold(RESTORED_BIAS_FLOOR_DEG_S.to_radians(), |a, &b| a.max(b));
        f.set_gyro_bias(Vector3::from(self.gyro_bias_rad_s), sigma);
        true
    }

    /// Read a kept bias; `None` if the file does not exist yet (the first run).
    pub fn load(path: &Path) -> Result<Option<Self>> {
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
        };
        let kept: Self = toml::from_str(&text).map_err(|e| {
            anyhow::anyhow!(
                "{}: {} (delete the file to start without a kept bias)",
                path.display(),
                inclino_io::profile::one_line_toml_error(&text, &e)
            )
        })?;
        let plausible = |v: &f64| v.is_finite() && v.abs() < 1.0;
        if !kept.gyro_bias_rad_s.iter().all(plausible)
            || !kept
                .gyro_bias_sigma_rad_s
                .iter()
                .all(|s| plausible(s) && *s >= 0.0)
        {
            bail!(
                "{}: the gyro bias and its 1σ must be finite and below 1 rad/s, the 1σ not \
                 negative (delete the file to start without a kept bias)",
                path.display()
            );
        }
        Ok(Some(kept))
    }

    /// Write it to `path` (through a temporary file: a power cut leaves the last whole one).
    pub fn save(&self, path: &Path) -> Result<()> {
        let body = format!(
            "# The gyro bias inclino's filter had estimated (body axes, after the calibration), \
             rad/s.\n{}",
            toml::to_string(self)?
        );
        inclino_io::output_file::write_file(path, body)
            .with_context(|| format!("cannot write {}", path.display()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use inclino_core::filters::vehicle_tilt::VehicleTilt;
    use inclino_core::{Filter, ImuSample};

    #[test]
    fn a_bias_learned_at_rest_is_kept_and_starts_the_next_run() {
        // At rest for 20 s with a gyro bias of (0.2, −0.1, 0.3) °/s: the filter learns it.
        let bias = Vector3::new(0.2, -0.1, 0.3).map(f64::to_radians);
        let mut f = VehicleTilt::default();
        for i in 0..2000 {
            let wobble = 0.02 * ((i as f64) * 1.7).sin();
            let s = ImuSample::new(bias, Vector3::new(wobble, 0.0, 9.80665));
            f.update(&s, if i == 0 { 0.0 } else { 0.01 });
        }
        let kept = KeptBias::of(&f).expect("the bias is known after a rest");
        let got = Vector3::from(kept.gyro_bias_rad_s);
        assert!((got - bias).norm().to_degrees() < 0.01, "kept {got}");
        // Saved and read back, and a fresh filter starts from it.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bias.toml");
        kept.save(&path).unwrap();
        let back = KeptBias::load(&path).unwrap().unwrap();
        assert_eq!(back, kept);
        let mut fresh = VehicleTilt::default();
        assert!(back.restore(&mut fresh));
        let b = fresh.bias_estimating().unwrap();
        assert_eq!(b.gyro_bias(), got);
        let sigma = b.gyro_bias_sigma_rad_s();
        assert!((sigma.x.to_degrees() - RESTORED_BIAS_FLOOR_DEG_S).abs() < 1e-12);
        // A fresh filter has learned nothing worth keeping.
        assert!(KeptBias::of(&VehicleTilt::default()).is_none());
        // No file yet: nothing to restore; a broken one: an error naming it and the line.
        assert!(KeptBias::load(&dir.path().join("none.toml"))
            .unwrap()
            .is_none());
        std::fs::write(
            &path,
            "gyro_bias_rad_s = [0.1, 0.2]\ngyro_bias_sigma_rad_s = 3\n",
        )
        .unwrap();
        let e = KeptBias::load(&path).unwrap_err().to_string();
        assert!(e.contains("bias.toml") && e.contains("line"), "{e}");
        std::fs::write(
            &path,
            "gyro_bias_rad_s = [0.1, nan, 0.0]\ngyro_bias_sigma_rad_s = [0.0, 0.0, 0.0]\n",
        )
        .unwrap();
        let e = KeptBias::load(&path).unwrap_err().to_string();
        assert!(e.contains("finite"), "{e}");
    }
}

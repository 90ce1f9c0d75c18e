//! Calibration profiles (TOML), the values of eqs. (1)–(2):
//!
//! ```toml
//! [accelerometer]
//! scale = [[-0.02, 1.01, -0.05], [-0.99, -0.02, -0.01], [-0.01, 0.06, 1.01]]  # K, rows
//! offset = [-0.05, 0.11, 0.41]                                                # U_a0
//! [gyroscope]
//! scale = [[58.159, 0.836, 3.051], [0.516, 57.198, -0.619], [-3.931, 0.357, 57.038]]  # R, rows
//! offset = [0.034, 0.038, 0.001]                                              # U_ω0
//! ```
//! Further keys are allowed (and ignored here), so tools can add reports and uncertainties.
use std::path::{Path, PathBuf};

use inclino_core::calibration::Sensor;
use inclino_core::nalgebra::{Matrix3, Vector3};
use inclino_core::{Calibration, CalibrationError, SensorModel};
use serde::{Deserialize, Serialize};

/// One `[accelerometer]` or `[gyroscope]` table.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct SensorSection {
    /// Scale/misalignment matrix (K or R), rows.
    pub scale: [[f64; 3]; 3],
    /// Zero offset (U_a0 or U_ω0), raw units.
    pub offset: [f64; 3],
}

/// The profile file.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct ProfileFile {
    /// Eq. (1).
    pub accelerometer: SensorSection,
    /// Eq. (2).
    pub gyroscope: SensorSection,
}

/// Why a profile could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ProfileError {
    /// Could not read the file.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// Not a valid profile (the message names the key and line).
    #[error("{path}: {message}")]
    Toml {
        /// The file.
        path: PathBuf,
        /// The TOML parser's message.
        message: String,
    },
    /// The values were refused (singular, badly conditioned, not finite).
    #[error("{path}: {source}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Which check failed.
        source: CalibrationError,
    },
}

impl SensorSection {
    fn model(&self, sensor: Sensor) -> Result<SensorModel, CalibrationError> {
        let s = &self.scale;
        SensorModel::new(
            sensor,
            Matrix3::new(
                s[0][0], s[0][1], s[0][2], s[1][0], s[1][1], s[1][2], s[2][0], s[2][1], s[2][2],
            ),
            Vector3::from(self.offset),
        )
    }

    /// The section of a sensor model.
    pub fn from_model(m: &SensorModel) -> Self {
        let k = m.scale();
        let o = m.offset();
        Self {
            scale: inclino_core::calibration::matrix_rows(k),
            offset: [o.x, o.y, o.z],
        }
    }
}

impl ProfileFile {
    /// The checked calibration of this profile.
    pub fn calibration(&self) -> Result<Calibration, CalibrationError> {
        Ok(Calibration {
            accelerometer: self.accelerometer.model(Sensor::Accelerometer)?,
            gyroscope: self.gyroscope.model(Sensor::Gyroscope)?,
        })
    }

    /// The profile of a calibration.
    pub fn from_calibration(c: &Calibration) -> Self {
        Self {
            accelerometer: SensorSection::from_model(&c.accelerometer),
            gyroscope: SensorSection::from_model(&c.gyroscope),
        }
    }

    /// Parse a profile from TOML text; `path` is only used in messages.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ProfileError> {
        toml::from_str(text).map_err(|e| ProfileError::Toml {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    }

    /// The TOML text of this profile.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }
}

/// Load and check a calibration profile.
pub fn load_profile(path: impl AsRef<Path>) -> Result<Calibration, ProfileError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| ProfileError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    ProfileFile::parse(&text, path)?
        .calibration()
        .map_err(|source| ProfileError::Invalid {
            path: path.to_path_buf(),
            source,
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SHIPPED: &str = include_str!("../../../profiles/seed-kpi-2020.toml");

    #[test]
    fn shipped_seed_profile_equals_the_seed_values() {
        let p = ProfileFile::parse(SHIPPED, Path::new("seed-kpi-2020.toml")).unwrap();
        assert_eq!(p.calibration().unwrap(), Calibration::seed_kpi_2020());
        let again = ProfileFile::parse(&p.to_toml(), Path::new("x")).unwrap();
        assert_eq!(again, p);
    }

    #[test]
    fn bad_profiles_name_the_field_and_the_file() {
        let e = ProfileFile::parse("[accelerometer]\nscale = 3\n", Path::new("bad.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("bad.toml") && e.contains("scale"), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("sing.toml");
        std::fs::write(
            &p,
            "[accelerometer]\nscale=[[1,0,0],[0,1,0],[1,1,0]]\noffset=[0,0,0]\n[gyroscope]\nscale=[[1,0,0],[0,1,0],[0,0,1]]\noffset=[0,0,0]\n",
        )
        .unwrap();
        let e = load_profile(&p).unwrap_err().to_string();
        assert!(
            e.contains("sing.toml") && e.contains("accelerometer") && e.contains("singular"),
            "{e}"
        );
    }
}

//! Calibration profiles (TOML), the values of eqs. (1)–(2):
//!
//! ```toml
//! [accelerometer]
//! scale = [[-0.02, 1.01, -0.05], [-0.99, -0.02, -0.01], [-0.01, 0.06, 1.01]]  # K, rows
//! offset = [-0.05, 0.11, 0.41]                                                # U_a0
//! [gyroscope]
//! scale = [[58.159, 0.836, 3.051], [0.516, 57.198, -0.619], [-3.931, 0.357, 57.038]]  # R, rows
//! offset = [0.034, 0.038, 0.001]                                              # U_ω0
//! [mount]            # optional: the sensor in the vehicle, degrees (what `inclino level` measures)
//! roll_deg = 1.2
//! pitch_deg = -0.8
//! yaw_deg = 0.0
//! ```
//! A profile may hold only `[mount]` (a sensor that already gives SI values); otherwise both
//! sensor tables are needed. Further keys are allowed (and ignored here), so tools can add
//! reports and uncertainties.
use std::path::{Path, PathBuf};

use inclino_core::calibration::{Sensor, DEG_S_PER_G};
use inclino_core::mount::Mount;
use inclino_core::nalgebra::{Matrix3, Vector3};
use inclino_core::{Calibration, CalibrationError, SensorModel};
use serde::{Deserialize, Serialize};

/// One `[accelerometer]` or `[gyroscope]` table.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SensorSection {
    /// Scale/misalignment matrix (K or R), rows.
    pub scale: [[f64; 3]; 3],
    /// Zero offset (U_a0 or U_ω0), raw units.
    pub offset: [f64; 3],
    /// `[gyroscope]` only: the calibrated rate's sensitivity to specific force, °/s per g, rows
    /// (`inclino calibrate gsens` fits it); left out: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub g_sensitivity_deg_s_per_g: Option<[[f64; 3]; 3]>,
    /// How the calibrated output changes with the die temperature (`inclino calibrate thermal`
    /// writes it); left out: not at all.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thermal: Option<ThermalSection>,
}

/// An `[accelerometer.thermal]` or `[gyroscope.thermal]` table: per sensor axis the change
/// `Σ c_k (T − reference_c)^k` of the calibrated output, `k = 1…3`, held at its end value outside
/// `min_c…max_c`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ThermalSection {
    /// Where every curve is zero (the main calibration's temperature), °C.
    pub reference_c: f64,
    /// The valid range (the data's), °C.
    pub min_c: f64,
    /// Its upper end, °C.
    pub max_c: f64,
    /// `[accelerometer.thermal]`: `[c1, c2, c3]` per axis, mg per °C, °C², °C³.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coefficients_mg: Option<[[f64; 3]; 3]>,
    /// `[gyroscope.thermal]`: `[c1, c2, c3]` per axis, °/s per °C, °C², °C³.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coefficients_deg_s: Option<[[f64; 3]; 3]>,
}

/// mg in m/s².
const MG_M_S2: f64 = inclino_core::STANDARD_GRAVITY_M_S2 * 1e-3;

impl ThermalSection {
    /// The model of the `table` (`accelerometer` or `gyroscope`), checked: a valid range, finite
    /// coefficients in the table's own unit, a change within the sensor's bounds.
    fn model(&self, table: &str) -> Result<inclino_core::ThermalModel, String> {
        let (coefficients, unit, to_si, most) = match table {
            "accelerometer" => (self.coefficients_mg, "mg", MG_M_S2, 1000.0),
            _ => (self.coefficients_deg_s, "deg_s", 1f64.to_radians(), 100.0),
        };
        let other = if table == "accelerometer" {
            self.coefficients_deg_s.is_some()
        } else {
            self.coefficients_mg.is_some()
        };
        let Some(c) = coefficients.filter(|_| !other) else {
            return Err(format!(
                "[{table}.thermal] needs `coefficients_{unit}` (and no other coefficients)"
            ));
        };
        if !(self.reference_c.is_finite()
            && self.min_c.is_finite()
            && self.max_c.is_finite()
            && self.min_c < self.max_c
            && (-60.0..=125.0).contains(&self.min_c)
            && (-60.0..=125.0).contains(&self.max_c))
        {
            return Err(format!(
                "[{table}.thermal] needs finite reference_c and min_c < max_c within −60…125 °C"
            ));
        }
        let model = inclino_core::ThermalModel {
            reference_c: self.reference_c,
            min_c: self.min_c,
            max_c: self.max_c,
            coefficients: c.map(|axis| axis.map(|v| v * to_si)),
        };
        let within = (0..=50).all(|k| {
            let t = self.min_c + (self.max_c - self.min_c) * f64::from(k) / 50.0;
            let d = model.change_at(t);
            d.iter().all(|v| v.is_finite() && v.abs() <= most * to_si)
        });
        if !within {
            return Err(format!(
                "[{table}.thermal] coefficients_{unit}: the change must stay finite and within ±{most} {unit} over min_c…max_c"
            ));
        }
        Ok(model)
    }
}

/// The `[mount]` table: the sensor's roll, pitch and yaw against the vehicle, degrees (ZYX, the
/// convention of the attitude).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct MountSection {
    /// Roll of the sensor in the vehicle, degrees.
    #[serde(default)]
    pub roll_deg: f64,
    /// Pitch of the sensor in the vehicle, degrees.
    #[serde(default)]
    pub pitch_deg: f64,
    /// Yaw of the sensor in the vehicle, degrees.
    #[serde(default)]
    pub yaw_deg: f64,
}

impl MountSection {
    /// The table of a mount.
    pub fn from_mount(m: &Mount) -> Self {
        let a = m.angles();
        Self {
            roll_deg: a.roll_rad.to_degrees(),
            pitch_deg: a.pitch_rad.to_degrees(),
            yaw_deg: a.yaw_rad.to_degrees(),
        }
    }

    /// The mount of this table (angles must be finite, |pitch| < 90°).
    pub fn mount(&self) -> Result<Mount, String> {
        for (k, v) in [
            ("roll_deg", self.roll_deg),
            ("pitch_deg", self.pitch_deg),
            ("yaw_deg", self.yaw_deg),
        ] {
            if !v.is_finite() {
                return Err(format!("{k} = {v} is not a finite angle"));
            }
        }
        if self.pitch_deg.abs() >= 90.0 {
            return Err(format!(
                "pitch_deg = {} must lie within ±90°",
                self.pitch_deg
            ));
        }
        Ok(Mount::from_degrees(
            self.roll_deg,
            self.pitch_deg,
            self.yaw_deg,
        ))
    }
}

/// The profile file.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ProfileFile {
    /// Eq. (1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accelerometer: Option<SensorSection>,
    /// Eq. (2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gyroscope: Option<SensorSection>,
    /// The sensor in the vehicle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mount: Option<MountSection>,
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
    /// A table is missing or out of range.
    #[error("{path}: {message}")]
    Content {
        /// The file.
        path: PathBuf,
        /// What is wrong and what to write.
        message: String,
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
            g_sensitivity_deg_s_per_g: None,
            thermal: None,
        }
    }
}

impl ProfileFile {
    /// The checked calibration of this profile; `path` names the file in messages.
    pub fn calibration_at(&self, path: &Path) -> Result<Calibration, ProfileError> {
        let content = |message: String| ProfileError::Content {
            path: path.to_path_buf(),
            message,
        };
        let invalid = |source| ProfileError::Invalid {
            path: path.to_path_buf(),
            source,
        };
        let mount = match &self.mount {
            Some(m) => m.mount().map_err(|e| content(format!("[mount] {e}")))?,
            None => Mount::default(),
        };
        let (accelerometer, gyroscope) = match (&self.accelerometer, &self.gyroscope) {
            (Some(a), Some(g)) => (
                a.model(Sensor::Accelerometer).map_err(invalid)?,
                g.model(Sensor::Gyroscope).map_err(invalid)?,
            ),
            (None, None) if self.mount.is_some() => {
                (SensorModel::identity(), SensorModel::identity())
            }
            (a, _) => {
                return Err(content(format!(
                    "no [{}] table: a profile needs both [accelerometer] and [gyroscope] \
                     (scale, offset), or only [mount]",
                    if a.is_none() {
                        "accelerometer"
                    } else {
                        "gyroscope"
                    }
                )))
            }
        };
        if self
            .accelerometer
            .as_ref()
            .is_some_and(|a| a.g_sensitivity_deg_s_per_g.is_some())
        {
            return Err(content(
                "g_sensitivity_deg_s_per_g belongs in [gyroscope], not [accelerometer]".into(),
            ));
        }
        let gyro_g_sensitivity = match self
            .gyroscope
            .as_ref()
            .and_then(|g| g.g_sensitivity_deg_s_per_g)
        {
            Some(m) => {
                if m.iter().flatten().any(|v| !v.is_finite() || v.abs() > 10.0) {
                    return Err(content(
                        "[gyroscope] g_sensitivity_deg_s_per_g: every entry must be a finite \
                         number of at most 10 °/s per g"
                            .into(),
                    ));
                }
                Matrix3::from_fn(|i, j| m[i][j] * DEG_S_PER_G)
            }
            None => Matrix3::zeros(),
        };
        let thermal = |section: &Option<SensorSection>, table: &str| match section
            .as_ref()
            .and_then(|s| s.thermal.as_ref())
        {
            Some(t) => t.model(table).map(Some).map_err(content),
            None => Ok(None),
        };
        Ok(Calibration {
            accelerometer,
            gyroscope,
            gyro_g_sensitivity,
            mount,
            accel_thermal: thermal(&self.accelerometer, "accelerometer")?,
            gyro_thermal: thermal(&self.gyroscope, "gyroscope")?,
        })
    }

    /// The checked calibration of this profile.
    pub fn calibration(&self) -> Result<Calibration, ProfileError> {
        self.calibration_at(Path::new("profile"))
    }

    /// The profile of a calibration (no `[mount]` table for a sensor square to the vehicle).
    pub fn from_calibration(c: &Calibration) -> Self {
        let section = |m: &Option<inclino_core::ThermalModel>, mg: bool| {
            m.map(|m| {
                let to = if mg { 1.0 / MG_M_S2 } else { 1f64.to_degrees() };
                let c = m.coefficients.map(|axis| axis.map(|v| v * to));
                ThermalSection {
                    reference_c: m.reference_c,
                    min_c: m.min_c,
                    max_c: m.max_c,
                    coefficients_mg: mg.then_some(c),
                    coefficients_deg_s: (!mg).then_some(c),
                }
            })
        };
        Self {
            accelerometer: Some(SensorSection {
                thermal: section(&c.accel_thermal, true),
                ..SensorSection::from_model(&c.accelerometer)
            }),
            gyroscope: Some(SensorSection {
                g_sensitivity_deg_s_per_g: (c.gyro_g_sensitivity != Matrix3::zeros()).then(|| {
                    inclino_core::calibration::matrix_rows(&(c.gyro_g_sensitivity / DEG_S_PER_G))
                }),
                thermal: section(&c.gyro_thermal, false),
                ..SensorSection::from_model(&c.gyroscope)
            }),
            mount: (!c.mount.is_identity()).then(|| MountSection::from_mount(&c.mount)),
        }
    }

    /// Parse a profile from TOML text; `path` is only used in messages.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ProfileError> {
        let toml_error = |message: String| ProfileError::Toml {
            path: path.to_path_buf(),
            message,
        };
        let value: toml::Table =
            toml::from_str(text).map_err(|e| toml_error(one_line_toml_error(text, &e)))?;
        check_shapes(&value).map_err(toml_error)?;
        toml::from_str(text).map_err(|e| toml_error(one_line_toml_error(text, &e)))
    }

    /// The TOML text of this profile.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }
}

/// A TOML error on one line: `line L, column C: message` (`text` is what was parsed).
pub fn one_line_toml_error(text: &str, e: &toml::de::Error) -> String {
    let message = e.message().split_whitespace().collect::<Vec<_>>().join(" ");
    match e.span() {
        Some(span) => {
            let mut end = span.start.min(text.len());
            while !text.is_char_boundary(end) {
                end -= 1;
            }
            let before = &text[..end];
            let line = before.matches('\n').count() + 1;
            let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            format!("line {line}, column {column}: {message}")
        }
        None => message,
    }
}

/// Every matrix of a sensor table exactly 3×3 and every vector 3 long, of numbers of a sane
/// size (a fourth column was silently dropped; `1e200` in K passed the condition check).
fn check_shapes(value: &toml::Table) -> Result<(), String> {
    for table in ["accelerometer", "gyroscope"] {
        let Some(t) = value.get(table).and_then(toml::Value::as_table) else {
            continue;
        };
        for (key, rows, most) in [
            ("scale", true, 1e6),
            ("g_sensitivity_deg_s_per_g", true, 1e6),
            ("offset", false, 1e9),
        ] {
            let Some(v) = t.get(key) else { continue };
            let numbers = |v: &toml::Value| -> Option<Vec<f64>> {
                let a = v.as_array()?;
                (a.len() == 3)
                    .then(|| {
                        a.iter()
                            .map(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64)))
                            .collect::<Option<Vec<f64>>>()
                    })
                    .flatten()
            };
            let ok = if rows {
                v.as_array().is_some_and(|r| {
                    r.len() == 3
                        && r.iter().all(|row| {
                            numbers(row)
                                .is_some_and(|n| n.iter().all(|x| x.is_finite() && x.abs() <= most))
                        })
                })
            } else {
                numbers(v).is_some_and(|n| n.iter().all(|x| x.is_finite() && x.abs() <= most))
            };
            if !ok {
                let shape = if rows {
                    "3 rows of 3 numbers"
                } else {
                    "3 numbers"
                };
                return Err(format!(
                    "[{table}] {key}: needs {shape}, each finite and at most {most:e} in size"
                ));
            }
        }
    }
    Ok(())
}

/// Load and check a calibration profile.
pub fn load_profile(path: impl AsRef<Path>) -> Result<Calibration, ProfileError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| ProfileError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    ProfileFile::parse(&text, path)?.calibration_at(path)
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
    fn a_mount_table_turns_the_samples_and_may_stand_alone() {
        let text = "[mount]\nroll_deg = 2.0\npitch_deg = -3.0\n";
        let p = ProfileFile::parse(text, Path::new("car.toml")).unwrap();
        let c = p.calibration().unwrap();
        assert_eq!(c.accelerometer, SensorModel::identity());
        assert_eq!(c.mount, Mount::from_degrees(2.0, -3.0, 0.0));
        // A level vehicle seen by the tilted sensor comes out level.
        let f_sensor = c.mount.c_vehicle_from_sensor().transpose() * Vector3::new(0.0, 0.0, 9.8);
        let s = c.apply(&Vector3::zeros(), &f_sensor);
        assert!((s.accel_m_s2 - Vector3::new(0.0, 0.0, 9.8)).norm() < 1e-12);
        // Round trip, with the seed's tables.
        let seed = Calibration {
            mount: c.mount,
            ..Calibration::seed_kpi_2020()
        };
        let again = ProfileFile::parse(
            &ProfileFile::from_calibration(&seed).to_toml(),
            Path::new("x"),
        )
        .unwrap()
        .calibration()
        .unwrap();
        assert!(
            (again.mount.c_vehicle_from_sensor() - seed.mount.c_vehicle_from_sensor()).amax()
                < 1e-12
        );
        assert_eq!(again.gyroscope, seed.gyroscope);
        // The gyro's g-sensitivity round-trips in °/s per g.
        let with_s = Calibration {
            gyro_g_sensitivity: Matrix3::from_diagonal_element(0.1 * DEG_S_PER_G),
            ..seed
        };
        let text = ProfileFile::from_calibration(&with_s).to_toml();
        assert!(text.contains("g_sensitivity_deg_s_per_g"), "{text}");
        let back = ProfileFile::parse(&text, Path::new("x"))
            .unwrap()
            .calibration()
            .unwrap();
        assert!((back.gyro_g_sensitivity - with_s.gyro_g_sensitivity).amax() < 1e-15);
        // No [mount] is written for a square sensor.
        assert!(
            !ProfileFile::from_calibration(&Calibration::seed_kpi_2020())
                .to_toml()
                .contains("mount")
        );
    }

    #[test]
    fn a_missing_table_or_a_bad_mount_is_refused_with_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let write = |name: &str, text: &str| {
            let p = dir.path().join(name);
            std::fs::write(&p, text).unwrap();
            load_profile(&p).unwrap_err().to_string()
        };
        let e = write(
            "half.toml",
            "[accelerometer]\nscale=[[1,0,0],[0,1,0],[0,0,1]]\noffset=[0,0,0]\n",
        );
        assert!(e.contains("half.toml") && e.contains("[gyroscope]"), "{e}");
        let e = write("empty.toml", "");
        assert!(
            e.contains("empty.toml") && e.contains("[accelerometer]"),
            "{e}"
        );
        let e = write("steep.toml", "[mount]\npitch_deg = 95\n");
        assert!(e.contains("steep.toml") && e.contains("pitch_deg"), "{e}");
        let e = write("typo.toml", "[mount]\npich_deg = 5\n");
        assert!(e.contains("typo.toml") && e.contains("pich_deg"), "{e}");
        let tables = "scale=[[1,0,0],[0,1,0],[0,0,1]]\noffset=[0,0,0]\n";
        let e = write(
            "where.toml",
            &format!("[accelerometer]\n{tables}g_sensitivity_deg_s_per_g=[[0,0,0],[0,0,0],[0,0,0]]\n[gyroscope]\n{tables}"),
        );
        assert!(e.contains("where.toml") && e.contains("[gyroscope]"), "{e}");
        let e = write(
            "big.toml",
            &format!("[accelerometer]\n{tables}[gyroscope]\n{tables}g_sensitivity_deg_s_per_g=[[50,0,0],[0,0,0],[0,0,0]]\n"),
        );
        assert!(e.contains("big.toml") && e.contains("at most 10"), "{e}");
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

    proptest::proptest! {
        /// Fuzzing the loader: any text, and the shipped profile with any line replaced by
        /// arbitrary text or any number put in the place of one, either loads to a calibration
        /// whose every entry is finite, or is refused with a one-line message naming the file.
        #[test]
        fn any_text_loads_or_is_refused_on_one_line(
            text in "\\PC{0,300}",
            line in 0usize..40,
            replacement in "\\PC{0,60}",
            number in proptest::num::f64::ANY,
        ) {
            let mut lines: Vec<String> = SHIPPED.lines().map(String::from).collect();
            let n = lines.len();
            let swapped = {
                let mut l = lines.clone();
                l[line % n] = replacement;
                l.join("\n")
            };
            let numbered = {
                let i = (0..n).map(|k| (line + k) % n).find(|&k| lines[k].contains("0.")).unwrap_or(0);
                lines[i] = lines[i].replacen("0.", &format!("{number:e}, 0."), 1);
                lines.join("\n")
            };
            for candidate in [text, swapped, numbered] {
                let at = Path::new("fuzz.toml");
                match ProfileFile::parse(&candidate, at).and_then(|p| p.calibration_at(at)) {
                    Ok(c) => {
                        let finite = |m: &SensorModel| {
                            m.scale().iter().chain(m.scale_inv().iter()).chain(m.offset().iter()).all(|v| v.is_finite())
                        };
                        proptest::prop_assert!(finite(&c.accelerometer) && finite(&c.gyroscope));
                    }
                    Err(e) => {
                        let msg = e.to_string();
                        proptest::prop_assert!(msg.contains("fuzz.toml") && !msg.contains('\n'), "{}", msg);
                    }
                }
            }
        }
    }

    #[test]
    fn thermal_tables_round_trip_and_bad_ones_are_refused() {
        let base = "[accelerometer]\nscale = [[1.0,0.0,0.0],[0.0,1.0,0.0],[0.0,0.0,1.0]]\noffset = [0.0,0.0,0.0]\n\
                    [gyroscope]\nscale = [[1.0,0.0,0.0],[0.0,1.0,0.0],[0.0,0.0,1.0]]\noffset = [0.0,0.0,0.0]\n";
        let table = |name: &str, key: &str, range: &str, c: &str| {
            format!("[{name}.thermal]\nreference_c = 25.0\n{range}\n{key} = [[{c},0.0,0.0],[0.0,0.0,0.0],[0.0,0.0,0.0]]\n")
        };
        let good = format!(
            "{base}{}{}",
            table(
                "accelerometer",
                "coefficients_mg",
                "min_c = 10.0\nmax_c = 40.0",
                "0.2"
            ),
            table(
                "gyroscope",
                "coefficients_deg_s",
                "min_c = 10.0\nmax_c = 40.0",
                "0.01"
            )
        );
        let p = ProfileFile::parse(&good, Path::new("t.toml")).unwrap();
        let c = p.calibration().unwrap();
        let a = c.accel_thermal.unwrap();
        assert!((a.change_at(35.0).x - 2.0 * MG_M_S2).abs() < 1e-12);
        assert!((c.gyro_thermal.unwrap().change_at(45.0).x - 0.15f64.to_radians()).abs() < 1e-12);
        let again =
            ProfileFile::parse(&ProfileFile::from_calibration(&c).to_toml(), Path::new("x"))
                .unwrap()
                .calibration()
                .unwrap();
        assert_eq!(again.accel_thermal.map(|m| m.min_c), Some(10.0));
        assert!((again.accel_thermal.unwrap().change_at(35.0) - a.change_at(35.0)).norm() < 1e-12);
        for (bad, says) in [
            (
                table(
                    "accelerometer",
                    "coefficients_deg_s",
                    "min_c = 10.0\nmax_c = 40.0",
                    "0.2",
                ),
                "needs `coefficients_mg`",
            ),
            (
                table(
                    "accelerometer",
                    "coefficients_mg",
                    "min_c = 40.0\nmax_c = 10.0",
                    "0.2",
                ),
                "min_c < max_c",
            ),
            (
                table(
                    "accelerometer",
                    "coefficients_mg",
                    "min_c = 10.0\nmax_c = 40.0",
                    "1e9",
                ),
                "within ±1000 mg",
            ),
            (
                table(
                    "accelerometer",
                    "coefficients_mg",
                    "min_c = 10.0\nmax_c = 40.0",
                    "nan",
                ),
                "stay finite",
            ),
        ] {
            let e = ProfileFile::parse(&format!("{base}{bad}"), Path::new("t.toml"))
                .unwrap()
                .calibration_at(Path::new("t.toml"))
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with("t.toml: [accelerometer.thermal]") && e.contains(says),
                "{e}"
            );
        }
    }
}

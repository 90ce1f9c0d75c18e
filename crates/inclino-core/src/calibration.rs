//! The seed's sensor model, eqs. (1)–(2).
//!
//! * accelerometers: `A = K⁻¹ (U_a − U_a0)` (1)
//! * gyros:          `W = R⁻¹ (U_ω − U_ω0)` (2)
//!
//! `K`, `R` are full 3×3 scale-factor/misalignment matrices (the seed's `K` is a signed axis
//! permutation, so nothing here assumes they are near the identity); `U_a0`, `U_ω0` are the zero
//! offsets; `U` are the raw outputs in whatever units the profile was made for. `A` comes out in
//! m/s² and `W` in rad/s. With the seed's values the raw accelerometer is in m/s² and the raw gyro
//! in °/s (its `R` has ≈ 57.3 = 180/π on the diagonal).
use core::fmt;

use nalgebra::{Matrix3, Vector3};

use crate::mount::Mount;
use crate::sample::ImuSample;

/// Condition numbers above this are refused: the inverse would amplify noise beyond use.
pub const MAX_CONDITION_NUMBER: f64 = 1e6;

/// One °/s per g (the unit profiles and reports give the gyro's g-sensitivity in) in rad/s per
/// m/s² (the unit of [`Calibration::gyro_g_sensitivity`]).
pub const DEG_S_PER_G: f64 = core::f64::consts::PI / 180.0 / crate::STANDARD_GRAVITY_M_S2;

/// Which triad a calibration value belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sensor {
    /// The accelerometer triad (matrix `K`, offset `U_a0`).
    Accelerometer,
    /// The gyroscope triad (matrix `R`, offset `U_ω0`).
    Gyroscope,
}

impl fmt::Display for Sensor {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Sensor::Accelerometer => "accelerometer",
            Sensor::Gyroscope => "gyroscope",
        })
    }
}

/// Why a calibration was refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CalibrationError {
    /// A scale or offset entry is NaN or infinite.
    NotFinite {
        /// The triad.
        sensor: Sensor,
    },
    /// The scale matrix has no inverse.
    Singular {
        /// The triad.
        sensor: Sensor,
    },
    /// The scale matrix is so badly conditioned that its inverse is meaningless.
    IllConditioned {
        /// The triad.
        sensor: Sensor,
        /// σ_max / σ_min of the matrix.
        condition_number: f64,
    },
}

impl fmt::Display for CalibrationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CalibrationError::NotFinite { sensor } => {
                write!(f, "{sensor}: scale or offset has a value that is not a finite number")
            }
            CalibrationError::Singular { sensor } => {
                write!(f, "{sensor}: scale matrix is singular (no inverse); check its rows")
            }
            CalibrationError::IllConditioned { sensor, condition_number } => write!(
                f,
                "{sensor}: scale matrix is badly conditioned (condition number {condition_number:.3e} > {MAX_CONDITION_NUMBER:.0e}); check its rows"
            ),
        }
    }
}

impl core::error::Error for CalibrationError {}

/// One triad's linear model `raw = S · true + offset`, with `S⁻¹` computed once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorModel {
    scale: Matrix3<f64>,
    scale_inv: Matrix3<f64>,
    offset: Vector3<f64>,
    condition_number: f64,
}

impl SensorModel {
    /// The model with scale matrix `scale` (K or R) and zero offset `offset` (U_a0 or U_ω0).
    /// Refuses non-finite values, a singular matrix and a condition number above
    /// [`MAX_CONDITION_NUMBER`].
    pub fn new(
        sensor: Sensor,
        scale: Matrix3<f64>,
        offset: Vector3<f64>,
    ) -> Result<Self, CalibrationError> {
        if !scale.iter().chain(offset.iter()).all(|v| v.is_finite()) {
            return Err(CalibrationError::NotFinite { sensor });
        }
        let sv = scale.singular_values();
        let (max, min) = (sv.max(), sv.min());
        if min <= 0.0 || max <= 0.0 || min < max * f64::EPSILON {
            return Err(CalibrationError::Singular { sensor });
        }
        let condition_number = max / min;
        if condition_number > MAX_CONDITION_NUMBER {
            return Err(CalibrationError::IllConditioned {
                sensor,
                condition_number,
            });
        }
        let scale_inv = scale
            .try_inverse()
            .ok_or(CalibrationError::Singular { sensor })?;
        Ok(Self {
            scale,
            scale_inv,
            offset,
            condition_number,
        })
    }

    /// The identity model: raw values are already in SI units.
    pub fn identity() -> Self {
        Self {
            scale: Matrix3::identity(),
            scale_inv: Matrix3::identity(),
            offset: Vector3::zeros(),
            condition_number: 1.0,
        }
    }

    /// Eq. (1)/(2): the true value from a raw reading, `S⁻¹ (raw − offset)`.
    #[inline]
    pub fn apply(&self, raw: &Vector3<f64>) -> Vector3<f64> {
        self.scale_inv * (raw - self.offset)
    }

    /// The forward model `S · true + offset`: what the sensor outputs for a true value.
    #[inline]
    pub fn raw_from_true(&self, true_value: &Vector3<f64>) -> Vector3<f64> {
        self.scale * true_value + self.offset
    }

    /// The scale matrix (K or R).
    pub fn scale(&self) -> &Matrix3<f64> {
        &self.scale
    }

    /// The scale matrix's inverse, computed once at construction.
    pub fn scale_inv(&self) -> &Matrix3<f64> {
        &self.scale_inv
    }

    /// The zero offset (U_a0 or U_ω0), raw units.
    pub fn offset(&self) -> &Vector3<f64> {
        &self.offset
    }

    /// σ_max / σ_min of the scale matrix.
    pub fn condition_number(&self) -> f64 {
        self.condition_number
    }
}

/// A matrix as row-major nested arrays, the layout of the calibration profile files and the
/// reports (`[[m₁₁, m₁₂, m₁₃], …]`).
pub fn matrix_rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

impl Default for SensorModel {
    fn default() -> Self {
        Self::identity()
    }
}

/// How a triad's calibrated output changes with the die temperature (beyond the seed's model):
/// per sensor axis `Σ c_k (T − T_ref)^k`, `k = 1…3`, zero at the reference temperature the main
/// calibration was taken at, held at its end value outside the fitted range `[min_c, max_c]`
/// (`inclino calibrate thermal` fits it). In the calibrated units (m/s², rad/s), sensor axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThermalModel {
    /// Where every curve is zero, °C.
    pub reference_c: f64,
    /// The valid range's lower end, °C.
    pub min_c: f64,
    /// The valid range's upper end, °C.
    pub max_c: f64,
    /// `[c1, c2, c3]` per axis, per °C, °C², °C³.
    pub coefficients: [[f64; 3]; 3],
}

impl ThermalModel {
    /// The change at `temp_c` (clamped to the valid range).
    #[inline]
    pub fn change_at(&self, temp_c: f64) -> Vector3<f64> {
        let x = temp_c.clamp(self.min_c, self.max_c) - self.reference_c;
        let c = &self.coefficients;
        Vector3::from_fn(|i, _| x * (c[i][0] + x * (c[i][1] + x * c[i][2])))
    }
}

/// A full IMU calibration: accelerometer model (K, U_a0), gyroscope model (R, U_ω0), and how
/// the sensor sits in the vehicle (the calibrated triads are turned into vehicle axes).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Calibration {
    /// Eq. (1): `A = K⁻¹(U_a − U_a0)`, A in m/s².
    pub accelerometer: SensorModel,
    /// Eq. (2): `W = R⁻¹(U_ω − U_ω0)`, W in rad/s.
    pub gyroscope: SensorModel,
    /// The gyro's sensitivity to specific force, `S` (rad/s per m/s², sensor axes; default zero,
    /// as in the seed's model): the calibrated rate is `W − S A` (an MPU6050: about 0.1 °/s/g).
    pub gyro_g_sensitivity: Matrix3<f64>,
    /// The sensor's orientation in the vehicle (default: square to it).
    pub mount: Mount,
    /// The accelerometer's change with temperature (default: none).
    pub accel_thermal: Option<ThermalModel>,
    /// The gyro's change with temperature (default: none).
    pub gyro_thermal: Option<ThermalModel>,
}

impl Calibration {
    /// The seed's values for its MPU6050 (raw accelerometer in m/s², raw gyro in °/s).
    pub fn seed_kpi_2020() -> Self {
        let k = Matrix3::new(-0.02, 1.01, -0.05, -0.99, -0.02, -0.01, -0.01, 0.06, 1.01);
        let r = Matrix3::new(
            58.159, 0.836, 3.051, 0.516, 57.198, -0.619, -3.931, 0.357, 57.038,
        );
        Self {
            // Both matrices are well conditioned (checked by the tests), so construction succeeds.
            accelerometer: SensorModel::new(
                Sensor::Accelerometer,
                k,
                Vector3::new(-0.05, 0.11, 0.41),
            )
            .unwrap_or_default(),
            gyroscope: SensorModel::new(Sensor::Gyroscope, r, Vector3::new(0.034, 0.038, 0.001))
                .unwrap_or_default(),
            gyro_g_sensitivity: Matrix3::zeros(),
            mount: Mount::default(),
            accel_thermal: None,
            gyro_thermal: None,
        }
    }

    /// Whether [`Self::apply`] returns its input unchanged (no profile: the log is already in
    /// SI units and vehicle axes). A caller that checks once can skip it on every sample.
    pub fn is_identity(&self) -> bool {
        *self == Self::default()
    }

    /// Apply eqs. (1)–(2) to a raw sample (gyro and accelerometer in the profile's raw units),
    /// then turn it into vehicle axes.
    #[inline]
    pub fn apply(&self, raw_gyro: &Vector3<f64>, raw_accel: &Vector3<f64>) -> ImuSample {
        self.in_vehicle_axes(
            self.gyroscope.apply(raw_gyro),
            self.accelerometer.apply(raw_accel),
        )
    }

    /// [`Self::apply`] for a sample read at the die temperature `temp_c`: the thermal models'
    /// change is removed after eqs. (1)–(2), before the mount (without a temperature, or without
    /// thermal models, the same as `apply`).
    #[inline]
    pub fn apply_at(
        &self,
        raw_gyro: &Vector3<f64>,
        raw_accel: &Vector3<f64>,
        temp_c: Option<f64>,
    ) -> ImuSample {
        let mut gyro_rad_s = self.gyroscope.apply(raw_gyro);
        let mut accel_m_s2 = self.accelerometer.apply(raw_accel);
        if let Some(t) = temp_c.filter(|t| t.is_finite()) {
            if let Some(m) = &self.accel_thermal {
                accel_m_s2 -= m.change_at(t);
            }
            if let Some(m) = &self.gyro_thermal {
                gyro_rad_s -= m.change_at(t);
            }
        }
        self.in_vehicle_axes(gyro_rad_s, accel_m_s2)
    }

    /// The calibrated triads in vehicle axes, the gyro's g-sensitivity removed.
    #[inline]
    fn in_vehicle_axes(&self, gyro_rad_s: Vector3<f64>, accel_m_s2: Vector3<f64>) -> ImuSample {
        self.mount.to_vehicle(&ImuSample {
            gyro_rad_s: gyro_rad_s - self.gyro_g_sensitivity * accel_m_s2,
            accel_m_s2,
        })
    }

    /// The raw sample a sensor with this calibration outputs for a true sample in vehicle axes.
    #[inline]
    pub fn raw_from_true(&self, truth: &ImuSample) -> (Vector3<f64>, Vector3<f64>) {
        let s = self.mount.to_sensor(truth);
        (
            self.gyroscope
                .raw_from_true(&(s.gyro_rad_s + self.gyro_g_sensitivity * s.accel_m_s2)),
            self.accelerometer.raw_from_true(&s.accel_m_s2),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_identity_calibration_changes_nothing_and_says_so() {
        let c = Calibration::default();
        assert!(c.is_identity());
        let (g, a) = (Vector3::new(0.1, -0.2, 0.3), Vector3::new(1.0, 2.0, 9.0));
        let s = c.apply(&g, &a);
        assert_eq!((s.gyro_rad_s, s.accel_m_s2), (g, a));
        assert!(!Calibration::seed_kpi_2020().is_identity());
        let tilted = Calibration {
            mount: Mount::from_degrees(1.0, 0.0, 0.0),
            ..Default::default()
        };
        assert!(!tilted.is_identity());
    }

    #[test]
    fn seed_profile_is_accepted_and_round_trips() {
        let cal = Calibration::seed_kpi_2020();
        assert!(
            cal.accelerometer.scale()[(0, 1)] == 1.01,
            "seed K was not loaded"
        );
        assert!(cal.accelerometer.condition_number() < 1.2);
        assert!(cal.gyroscope.condition_number() < 1.2);
        let truth = ImuSample::new(Vector3::new(0.1, -0.25, 1.3), Vector3::new(0.5, -9.0, 3.2));
        let (raw_g, raw_a) = cal.raw_from_true(&truth);
        let back = cal.apply(&raw_g, &raw_a);
        assert!((back.gyro_rad_s - truth.gyro_rad_s).amax() < 1e-14);
        assert!((back.accel_m_s2 - truth.accel_m_s2).amax() < 1e-13);
        // The seed's K swaps X and Y with a sign: a true +X force shows on raw −Y.
        let (_, raw) = cal.raw_from_true(&ImuSample::new(Vector3::zeros(), Vector3::x()));
        assert!((raw - Vector3::new(-0.02 - 0.05, -0.99 + 0.11, -0.01 + 0.41)).amax() < 1e-15);
        // The seed's R turns 57.3 °/s raw into about 1 rad/s.
        let w = cal
            .gyroscope
            .apply(&Vector3::new(58.159 + 0.034, 0.516 + 0.038, -3.931 + 0.001));
        assert!((w - Vector3::x()).amax() < 1e-12);
    }

    #[test]
    fn singular_and_ill_conditioned_matrices_are_refused() {
        let singular = Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0);
        assert_eq!(
            SensorModel::new(Sensor::Accelerometer, singular, Vector3::zeros()),
            Err(CalibrationError::Singular {
                sensor: Sensor::Accelerometer
            })
        );
        let bad = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 1e-7));
        assert!(matches!(
            SensorModel::new(Sensor::Gyroscope, bad, Vector3::zeros()),
            Err(CalibrationError::IllConditioned {
                sensor: Sensor::Gyroscope,
                ..
            })
        ));
        let nan = Vector3::new(0.0, f64::NAN, 0.0);
        assert!(matches!(
            SensorModel::new(Sensor::Gyroscope, Matrix3::identity(), nan),
            Err(CalibrationError::NotFinite { .. })
        ));
    }

    #[test]
    fn identity_default_passes_values_through() {
        let cal = Calibration::default();
        let s = cal.apply(&Vector3::new(1.0, 2.0, 3.0), &Vector3::new(4.0, 5.0, 6.0));
        assert_eq!(s.gyro_rad_s, Vector3::new(1.0, 2.0, 3.0));
        assert_eq!(s.accel_m_s2, Vector3::new(4.0, 5.0, 6.0));
    }
}

#[cfg(test)]
mod thermal_tests {
    use super::*;

    #[test]
    fn the_thermal_change_is_removed_at_its_temperature_and_held_outside_its_range() {
        let m = ThermalModel {
            reference_c: 25.0,
            min_c: 10.0,
            max_c: 40.0,
            coefficients: [[0.001, 0.0, 0.0], [0.0, 1e-5, 0.0], [0.0, 0.0, 1e-6]],
        };
        assert_eq!(m.change_at(25.0), Vector3::zeros());
        assert!((m.change_at(35.0) - Vector3::new(0.01, 1e-3, 1e-3)).norm() < 1e-12);
        assert_eq!(m.change_at(80.0), m.change_at(40.0));
        let c = Calibration {
            accel_thermal: Some(m),
            gyro_thermal: Some(m),
            ..Default::default()
        };
        let (g, a) = (Vector3::new(0.1, 0.0, 0.0), Vector3::new(0.0, 0.0, 9.8));
        let s = c.apply_at(&g, &a, Some(35.0));
        assert!((s.accel_m_s2 - (a - m.change_at(35.0))).norm() < 1e-12);
        assert!((s.gyro_rad_s - (g - m.change_at(35.0))).norm() < 1e-12);
        assert_eq!(c.apply_at(&g, &a, None), c.apply(&g, &a));
        assert_eq!(c.apply_at(&g, &a, Some(f64::NAN)), c.apply(&g, &a));
        assert!(!c.is_identity());
    }
}

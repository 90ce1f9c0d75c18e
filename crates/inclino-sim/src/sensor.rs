//! The MPU6050 error model. Every parameter comes from a TOML profile (see
//! `profiles/sensor-mpu6050.toml`); constant errors are drawn once per run from the seed.
//!
//! Per sample, in SI units, for a true rate `W` and specific force `A`:
//! * `gyro = S_g W + b_g + b_g,inst(t) + b_g,rw(t) + G_s A/g + n_g`
//! * `accel = S_a A + b_a + b_a,inst(t) + n_a`
//!
//! with `S = I + diag(scale errors) + misalignment` (small random off-diagonal angles), constant
//! biases `b`, a bias-instability process (a bank of four first-order Gauss–Markov processes with
//! correlation times 3, 30, 300 and 3000 s, scaled so that the Allan deviation floor is
//! `0.664 × bias_instability`), an optional bias random walk, white noise of the given density
//! (`σ = N √f_s`, so that the Allan deviation at τ is `N/√τ`), an optional first-order digital
//! low-pass filter, quantisation to the LSB of the full scale and saturation at full scale.
//!
//! With a calibration truth (eqs. (1)–(2)) the output is raw: `U_a = K A' + U_a0`,
//! `U_ω = R W' + U_ω0` with `A'`, `W'` carrying noise, bias instability and random walk only (no
//! random scale, misalignment or turn-on bias, no g-sensitivity unless asked for), quantised with
//! the LSB mapped into raw units.
use std::path::Path;

use inclino_core::calibration::matrix_rows;
use inclino_core::nalgebra::{Matrix3, Vector3};
use inclino_core::{Calibration, STANDARD_GRAVITY_M_S2 as G};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::thermal::ThermalErrors;

/// Gyroscope parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GyroParams {
    /// White rate noise density, °/s/√Hz.
    pub noise_density_deg_s_rt_hz: f64,
    /// Constant bias drawn uniformly in ±range per axis, °/s.
    pub bias_range_deg_s: f64,
    /// Bias instability (Allan floor / 0.664), °/s.
    pub bias_instability_deg_s: f64,
    /// Bias random walk, °/s/√s.
    pub rate_random_walk_deg_s_rt_s: f64,
    /// Scale factor error drawn in ±range (fraction).
    pub scale_error_range: f64,
    /// Misalignment (cross-axis) angles drawn in ±range, degrees.
    pub misalignment_range_deg: f64,
    /// Linear acceleration sensitivity, °/s per g.
    pub g_sensitivity_deg_s_per_g: f64,
    /// Full scale, °/s (250, 500, 1000, 2000).
    pub full_scale_deg_s: f64,
}

/// Accelerometer parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AccelParams {
    /// White noise density, µg/√Hz.
    pub noise_density_ug_rt_hz: f64,
    /// Constant bias drawn uniformly in ±range per axis (X, Y, Z), mg.
    pub bias_range_mg: [f64; 3],
    /// Bias instability (Allan floor / 0.664), µg.
    pub bias_instability_ug: f64,
    /// Scale factor error drawn in ±range (fraction).
    pub scale_error_range: f64,
    /// Misalignment angles drawn in ±range, degrees.
    pub misalignment_range_deg: f64,
    /// Full scale, g (2, 4, 8, 16).
    pub full_scale_g: f64,
}

/// Output stage parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputParams {
    /// Digital low-pass filter corner, Hz (0 = off).
    pub dlpf_hz: f64,
    /// Quantise to the 16-bit LSB and saturate at full scale (default on).
    #[serde(default = "default_true")]
    pub quantise: bool,
}

fn default_true() -> bool {
    true
}

/// A sensor profile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorProfile {
    /// Profile name.
    pub name: String,
    /// Gyroscope.
    pub gyroscope: GyroParams,
    /// Accelerometer.
    pub accelerometer: AccelParams,
    /// Output stage.
    pub output: OutputParams,
}

/// Names of the built-in sensor profiles.
pub const SENSOR_NAMES: [&str; 3] = ["mpu6050", "mpu6050-calibrated", "mpu6050-drifted"];

/// Why a sensor profile was refused.
#[derive(Debug, thiserror::Error)]
pub enum SensorError {
    /// Not readable.
    #[error("{path}: {message}")]
    Read {
        /// File.
        path: String,
        /// Message.
        message: String,
    },
    /// A value is out of its range.
    #[error("{path}: `{field}` = {value}: {why}")]
    Value {
        /// File.
        path: String,
        /// Key.
        field: &'static str,
        /// Value found.
        value: f64,
        /// What is allowed.
        why: &'static str,
    },
}

impl SensorProfile {
    /// A built-in profile by name.
    pub fn builtin(name: &str) -> Option<Self> {
        let text = match name {
            "mpu6050" => include_str!("../../../profiles/sensor-mpu6050.toml"),
            "mpu6050-calibrated" => {
                include_str!("../../../profiles/sensor-mpu6050-calibrated.toml")
            }
            "mpu6050-drifted" => include_str!("../../../profiles/sensor-mpu6050-drifted.toml"),
            _ => return None,
        };
        Self::parse(text, name).ok()
    }

    /// A built-in name or a TOML file.
    pub fn load(name_or_path: &str) -> Result<Self, SensorError> {
        if let Some(p) = Self::builtin(name_or_path) {
            return Ok(p);
        }
        let text =
            std::fs::read_to_string(Path::new(name_or_path)).map_err(|e| SensorError::Read {
                path: name_or_path.to_string(),
                message: format!("{e} (built-in sensors: {})", SENSOR_NAMES.join(", ")),
            })?;
        Self::parse(&text, name_or_path)
    }

    /// Parse and check a profile.
    pub fn parse(text: &str, path: &str) -> Result<Self, SensorError> {
        let p: Self = toml::from_str(text).map_err(|e| {
            // On one line: where, then what.
            let line = e
                .span()
                .and_then(|s| text.get(..s.start))
                .map(|before| format!("line {}: ", before.matches('\n').count() + 1))
                .unwrap_or_default();
            let what = e.message().split_whitespace().collect::<Vec<_>>().join(" ");
            SensorError::Read {
                path: path.to_string(),
                message: format!("{line}{what}"),
            }
        })?;
        p.check(path)?;
        Ok(p)
    }

    fn check(&self, path: &str) -> Result<(), SensorError> {
        let g = &self.gyroscope;
        let a = &self.accelerometer;
        let nonneg: [(&'static str, f64); 12] = [
            (
                "gyroscope.noise_density_deg_s_rt_hz",
                g.noise_density_deg_s_rt_hz,
            ),
            ("gyroscope.bias_range_deg_s", g.bias_range_deg_s),
            ("gyroscope.bias_instability_deg_s", g.bias_instability_deg_s),
            (
                "gyroscope.rate_random_walk_deg_s_rt_s",
                g.rate_random_walk_deg_s_rt_s,
            ),
            ("gyroscope.scale_error_range", g.scale_error_range),
            ("gyroscope.misalignment_range_deg", g.misalignment_range_deg),
            (
                "gyroscope.g_sensitivity_deg_s_per_g",
                g.g_sensitivity_deg_s_per_g,
            ),
            (
                "accelerometer.noise_density_ug_rt_hz",
                a.noise_density_ug_rt_hz,
            ),
            ("accelerometer.bias_instability_ug", a.bias_instability_ug),
            ("accelerometer.scale_error_range", a.scale_error_range),
            (
                "accelerometer.misalignment_range_deg",
                a.misalignment_range_deg,
            ),
            ("output.dlpf_hz", self.output.dlpf_hz),
        ];
        for (field, value) in nonneg {
            if !(value.is_finite() && value >= 0.0) {
                return Err(SensorError::Value {
                    path: path.into(),
                    field,
                    value,
                    why: "must be a finite number ≥ 0",
                });
            }
        }
        for (i, v) in a.bias_range_mg.iter().enumerate() {
            if !(v.is_finite() && *v >= 0.0) {
                let field = [
                    "accelerometer.bias_range_mg[0]",
                    "accelerometer.bias_range_mg[1]",
                    "accelerometer.bias_range_mg[2]",
                ][i];
                return Err(SensorError::Value {
                    path: path.into(),
                    field,
                    value: *v,
                    why: "must be a finite number ≥ 0",
                });
            }
        }
        if ![250.0, 500.0, 1000.0, 2000.0].contains(&g.full_scale_deg_s) {
            return Err(SensorError::Value {
                path: path.into(),
                field: "gyroscope.full_scale_deg_s",
                value: g.full_scale_deg_s,
                why: "must be 250, 500, 1000 or 2000",
            });
        }
        if ![2.0, 4.0, 8.0, 16.0].contains(&a.full_scale_g) {
            return Err(SensorError::Value {
                path: path.into(),
                field: "accelerometer.full_scale_g",
                value: a.full_scale_g,
                why: "must be 2, 4, 8 or 16",
            });
        }
        if g.scale_error_range >= 0.5 || a.scale_error_range >= 0.5 {
            return Err(SensorError::Value {
                path: path.into(),
                field: "scale_error_range",
                value: g.scale_error_range.max(a.scale_error_range),
                why: "must be below 0.5",
            });
        }
        Ok(())
    }

    /// Every error off: the output is the truth (gyro: mean rate over the sample interval).
    pub fn ideal() -> Self {
        Self {
            name: "ideal".into(),
            gyroscope: GyroParams {
                noise_density_deg_s_rt_hz: 0.0,
                bias_range_deg_s: 0.0,
                bias_instability_deg_s: 0.0,
                rate_random_walk_deg_s_rt_s: 0.0,
                scale_error_range: 0.0,
                misalignment_range_deg: 0.0,
                g_sensitivity_deg_s_per_g: 0.0,
                full_scale_deg_s: 2000.0,
            },
            accelerometer: AccelParams {
                noise_density_ug_rt_hz: 0.0,
                bias_range_mg: [0.0; 3],
                bias_instability_ug: 0.0,
                scale_error_range: 0.0,
                misalignment_range_deg: 0.0,
                full_scale_g: 16.0,
            },
            output: OutputParams {
                dlpf_hz: 0.0,
                quantise: false,
            },
        }
    }
}

/// Correlation times of the bias-instability bank, s.
const BANK_TAU_S: [f64; 4] = [3.0, 30.0, 300.0, 3000.0];
/// Per-process σ of the bank, in units of the bias instability B, that gives an Allan floor of
/// 0.664 B: with σ = 0.56 B the plateau from 10 s to 1000 s measured 0.42 B on a 2·10⁵ s record
/// (`examples/bank_probe.rs`), hence 0.56 × 0.664 / 0.42.
const BANK_SIGMA_PER_B: f64 = 0.885;

/// A bank of Gauss–Markov processes approximating flicker (bias instability) noise.
#[derive(Debug, Clone)]
struct FlickerBank {
    state: [Vector3<f64>; 4],
    phi: [f64; 4],
    drive: [f64; 4],
}

impl FlickerBank {
    fn new(b: f64, dt_s: f64, rng: &mut ChaCha8Rng) -> Self {
        let sigma = BANK_SIGMA_PER_B * b;
        let mut state = [Vector3::zeros(); 4];
        for s in &mut state {
            *s = gauss3(rng) * sigma; // start in the stationary distribution
        }
        let phi = BANK_TAU_S.map(|tau| (-dt_s / tau).exp());
        let drive = phi.map(|p| sigma * (1.0 - p * p).sqrt());
        Self { state, phi, drive }
    }

    fn step(&mut self, rng: &mut ChaCha8Rng) -> Vector3<f64> {
        let mut sum = Vector3::zeros();
        for i in 0..4 {
            self.state[i] = self.state[i] * self.phi[i] + gauss3(rng) * self.drive[i];
            sum += self.state[i];
        }
        sum
    }
}

fn gauss3(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    Vector3::new(
        StandardNormal.sample(rng),
        StandardNormal.sample(rng),
        StandardNormal.sample(rng),
    )
}

fn uniform3(rng: &mut ChaCha8Rng, range: [f64; 3]) -> Vector3<f64> {
    Vector3::new(
        rng.gen_range(-1.0..=1.0) * range[0],
        rng.gen_range(-1.0..=1.0) * range[1],
        rng.gen_range(-1.0..=1.0) * range[2],
    )
}

fn scale_matrix(rng: &mut ChaCha8Rng, scale: f64, misalign_deg: f64) -> Matrix3<f64> {
    let m = misalign_deg.to_radians();
    let mut s = Matrix3::identity();
    for i in 0..3 {
        for j in 0..3 {
            s[(i, j)] += if i == j {
                rng.gen_range(-1.0..=1.0) * scale
            } else {
                rng.gen_range(-1.0..=1.0) * m
            };
        }
    }
    s
}

/// The constant errors drawn for one run (reported in the sidecar).
#[derive(Debug, Clone, Serialize)]
pub struct DrawnErrors {
    /// Gyro bias, rad/s.
    pub gyro_bias_rad_s: [f64; 3],
    /// Accelerometer bias, m/s².
    pub accel_bias_m_s2: [f64; 3],
    /// Gyro scale/misalignment matrix, rows.
    pub gyro_scale: [[f64; 3]; 3],
    /// Accelerometer scale/misalignment matrix, rows.
    pub accel_scale: [[f64; 3]; 3],
}

/// One output sample of the sensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorOutput {
    /// Gyro: rad/s (SI) or raw units (with a calibration truth).
    pub gyro: Vector3<f64>,
    /// Accelerometer: m/s² (SI) or raw units.
    pub accel: Vector3<f64>,
}

/// The sensor during one run.
#[derive(Debug, Clone)]
pub struct Sensor {
    profile: SensorProfile,
    dt_s: f64,
    rng: ChaCha8Rng,
    gyro_scale: Matrix3<f64>,
    accel_scale: Matrix3<f64>,
    gyro_bias: Vector3<f64>,
    accel_bias: Vector3<f64>,
    gyro_bank: FlickerBank,
    accel_bank: FlickerBank,
    gyro_rw: Vector3<f64>,
    g_sensitivity: f64,
    calibration: Option<Calibration>,
    lpf: Option<(f64, SensorOutput)>,
    /// The temperature behaviour (with the temperature sensor's own noise source) and the die's
    /// true temperature now, °C.
    thermal: Option<(ThermalErrors, ChaCha8Rng)>,
    temperature_c: f64,
}

impl Sensor {
    /// A sensor with `profile` sampled at `rate_hz`, its constant errors drawn from `seed`.
    /// With `calibration_truth`, outputs are raw through that profile's K, R and offsets and no
    /// random constant error is drawn; `g_sensitivity` then decides whether the gyro's
    /// acceleration sensitivity stays on.
    pub fn new(
        profile: SensorProfile,
        rate_hz: f64,
        seed: u64,
        calibration_truth: Option<Calibration>,
        g_sensitivity: bool,
    ) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x004d_5055_3630_3530);
        let dt_s = 1.0 / rate_hz;
        let g = &profile.gyroscope;
        let a = &profile.accelerometer;
        let exact = calibration_truth.is_some();
        let (gyro_scale, accel_scale, gyro_bias, accel_bias) = if exact {
            (
                Matrix3::identity(),
                Matrix3::identity(),
                Vector3::zeros(),
                Vector3::zeros(),
            )
        } else {
            (
                scale_matrix(&mut rng, g.scale_error_range, g.misalignment_range_deg),
                scale_matrix(&mut rng, a.scale_error_range, a.misalignment_range_deg),
                uniform3(&mut rng, [g.bias_range_deg_s.to_radians(); 3]),
                uniform3(&mut rng, a.bias_range_mg.map(|v| v * 1e-3 * G)),
            )
        };
        let gyro_bank = FlickerBank::new(g.bias_instability_deg_s.to_radians(), dt_s, &mut rng);
        let accel_bank = FlickerBank::new(a.bias_instability_ug * 1e-6 * G, dt_s, &mut rng);
        let g_sensitivity = if exact && !g_sensitivity {
            0.0
        } else {
            g.g_sensitivity_deg_s_per_g.to_radians() / G
        };
        Self {
            profile,
            dt_s,
            rng,
            gyro_scale,
            accel_scale,
            gyro_bias,
            accel_bias,
            gyro_bank,
            accel_bank,
            gyro_rw: Vector3::zeros(),
            g_sensitivity,
            calibration: calibration_truth,
            lpf: None,
            thermal: None,
            temperature_c: crate::thermal::REFERENCE_C,
        }
    }

    /// The same sensor with a temperature behaviour: its offsets, sensitivity and zero rate then
    /// follow [`Sensor::set_temperature`], and [`Sensor::read_temperature_c`] reads the die.
    pub fn with_thermal(mut self, errors: ThermalErrors, seed: u64) -> Self {
        self.thermal = Some((
            errors,
            ChaCha8Rng::seed_from_u64(seed ^ 0x0054_454d_505f_4f55),
        ));
        self
    }

    /// The temperature behaviour, if the sensor has one.
    pub fn thermal(&self) -> Option<&ThermalErrors> {
        self.thermal.as_ref().map(|(t, _)| t)
    }

    /// The die's true temperature for the next samples, °C.
    pub fn set_temperature(&mut self, temp_c: f64) {
        self.temperature_c = temp_c;
    }

    /// What the temperature sensor reads now, °C (`None` without a temperature behaviour).
    pub fn read_temperature_c(&mut self) -> Option<f64> {
        let t = self.temperature_c;
        self.thermal.as_mut().map(|(e, rng)| e.read_c(t, rng))
    }

    /// The constant errors of this run.
    pub fn drawn(&self) -> DrawnErrors {
        DrawnErrors {
            gyro_bias_rad_s: self.gyro_bias.into(),
            accel_bias_m_s2: self.accel_bias.into(),
            gyro_scale: matrix_rows(&self.gyro_scale),
            accel_scale: matrix_rows(&self.accel_scale),
        }
    }

    /// The profile.
    pub fn profile(&self) -> &SensorProfile {
        &self.profile
    }

    /// Least significant bit and full scale of (gyro rad/s, accel m/s²).
    pub fn lsb_and_full_scale(&self) -> ((f64, f64), (f64, f64)) {
        let gfs = self.profile.gyroscope.full_scale_deg_s.to_radians();
        let afs = self.profile.accelerometer.full_scale_g * G;
        ((gfs / 32768.0, gfs), (afs / 32768.0, afs))
    }

    /// One sample from the true mean rate over the interval (rad/s) and the true specific force
    /// (m/s²).
    pub fn sample(
        &mut self,
        true_gyro_rad_s: &Vector3<f64>,
        true_accel_m_s2: &Vector3<f64>,
    ) -> SensorOutput {
        let p = &self.profile;
        let sq = self.dt_s.sqrt();
        let gn = p.gyroscope.noise_density_deg_s_rt_hz.to_radians() / sq;
        let an = p.accelerometer.noise_density_ug_rt_hz * 1e-6 * G / sq;
        let rw = p.gyroscope.rate_random_walk_deg_s_rt_s.to_radians() * sq;
        if rw > 0.0 {
            self.gyro_rw += gauss3(&mut self.rng) * rw;
        }
        let gyro_inst = self.gyro_bank.step(&mut self.rng);
        let accel_inst = self.accel_bank.step(&mut self.rng);
        let mut gyro = self.gyro_scale * true_gyro_rad_s
            + self.gyro_bias
            + gyro_inst
            + self.gyro_rw
            + true_accel_m_s2 * self.g_sensitivity;
        let mut sensed = self.accel_scale * true_accel_m_s2;
        if let Some((t, _)) = &self.thermal {
            gyro += t.gyro_offset_at(self.temperature_c);
            sensed.component_mul_assign(&t.accel_scale_at(self.temperature_c));
        }
        let mut accel = sensed + self.accel_bias + accel_inst;
        if let Some((t, _)) = &self.thermal {
            accel += t.accel_offset_at(self.temperature_c);
        }
        if gn > 0.0 {
            gyro += gauss3(&mut self.rng) * gn;
        }
        if an > 0.0 {
            accel += gauss3(&mut self.rng) * an;
        }
        let mut out = SensorOutput { gyro, accel };
        if p.output.dlpf_hz > 0.0 {
            let alpha = 1.0 - (-2.0 * std::f64::consts::PI * p.output.dlpf_hz * self.dt_s).exp();
            let (_, prev) = self.lpf.get_or_insert((alpha, out));
            prev.gyro += (out.gyro - prev.gyro) * alpha;
            prev.accel += (out.accel - prev.accel) * alpha;
            out = *prev;
        }
        let ((mut g_lsb, _), (mut a_lsb, _)) = self.lsb_and_full_scale();
        if !p.output.quantise {
            (g_lsb, a_lsb) = (0.0, 0.0);
        }
        match &self.calibration {
            None => SensorOutput {
                gyro: quantise(&out.gyro, &[g_lsb; 3]),
                accel: quantise(&out.accel, &[a_lsb; 3]),
            },
            Some(cal) => {
                let raw_g = cal.gyroscope.raw_from_true(&out.gyro);
                let raw_a = cal.accelerometer.raw_from_true(&out.accel);
                // The chip's LSB lives in the raw axes: map it through each row of the matrix.
                let row_norm = |m: &Matrix3<f64>, i: usize| m.row(i).norm();
                let kg = cal.gyroscope.scale();
                let ka = cal.accelerometer.scale();
                let gl = [0, 1, 2].map(|i| g_lsb * row_norm(kg, i));
                let al = [0, 1, 2].map(|i| a_lsb * row_norm(ka, i));
                let go = cal.gyroscope.offset();
                let ao = cal.accelerometer.offset();
                SensorOutput {
                    gyro: quantise(&(raw_g - go), &gl) + go,
                    accel: quantise(&(raw_a - ao), &al) + ao,
                }
            }
        }
    }
}

/// Round to the LSB grid and clamp to the 16-bit range (−FS … +FS − 1 LSB); an LSB of 0 means
/// no quantisation and no saturation.
fn quantise(v: &Vector3<f64>, lsb: &[f64; 3]) -> Vector3<f64> {
    Vector3::from_fn(|i, _| {
        if lsb[i] <= 0.0 {
            return v[i];
        }
        (v[i] / lsb[i]).round().clamp(-32768.0, 32767.0) * lsb[i]
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_profiles_load_and_bad_values_are_named() {
        for n in SENSOR_NAMES {
            assert!(SensorProfile::builtin(n).is_some(), "{n}");
        }
        let text = include_str!("../../../profiles/sensor-mpu6050.toml")
            .replace("full_scale_g = 2.0", "full_scale_g = 3.0");
        let e = SensorProfile::parse(&text, "x.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("x.toml") && e.contains("accelerometer.full_scale_g"),
            "{e}"
        );
        let text = include_str!("../../../profiles/sensor-mpu6050.toml").replace(
            "noise_density_ug_rt_hz = 400.0",
            "noise_density_ug_rt_hz = -1",
        );
        let e = SensorProfile::parse(&text, "y.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("accelerometer.noise_density_ug_rt_hz"), "{e}");
        let e = SensorProfile::parse("name = 1", "z.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("z.toml"), "{e}");
    }

    #[test]
    fn bank_gives_the_configured_allan_floor() {
        let mut p = SensorProfile::ideal();
        p.gyroscope.bias_instability_deg_s = 0.01;
        let rate = 10.0;
        let mut s = Sensor::new(p, rate, 11, None, false);
        let y: Vec<f64> = (0..300_000)
            .map(|_| {
                s.sample(&Vector3::zeros(), &Vector3::zeros())
                    .gyro
                    .x
                    .to_degrees()
            })
            .collect();
        let c = crate::allan::allan_deviation(&y, 1.0 / rate, 5);
        let plateau: Vec<f64> = c
            .tau_s
            .iter()
            .zip(&c.adev)
            .filter(|(t, _)| (10.0..=1000.0).contains(*t))
            .map(|(_, a)| *a)
            .collect();
        let mean = plateau.iter().sum::<f64>() / plateau.len() as f64;
        assert!((mean / (0.664 * 0.01) - 1.0).abs() < 0.25, "plateau {mean}");
    }

    #[test]
    fn ideal_sensor_passes_the_truth_within_an_lsb() {
        let mut s = Sensor::new(SensorProfile::ideal(), 100.0, 1, None, false);
        let w = Vector3::new(0.1, -0.2, 0.3);
        let f = Vector3::new(1.0, -2.0, 9.0);
        let o = s.sample(&w, &f);
        assert_eq!(o.gyro, w);
        assert_eq!(o.accel, f);
    }

    #[test]
    fn saturation_clamps_at_full_scale() {
        let p = SensorProfile::builtin("mpu6050-calibrated").unwrap();
        let mut s = Sensor::new(p, 100.0, 1, None, false);
        let o = s.sample(&Vector3::new(10.0, 0.0, 0.0), &Vector3::new(50.0, 0.0, 9.8));
        assert!(o.gyro.x <= 250f64.to_radians() && o.gyro.x > 249f64.to_radians());
        assert!(o.accel.x <= 2.0 * G && o.accel.x > 1.99 * G);
    }

    #[test]
    fn calibration_truth_output_recovers_the_truth_through_eqs_1_2() {
        let cal = Calibration::seed_kpi_2020();
        let mut s = Sensor::new(SensorProfile::ideal(), 100.0, 1, Some(cal), false);
        let w = Vector3::new(0.5, -0.2, 0.1);
        let f = Vector3::new(0.3, 9.0, -2.0);
        let o = s.sample(&w, &f);
        let back = cal.apply(&o.gyro, &o.accel);
        assert!(
            (back.gyro_rad_s - w).amax() < 1e-14,
            "{:?}",
            back.gyro_rad_s - w
        );
        assert!((back.accel_m_s2 - f).amax() < 1e-13);
    }
}

#[cfg(test)]
mod realism {
    use super::*;
    use crate::allan::{allan_deviation, noise_terms};

    /// One hour at rest through the datasheet profile: the Allan deviation gives back the noise
    /// densities within 10 % and the bias instabilities within a factor 1.5.
    #[test]
    fn allan_of_a_simulated_hour_gives_back_the_profile() {
        let p = SensorProfile::builtin("mpu6050").unwrap();
        let rate = 100.0;
        let mut s = Sensor::new(p.clone(), rate, 3, None, false);
        let f = Vector3::new(0.0, 0.0, G);
        let mut cols: [Vec<f64>; 6] = Default::default();
        for _ in 0..360_000 {
            let o = s.sample(&Vector3::zeros(), &f);
            for i in 0..3 {
                cols[i].push(o.gyro[i].to_degrees());
                cols[3 + i].push(o.accel[i] / G * 1e6);
            }
        }
        for (i, y) in cols.iter().enumerate() {
            let t = noise_terms(&allan_deviation(y, 1.0 / rate, 10)).unwrap();
            let (nd, bi) = if i < 3 {
                (
                    p.gyroscope.noise_density_deg_s_rt_hz,
                    p.gyroscope.bias_instability_deg_s,
                )
            } else {
                (
                    p.accelerometer.noise_density_ug_rt_hz,
                    p.accelerometer.bias_instability_ug,
                )
            };
            assert!(
                (t.noise_density / nd - 1.0).abs() < 0.10,
                "axis {i}: N = {} vs {nd}",
                t.noise_density
            );
            let ratio = t.bias_instability / bi;
            assert!(
                (1.0 / 1.5..1.5).contains(&ratio),
                "axis {i}: B = {} vs {bi}",
                t.bias_instability
            );
        }
    }
}

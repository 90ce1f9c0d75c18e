//! Temperature: how it runs during a recording, and what it does to an MPU6050.
//!
//! The datasheet (PS-MPU-6000A rev 3.4) bounds the effects over the operating range: the
//! accelerometer's zero-g level changes by ±35 mg on X and Y and ±60 mg on Z over 0–70 °C, its
//! sensitivity by ±0.02 %/°C, the gyro's zero-rate output by ±20 °/s over −40…85 °C (a limit
//! far beyond a typical part, whose zero rate moves by a few hundredths of °/s per °C). A drawn
//! sensor gets smooth curves inside those limits: each offset a cubic in the temperature,
//! `Σ c_k (T − T_ref)^k`, with `T_ref` = [`REFERENCE_C`], where the calibration is taken.
use inclino_core::nalgebra::Vector3;
use inclino_core::STANDARD_GRAVITY_M_S2 as G;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::Serialize;

/// The temperature the sensor's calibration (and every drawn curve's zero) refers to, °C.
pub const REFERENCE_C: f64 = 25.0;

/// The die temperature's output scale (TEMP_OUT = 340 LSB/°C).
pub const TEMP_LSB_PER_C: f64 = 340.0;

/// How the die temperature runs during a recording.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TemperatureProfile {
    /// Constant, °C.
    Constant(f64),
    /// A cold start: from `from_c` towards `to_c` with time constant `tau_s` (a car parked in the
    /// cold, its cab heating up; a sensor warming itself after power-on).
    ColdStart {
        /// Start, °C.
        from_c: f64,
        /// Where it settles, °C.
        to_c: f64,
        /// Time constant, s.
        tau_s: f64,
    },
    /// A heater cycling: a triangle wave about `mean_c`.
    Heater {
        /// Mean, °C.
        mean_c: f64,
        /// Half the swing, °C.
        amplitude_c: f64,
        /// Period, s.
        period_s: f64,
    },
}

/// The names `--temperature` takes.
pub const TEMPERATURE_PROFILES: [&str; 4] = ["constant", "cold-start", "warm-up", "heater"];

impl TemperatureProfile {
    /// A named profile: `constant` (25 °C), `cold-start` (10 → 40 °C, τ 10 min: 95 % there after
    /// 30 min), `warm-up` (10 → 45 °C, τ 8 min, a calibration recording) or `heater` (25 ± 8 °C,
    /// a 10-minute cycle).
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "constant" => Self::Constant(REFERENCE_C),
            "cold-start" => Self::ColdStart {
                from_c: 10.0,
                to_c: 40.0,
                tau_s: 600.0,
            },
            "warm-up" => Self::ColdStart {
                from_c: 10.0,
                to_c: 45.0,
                tau_s: 480.0,
            },
            "heater" => Self::Heater {
                mean_c: REFERENCE_C,
                amplitude_c: 8.0,
                period_s: 600.0,
            },
            _ => return None,
        })
    }

    /// The true die temperature `t_s` after the start, °C.
    pub fn temperature_c(&self, t_s: f64) -> f64 {
        match *self {
            Self::Constant(c) => c,
            Self::ColdStart {
                from_c,
                to_c,
                tau_s,
            } => to_c + (from_c - to_c) * (-t_s.max(0.0) / tau_s).exp(),
            Self::Heater {
                mean_c,
                amplitude_c,
                period_s,
            } => {
                let phase = (t_s / period_s).rem_euclid(1.0);
                let tri = if phase < 0.5 {
                    4.0 * phase - 1.0
                } else {
                    3.0 - 4.0 * phase
                };
                mean_c + amplitude_c * tri
            }
        }
    }
}

/// One sensor's drawn temperature behaviour (the truth a thermal calibration should find).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ThermalErrors {
    /// The temperature every curve is zero at, °C.
    pub reference_c: f64,
    /// Accelerometer offset change per axis: `[c1, c2, c3]` in m/s² per °C, °C², °C³.
    pub accel_offset: [[f64; 3]; 3],
    /// Accelerometer sensitivity change per axis, fraction per °C.
    pub accel_scale_per_c: [f64; 3],
    /// Gyro zero-rate change per axis: `[c1, c2, c3]` in rad/s per °C, °C², °C³.
    pub gyro_offset: [[f64; 3]; 3],
    /// The temperature sensor's own offset, °C.
    pub sensor_offset_c: f64,
    /// Its noise, 1σ, °C.
    pub sensor_noise_c: f64,
}

/// The curve `Σ c_k x^k` (no constant term).
pub fn cubic(c: &[f64; 3], x: f64) -> f64 {
    x * (c[0] + x * (c[1] + x * c[2]))
}

/// Coefficients of a cubic whose change over ±`half_span` of its zero stays within ±`limit`:
/// the linear part takes up to 60 %, the square 25 %, the cube 15 %.
fn draw_cubic(rng: &mut ChaCha8Rng, limit: f64, half_span: f64) -> [f64; 3] {
    let mut u = |share: f64, k: i32| rng.gen_range(-1.0..=1.0) * share * limit / half_span.powi(k);
    [u(0.6, 1), u(0.25, 2), u(0.15, 3)]
}

impl ThermalErrors {
    /// A sensor drawn within the datasheet's limits over 0–70 °C (the gyro's zero rate within
    /// ±1 °/s over that range, a typical part's), from `seed`.
    pub fn draw(seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x7e4d_7e4d_0000_0340);
        // Over 0–70 °C the reference (25 °C) is at most 45 °C from either end.
        let span = 45.0;
        let mg = 1e-3 * G;
        let accel_offset =
            [35.0 * mg, 35.0 * mg, 60.0 * mg].map(|l| draw_cubic(&mut rng, l / 2.0, span));
        let accel_scale_per_c = [0; 3].map(|_| rng.gen_range(-2e-4..=2e-4));
        let gyro_offset = [0; 3].map(|_| draw_cubic(&mut rng, 1f64.to_radians(), span));
        Self {
            reference_c: REFERENCE_C,
            accel_offset,
            accel_scale_per_c,
            gyro_offset,
            sensor_offset_c: rng.gen_range(-1.0..=1.0),
            sensor_noise_c: 0.05,
        }
    }

    /// The accelerometer's offset change at `temp_c`, m/s².
    pub fn accel_offset_at(&self, temp_c: f64) -> Vector3<f64> {
        let x = temp_c - self.reference_c;
        Vector3::from_fn(|i, _| cubic(&self.accel_offset[i], x))
    }

    /// The accelerometer's sensitivity at `temp_c` (1 at the reference), per axis.
    pub fn accel_scale_at(&self, temp_c: f64) -> Vector3<f64> {
        let x = temp_c - self.reference_c;
        Vector3::from_fn(|i, _| 1.0 + self.accel_scale_per_c[i] * x)
    }

    /// The gyro's zero-rate change at `temp_c`, rad/s.
    pub fn gyro_offset_at(&self, temp_c: f64) -> Vector3<f64> {
        let x = temp_c - self.reference_c;
        Vector3::from_fn(|i, _| cubic(&self.gyro_offset[i], x))
    }

    /// What the temperature sensor reads at the true `temp_c`: its offset, its noise, and the
    /// 1/340 °C step of TEMP_OUT.
    pub fn read_c(&self, temp_c: f64, rng: &mut ChaCha8Rng) -> f64 {
        let noise: f64 = StandardNormal.sample(rng);
        let c = temp_c + self.sensor_offset_c + self.sensor_noise_c * noise;
        (c * TEMP_LSB_PER_C).round() / TEMP_LSB_PER_C
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drawn_curves_stay_within_the_datasheet_limits() {
        let mg = 1e-3 * G;
        for seed in 0..200 {
            let t = ThermalErrors::draw(seed);
            for k in 0..=70 {
                let c = f64::from(k);
                let a = t.accel_offset_at(c);
                assert!(a.x.abs() <= 35.0 * mg && a.y.abs() <= 35.0 * mg && a.z.abs() <= 60.0 * mg);
                assert!(t.gyro_offset_at(c).abs().max() <= 1f64.to_radians());
                assert!((t.accel_scale_at(c) - Vector3::repeat(1.0)).abs().max() <= 2e-4 * 45.0);
            }
            assert_eq!(t.accel_offset_at(REFERENCE_C), Vector3::zeros());
        }
    }

    #[test]
    fn the_profiles_run_as_named() {
        let cold = TemperatureProfile::from_name("cold-start").unwrap();
        assert_eq!(cold.temperature_c(0.0), 10.0);
        assert!((cold.temperature_c(1800.0) - 40.0).abs() < 1.6);
        let heater = TemperatureProfile::from_name("heater").unwrap();
        assert!((heater.temperature_c(0.0) - 17.0).abs() < 1e-9);
        assert!((heater.temperature_c(300.0) - 33.0).abs() < 1e-9);
        assert_eq!(TemperatureProfile::from_name("sauna"), None);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let t = ThermalErrors::draw(3);
        let r = t.read_c(20.0, &mut rng);
        assert!((r - 20.0 - t.sensor_offset_c).abs() < 0.3);
        let lsb = r * TEMP_LSB_PER_C;
        assert!((lsb - lsb.round()).abs() < 1e-6, "{lsb}");
    }
}

//! Named scenarios: a trajectory built from a name and options.
use inclino_core::nalgebra::{UnitQuaternion, Vector3};
use inclino_core::rotation::quaternion_from_dcm;

use crate::coning::Coning;
use crate::road::{RoadDrive, RoadParams, ROAD_VARIANTS};
use crate::sensor::{Sensor, SensorOutput};
use crate::thermal::TemperatureProfile;
use crate::trajectory::{
    ConingTrajectory, Positions, StaticTable, Trajectory, Turntable, Vehicle, VehicleParams,
    VEHICLE_VARIANTS,
};

/// Every scenario name.
pub const SCENARIO_NAMES: [&str; 10] = [
    "static",
    "vehicle",
    "vehicle-gentle",
    "vehicle-rough",
    "town",
    "hills",
    "highway",
    "turntable",
    "positions",
    "coning",
];

/// Options of the scenarios (each uses the ones that concern it).
#[derive(Debug, Clone)]
pub struct ScenarioOptions {
    /// Length, s; `None`: the scenario's default.
    pub duration_s: Option<f64>,
    /// Seed of the random drive / poses.
    pub seed: u64,
    /// Static: table roll and pitch, degrees.
    pub static_roll_pitch_deg: (f64, f64),
    /// Turntable: body axis (0, 1, 2) and rate, °/s.
    pub turntable: (usize, f64),
    /// Positions: `None` for the six-position set, or the number of random poses.
    pub poses: Option<usize>,
    /// Positions: hold and move times, s.
    pub hold_move_s: (f64, f64),
    /// Coning: half-angle, degrees, and frequency, Hz.
    pub coning: (f64, f64),
    /// Road drives (`town`, `highway`): the speed at the start, m/s (`None`: the variant's).
    pub start_speed_m_s: Option<f64>,
    /// Road drives: the sensor's mount in the car (roll, pitch, yaw), degrees; the truth is the
    /// sensor's attitude.
    pub road_mount_deg: [f64; 3],
    /// Road drives: parameters of the road model changed by name (see [`crate::road::ROAD_PARAMS`]).
    pub road_params: Vec<(String, f64)>,
}

impl Default for ScenarioOptions {
    fn default() -> Self {
        Self {
            duration_s: None,
            seed: 1,
            static_roll_pitch_deg: (-0.2, 0.3),
            turntable: (2, 90.0),
            poses: None,
            hold_move_s: (5.0, 3.0),
            coning: (5.0, 1.0),
            start_speed_m_s: None,
            road_mount_deg: [0.0; 3],
            road_params: Vec::new(),
        }
    }
}

/// Why a scenario could not be built.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// Unknown name.
    #[error("unknown scenario `{0}`; valid scenarios: {names}", names = SCENARIO_NAMES.join(", "))]
    Unknown(String),
    /// Bad option.
    #[error("{0}")]
    Bad(String),
}

/// Build a scenario.
pub fn build(name: &str, o: &ScenarioOptions) -> Result<Box<dyn Trajectory>, ScenarioError> {
    if let Some(d) = o.duration_s {
        if !(d.is_finite() && d > 0.0) {
            return Err(ScenarioError::Bad(format!(
                "--duration must be a positive number of seconds, got {d}"
            )));
        }
    }
    if !o.road_params.is_empty() && !ROAD_VARIANTS.contains(&name) {
        return Err(ScenarioError::Bad(format!(
            "--road is an option of the road drives ({}), not of `{name}`",
            ROAD_VARIANTS.join(", ")
        )));
    }
    Ok(match name {
        "static" => Box::new(StaticTable {
            duration_s: o.duration_s.unwrap_or(600.0),
            roll_deg: o.static_roll_pitch_deg.0,
            pitch_deg: o.static_roll_pitch_deg.1,
        }),
        v if VEHICLE_VARIANTS.contains(&v) => {
            let mut p =
                VehicleParams::variant(v).ok_or_else(|| ScenarioError::Unknown(v.into()))?;
            if let Some(d) = o.duration_s {
                if !(60.0..=36_000.0).contains(&d) {
                    return Err(ScenarioError::Bad(format!(
                        "a vehicle drive needs 60 s ≤ --duration ≤ 36000 s, got {d}"
                    )));
                }
                p.duration_s = d;
            }
            Box::new(Vehicle::new(p, o.seed))
        }
        r if ROAD_VARIANTS.contains(&r) => {
            let mut p = RoadParams::variant(r).ok_or_else(|| ScenarioError::Unknown(r.into()))?;
            if let Some(d) = o.duration_s {
                if !(60.0..=3600.0).contains(&d) {
                    return Err(ScenarioError::Bad(format!(
                        "a road drive needs 60 s ≤ --duration ≤ 3600 s, got {d}"
                    )));
                }
                p.duration_s = d;
            }
            if let Some(v) = o.start_speed_m_s {
                if !(0.0..=40.0).contains(&v) {
                    return Err(ScenarioError::Bad(format!(
                        "the start speed must be within 0–40 m/s, got {v}"
                    )));
                }
                p.start_speed_m_s = v;
            }
            if o.road_mount_deg
                .iter()
                .any(|a| !(a.is_finite() && a.abs() <= 45.0))
            {
                return Err(ScenarioError::Bad(format!(
                    "mount angles must be within ±45°, got {:?}",
                    o.road_mount_deg
                )));
            }
            p.mount_deg = o.road_mount_deg;
            for (name, value) in &o.road_params {
                p.set(name, *value).map_err(ScenarioError::Bad)?;
            }
            Box::new(RoadDrive::new(p, o.seed))
        }
        "turntable" => {
            let (axis, rate) = o.turntable;
            if !rate.is_finite() || rate == 0.0 || rate.abs() > 2000.0 {
                return Err(ScenarioError::Bad(format!(
                    "--rate-deg-s must be a non-zero rate within ±2000 °/s, got {rate}"
                )));
            }
            let d = o.duration_s.unwrap_or(40.0);
            if d < 14.0 {
                return Err(ScenarioError::Bad(format!(
                    "a turntable run needs --duration ≥ 14 s (5 s rests, 1 s ramps), got {d}"
                )));
            }
            Box::new(Turntable {
                axis: axis.min(2),
                rate_deg_s: rate,
                duration_s: d,
                rest_s: 5.0,
                ramp_s: 1.0,
            })
        }
        "positions" => {
            if let Some(n) = o.poses {
                if n < 2 {
                    return Err(ScenarioError::Bad(format!(
                        "--poses needs at least 2 poses, got {n}"
                    )));
                }
            }
            let (hold, mv) = o.hold_move_s;
            Box::new(Positions::new(o.poses, o.seed, hold, mv))
        }
        "coning" => {
            let (a, f) = o.coning;
            if !(a > 0.0 && a < 90.0 && f.is_finite() && f > 0.0) {
                return Err(ScenarioError::Bad(format!(
                    "coning needs 0 < half-angle < 90° and a positive frequency, got {a}°, {f} Hz"
                )));
            }
            Box::new(ConingTrajectory {
                coning: Coning::new(a.to_radians(), f),
                duration_s: o.duration_s.unwrap_or(60.0),
            })
        }
        other => return Err(ScenarioError::Unknown(other.into())),
    })
}

/// Refuse a run of `tr` at `rate_hz` beyond `most` samples; `holds` says what the limit protects
/// (memory, the disk), for the message.
pub fn refuse_more_samples_than(
    tr: &dyn Trajectory,
    rate_hz: f64,
    most: f64,
    holds: &str,
) -> Result<(), ScenarioError> {
    let samples = tr.duration_s() * rate_hz;
    if samples > most {
        return Err(ScenarioError::Bad(format!(
            "{} s at {rate_hz} Hz is {samples:.3e} samples: at most {most:.0e} ({holds}); shorten --duration or lower --rate",
            tr.duration_s()
        )));
    }
    Ok(())
}

/// One simulated sample.
#[derive(Debug, Clone, Copy)]
pub struct SimSample {
    /// Sample index.
    pub index: u64,
    /// Time, s.
    pub t_s: f64,
    /// What the sensor output.
    pub output: SensorOutput,
    /// True attitude, body → level.
    pub truth: UnitQuaternion<f64>,
    /// True specific force, m/s².
    pub true_accel_m_s2: Vector3<f64>,
    /// True mean rate over the sample interval, rad/s.
    pub true_gyro_rad_s: Vector3<f64>,
    /// Speed along body X, m/s (vehicles).
    pub speed_m_s: Option<f64>,
    /// Exact angle increment over the sample interval, rad (coning).
    pub increment_rad: Option<Vector3<f64>>,
    /// What the die's temperature sensor read, °C (a sensor with a temperature behaviour).
    pub temp_c: Option<f64>,
}

/// Sample `tr` at `rate_hz` through `sensor`: the gyro sees the mean rate over each sample
/// interval (the exact increment divided by the interval: what a rate output with an anti-alias
/// filter reports, and what makes one exponential step per sample exact but for coning), the
/// accelerometer the specific force at the sample instant.
pub fn simulate<E>(
    tr: &dyn Trajectory,
    sensor: &mut Sensor,
    rate_hz: f64,
    sink: impl FnMut(&SimSample) -> Result<(), E>,
) -> Result<u64, E> {
    simulate_with_temperature(tr, sensor, rate_hz, None, sink)
}

/// [`simulate`] with the die's temperature running as `temperature` says (the sensor's
/// temperature behaviour, if it has one, then acts, and each sample carries what the
/// temperature sensor read).
pub fn simulate_with_temperature<E>(
    tr: &dyn Trajectory,
    sensor: &mut Sensor,
    rate_hz: f64,
    temperature: Option<&TemperatureProfile>,
    mut sink: impl FnMut(&SimSample) -> Result<(), E>,
) -> Result<u64, E> {
    let h = 1.0 / rate_hz;
    let n = (tr.duration_s() * rate_hz + 1e-9).floor() as u64;
    for k in 0..=n {
        let t = k as f64 * h;
        let s = tr.state(t);
        let inc = tr.increment(t - h, t);
        let mean_rate = inc / h;
        if let Some(p) = temperature {
            sensor.set_temperature(p.temperature_c(t));
        }
        let output = sensor.sample(&mean_rate, &s.accel_m_s2);
        let temp_c = temperature.and_then(|_| sensor.read_temperature_c());
        sink(&SimSample {
            index: k,
            t_s: t,
            output,
            truth: quaternion_from_dcm(&s.c_level_from_body),
            true_accel_m_s2: s.accel_m_s2,
            true_gyro_rad_s: mean_rate,
            speed_m_s: s.speed_m_s,
            increment_rad: tr.exact_increments_column().then_some(inc),
            temp_c,
        })?;
    }
    Ok(n + 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensor::SensorProfile;
    use inclino_core::poisson::{Exponential, PoissonIntegrator};
    use inclino_core::rotation::{dcm_from_quaternion, orthonormalise};

    #[test]
    fn unknown_and_impossible_scenarios_are_refused() {
        let e = build("boat", &ScenarioOptions::default())
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("unknown scenario `boat`") && e.contains("vehicle-rough"),
            "{e}"
        );
        let o = ScenarioOptions {
            duration_s: Some(-3.0),
            ..Default::default()
        };
        assert!(build("static", &o)
            .err()
            .unwrap()
            .to_string()
            .contains("positive"));
        let o = ScenarioOptions {
            turntable: (0, 0.0),
            ..Default::default()
        };
        assert!(build("turntable", &o)
            .err()
            .unwrap()
            .to_string()
            .contains("non-zero"));
    }

    /// The consistency acceptance: with an ideal sensor, one exponential step per sample of the
    /// simulated gyro reproduces the truth over the whole drive at 1 kHz, and the accelerometer
    /// is the true specific force.
    #[test]
    fn ideal_gyro_integrates_to_the_truth_over_the_whole_drive() {
        for (variant, duration_s) in [
            ("vehicle", None),
            ("vehicle-rough", None),
            ("town", Some(90.0)),
            ("hills", Some(90.0)),
            ("highway", Some(60.0)),
        ] {
            let o = ScenarioOptions {
                duration_s,
                ..Default::default()
            };
            let tr = build(variant, &o).unwrap();
            let rate = 1000.0;
            let mut sensor = Sensor::new(SensorProfile::ideal(), rate, 1, None, false);
            let mut c = None;
            let mut worst = 0.0f64;
            let mut integ = Exponential;
            simulate(tr.as_ref(), &mut sensor, rate, |s| -> Result<(), ()> {
                assert_eq!(s.output.accel, s.true_accel_m_s2);
                let cur = match c {
                    None => dcm_from_quaternion(&s.truth),
                    Some(prev) => {
                        let mut next = integ.step(&prev, &s.output.gyro, 1.0 / rate);
                        orthonormalise(&mut next);
                        next
                    }
                };
                let q = inclino_core::rotation::quaternion_from_dcm(&cur);
                worst = worst.max(q.angle_to(&s.truth));
                c = Some(cur);
                Ok(())
            })
            .unwrap();
            assert!(
                worst < 1e-6,
                "{variant}: worst attitude error {worst:e} rad"
            );
        }
    }
}

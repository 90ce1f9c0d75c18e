//! A scenario through the sensor model, and the filters over it.
use anyhow::{bail, Result};
use inclino_core::nalgebra::UnitQuaternion;
use inclino_core::sample_clock::SampleClock;
use inclino_core::{Calibration, Filter, ImuSample};
use inclino_sim::scenario::{
    build, refuse_more_samples_than, simulate_with_temperature, ScenarioOptions, SimSample,
};
use inclino_sim::sensor::{Sensor, SensorProfile};
use inclino_sim::thermal::{TemperatureProfile, ThermalErrors};

/// The simulated sensor of an experiment.
#[derive(Debug, Clone)]
pub struct SimSettings {
    /// Seed of the simulation (drive, sensor errors, noise).
    pub seed: u64,
    /// IMU output rate, Hz (1–100 000).
    pub rate_hz: f64,
    /// Sensor profile: a built-in name or a TOML file.
    pub sensor: String,
}

/// How far a simulation has come: samples done, samples in all.
pub type Progress<'a> = &'a mut dyn FnMut(u64, u64);

/// Simulated samples in SI units with their truth.
pub struct Run {
    /// The samples as the simulated sensor gives them, with the truth.
    pub samples: Vec<SimSample>,
    /// The samples through the calibration the experiment applies.
    pub calibrated: Vec<ImuSample>,
}

/// `scenario` through the sensor of `sim` (with `truth_cal` as its calibration truth, and a
/// temperature behaviour where a `temperature` profile is given), then `apply_cal`.
pub fn simulate_run(
    scenario: &str,
    o: &ScenarioOptions,
    sim: &SimSettings,
    truth_cal: Option<Calibration>,
    apply_cal: Calibration,
    temperature: Option<&TemperatureProfile>,
    progress: Progress<'_>,
) -> Result<Run> {
    if !(1.0..=100_000.0).contains(&sim.rate_hz) {
        bail!(
            "--rate must be between 1 and 100000 Hz, got {}",
            sim.rate_hz
        );
    }
    let tr = build(scenario, o)?;
    // The experiment holds the drive in memory (about 250 bytes a sample).
    refuse_more_samples_than(
        tr.as_ref(),
        sim.rate_hz,
        4e6,
        "an experiment holds them in memory",
    )?;
    let profile = SensorProfile::load(&sim.sensor)?;
    let mut sensor = Sensor::new(profile, sim.rate_hz, sim.seed, truth_cal, false);
    if temperature.is_some() {
        sensor = sensor.with_thermal(ThermalErrors::draw(sim.seed), sim.seed);
    }
    let total = (tr.duration_s() * sim.rate_hz) as u64 + 1;
    let mut samples = Vec::with_capacity(total as usize);
    simulate_with_temperature(
        tr.as_ref(),
        &mut sensor,
        sim.rate_hz,
        temperature,
        |s| -> Result<(), ()> {
            samples.push(*s);
            if s.index % 4096 == 0 {
                progress(s.index, total);
            }
            Ok(())
        },
    )
    .ok();
    progress(total, total);
    let calibrated = samples
        .iter()
        .map(|s| apply_cal.apply_at(&s.output.gyro, &s.output.accel, s.temp_c))
        .collect();
    Ok(Run {
        samples,
        calibrated,
    })
}

/// A thermal calibration of the sensor `sim` draws (its temperature behaviour included), fitted
/// as `inclino calibrate thermal` does on a simulated 40-minute warm-up at rest (10 → 45 °C): the
/// thermal models and the range they were fitted over, °C.
pub fn warm_up_thermal_calibration(
    sim: &SimSettings,
    truth_cal: Option<Calibration>,
    apply_cal: Calibration,
    progress: Progress<'_>,
) -> Result<(Calibration, (f64, f64))> {
    let warm = simulate_run(
        "static",
        &ScenarioOptions {
            duration_s: Some(2400.0),
            seed: sim.seed,
            ..Default::default()
        },
        sim,
        truth_cal,
        apply_cal,
        TemperatureProfile::from_name("warm-up").as_ref(),
        progress,
    )?;
    let mut series = inclino_calib::thermal_fit::ThermalSeries::default();
    for (s, x) in warm.samples.iter().zip(&warm.calibrated) {
        if let Some(t) = s.temp_c {
            series.push(s.t_s, t, &x.gyro_rad_s, &x.accel_m_s2)?;
        }
    }
    let fit = inclino_calib::thermal_fit::fit_thermal(&series.finish().0, 25.0)?;
    Ok((
        fit.calibration(&Calibration::default()),
        (fit.min_c, fit.max_c),
    ))
}

/// `run`'s calibrated samples with `thermal`'s change at each sample's read temperature removed.
pub fn compensate(run: &Run, thermal: &Calibration) -> Vec<ImuSample> {
    run.samples
        .iter()
        .zip(&run.calibrated)
        .map(|(s, x)| thermal.apply_at(&x.gyro_rad_s, &x.accel_m_s2, s.temp_c))
        .collect()
}

/// Where a filter's speed input comes from in an experiment.
#[derive(Debug, Clone, Copy)]
pub enum SpeedFeed {
    /// No speed input.
    None,
    /// The drive's exact, signed speed at every sample.
    Exact,
    /// The fixes of the `i`-th speed source: one value per sample, NaN where nothing arrives
    /// (a [`SpeedSensor`](inclino_sim::speed_sensor::SpeedSensor)'s).
    Source(usize),
}

/// The filter's attitude and its 1σ roll and pitch (rad) at every sample of `run`, fed with
/// `calibrated` (the run's own, or compensated); `fixes` holds each speed source's fixes of this
/// drive.
pub fn run_filter(
    f: &mut dyn Filter,
    run: &Run,
    calibrated: &[ImuSample],
    speed: SpeedFeed,
    fixes: &[Vec<f64>],
) -> Vec<(UnitQuaternion<f64>, (f64, f64))> {
    // The time policy of every log (the simulator's stamps are regular: every step is one).
    let mut clock = SampleClock::default();
    run.samples
        .iter()
        .zip(calibrated)
        .enumerate()
        .map(|(i, (s, x))| {
            let dt = clock.advance(s.t_s).dt_for(f);
            let v = match speed {
                SpeedFeed::None => None,
                SpeedFeed::Exact => s.speed_m_s,
                SpeedFeed::Source(k) => fixes
                    .get(k)
                    .and_then(|v| v.get(i))
                    .copied()
                    .filter(|v| v.is_finite()),
            };
            if let Some(dt) = dt {
                inclino_core::filters::update_with_inputs(f, x, dt, v, s.temp_c);
            }
            let st = f.status();
            (f.attitude(), (st.roll_sigma_rad, st.pitch_sigma_rad))
        })
        .collect()
}

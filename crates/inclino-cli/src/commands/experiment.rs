//! `inclino experiment static|vehicle`: the seed's experiments, reproducible from a seed.
//!
//! Both simulate an MPU6050 that went through the seed's calibration (built-in sensor
//! `mpu6050-calibrated`: what remains is the residual error, see that profile's comments).
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use inclino_core::angles::{wrap_pi, EulerZyx};
use inclino_core::metrics::{inclination_error_rad, ErrorStats};
use inclino_core::nalgebra::UnitQuaternion;
use inclino_core::sample_clock::SampleClock;
use inclino_core::{Filter, ImuSample};
use inclino_plot::{LineChart, Series};
use inclino_sim::scenario::{
    build, refuse_more_samples_than, simulate_with_temperature, ScenarioOptions, SimSample,
};
use inclino_sim::sensor::{Sensor, SensorProfile};
use inclino_sim::speed_sensor::{SpeedSensor, SPEED_SOURCE_NAMES};
use inclino_sim::thermal::{TemperatureProfile, ThermalErrors, TEMPERATURE_PROFILES};
use inclino_sim::trajectory::VEHICLE_VARIANTS;
use serde_json::json;

use crate::filter_choice::{
    gnss_experiment_filters, speed_source_experiment_filters, vehicle_experiment_filters,
    FilterChoice, SpeedInput,
};
use crate::progress;
use inclino_runner::drift_fit::slope_with_ci;
use inclino_runner::scoring::SETTLE_S;

/// `inclino experiment` subcommands.
#[derive(Debug, Subcommand)]
pub enum ExperimentCommand {
    /// The seed's 10-minute static test: drift of pitch and roll on a tilted table.
    Static(StaticArgs),
    /// The moving-vehicle test: accelerometer-only tilt vs the filters on an off-road drive.
    Vehicle(VehicleArgs),
}

/// Arguments of `inclino experiment`.
#[derive(Debug, Args)]
pub struct ExperimentArgs {
    #[command(subcommand)]
    pub command: ExperimentCommand,
}

/// Options common to both experiments.
#[derive(Debug, Clone, Args)]
pub struct Common {
    /// Seed of the simulation.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// IMU output rate, Hz.
    #[arg(
        value_parser = crate::number_arg::finite,
        long,
        default_value_t = 100.0,
        value_name = "HZ",
        allow_negative_numbers = true
    )]
    pub rate: f64,
    /// Sensor profile (built-in name or TOML file).
    #[arg(long, default_value = "mpu6050-calibrated", value_name = "NAME|FILE")]
    pub sensor: String,
    /// Also run this filter setting (a `--filter-config`-style extra row): complementary τ, s.
    #[arg(long, value_name = "SECONDS", value_parser = crate::number_arg::finite, allow_negative_numbers = true)]
    pub tau: Option<f64>,
    /// Also run this filter (an extra row, with `--param` / `--filter-config`; every filter is
    /// already in the table at its defaults).
    #[arg(long, value_name = "NAME")]
    pub filter: Option<String>,
    /// A parameter of `--filter`, `NAME=VALUE` (repeatable; `inclino filters` lists them).
    #[arg(long = "param", value_name = "NAME=VALUE", requires = "filter")]
    pub params: Vec<String>,
    /// `--filter` and its parameters from a TOML file (`filter = "NAME"`, `[params]`).
    #[arg(long, value_name = "FILE.toml")]
    pub filter_config: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Write SVG plots into this folder.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
}

impl Common {
    /// The rows `--tau` and `--filter` (with its parameters) add, checked.
    fn extra_settings(&self) -> Result<Vec<(String, FilterChoice)>> {
        let mut v = Vec::new();
        if let Some(t) = self.tau {
            v.push((
                format!("complementary, tau = {t} s"),
                FilterChoice {
                    tau: Some(t),
                    ..FilterChoice::seed()
                },
            ));
        }
        if self.filter.is_some() || self.filter_config.is_some() {
            let opts = FilterChoice {
                filter: self.filter.clone(),
                params: self.params.clone(),
                filter_config: self.filter_config.clone(),
                ..FilterChoice::default()
            };
            opts.spec()?;
            v.push((opts.label(), opts));
        }
        Ok(v)
    }
}

/// Arguments of `inclino experiment static`.
#[derive(Debug, Args)]
pub struct StaticArgs {
    /// Length of the test, s.
    #[arg(
        value_parser = crate::number_arg::finite,
        long,
        default_value_t = 600.0,
        value_name = "S",
        allow_negative_numbers = true
    )]
    pub duration: f64,
    /// Table roll, degrees.
    #[arg(long, default_value_t = -0.2, value_name = "DEG", allow_negative_numbers = true, value_parser = crate::number_arg::finite)]
    pub roll_deg: f64,
    /// Table pitch, degrees.
    #[arg(
        value_parser = crate::number_arg::finite,
        long,
        default_value_t = 0.3,
        value_name = "DEG",
        allow_negative_numbers = true
    )]
    pub pitch_deg: f64,
    /// Calibration profile applied to the simulated raw sensor (with `--calibration-truth`).
    #[arg(long, value_name = "FILE")]
    pub calibration: Option<PathBuf>,
    /// Simulate a raw sensor with this calibration truth (K, R, offsets), then apply
    /// `--calibration` (or the identity) before the filters.
    #[arg(long, value_name = "FILE")]
    pub calibration_truth: Option<PathBuf>,
    /// The die's temperature through the test (`cold-start`: 10 → 40 °C, τ 10 min; see
    /// `simulate --temperature`): the sensor gets a temperature behaviour, and a row of the
    /// project default runs on samples compensated by a thermal calibration fitted on a
    /// 40-minute warm-up of the same sensor.
    #[arg(long, value_name = "PROFILE", value_parser = clap::builder::PossibleValuesParser::new(TEMPERATURE_PROFILES))]
    pub temperature: Option<String>,
    #[command(flatten)]
    pub common: Common,
}

/// Arguments of `inclino experiment vehicle`.
#[derive(Debug, Args)]
pub struct VehicleArgs {
    /// Drive: vehicle, vehicle-gentle, vehicle-rough (off-road), town, highway (roads: stops,
    /// reversing, side slip, the sensor ahead of the rear axle; highway starts at speed).
    #[arg(long, default_value = "vehicle", value_name = "NAME")]
    pub variant: String,
    /// Length of the drive, s (default 300).
    #[arg(long, value_name = "S", allow_negative_numbers = true, value_parser = crate::number_arg::finite)]
    pub duration: Option<f64>,
    /// Drives to run, `A-B` or `N` (default: --seed): the table then gives the mean RMSE over
    /// the drives, the worst drive's RMSE and the worst error of any.
    #[arg(long, value_name = "A-B")]
    pub seeds: Option<String>,
    /// Road drives: the speed at the start, m/s (a log that begins while driving).
    #[arg(long, value_name = "M_S", allow_negative_numbers = true, value_parser = crate::number_arg::finite)]
    pub start_speed_m_s: Option<f64>,
    /// Road drives: the sensor turned in the car, `ROLL,PITCH[,YAW]` degrees (windscreen:
    /// pitched; floor box: yawed). The truth is the sensor's attitude, which the filters
    /// estimate.
    #[arg(long, value_name = "R,P[,Y]", allow_negative_numbers = true)]
    pub mount_deg: Option<String>,
    /// The die's temperature through the drive (`cold-start`: a cab warming from 10 to 40 °C,
    /// τ 10 min; see `simulate --temperature`): the sensor drifts with it, and a last row runs
    /// the vehicle profile on the samples compensated by a thermal calibration of the same
    /// sensor fitted on a simulated warm-up.
    #[arg(long, value_name = "PROFILE", value_parser = clap::builder::PossibleValuesParser::new(TEMPERATURE_PROFILES))]
    pub temperature: Option<String>,
    #[command(flatten)]
    pub common: Common,
}

/// `A-B` or `N` → the seeds.
fn parse_seeds(text: &str) -> Result<Vec<u64>> {
    let bad =
        || format!("--seeds wants `A-B` or `N` (whole numbers, at most 1000 drives), got `{text}`");
    let (a, b) = match text.split_once('-') {
        Some((a, b)) => (a.trim().parse::<u64>(), b.trim().parse::<u64>()),
        None => (text.trim().parse::<u64>(), text.trim().parse::<u64>()),
    };
    let (a, b) = (a.with_context(bad)?, b.with_context(bad)?);
    if b < a || b - a >= 1000 {
        bail!(bad());
    }
    Ok((a..=b).collect())
}

/// Simulated samples in SI units with their truth.
struct Run {
    samples: Vec<SimSample>,
    calibrated: Vec<ImuSample>,
}

fn simulate_run(
    scenario: &str,
    o: &ScenarioOptions,
    c: &Common,
    truth_cal: Option<inclino_core::Calibration>,
    apply_cal: inclino_core::Calibration,
    temperature: Option<&TemperatureProfile>,
) -> Result<Run> {
    if !(1.0..=100_000.0).contains(&c.rate) {
        bail!("--rate must be between 1 and 100000 Hz, got {}", c.rate);
    }
    let tr = build(scenario, o)?;
    // The experiment holds the drive in memory (about 250 bytes a sample).
    refuse_more_samples_than(
        tr.as_ref(),
        c.rate,
        4e6,
        "an experiment holds them in memory",
    )?;
    let profile = SensorProfile::load(&c.sensor)?;
    let mut sensor = Sensor::new(profile, c.rate, c.seed, truth_cal, false);
    if temperature.is_some() {
        sensor = sensor.with_thermal(ThermalErrors::draw(c.seed), c.seed);
    }
    let mut samples = Vec::with_capacity((tr.duration_s() * c.rate) as usize + 1);
    let pb = progress::bar((tr.duration_s() * c.rate) as u64 + 1, "simulating");
    simulate_with_temperature(
        tr.as_ref(),
        &mut sensor,
        c.rate,
        temperature,
        |s| -> Result<(), ()> {
            samples.push(*s);
            if s.index % 4096 == 0 {
                pb.set_position(s.index);
            }
            Ok(())
        },
    )
    .ok();
    pb.finish_and_clear();
    let calibrated = samples
        .iter()
        .map(|s| apply_cal.apply_at(&s.output.gyro, &s.output.accel, s.temp_c))
        .collect();
    Ok(Run {
        samples,
        calibrated,
    })
}

/// A thermal calibration of the sensor `c` draws (its temperature behaviour included), fitted as
/// `inclino calibrate thermal` does on a simulated 40-minute warm-up at rest (10 → 45 °C): the
/// thermal models and the range they were fitted over, °C.
fn warm_up_thermal_calibration(
    c: &Common,
    truth_cal: Option<inclino_core::Calibration>,
    apply_cal: inclino_core::Calibration,
) -> Result<(inclino_core::Calibration, (f64, f64))> {
    let warm = simulate_run(
        "static",
        &ScenarioOptions {
            duration_s: Some(2400.0),
            seed: c.seed,
            ..Default::default()
        },
        c,
        truth_cal,
        apply_cal,
        TemperatureProfile::from_name("warm-up").as_ref(),
    )?;
    let mut series = inclino_calib::thermal_fit::ThermalSeries::default();
    for (s, x) in warm.samples.iter().zip(&warm.calibrated) {
        if let Some(t) = s.temp_c {
            series.push(s.t_s, t, &x.gyro_rad_s, &x.accel_m_s2)?;
        }
    }
    let fit = inclino_calib::thermal_fit::fit_thermal(&series.finish().0, 25.0)?;
    Ok((
        fit.calibration(&inclino_core::Calibration::default()),
        (fit.min_c, fit.max_c),
    ))
}

/// `run`'s calibrated samples with `thermal`'s change at each sample's read temperature removed.
fn compensate(run: &Run, thermal: &inclino_core::Calibration) -> Vec<ImuSample> {
    run.samples
        .iter()
        .zip(&run.calibrated)
        .map(|(s, x)| thermal.apply_at(&x.gyro_rad_s, &x.accel_m_s2, s.temp_c))
        .collect()
}

/// Where a filter's speed input comes from in an experiment.
#[derive(Clone, Copy)]
enum SpeedFeed {
    /// No speed input.
    None,
    /// The drive's exact, signed speed at every sample.
    Exact,
    /// The fixes of the `i`-th speed source: one value per sample, NaN where nothing arrives
    /// (a [`SpeedSensor`]'s).
    Source(usize),
}

/// The filter's attitude and its 1σ roll and pitch (rad) at every sample of `run`, fed with
/// `calibrated` (the run's own, or compensated); `fixes` holds each speed source's fixes of this
/// drive.
fn run_filter(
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

/// Every `k`-th point, so that a chart holds at most `max`.
fn downsample(points: Vec<(f64, f64)>, max: usize) -> Vec<(f64, f64)> {
    let step = points.len().div_ceil(max).max(1);
    points.into_iter().step_by(step).collect()
}

/// A filter's label and its `(t_s, pitch_deg, roll_deg)` samples.
type AngleTrace = (String, Vec<(f64, f64, f64)>);

/// One chart series per filter from its trace, pitch or roll, thinned to `max` points; gyro-only
/// is left out (it drifts off the chart).
fn filter_angle_series(traces: &[AngleTrace], pitch: bool, max: usize) -> Vec<Series> {
    traces
        .iter()
        .filter(|(label, _)| !label.starts_with("gyro"))
        .map(|(label, tr)| Series {
            name: label.clone(),
            points: downsample(
                tr.iter()
                    .map(|&(t, p, r)| (t, if pitch { p } else { r }))
                    .collect(),
                max,
            ),
        })
        .collect()
}

fn chart(path: &Path, title: &str, y_label: &str, series: Vec<Series>) -> Result<()> {
    LineChart {
        title: title.into(),
        x_label: "time (s)".into(),
        y_label: y_label.into(),
        log_x: false,
        log_y: false,
        markers: false,
        series,
    }
    .write(path, 1000, 600)?;
    Ok(())
}

fn run_static(a: &StaticArgs) -> Result<()> {
    let c = &a.common;
    if !(a.duration.is_finite() && a.duration >= 30.0) {
        bail!("--duration must be at least 30 s, got {}", a.duration);
    }
    let o = ScenarioOptions {
        duration_s: Some(a.duration),
        seed: c.seed,
        static_roll_pitch_deg: (a.roll_deg, a.pitch_deg),
        ..Default::default()
    };
    let truth_cal = match &a.calibration_truth {
        Some(p) => Some(inclino_io::load_profile(p)?),
        None => None,
    };
    let apply_cal = match &a.calibration {
        Some(p) => inclino_io::load_profile(p)?,
        None => inclino_core::Calibration::default(),
    };
    let temperature = a
        .temperature
        .as_deref()
        .and_then(TemperatureProfile::from_name);
    let run = simulate_run("static", &o, c, truth_cal, apply_cal, temperature.as_ref())?;
    let mut settings: Vec<(String, FilterChoice)> = vec![
        ("seed complementary, k = 0.05".into(), FilterChoice::seed()),
        (
            format!(
                "project default ({})",
                FilterChoice::project_default().label()
            ),
            FilterChoice::project_default(),
        ),
        ("gyro-only".into(), FilterChoice::named("gyro-only")),
    ];
    settings.extend(c.extra_settings()?);
    // With a temperature: the project default again on the samples compensated by a thermal
    // calibration of the same sensor, fitted on a 40-minute warm-up recording of it.
    let mut compensated: Option<Vec<ImuSample>> = None;
    if temperature.is_some() {
        let (thermal, (min_c, max_c)) = warm_up_thermal_calibration(c, truth_cal, apply_cal)?;
        compensated = Some(compensate(&run, &thermal));
        settings.push((
            format!(
                "{} + thermal calibration (a warm-up, {min_c:.0}–{max_c:.0} °C)",
                FilterChoice::project_default().label(),
            ),
            FilterChoice::project_default(),
        ));
    }
    let n_plain = settings.len() - usize::from(compensated.is_some());
    let (true_roll, true_pitch) = (a.roll_deg, a.pitch_deg);
    let times: Vec<f64> = run.samples.iter().map(|s| s.t_s).collect();
    let settle = SETTLE_S;
    let idx: Vec<usize> = (0..times.len()).filter(|&i| times[i] >= settle).collect();
    let mut rows = Vec::new();
    let mut angle_series = Vec::new();
    for (k, (label, opts)) in settings.iter().enumerate() {
        let mut f = opts.build()?;
        let input = match &compensated {
            Some(comp) if k >= n_plain => comp,
            _ => &run.calibrated,
        };
        let att = run_filter(f.as_mut(), &run, input, SpeedFeed::None, &[]);
        let angles: Vec<EulerZyx> = att
            .iter()
            .map(|(q, _)| EulerZyx::from_quaternion(q))
            .collect();
        let t: Vec<f64> = idx.iter().map(|&i| times[i]).collect();
        let pitch: Vec<f64> = idx
            .iter()
            .map(|&i| angles[i].pitch_rad.to_degrees())
            .collect();
        let roll: Vec<f64> = idx
            .iter()
            .map(|&i| angles[i].roll_rad.to_degrees())
            .collect();
        let (bp, cip) = slope_with_ci(&t, &pitch);
        let (br, cir) = slope_with_ci(&t, &roll);
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let mut ep = ErrorStats::default();
        let mut er = ErrorStats::default();
        for (p, r) in pitch.iter().zip(&roll) {
            ep.add(p - true_pitch);
            er.add(r - true_roll);
        }
        rows.push(json!({
            "filter": label,
            "pitch_drift_deg": bp * a.duration, "pitch_drift_ci95_deg": cip * a.duration,
            "pitch_drift_rate_deg_s": bp, "pitch_drift_rate_ci95_deg_s": cip,
            "roll_drift_deg": br * a.duration, "roll_drift_ci95_deg": cir * a.duration,
            "roll_drift_rate_deg_s": br, "roll_drift_rate_ci95_deg_s": cir,
            "pitch_mean_deg": mean(&pitch), "roll_mean_deg": mean(&roll),
            "pitch_mean_error_deg": mean(&pitch) - true_pitch, "roll_mean_error_deg": mean(&roll) - true_roll,
            "pitch_rmse_deg": ep.rms(), "roll_rmse_deg": er.rms(),
        }));
        angle_series.push((
            label.clone(),
            t.iter()
                .zip(&pitch)
                .zip(&roll)
                .map(|((&t, &p), &r)| (t, p, r))
                .collect::<Vec<_>>(),
        ));
    }
    if let Some(dir) = &c.plot {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let tt = |i: usize| run.samples[i].t_s;
        let rates: Vec<Series> = ["x", "y", "z"]
            .iter()
            .enumerate()
            .map(|(k, n)| Series {
                name: format!("ω{n}"),
                points: downsample(
                    (0..run.samples.len())
                        .map(|i| (tt(i), run.calibrated[i].gyro_rad_s[k].to_degrees()))
                        .collect(),
                    4000,
                ),
            })
            .collect();
        chart(
            &dir.join("static_rates.svg"),
            "Static test: angular rates (seed fig. 4)",
            "angular rate (°/s)",
            rates,
        )?;
        let accs: Vec<Series> = ["x", "y", "z"]
            .iter()
            .enumerate()
            .map(|(k, n)| Series {
                name: format!("a{n}"),
                points: downsample(
                    (0..run.samples.len())
                        .map(|i| (tt(i), run.calibrated[i].accel_m_s2[k]))
                        .collect(),
                    4000,
                ),
            })
            .collect();
        chart(
            &dir.join("static_accelerations.svg"),
            "Static test: specific force (seed fig. 4)",
            "specific force (m/s²)",
            accs,
        )?;
        for (which, pick) in [("pitch", 2usize), ("roll", 3usize)] {
            let mut series = filter_angle_series(&angle_series, pick == 2, 4000);
            let truth = if pick == 2 { true_pitch } else { true_roll };
            series.push(Series {
                name: "table (truth)".into(),
                points: vec![(settle, truth), (a.duration, truth)],
            });
            chart(
                &dir.join(format!("static_{which}.svg")),
                &format!("Static test: {which} (seed fig. 5)"),
                &format!("{which} (°)"),
                series,
            )?;
        }
    }
    if c.json {
        println!(
            "{}",
            serde_json::to_string_pretty(
                &json!({"duration_s": a.duration, "seed": c.seed, "rate_hz": c.rate, "sensor": c.sensor, "table_roll_deg": true_roll, "table_pitch_deg": true_pitch, "filters": rows})
            )?
        );
    } else {
        println!("Static test: {} s on a table at roll {true_roll}°, pitch {true_pitch}°, sensor {}, {} Hz, seed {}.", a.duration, c.sensor, c.rate, c.seed);
        println!("Drift = least-squares slope × {} s (fit from t = {settle} s), ± the 95 % interval from the noise.\n", a.duration);
        println!("| filter | pitch drift (°) | roll drift (°) | pitch drift rate (°/s) | roll drift rate (°/s) | pitch mean error (°) | roll mean error (°) |\n|---|---:|---:|---:|---:|---:|---:|");
        for r in &rows {
            let g = |k: &str| r[k].as_f64().unwrap_or(f64::NAN);
            println!(
                "| {} | {:.2e} ± {:.1e} | {:.2e} ± {:.1e} | {:.2e} | {:.2e} | {:+.4} | {:+.4} |",
                r["filter"].as_str().unwrap_or(""),
                g("pitch_drift_deg"),
                g("pitch_drift_ci95_deg"),
                g("roll_drift_deg"),
                g("roll_drift_ci95_deg"),
                g("pitch_drift_rate_deg_s"),
                g("roll_drift_rate_deg_s"),
                g("pitch_mean_error_deg"),
                g("roll_mean_error_deg")
            );
        }
        println!(
            "\nThe seed reports pitch 6.27e-5°, roll 2.51e-4° over 600 s (1.04e-7, 4.18e-7 °/s)."
        );
    }
    Ok(())
}

/// One row's figures summed over the drives.
#[derive(Default)]
struct RowStats {
    drives: usize,
    pitch_rms_sum: f64,
    roll_rms_sum: f64,
    incl_rms_sum: f64,
    worst_incl_rms: f64,
    pitch_max: f64,
    roll_max: f64,
    incl_max: f64,
    /// Scored samples whose roll and pitch errors are both within 2σ, and those with a 1σ.
    within_2sigma: (u64, u64),
    /// The longest time after the first turn until the error stays below 0.5°, s (drives that
    /// start in motion).
    settle_after_turn_s: Option<f64>,
}

/// How long the error must stay below 0.5° to count as settled, s.
const SETTLED_HOLD_S: f64 = 10.0;

/// How long after the first turn (true yaw rate above 0.03 rad/s) the inclination error of a
/// drive that starts in motion first falls below 0.5° and stays there for 10 s, s (the end of
/// the drive where it never does).
fn settle_after_first_turn(run: &Run, incl_deg: &[f64]) -> Option<f64> {
    let turn = run
        .samples
        .iter()
        .find(|s| s.true_gyro_rad_s.z.abs() > 0.03)?
        .t_s;
    let mut since: Option<f64> = None;
    for (s, e) in run.samples.iter().zip(incl_deg) {
        if s.t_s < turn {
            continue;
        }
        match (since, *e < 0.5) {
            (None, true) => since = Some(s.t_s),
            (Some(_), false) => since = None,
            (Some(t0), true) if s.t_s - t0 >= SETTLED_HOLD_S => return Some(t0 - turn),
            _ => {}
        }
    }
    run.samples.last().map(|s| s.t_s - turn)
}

fn run_vehicle(a: &VehicleArgs) -> Result<()> {
    let c = &a.common;
    let road = inclino_sim::road::ROAD_VARIANTS.contains(&a.variant.as_str());
    if !(VEHICLE_VARIANTS.contains(&a.variant.as_str()) || road) {
        bail!(
            "unknown variant `{}`; valid variants: {}, {}",
            a.variant,
            VEHICLE_VARIANTS.join(", "),
            inclino_sim::road::ROAD_VARIANTS.join(", ")
        );
    }
    if !road && (a.start_speed_m_s.is_some() || a.mount_deg.is_some()) {
        bail!("--start-speed-m-s and --mount-deg are options of the road drives (town, highway)");
    }
    let mount_deg = match &a.mount_deg {
        Some(m) => {
            let e = crate::commands::simulate::parse_mount_deg(m)?.angles();
            [e.roll_rad, e.pitch_rad, e.yaw_rad].map(f64::to_degrees)
        }
        None => [0.0; 3],
    };
    let seeds = match &a.seeds {
        Some(t) => parse_seeds(t)?,
        None => vec![c.seed],
    };
    // The speed sources, and the rows: the baselines, the profiles with the exact speed, the
    // vehicle profile fed by each source (told its age), and the GNSS rows of a source not
    // told its age and of the general profile.
    let sources: Vec<(&str, SpeedSensor)> = SPEED_SOURCE_NAMES
        .iter()
        .filter_map(|n| SpeedSensor::named(n).map(|s| (*n, s)))
        .collect();
    let gnss_index = sources.iter().position(|(n, _)| *n == "gnss").unwrap_or(0);
    let mut settings: Vec<(String, FilterChoice, SpeedFeed)> = vehicle_experiment_filters()
        .into_iter()
        .map(|(label, o, speed)| {
            let feed = match speed {
                SpeedInput::Drive => SpeedFeed::Exact,
                SpeedInput::None => SpeedFeed::None,
            };
            (label, o, feed)
        })
        .collect();
    for (i, (label, o)) in speed_source_experiment_filters(&sources)
        .into_iter()
        .enumerate()
    {
        settings.push((label, o, SpeedFeed::Source(i)));
    }
    for (label, o) in gnss_experiment_filters(&sources[gnss_index].1) {
        settings.push((label, o, SpeedFeed::Source(gnss_index)));
    }
    settings.extend(
        c.extra_settings()?
            .into_iter()
            .map(|(label, o)| (label, o, SpeedFeed::None)),
    );
    let temperature = a
        .temperature
        .as_deref()
        .and_then(TemperatureProfile::from_name);
    let n_plain = settings.len();
    if temperature.is_some() {
        let v = FilterChoice::project_default_for(inclino_runner::MotionProfile::Vehicle);
        settings.push((
            format!("{} + thermal calibration (a warm-up)", v.label()),
            v,
            SpeedFeed::None,
        ));
    }
    let settle = SETTLE_S;
    let mut stats: Vec<RowStats> = settings.iter().map(|_| RowStats::default()).collect();
    let mut traces = Vec::new();
    let mut starts_in_motion = false;
    for &seed in &seeds {
        let o = ScenarioOptions {
            duration_s: a.duration,
            seed,
            start_speed_m_s: a.start_speed_m_s,
            road_mount_deg: mount_deg,
            ..Default::default()
        };
        let common = Common { seed, ..c.clone() };
        let run = simulate_run(
            &a.variant,
            &o,
            &common,
            None,
            inclino_core::Calibration::default(),
            temperature.as_ref(),
        )?;
        let compensated = match temperature {
            Some(_) => {
                let (thermal, _) = warm_up_thermal_calibration(
                    &common,
                    None,
                    inclino_core::Calibration::default(),
                )?;
                Some(compensate(&run, &thermal))
            }
            None => None,
        };
        starts_in_motion = run
            .samples
            .first()
            .and_then(|s| s.speed_m_s)
            .is_some_and(|v| v.abs() > 0.5);
        let drive_speed: Vec<(f64, f64)> = run
            .samples
            .iter()
            .map(|s| (s.t_s, s.speed_m_s.unwrap_or(0.0)))
            .collect();
        let fixes: Vec<Vec<f64>> = sources
            .iter()
            .map(|(_, src)| src.fixes(&drive_speed, seed))
            .collect();
        traces.clear();
        for (k, ((label, opts, feed), st)) in settings.iter().zip(stats.iter_mut()).enumerate() {
            let mut f = opts.build()?;
            let input = match &compensated {
                Some(comp) if k >= n_plain => comp,
                _ => &run.calibrated,
            };
            let out = run_filter(f.as_mut(), &run, input, *feed, &fixes);
            let (mut ep, mut er, mut ei) = (
                ErrorStats::default(),
                ErrorStats::default(),
                ErrorStats::default(),
            );
            let mut trace = Vec::new();
            let mut incl = Vec::with_capacity(out.len());
            for (s, (q, sigma)) in run.samples.iter().zip(&out) {
                let e = EulerZyx::from_quaternion(q);
                trace.push((s.t_s, e.pitch_rad.to_degrees(), e.roll_rad.to_degrees()));
                let inclination = inclination_error_rad(&s.truth, q).to_degrees();
                incl.push(if s.t_s < settle { 0.0 } else { inclination });
                if s.t_s < settle {
                    continue;
                }
                let t = EulerZyx::from_quaternion(&s.truth);
                let (dp, dr) = (
                    wrap_pi(e.pitch_rad - t.pitch_rad),
                    wrap_pi(e.roll_rad - t.roll_rad),
                );
                ep.add(dp.to_degrees());
                er.add(dr.to_degrees());
                ei.add(inclination);
                if sigma.0 > 0.0 && sigma.1 > 0.0 {
                    st.within_2sigma.1 += 1;
                    if dr.abs() <= 2.0 * sigma.0 && dp.abs() <= 2.0 * sigma.1 {
                        st.within_2sigma.0 += 1;
                    }
                }
            }
            st.drives += 1;
            st.pitch_rms_sum += ep.rms();
            st.roll_rms_sum += er.rms();
            st.incl_rms_sum += ei.rms();
            st.worst_incl_rms = st.worst_incl_rms.max(ei.rms());
            st.pitch_max = st.pitch_max.max(ep.max_abs());
            st.roll_max = st.roll_max.max(er.max_abs());
            st.incl_max = st.incl_max.max(ei.max_abs());
            if starts_in_motion {
                if let Some(t) = settle_after_first_turn(&run, &incl) {
                    st.settle_after_turn_s = Some(st.settle_after_turn_s.map_or(t, |w| w.max(t)));
                }
            }
            traces.push((label.clone(), trace));
        }
        if let (Some(dir), true) = (&c.plot, seed == *seeds.last().unwrap_or(&seed)) {
            plot_vehicle(dir, &a.variant, &run, &traces)?;
        }
    }
    let rows: Vec<serde_json::Value> = settings
        .iter()
        .zip(&stats)
        .map(|((label, _, _), st)| {
            let n = st.drives.max(1) as f64;
            let within = (st.within_2sigma.1 > 0)
                .then(|| st.within_2sigma.0 as f64 / st.within_2sigma.1 as f64);
            json!({"filter": label, "pitch_rmse_deg": st.pitch_rms_sum / n, "pitch_max_deg": st.pitch_max,
                "roll_rmse_deg": st.roll_rms_sum / n, "roll_max_deg": st.roll_max,
                "inclination_rmse_deg": st.incl_rms_sum / n, "worst_drive_inclination_rmse_deg": st.worst_incl_rms,
                "inclination_max_deg": st.incl_max, "within_2sigma": within,
                "settle_after_first_turn_s": st.settle_after_turn_s})
        })
        .collect();
    let seeds_text = match (seeds.first(), seeds.last()) {
        (Some(a), Some(b)) if a != b => format!("seeds {a}–{b}"),
        _ => format!("seed {}", seeds.first().copied().unwrap_or(c.seed)),
    };
    if c.json {
        println!(
            "{}",
            serde_json::to_string_pretty(
                &json!({"variant": a.variant, "seeds": seeds, "rate_hz": c.rate, "sensor": c.sensor,
                    "start_speed_m_s": a.start_speed_m_s, "mount_deg": mount_deg, "filters": rows})
            )?
        );
        return Ok(());
    }
    let mount_text = if mount_deg == [0.0; 3] {
        String::new()
    } else {
        format!(", sensor mount {mount_deg:?}°")
    };
    println!(
        "Moving vehicle: `{}` drive{mount_text}, sensor {}, {} Hz, {seeds_text}; errors from t = {settle} s.\n",
        a.variant, c.sensor, c.rate
    );
    let many = seeds.len() > 1;
    let mut header = String::from("| filter | pitch RMSE (°) | pitch max (°) | roll RMSE (°) | roll max (°) | inclination RMSE (°) |");
    let mut rule = String::from("|---|---:|---:|---:|---:|---:|");
    if many {
        header.push_str(" worst drive (°) |");
        rule.push_str("---:|");
    }
    header.push_str(" within 2σ |");
    rule.push_str("---:|");
    if starts_in_motion {
        header.push_str(" below 0.5° after first turn (s) |");
        rule.push_str("---:|");
    }
    println!("{header}\n{rule}");
    for r in &rows {
        let g = |k: &str| r[k].as_f64().unwrap_or(f64::NAN);
        let mut line = format!(
            "| {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |",
            r["filter"].as_str().unwrap_or(""),
            g("pitch_rmse_deg"),
            g("pitch_max_deg"),
            g("roll_rmse_deg"),
            g("roll_max_deg"),
            g("inclination_rmse_deg")
        );
        if many {
            line.push_str(&format!(" {:.3} |", g("worst_drive_inclination_rmse_deg")));
        }
        match r["within_2sigma"].as_f64() {
            Some(w) => line.push_str(&format!(" {:.1} % |", 100.0 * w)),
            None => line.push_str(" – |"),
        }
        if starts_in_motion {
            line.push_str(&format!(" {:.1} |", g("settle_after_first_turn_s")));
        }
        println!("{line}");
    }
    Ok(())
}

fn plot_vehicle(dir: &Path, variant: &str, run: &Run, traces: &[AngleTrace]) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    for (which, k) in [("pitch", 1usize), ("roll", 2usize)] {
        let mut series = vec![Series {
            name: "truth".into(),
            points: downsample(
                run.samples
                    .iter()
                    .map(|s| {
                        let e = EulerZyx::from_quaternion(&s.truth);
                        (
                            s.t_s,
                            if k == 1 { e.pitch_rad } else { e.roll_rad }.to_degrees(),
                        )
                    })
                    .collect(),
                5000,
            ),
        }];
        series.extend(filter_angle_series(traces, k == 1, 5000));
        chart(
            &dir.join(format!("vehicle_{which}.svg")),
            &format!("Moving vehicle ({variant}): true vs estimated {which} (seed fig. 1)"),
            &format!("{which} (°)"),
            series,
        )?;
    }
    Ok(())
}

/// Run `inclino experiment`.
pub fn run(args: &ExperimentArgs) -> Result<()> {
    match &args.command {
        ExperimentCommand::Static(a) => run_static(a),
        ExperimentCommand::Vehicle(a) => run_vehicle(a),
    }
}

//! `inclino experiment static|vehicle`: the seed's experiments, reproducible from a seed.
//!
//! Both simulate an MPU6050 that went through the seed's calibration (built-in sensor
//! `mpu6050-calibrated`: what remains is the residual error, see that profile's comments).
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use inclino_core::angles::EulerZyx;
use inclino_experiment::moving_vehicle::MovingVehicleTest;
use inclino_experiment::static_drift::{AngleTrace, StaticDriftReport, StaticDriftTest};
use inclino_experiment::{Run, SimSettings};
use inclino_plot::{LineChart, Series};
use inclino_runner::scoring::SETTLE_S;
use inclino_sim::thermal::{TemperatureProfile, TEMPERATURE_PROFILES};
use serde_json::json;

use crate::filter_choice::FilterChoice;
use crate::progress;

/// `inclino experiment` subcommands.
#[derive(Debug, Subcommand)]
pub enum ExperimentCommand {
    /// The seed's 10-minute static test: drift of pitch and roll on a tilted table.
    Static(StaticArgs),
    /// The moving-vehicle test: accelerometer-only tilt vs the filters on a simulated drive (off-road, town, hills, highway).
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
    /// The simulated sensor.
    fn sim(&self) -> SimSettings {
        SimSettings {
            seed: self.seed,
            rate_hz: self.rate,
            sensor: self.sensor.clone(),
        }
    }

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
    /// Drive: vehicle, vehicle-gentle, vehicle-rough (off-road), town, hills, highway (roads:
    /// stops, reversing, side slip, the sensor ahead of the rear axle; hills is town on grades to
    /// ±12°; highway starts at speed).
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
    /// Road drives: a parameter of the road model, `NAME=VALUE` (repeatable): slip_deg_per_m_s2,
    /// dive_deg_per_m_s2, body_roll_deg_per_m_s2, lever_arm_m, vibration_deg, bounce_m_s2,
    /// pitching_deg, undulation_deg, engine_m_s2, engine_deg_s, road_shake_m_s2 (a car unlike the model's, or
    /// how much the filters depend on it)
    #[arg(
        long = "road",
        value_name = "NAME=VALUE",
        allow_negative_numbers = true
    )]
    pub road: Vec<String>,
    /// The die's temperature through the drive (`cold-start`: a cab warming from 10 to 40 °C,
    /// τ 10 min; see `simulate --temperature`): the sensor drifts with it, and a last row runs
    /// the vehicle profile on the samples compensated by a thermal calibration of the same
    /// sensor fitted on a simulated warm-up.
    #[arg(long, value_name = "PROFILE", value_parser = clap::builder::PossibleValuesParser::new(TEMPERATURE_PROFILES))]
    pub temperature: Option<String>,
    /// What the wheel-speed sources (CAN, OBD-II) read for a true speed of 1: tyres worn or
    /// not of the car's size, a speedometer that reads high (default 1: exact; within 0.5–2;
    /// GNSS and the exact signed speed stay exact).
    #[arg(long, value_name = "FACTOR", default_value_t = 1.0, value_parser = crate::number_arg::finite)]
    pub speed_scale: f64,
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

/// A progress bar on the terminal for each simulation (cleared when it is done).
fn progress_bar() -> impl FnMut(u64, u64) {
    let mut bar: Option<indicatif::ProgressBar> = None;
    move |done, total| {
        let pb = bar.get_or_insert_with(|| progress::bar(total, "simulating"));
        if done >= total {
            pb.finish_and_clear();
            bar = None;
        } else {
            pb.set_position(done);
        }
    }
}

/// Every `k`-th point, so that a chart holds at most `max`.
fn downsample(points: Vec<(f64, f64)>, max: usize) -> Vec<(f64, f64)> {
    let step = points.len().div_ceil(max).max(1);
    points.into_iter().step_by(step).collect()
}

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
    let truth_cal = match &a.calibration_truth {
        Some(p) => Some(inclino_io::load_profile(p)?),
        None => None,
    };
    let apply_cal = match &a.calibration {
        Some(p) => inclino_io::load_profile(p)?,
        None => inclino_core::Calibration::default(),
    };
    let test = StaticDriftTest {
        duration_s: a.duration,
        roll_deg: a.roll_deg,
        pitch_deg: a.pitch_deg,
        truth_cal,
        apply_cal,
        temperature: a
            .temperature
            .as_deref()
            .and_then(TemperatureProfile::from_name),
        extra: c.extra_settings()?,
    };
    let StaticDriftReport { rows, traces, run } = test.run(&c.sim(), &mut progress_bar())?;
    let rows: Vec<serde_json::Value> = rows
        .iter()
        .map(serde_json::to_value)
        .collect::<Result<_, _>>()?;
    let angle_series = traces;
    let (true_roll, true_pitch) = (a.roll_deg, a.pitch_deg);
    let settle = SETTLE_S;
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

fn run_vehicle(a: &VehicleArgs) -> Result<()> {
    let c = &a.common;
    let mount = match &a.mount_deg {
        Some(m) => {
            let e = crate::commands::simulate::parse_mount_deg(m)?.angles();
            Some([e.roll_rad, e.pitch_rad, e.yaw_rad].map(f64::to_degrees))
        }
        None => None,
    };
    let mount_deg = mount.unwrap_or([0.0; 3]);
    let seeds = match &a.seeds {
        Some(t) => parse_seeds(t)?,
        None => vec![c.seed],
    };
    if !(0.5..=2.0).contains(&a.speed_scale) {
        bail!(
            "--speed-scale is what a wheel speed reads for a true speed of 1 (tyres, a speedometer: 0.9–1.1), within 0.5–2, got {}",
            a.speed_scale
        );
    }
    let road_params = a
        .road
        .iter()
        .map(|kv| crate::commands::simulate::parse_road_param(kv))
        .collect::<Result<Vec<_>>>()?;
    let test = MovingVehicleTest {
        variant: a.variant.clone(),
        duration_s: a.duration,
        seeds: seeds.clone(),
        start_speed_m_s: a.start_speed_m_s,
        mount_deg: mount,
        road_params: road_params.clone(),
        temperature: a
            .temperature
            .as_deref()
            .and_then(TemperatureProfile::from_name),
        speed_scale: a.speed_scale,
        extra: c.extra_settings()?,
    };
    let report = test.run(&c.sim(), &mut progress_bar())?;
    if let (Some(dir), Some((run, traces))) = (&c.plot, &report.last) {
        plot_vehicle(dir, &a.variant, run, traces)?;
    }
    let starts_in_motion = report.starts_in_motion;
    let settle = SETTLE_S;
    let rows: Vec<serde_json::Value> = report
        .rows
        .iter()
        .map(serde_json::to_value)
        .collect::<Result<_, _>>()?;
    let seeds_text = match (seeds.first(), seeds.last()) {
        (Some(a), Some(b)) if a != b => format!("seeds {a}–{b}"),
        _ => format!("seed {}", seeds.first().copied().unwrap_or(c.seed)),
    };
    if c.json {
        println!(
            "{}",
            serde_json::to_string_pretty(
                &json!({"variant": a.variant, "seeds": seeds, "rate_hz": c.rate, "sensor": c.sensor,
                    "start_speed_m_s": a.start_speed_m_s, "mount_deg": mount_deg,
                    "road": road_params, "speed_scale": a.speed_scale, "filters": rows})
            )?
        );
        return Ok(());
    }
    let road_text: String = road_params
        .iter()
        .map(|(k, v)| format!(", {k} = {v}"))
        .collect();
    let mount_text = if mount_deg == [0.0; 3] {
        String::new()
    } else {
        format!(", sensor mount {mount_deg:?}°")
    };
    let scale_text = if a.speed_scale == 1.0 {
        String::new()
    } else {
        format!(", wheel speeds reading {}× the speed", a.speed_scale)
    };
    println!(
        "Moving vehicle: `{}` drive{mount_text}{road_text}{scale_text}, sensor {}, {} Hz, {seeds_text}; errors from t = {settle} s.\n",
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

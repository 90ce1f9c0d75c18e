//! `inclino simulate`: a scenario through the sensor model into a canonical log.
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use inclino_core::mount::Mount;
use inclino_io::profile::MountSection;
use inclino_io::{LogUnits, LogWriter, Sidecar};
use inclino_sim::scenario::{
    build, refuse_more_samples_than, simulate_with_temperature, ScenarioOptions,
};
use inclino_sim::sensor::{Sensor, SensorProfile};
use inclino_sim::thermal::{TemperatureProfile, ThermalErrors};
use inclino_sim::trajectory::Mounted;
use serde_json::json;

use crate::progress;

/// A body axis.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum Axis {
    /// Body X.
    X,
    /// Body Y.
    Y,
    /// Body Z.
    Z,
}

/// Arguments of `inclino simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Scenario: static, vehicle, vehicle-gentle, vehicle-rough, town, hills, highway, turntable,
    /// positions, coning.
    pub scenario: String,
    /// Output log (`.csv` or `.csv.gz`); a sidecar `.json` is written beside it.
    #[arg(short = 'o', long = "output", value_name = "OUT.csv")]
    pub output: PathBuf,
    #[command(flatten)]
    pub sim: SimOptions,
}

/// Options shared by `simulate` and the experiments.
#[derive(Debug, Args, Clone)]
pub struct SimOptions {
    /// Length, s (default: the scenario's: static 600, vehicle 300, turntable 40, coning 60).
    #[arg(long, value_name = "S", allow_negative_numbers = true, value_parser = crate::number_arg::finite)]
    pub duration: Option<f64>,
    /// Output data rate, Hz.
    #[arg(
        value_parser = crate::number_arg::finite,
        long,
        default_value_t = 100.0,
        value_name = "HZ",
        allow_negative_numbers = true
    )]
    pub rate: f64,
    /// Seed of everything random (drive, poses, sensor errors, noise).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Sensor profile: a built-in name (mpu6050, mpu6050-calibrated, mpu6050-drifted) or a TOML file.
    #[arg(long, default_value = "mpu6050", value_name = "NAME|FILE")]
    pub sensor: String,
    /// Write raw output (gx_raw…) through this calibration profile's K, R and offsets, exactly.
    #[arg(long, value_name = "FILE")]
    pub calibration_truth: Option<PathBuf>,
    /// With --calibration-truth: keep the gyro's g-sensitivity on.
    #[arg(long, requires = "calibration_truth")]
    pub g_sensitivity: bool,
    /// Turn every sensor error off (no noise, bias, scale, quantisation).
    #[arg(long)]
    pub ideal: bool,
    /// Turntable: body axis on the table axis, pointing up.
    #[arg(long, value_enum, default_value = "z")]
    pub axis: Axis,
    /// Turntable: rate, °/s (negative for the other direction).
    #[arg(
        value_parser = crate::number_arg::finite,
        long,
        default_value_t = 90.0,
        value_name = "DEG_S",
        allow_negative_numbers = true
    )]
    pub rate_deg_s: f64,
    /// Positions: `six` (each axis up and down) or a number of random well-spread poses.
    #[arg(long, default_value = "six", value_name = "six|N")]
    pub poses: String,
    /// Positions: time held still in each pose, s.
    #[arg(long, default_value_t = 5.0, value_name = "S", value_parser = crate::number_arg::finite, allow_negative_numbers = true)]
    pub hold_s: f64,
    /// Positions: time of each rotation between poses, s.
    #[arg(long, default_value_t = 3.0, value_name = "S", value_parser = crate::number_arg::finite, allow_negative_numbers = true)]
    pub move_s: f64,
    /// Coning: half-angle, degrees.
    #[arg(long, default_value_t = 5.0, value_name = "DEG", value_parser = crate::number_arg::finite, allow_negative_numbers = true)]
    pub half_angle_deg: f64,
    /// Coning: frequency, Hz.
    #[arg(long, default_value_t = 1.0, value_name = "HZ", value_parser = crate::number_arg::finite, allow_negative_numbers = true)]
    pub freq_hz: f64,
    /// Static: table roll, degrees.
    #[arg(long, default_value_t = -0.2, value_name = "DEG", allow_negative_numbers = true, value_parser = crate::number_arg::finite)]
    pub roll_deg: f64,
    /// Static: table pitch, degrees.
    #[arg(
        value_parser = crate::number_arg::finite,
        long,
        default_value_t = 0.3,
        value_name = "DEG",
        allow_negative_numbers = true
    )]
    pub pitch_deg: f64,
    /// The sensor turned in the vehicle: `ROLL,PITCH[,YAW]`, degrees (ZYX); the truth stays the
    /// vehicle's attitude. Default: a `[mount]` in --calibration-truth, else square.
    #[arg(long, value_name = "R,P[,Y]", allow_negative_numbers = true)]
    pub mount_deg: Option<String>,
    /// Road drives (town, hills, highway): the speed at the start, m/s (0: the log starts at
    /// rest; default: town and hills 0, highway 22).
    #[arg(long, value_name = "M_S", allow_negative_numbers = true, value_parser = crate::number_arg::finite)]
    pub start_speed_m_s: Option<f64>,
    /// Road drives: a parameter of the road model, `NAME=VALUE` (repeatable; `experiment
    /// vehicle --help` lists them).
    #[arg(
        long = "road",
        value_name = "NAME=VALUE",
        allow_negative_numbers = true
    )]
    pub road: Vec<String>,
    /// The die's temperature through the recording: constant (25 °C), cold-start (10 → 40 °C,
    /// τ 10 min), warm-up (10 → 45 °C, τ 8 min) or heater (25 ± 8 °C, 10-minute cycle). The
    /// sensor then gets a temperature behaviour drawn from --seed within the datasheet's limits
    /// (in the sidecar's `thermal_errors`), and the log a `temp_c` column.
    #[arg(long, value_name = "PROFILE", value_parser = clap::builder::PossibleValuesParser::new(inclino_sim::thermal::TEMPERATURE_PROFILES))]
    pub temperature: Option<String>,
}

/// `ROLL,PITCH[,YAW]` in degrees → a mount.
pub fn parse_mount_deg(text: &str) -> Result<Mount> {
    let v: Vec<f64> = text
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("--mount-deg wants ROLL,PITCH[,YAW] in degrees, got `{text}`"))?;
    let (roll_deg, pitch_deg, yaw_deg) = match v[..] {
        [r, p] => (r, p, 0.0),
        [r, p, y] => (r, p, y),
        _ => bail!("--mount-deg wants two or three angles (ROLL,PITCH[,YAW]), got `{text}`"),
    };
    // The same checks as a profile's [mount] table.
    MountSection {
        roll_deg,
        pitch_deg,
        yaw_deg,
    }
    .mount()
    .map_err(|e| anyhow::anyhow!("--mount-deg {text}: {e}"))
}

/// `--road NAME=VALUE` (a parameter of the road model; its name and range are checked when
/// the drive is built).
pub fn parse_road_param(text: &str) -> Result<(String, f64)> {
    let (name, value) = text
        .split_once('=')
        .ok_or_else(|| anyhow::anyhow!("--road {text}: expected NAME=VALUE"))?;
    let value: f64 = value
        .trim()
        .parse()
        .map_err(|_| anyhow::anyhow!("--road {text}: `{value}` is not a number"))?;
    Ok((name.trim().to_string(), value))
}

impl SimOptions {
    /// The scenario options.
    pub fn scenario_options(&self) -> Result<ScenarioOptions> {
        if !(self.rate.is_finite() && self.rate > 0.0 && self.rate <= 100_000.0) {
            bail!(
                "--rate must be a positive number of Hz (at most 100000), got {}",
                self.rate
            );
        }
        let poses = match self.poses.as_str() {
            "six" => None,
            n => Some(n.parse::<usize>().with_context(|| {
                format!("--poses must be `six` or a number of poses, got `{n}`")
            })?),
        };
        if !(self.hold_s > 0.0 && self.move_s > 0.0) {
            bail!("--hold-s and --move-s must be positive");
        }
        Ok(ScenarioOptions {
            duration_s: self.duration,
            seed: self.seed,
            static_roll_pitch_deg: (self.roll_deg, self.pitch_deg),
            turntable: (self.axis as usize, self.rate_deg_s),
            poses,
            hold_move_s: (self.hold_s, self.move_s),
            coning: (self.half_angle_deg, self.freq_hz),
            start_speed_m_s: self.start_speed_m_s,
            road_mount_deg: [0.0; 3],
            road_params: self
                .road
                .iter()
                .map(|kv| parse_road_param(kv))
                .collect::<Result<_>>()?,
        })
    }

    /// The sensor profile (ideal with --ideal).
    pub fn sensor_profile(&self) -> Result<SensorProfile> {
        if self.ideal {
            return Ok(SensorProfile::ideal());
        }
        Ok(SensorProfile::load(&self.sensor)?)
    }
}

/// Run `inclino simulate`.
pub fn run(args: &SimulateArgs) -> Result<()> {
    let o = &args.sim;
    let mut scenario = build(&args.scenario, &o.scenario_options()?)?;
    // About 200 bytes a row: 10 GB at the most.
    refuse_more_samples_than(scenario.as_ref(), o.rate, 5e7, "about 10 GB of log")?;
    let profile = o.sensor_profile()?;
    let calibration = match &o.calibration_truth {
        Some(p) => Some(inclino_io::load_profile(p).context("cannot use the calibration truth")?),
        None => None,
    };
    let mount = match (&o.mount_deg, &calibration) {
        (Some(m), _) => parse_mount_deg(m)?,
        (None, Some(c)) => c.mount,
        (None, None) => Mount::default(),
    };
    if !mount.is_identity() {
        scenario = Box::new(Mounted::new(scenario, mount));
    }
    let mut sensor = Sensor::new(
        profile.clone(),
        o.rate,
        o.seed,
        calibration,
        o.g_sensitivity,
    );
    let temperature = o
        .temperature
        .as_deref()
        .and_then(TemperatureProfile::from_name);
    if temperature.is_some() {
        sensor = sensor.with_thermal(ThermalErrors::draw(o.seed), o.seed);
    }
    let units = if calibration.is_some() {
        LogUnits::Raw
    } else {
        LogUnits::Si
    };
    let vehicle = args.scenario.starts_with("vehicle")
        || inclino_sim::road::ROAD_VARIANTS.contains(&args.scenario.as_str());
    let coning = args.scenario == "coning";
    let mut extra: Vec<&str> = Vec::new();
    if vehicle {
        extra.push("speed_m_s");
    }
    if coning {
        extra.extend(["dthx_rad", "dthy_rad", "dthz_rad"]);
    }
    if temperature.is_some() {
        extra.push("temp_c");
    }
    // The log appears only when complete, and never over an input.
    let inputs = o
        .calibration_truth
        .iter()
        .map(PathBuf::as_path)
        .chain(Some(Path::new(&o.sensor)).filter(|p| p.exists()));
    inclino_io::output_file::refuse_if_input(&args.output, inputs)?;
    let (file, pending) = inclino_io::output_file::PendingOutput::create(&args.output)
        .with_context(|| format!("cannot create {}", args.output.display()))?;
    let mut w = LogWriter::on_file(file, &args.output, units, true, &extra)
        .with_context(|| format!("cannot create {}", args.output.display()))?;
    let n_total = (scenario.duration_s() * o.rate) as u64 + 1;
    let pb = progress::bar(n_total, "simulating");
    let n = simulate_with_temperature(
        scenario.as_ref(),
        &mut sensor,
        o.rate,
        temperature.as_ref(),
        |s| -> std::io::Result<()> {
            let q = s.truth;
            let mut ex = [f64::NAN; 4];
            let mut m = 0;
            if let Some(v) = s.speed_m_s {
                ex[0] = v;
                m = 1;
            }
            if let Some(d) = s.increment_rad {
                ex[..3].copy_from_slice(&[d.x, d.y, d.z]);
                m = 3;
            }
            if let Some(c) = s.temp_c {
                ex[m] = c;
                m += 1;
            }
            if s.index % 4096 == 0 {
                pb.set_position(s.index);
            }
            w.row(
                s.t_s,
                s.output.gyro.into(),
                s.output.accel.into(),
                Some([q.w, q.i, q.j, q.k]),
                &ex[..m],
            )
        },
    )
    .with_context(|| format!("cannot write {}", args.output.display()))?;
    pb.finish_and_clear();
    // A device or a pipe (`/dev/null`, `/dev/stdout`) has no folder of its own for a sidecar.
    let sidecar_wanted = !pending.in_place();
    w.finish()
        .and_then(|()| pending.commit())
        .with_context(|| format!("cannot write {}", args.output.display()))?;
    let mut meta = json!({
        "simulated": true,
        "scenario": args.scenario,
        "seed": o.seed,
        "rate_hz": o.rate,
        "dt_s": 1.0 / o.rate,
        "n_samples": n,
        "duration_s": scenario.duration_s(),
        "units": if calibration.is_some() { "raw" } else { "si" },
        "gyro_model": "mean rate over each sample interval (exact increment / dt)",
        "sensor": profile,
        "drawn_errors": if calibration.is_some() { serde_json::Value::Null } else { serde_json::to_value(sensor.drawn())? },
        "trajectory": scenario.metadata(),
    });
    if let Some(t) = sensor.thermal() {
        meta["temperature"] = json!(o.temperature);
        meta["thermal_errors"] = serde_json::to_value(t)?;
    }
    if let Some(c) = &calibration {
        meta["calibration_truth"] =
            serde_json::to_value(inclino_io::profile::ProfileFile::from_calibration(c))?;
    }
    // Static intervals of a pose sequence, as row-index ranges (what calibration reads).
    if let Some(poses) = meta["trajectory"]["poses"].as_array_mut() {
        for p in poses {
            if let Some([a, b]) = p["interval_s"]
                .as_array()
                .map(|v| [v[0].as_f64().unwrap_or(0.0), v[1].as_f64().unwrap_or(0.0)])
            {
                p["index_range"] =
                    json!([(a * o.rate).ceil() as u64, (b * o.rate).floor() as u64 + 1]);
            }
        }
    }
    let sidecar = if sidecar_wanted {
        let side = Sidecar::path_for(&args.output);
        inclino_io::output_file::write_file(&side, serde_json::to_string_pretty(&meta)?)
            .with_context(|| format!("cannot write {}", side.display()))?;
        format!("sidecar {}", side.display())
    } else {
        "no sidecar (the output is not a regular file)".to_string()
    };
    eprintln!(
        "{}: {n} samples at {} Hz ({} s of {}), {sidecar}",
        args.output.display(),
        o.rate,
        scenario.duration_s(),
        args.scenario,
    );
    Ok(())
}

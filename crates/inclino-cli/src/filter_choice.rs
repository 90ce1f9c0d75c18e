//! `--filter NAME` and its settings → a boxed [`Filter`].
//!
//! Every filter has named numeric parameters in human units (seconds, °/s); they are set with
//! `--param NAME=VALUE` (repeatable), with the shortcuts `--k`, `--tau`, `--beta`, or from a
//! `--filter-config FILE.toml` (`filter = "NAME"` and a `[params]` table, which is what
//! `inclino tune` prints).
use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use inclino_core::inertial_tilt::{InertialTilt, InertialTiltParams};
use inclino_core::kalman::{Kalman, KalmanParams};
use inclino_core::madgwick::{Madgwick, MadgwickParams};
use inclino_core::mahony::{Mahony, MahonyParams};
use inclino_core::poisson::{IntegratorKind, INTEGRATOR_NAMES};
use inclino_core::vehicle_tilt::{VehicleTilt, VehicleTiltParams};
use inclino_core::{Complementary, ComplementaryParams, Filter, Gain};
use serde::Deserialize;
use serde_json::json;

/// A parameter of a filter: name, default, meaning.
/// The largest finite value any filter parameter may take (no gain, time or noise of a
/// filter comes near it; beyond it the arithmetic overflows).
pub const PARAM_MOST: f64 = 1e6;

pub struct ParamInfo {
    /// Name used by `--param` and the config file.
    pub name: &'static str,
    /// Default value.
    pub default: f64,
    /// What it means, with its unit.
    pub doc: &'static str,
}

macro_rules! params {
    ($($name:literal = $def:expr, $doc:literal;)*) => { &[$(ParamInfo { name: $name, default: $def, doc: $doc }),*] };
}

/// Every filter: name, what it is, its parameters.
pub const FILTERS: &[(&str, &str, &[ParamInfo])] = &[
    ("default", "the project's filter (general motion profile): accelerometer low-passed in an almost-inertial frame, gyro bias at rest and in motion", params![
        "tau_acc_s" = 2.5, "time constant of the inertial-frame accelerometer low-pass, s";
        "rest_bias_tau_s" = 3.0, "time constant of the bias estimate at rest, s";
        "motion_bias_tau_s" = 100.0, "time constant of the bias estimate in motion, s (0: off)";
        "rest_gyro_deg_s" = 2.0, "rest detection: gyro deviation threshold, °/s";
        "rest_accel_m_s2" = 0.5, "rest detection: accelerometer deviation threshold, m/s²";
        "rest_min_s" = 1.5, "rest detection: minimum duration, s";
        "bias_clip_deg_s" = 2.0, "largest accepted bias per axis, °/s";
        "alignment_s" = 0.5, "initial alignment window, s";
        "accel_saturation_m_s2" = f64::INFINITY, "accelerometer full scale per axis, m/s²: samples at or beyond it are not used (inf: unknown)";
        "gyro_delay_s" = 0.002, "gyro group delay compensated by extrapolation, s";
    ]),
    ("vehicle", "the project's filter for a sensor fixed in a wheeled vehicle, X forward (= default with --motion-profile vehicle): estimates the speed from the no-side-slip constraint and removes turn and braking accelerations", params![
        "lateral_noise_m_s2" = 0.3, "lateral model error (side slip, lever arm, vibration), 1σ, m/s²: the least assumed";
        "lateral_adapt_s" = 5.0, "the residuals' mean square over this time is the lateral model error where larger, s (0: fixed)";
        "longitudinal_noise_m_s2_rt_hz" = 0.05, "longitudinal acceleration noise, m/s²/√Hz";
        "gyro_noise_deg_s_rt_hz" = 0.005, "gyro white-noise density, °/s/√Hz";
        "bias_walk_deg_s_rt_s" = 0.006, "gyro bias random walk, °/s/√s";
        "rest_accel_noise_m_s2" = 0.05, "accelerometer noise at rest, 1σ per axis, m/s²";
        "speed_noise_m_s" = 0.05, "1σ of a speed input, m/s";
        "speed_delay_s" = 0.0, "age of a speed input when it arrives, s (GNSS: 0.1–0.5; at most 1.27)";
        "mount_yaw_sigma_deg" = 5.0, "initial 1σ of the mount's yaw misalignment, ° (0: aligned)";
        "initial_bias_sigma_deg_s" = 0.1, "initial 1σ of the gyro bias, °/s (calibrated MPU6050; uncalibrated: 3)";
        "initial_speed_sigma_m_s" = 20.0, "initial 1σ of the speed, m/s (switched on while driving; 0: starts at rest)";
        "initial_tilt_sigma_deg" = 10.0, "initial 1σ of roll and pitch after the alignment, °";
        "level_prior_sigma_deg" = 4.0, "1σ of a vehicle's roll and pitch against the level before the sensor is read (grade, cross-fall, mount), ° (0: not used)";
        "rest_gate_m_s2" = 0.2, "a rest is accepted where the mean accelerometer is within 3σ of the tilt plus this of the predicted gravity, m/s²";
        "vertical_noise_m_s2" = 0.1, "vertical channel's model error (band-passed −v ω_y over crests and dips), 1σ, m/s² (inf: not used)";
        "lever_arm_m" = 0.0, "the sensor's distance ahead of the rear axle, m (the estimate's start)";
        "lever_arm_sigma_m" = 1.5, "initial 1σ of that distance, m (0: known)";
        "rest_exit_gyro_deg_s" = 0.3, "rest ends when the gyro leaves its mean over the rest by this much, °/s (inf: off)";
        "accel_offset_sigma_m_s2" = 0.05, "the accelerometer offset its calibration left, 1σ, m/s²: part of the reported tilt 1σ";
        "speed_signed" = 0.0, "1: a speed input carries its sign; 0: unsigned (GNSS, OBD), signed by the estimate";
        "rest_gyro_deg_s" = 2.0, "rest detection: gyro deviation threshold, °/s";
        "rest_accel_m_s2" = 0.5, "rest detection: accelerometer deviation threshold, m/s²";
        "rest_min_s" = 1.5, "rest detection: minimum duration, s";
        "rest_exit_m_s2" = 0.2, "rest ends when the accelerometer leaves its mean over the rest by this much, m/s² (inf: off)";
        "alignment_s" = 0.5, "initial alignment window, s";
        "accel_saturation_m_s2" = f64::INFINITY, "accelerometer full scale per axis, m/s²: samples at or beyond it are not used (inf: unknown)";
    ]),
    ("complementary", "the seed's complementary DCM filter, eq. (5)", params![
        "k" = 0.05, "gain per step, 0 ≤ k < 1 (the seed's)";
        "tau_s" = 0.0, "time constant, s (> 0 overrides k: k = dt/(tau + dt))";
        "alignment_s" = 0.5, "initial alignment window, s";
        "accel_saturation_m_s2" = f64::INFINITY, "accelerometer full scale per axis, m/s²: samples at or beyond it are not used (inf: unknown)";
    ]),
    ("madgwick", "Madgwick's gradient-descent filter (6D)", params![
        "beta" = 0.033, "gradient-descent gain, rad/s";
        "accel_saturation_m_s2" = f64::INFINITY, "accelerometer full scale per axis, m/s²: samples at or beyond it are not used (inf: unknown)";
    ]),
    ("mahony", "Mahony's explicit complementary filter with integral (bias) term and anti-windup", params![
        "kp" = 0.74, "proportional gain, rad/s";
        "ki" = 0.0012, "integral gain, rad/s²";
        "integral_limit_deg_s" = 2.0, "anti-windup: largest integral correction per axis, °/s";
        "accel_rejection" = f64::INFINITY, "the accelerometer is not used when ||f| − g|/g exceeds this (inf: always used)";
        "accel_saturation_m_s2" = f64::INFINITY, "accelerometer full scale per axis, m/s²: samples at or beyond it are not used (inf: unknown)";
    ]),
    ("kalman", "multiplicative EKF on attitude with gyro-bias states", params![
        "gyro_noise_deg_s_rt_hz" = 0.2, "gyro white-noise density (also covers scale errors), °/s/√Hz";
        "bias_walk_deg_s_rt_s" = 0.0005, "gyro bias random walk, °/s/√s";
        "accel_noise_rad" = 0.01, "accelerometer direction noise, rad";
        "disturbance_gain" = 1.0, "noise inflation per unit of ||f| − g|/g";
        "rejection" = 0.5, "||f| − g|/g above which a sample is not used";
        "accel_prefilter_tau_s" = 2.75, "inertial-frame low-pass of the accelerometer, s (0: raw)";
        "accel_saturation_m_s2" = f64::INFINITY, "accelerometer full scale per axis, m/s²: samples at or beyond it are not used (inf: unknown)";
    ]),
    ("accel-only", "tilt of each accelerometer sample (complementary k = 1)", params![]),
    ("gyro-only", "gyro integration from the initial alignment (complementary k = 0)", params![
        "alignment_s" = 0.5, "initial alignment window, s";
    ]),
];

/// Print every filter with its parameters and defaults (`inclino filters`).
pub fn print_filters() {
    for (name, what, params) in FILTERS {
        println!("{name}: {what}");
        for p in params.iter() {
            println!("    {:<30} {:<8} {}", p.name, p.default, p.doc);
        }
    }
}

/// The names `--filter` accepts.
pub fn filter_names() -> Vec<&'static str> {
    FILTERS.iter().map(|f| f.0).collect()
}

fn info(name: &str) -> Result<&'static [ParamInfo]> {
    FILTERS
        .iter()
        .find(|f| f.0 == name)
        .map(|f| f.2)
        .with_context(|| {
            format!(
                "unknown filter `{name}`; valid filters: {}",
                filter_names().join(", ")
            )
        })
}

/// What the sensor is fixed to: the `default` filter picks its estimator for it (like the
/// motion profiles of commercial AHRS). A platform is a fact about the installation, not a tuned
/// setting: without a speed input, only the vehicle's own kinematics (it moves along its X and
/// does not slip sideways) tell a sustained turn or braking from a tilt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MotionProfile {
    /// Any motion (hand-held, robot arm, drone, a table): the inertial-frame filter.
    General,
    /// A sensor fixed in a wheeled vehicle, X forward: the vehicle estimator (`--filter
    /// vehicle`), which estimates the speed from the no-side-slip constraint.
    Vehicle,
}

impl MotionProfile {
    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::General => "general",
            Self::Vehicle => "vehicle",
        }
    }

    /// The filter `default` stands for with this profile.
    pub fn default_filter(self) -> &'static str {
        match self {
            Self::General => "default",
            Self::Vehicle => "vehicle",
        }
    }
}

/// Filter selection and settings shared by `replay`, `evaluate`, `compare`, `experiment`.
#[derive(Debug, Clone, Args)]
pub struct FilterOptions {
    /// Attitude filter: default (the project's), vehicle (the project's, for a sensor fixed in a
    /// wheeled vehicle), complementary (the seed's), madgwick, mahony, kalman, accel-only,
    /// gyro-only. Default: `default`, or the `--filter-config` file's `filter`.
    #[arg(long, value_name = "NAME")]
    pub filter: Option<String>,
    /// What the sensor is fixed to, for `default`: general (any motion) or vehicle (fixed in a
    /// wheeled vehicle, X forward; = `--filter vehicle`). Default: general.
    #[arg(long, value_enum, value_name = "PROFILE")]
    pub motion_profile: Option<MotionProfile>,
    /// A filter parameter, `NAME=VALUE` (repeatable; `inclino filters` lists them).
    #[arg(long = "param", value_name = "NAME=VALUE")]
    pub params: Vec<String>,
    /// Filter and parameters from a TOML file (`filter = "NAME"`, `[params]`); flags override it.
    #[arg(long, value_name = "FILE.toml")]
    pub filter_config: Option<PathBuf>,
    /// Complementary gain per step (= --param k=K).
    #[arg(
        value_parser = crate::number_arg::finite,
        long,
        value_name = "K",
        conflicts_with = "tau",
        allow_negative_numbers = true
    )]
    pub k: Option<f64>,
    /// Complementary time constant, s (= --param tau_s=S).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = crate::number_arg::finite)]
    pub tau: Option<f64>,
    /// Madgwick gain β, rad/s (= --param beta=B).
    #[arg(long, value_name = "RAD_S", allow_negative_numbers = true, value_parser = crate::number_arg::finite)]
    pub beta: Option<f64>,
    /// Poisson integrator of the complementary filter (and gyro-only, accel-only): rectangle,
    /// trapezoid or exponential (default).
    #[arg(long, value_name = "NAME")]
    pub integrator: Option<String>,
    /// Acausal forward–backward smoothing of the whole log (logs only).
    #[arg(long)]
    pub offline: bool,
    /// Constant speed along body X, m/s, where the log has no `speed_m_s` column (vehicle
    /// logs: removes the longitudinal and centripetal accelerations; `default` and `vehicle`).
    #[arg(long, value_name = "M_S", allow_negative_numbers = true, value_parser = crate::number_arg::finite)]
    pub speed_m_s: Option<f64>,
    /// Ignore a `speed_m_s` column in the log.
    #[arg(long)]
    pub no_speed: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ConfigFile {
    filter: Option<String>,
    motion_profile: Option<MotionProfile>,
    #[serde(default)]
    params: BTreeMap<String, f64>,
}

/// A resolved filter setting: name and every parameter value.
#[derive(Debug, Clone, PartialEq)]
pub struct FilterSpec {
    /// Filter name.
    pub name: String,
    /// Parameter values (all of the filter's, defaults filled in).
    pub params: BTreeMap<String, f64>,
    /// Integrator (complementary filters).
    pub integrator: IntegratorKind,
    /// The motion profile `default` was resolved with, where one was given.
    pub profile: Option<MotionProfile>,
}

impl Default for FilterOptions {
    /// The project's default filter, as `--filter default` with no other option.
    fn default() -> Self {
        Self {
            filter: None,
            motion_profile: None,
            params: Vec::new(),
            filter_config: None,
            k: None,
            tau: None,
            beta: None,
            integrator: None,
            offline: false,
            speed_m_s: None,
            no_speed: false,
        }
    }
}

impl FilterOptions {
    /// The named filter at its defaults.
    pub fn named(name: &str) -> Self {
        Self {
            filter: Some(name.to_string()),
            ..Self::default()
        }
    }

    /// The seed's setting: complementary, k = 0.05 per step.
    pub fn seed() -> Self {
        Self::named("complementary")
    }

    /// The project's default filter (general motion profile).
    pub fn project_default() -> Self {
        Self::named("default")
    }

    /// The project's default filter with a motion profile.
    pub fn project_default_for(profile: MotionProfile) -> Self {
        Self {
            motion_profile: Some(profile),
            ..Self::project_default()
        }
    }

    /// Resolve names, the config file, the flags and the defaults into a checked spec.
    pub fn spec(&self) -> Result<FilterSpec> {
        // A flag overrides the file, as for every other setting.
        let mut name = self.filter.clone().unwrap_or_else(|| "default".into());
        let mut profile = self.motion_profile;
        let mut given: BTreeMap<String, f64> = BTreeMap::new();
        // The file's values, for messages that name the file they came from.
        let mut from_file: BTreeMap<String, f64> = BTreeMap::new();
        if let Some(p) = &self.filter_config {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read {}", p.display()))?;
            let cfg: ConfigFile =
                toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?;
            if let (Some(n), None) = (cfg.filter, &self.filter) {
                name = n;
            }
            profile = profile.or(cfg.motion_profile);
            from_file.clone_from(&cfg.params);
            given.extend(cfg.params);
        }
        for kv in &self.params {
            let (k, v) = kv
                .split_once('=')
                .with_context(|| format!("--param wants NAME=VALUE, got `{kv}`"))?;
            let v: f64 = v
                .trim()
                .parse()
                .with_context(|| format!("--param {k}: `{v}` is not a number"))?;
            given.insert(k.trim().to_string(), v);
        }
        if let Some(k) = self.k {
            given.insert("k".into(), k);
        }
        if let Some(t) = self.tau {
            given.insert("tau_s".into(), t);
        }
        if let Some(b) = self.beta {
            given.insert("beta".into(), b);
        }
        if let Some(t) = self.tau {
            if t.is_nan() || t <= 0.0 {
                bail!("--tau must be a positive number of seconds, got {t}");
            }
        }
        if let Some(pr) = profile {
            if name != "default" {
                bail!(
                    "--motion-profile chooses what `default` runs; `{name}` has no profile \
                     (drop --motion-profile, or use --filter default)"
                );
            }
            name = pr.default_filter().to_string();
        }
        let infos = match (&self.filter, &self.filter_config) {
            // The name came from the file: say which.
            (None, Some(file)) => info(&name).with_context(|| file.display().to_string())?,
            _ => info(&name)?,
        };
        let file_of = |key: &str| match (&self.filter_config, from_file.get(key)) {
            (Some(f), Some(v)) if given.get(key) == Some(v) => format!("{}: ", f.display()),
            _ => String::new(),
        };
        for key in given.keys() {
            if !infos.iter().any(|i| i.name == key) {
                let valid: Vec<&str> = infos.iter().map(|i| i.name).collect();
                bail!(
                    "{}filter `{name}` has no parameter `{key}`; its parameters: {}",
                    file_of(key),
                    if valid.is_empty() {
                        "none".into()
                    } else {
                        valid.join(", ")
                    }
                );
            }
        }
        // (A NaN speed is the experiments' own "the log's speed", never a user's: the flag's
        // parser refuses it.)
        if let Some(v) = self.speed_m_s.filter(|v| !v.is_nan()) {
            let most = inclino_core::sample::PLAUSIBLE_SPEED_M_S;
            if v.abs() > most {
                bail!("--speed-m-s must be within ±{most} m/s, got {v}");
            }
            if !matches!(name.as_str(), "default" | "vehicle") {
                bail!(
                    "--speed-m-s is used by `default` and `vehicle` only; `{name}` has no speed input (drop it, or use --filter default)"
                );
            }
        }
        let mut params = BTreeMap::new();
        for i in infos {
            let v = given.get(i.name).copied().unwrap_or(i.default);
            let place = file_of(i.name);
            if v.is_nan() || (v < 0.0) {
                bail!(
                    "{place}filter `{name}`: parameter `{}` must be ≥ 0, got {v}",
                    i.name
                );
            }
            // Infinite only where the table says what infinite means ("inf: off").
            if v.is_infinite() && !i.doc.contains("(inf:") {
                bail!(
                    "{place}filter `{name}`: parameter `{}` must be a finite number, got {v}",
                    i.name
                );
            }
            if v.is_finite() && v > PARAM_MOST {
                bail!(
                    "{place}filter `{name}`: parameter `{}` must be at most {PARAM_MOST:e}, got {v:e}",
                    i.name
                );
            }
            params.insert(i.name.to_string(), v);
        }
        if let Some(&d) = params.get("speed_delay_s") {
            let most = inclino_core::vehicle_tilt::SPEED_HISTORY_S;
            if d > most + 1e-9 {
                bail!("filter `{name}`: parameter `speed_delay_s` must be at most {most} s (the filter's speed history), got {d}");
            }
        }
        if name == "complementary" {
            let k = params["k"];
            if !(0.0..1.0).contains(&k) {
                bail!("--k must be in [0, 1), got {k}");
            }
        }
        let integrator_name = self.integrator.as_deref().unwrap_or("exponential");
        let integrator = IntegratorKind::from_name(integrator_name).with_context(|| {
            format!(
                "unknown integrator `{integrator_name}`; valid integrators: {}",
                INTEGRATOR_NAMES.join(", ")
            )
        })?;
        if self.integrator.is_some()
            && !matches!(name.as_str(), "complementary" | "gyro-only" | "accel-only")
        {
            bail!(
                "--integrator chooses the complementary filter's Poisson integrator; `{name}` has none (drop it, or use --filter complementary)"
            );
        }
        Ok(FilterSpec {
            name,
            params,
            integrator,
            profile,
        })
    }

    /// Build the filter these options describe, refusing bad names and values.
    pub fn build(&self) -> Result<Box<dyn Filter + Send>> {
        Ok(self.spec()?.build())
    }

    /// How logs are run with these options.
    pub fn mode(&self) -> crate::pipeline::RunMode {
        crate::pipeline::RunMode {
            status: true,
            offline: self.offline,
            speed_m_s: self.speed_m_s,
            ignore_speed_column: self.no_speed,
        }
    }

    /// A JSON description of the setting (for reports).
    pub fn describe(&self) -> serde_json::Value {
        match self.spec() {
            Ok(s) => json!({
                "filter": s.name,
                "motion_profile": s.profile.map(MotionProfile::name),
                "params": s.params,
                "integrator": s.integrator.name()
            }),
            Err(_) => json!({"filter": self.filter.as_deref().unwrap_or("default")}),
        }
    }

    /// A short human label of the setting.
    pub fn label(&self) -> String {
        let Ok(s) = self.spec() else {
            return self.filter.clone().unwrap_or_else(|| "default".into());
        };
        let defaults = info(&s.name)
            .map(|i| {
                i.iter()
                    .map(|p| (p.name, p.default))
                    .collect::<BTreeMap<_, _>>()
            })
            .unwrap_or_default();
        let changed: Vec<String> = s
            .params
            .iter()
            .filter(|(k, v)| defaults.get(k.as_str()).is_some_and(|d| d != *v))
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        if s.name == "complementary" && changed.is_empty() {
            return "complementary k=0.05".into();
        }
        let name = match s.profile {
            Some(p) => format!("default ({} profile)", p.name()),
            None => s.name,
        };
        let base = if changed.is_empty() {
            name
        } else {
            format!("{name} {}", changed.join(" "))
        };
        if self.offline {
            format!("{base} (offline)")
        } else {
            base
        }
    }
}

impl FilterSpec {
    /// The `vehicle` filter's settings from these parameters (missing ones NaN).
    pub fn vehicle_params(&self) -> VehicleTiltParams {
        let p = |k: &str| self.params.get(k).copied().unwrap_or(f64::NAN);
        VehicleTiltParams {
            lateral_noise_m_s2: p("lateral_noise_m_s2"),
            lateral_adapt_s: p("lateral_adapt_s"),
            longitudinal_noise_m_s2_rt_hz: p("longitudinal_noise_m_s2_rt_hz"),
            gyro_noise_deg_s_rt_hz: p("gyro_noise_deg_s_rt_hz"),
            bias_walk_deg_s_rt_s: p("bias_walk_deg_s_rt_s"),
            rest_accel_noise_m_s2: p("rest_accel_noise_m_s2"),
            speed_noise_m_s: p("speed_noise_m_s"),
            speed_delay_s: p("speed_delay_s"),
            rest_gyro_deg_s: p("rest_gyro_deg_s"),
            rest_accel_m_s2: p("rest_accel_m_s2"),
            rest_min_s: p("rest_min_s"),
            rest_exit_m_s2: p("rest_exit_m_s2"),
            alignment_s: p("alignment_s"),
            accel_saturation_m_s2: p("accel_saturation_m_s2"),
            mount_yaw_sigma_deg: p("mount_yaw_sigma_deg"),
            initial_speed_sigma_m_s: p("initial_speed_sigma_m_s"),
            initial_bias_sigma_deg_s: p("initial_bias_sigma_deg_s"),
            initial_tilt_sigma_deg: p("initial_tilt_sigma_deg"),
            level_prior_sigma_deg: p("level_prior_sigma_deg"),
            rest_gate_m_s2: p("rest_gate_m_s2"),
            speed_signed: p("speed_signed") > 0.0,
            vertical_noise_m_s2: p("vertical_noise_m_s2"),
            lever_arm_m: p("lever_arm_m"),
            lever_arm_sigma_m: p("lever_arm_sigma_m"),
            rest_exit_gyro_deg_s: p("rest_exit_gyro_deg_s"),
            accel_offset_sigma_m_s2: p("accel_offset_sigma_m_s2"),
        }
    }

    /// The filter.
    pub fn build(&self) -> Box<dyn Filter + Send> {
        let p = |k: &str| self.params.get(k).copied().unwrap_or(f64::NAN);
        match self.name.as_str() {
            "default" => Box::new(InertialTilt::new(InertialTiltParams {
                tau_acc_s: p("tau_acc_s"),
                rest_bias_tau_s: p("rest_bias_tau_s"),
                motion_bias_tau_s: p("motion_bias_tau_s"),
                rest_gyro_deg_s: p("rest_gyro_deg_s"),
                rest_accel_m_s2: p("rest_accel_m_s2"),
                rest_min_s: p("rest_min_s"),
                bias_clip_deg_s: p("bias_clip_deg_s"),
                alignment_s: p("alignment_s"),
                accel_saturation_m_s2: p("accel_saturation_m_s2"),
                gyro_delay_s: p("gyro_delay_s"),
                ..InertialTiltParams::default()
            })),
            "vehicle" => Box::new(VehicleTilt::new(self.vehicle_params())),
            "madgwick" => Box::new(Madgwick::new(MadgwickParams {
                beta: p("beta"),
                accel_saturation_m_s2: p("accel_saturation_m_s2"),
            })),
            "mahony" => Box::new(Mahony::new(MahonyParams {
                kp: p("kp"),
                ki: p("ki"),
                integral_limit_deg_s: p("integral_limit_deg_s"),
                accel_rejection: p("accel_rejection"),
                accel_saturation_m_s2: p("accel_saturation_m_s2"),
            })),
            "kalman" => Box::new(Kalman::new(KalmanParams {
                gyro_noise_deg_s_rt_hz: p("gyro_noise_deg_s_rt_hz"),
                bias_walk_deg_s_rt_s: p("bias_walk_deg_s_rt_s"),
                accel_noise_rad: p("accel_noise_rad"),
                disturbance_gain: p("disturbance_gain"),
                rejection: p("rejection"),
                accel_prefilter_tau_s: p("accel_prefilter_tau_s"),
                accel_saturation_m_s2: p("accel_saturation_m_s2"),
                ..KalmanParams::default()
            })),
            name => {
                let gain = match name {
                    "accel-only" => Gain::PerStep(1.0),
                    "gyro-only" => Gain::PerStep(0.0),
                    _ if p("tau_s") > 0.0 => Gain::TimeConstant { tau_s: p("tau_s") },
                    _ => Gain::PerStep(p("k")),
                };
                let alignment_s = self.params.get("alignment_s").copied().unwrap_or(0.5);
                let saturation = self
                    .params
                    .get("accel_saturation_m_s2")
                    .copied()
                    .unwrap_or(f64::INFINITY);
                Box::new(Complementary::new(ComplementaryParams {
                    gain,
                    integrator: self.integrator,
                    alignment_s,
                    accel_saturation_m_s2: saturation,
                    reorthonormalise: true,
                }))
            }
        }
    }
}

/// What the moving-vehicle experiment compares, with labels: the baselines, the seed's setting,
/// the project's `default` with each motion profile (the drive is a vehicle: `vehicle` is the
/// profile a user would choose; `general` shows what the platform knowledge is worth) and every
/// other filter at its defaults; then both profiles again with the drive's speed as input
/// (`speed_m_s` NaN asks for the log's speed).
pub fn vehicle_experiment_filters() -> Vec<(String, FilterOptions)> {
    let with_speed = |o: FilterOptions| FilterOptions {
        speed_m_s: Some(f64::NAN),
        ..o
    };
    let mut v: Vec<(String, FilterOptions)> = vec![
        ("accel-only".into(), FilterOptions::named("accel-only")),
        ("gyro-only".into(), FilterOptions::named("gyro-only")),
        ("seed complementary, k = 0.05".into(), FilterOptions::seed()),
    ];
    let profiles = [MotionProfile::Vehicle, MotionProfile::General];
    for p in profiles {
        let o = FilterOptions::project_default_for(p);
        v.push((o.label(), o));
    }
    for (name, _, _) in FILTERS {
        if ![
            "accel-only",
            "gyro-only",
            "complementary",
            "default",
            "vehicle",
        ]
        .contains(name)
        {
            v.push((name.to_string(), FilterOptions::named(name)));
        }
    }
    for p in profiles {
        let o = FilterOptions::project_default_for(p);
        v.push((format!("{} + speed input", o.label()), with_speed(o)));
    }
    v
}

/// The moving-vehicle experiment's rows fed by each speed source (name, model): the vehicle
/// profile told the source's age (`speed_delay_s`).
pub fn speed_source_experiment_filters(
    sources: &[(&str, inclino_sim::speed_sensor::SpeedSensor)],
) -> Vec<(String, FilterOptions)> {
    let vehicle = FilterOptions::project_default_for(MotionProfile::Vehicle);
    sources
        .iter()
        .map(|(name, src)| {
            let sign = if src.unsigned { "unsigned" } else { "signed" };
            let gaps = match src.dropout_s {
                Some((every, length)) => format!(", silent {length} s every {every} s"),
                None => String::new(),
            };
            (
                format!(
                    "{} + {name} speed ({} Hz, {} s late, {sign}{gaps})",
                    vehicle.label(),
                    src.rate_hz,
                    src.delay_s
                ),
                FilterOptions {
                    params: vec![format!("speed_delay_s={}", src.delay_s)],
                    ..vehicle.clone()
                },
            )
        })
        .collect()
}

/// The moving-vehicle experiment's rows fed by a GNSS receiver's speed fixes (`gnss`) beside
/// [`speed_source_experiment_filters`]' (which tell the vehicle profile their age): the vehicle
/// profile not told, and the general profile (which takes each fix as the speed of now and
/// holds it until the next).
pub fn gnss_experiment_filters(
    gnss: &inclino_sim::speed_sensor::SpeedSensor,
) -> Vec<(String, FilterOptions)> {
    let source = format!("GNSS speed ({} Hz, {} s late)", gnss.rate_hz, gnss.delay_s);
    let vehicle = FilterOptions::project_default_for(MotionProfile::Vehicle);
    let general = FilterOptions::project_default_for(MotionProfile::General);
    vec![
        (
            format!("{} + {source}, taken as current", vehicle.label()),
            vehicle,
        ),
        (format!("{} + {source}", general.label()), general),
    ]
}

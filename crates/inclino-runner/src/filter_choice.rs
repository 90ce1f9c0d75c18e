//! A filter by name and its settings → a boxed [`Filter`]: the registry of every filter, and
//! [`FilterChoice`], what a front end was asked for (a name, a motion profile, parameters as
//! `NAME=VALUE`, a configuration file), resolved and checked into a [`FilterSpec`].
//!
//! Every filter has named numeric parameters in human units (seconds, °/s), declared once in the
//! core beside their fields ([`ParamTable`]); a configuration file holds `filter = "NAME"` and a
//! `[params]` table (what `inclino tune` prints).
use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use inclino_core::filters::complementary::GYRO_ONLY_PARAMS;
use inclino_core::filters::default_tilt::{DefaultTilt, DefaultTiltParams};
use inclino_core::filters::kalman::{Kalman, KalmanParams};
use inclino_core::filters::madgwick::{Madgwick, MadgwickParams};
use inclino_core::filters::mahony::{Mahony, MahonyParams};
use inclino_core::filters::vehicle_tilt::{VehicleTilt, VehicleTiltParams};
use inclino_core::param_table::{Param, ParamTable};
use inclino_core::poisson::{IntegratorKind, INTEGRATOR_NAMES};
use inclino_core::{Complementary, ComplementaryParams, Filter, Gain};
use serde::Deserialize;
use serde_json::json;

/// A parameter of a filter: name, default, meaning (from the filter's own table in the core,
/// [`ParamTable`]).
pub struct ParamInfo {
    /// Name used by `--param` and the config file.
    pub name: &'static str,
    /// Default value.
    pub default: f64,
    /// What it means, with its unit.
    pub doc: &'static str,
    /// Its range.
    pub param: &'static Param,
}

/// One filter of the registry: its name, what it is, its parameters and their defaults.
pub struct FilterEntry {
    /// The name `--filter` takes.
    pub name: &'static str,
    /// What it is.
    pub what: &'static str,
    /// Its parameters (the core's table).
    pub params: &'static [Param],
    /// A parameter's default.
    pub default_of: fn(&str) -> Option<f64>,
}

/// Every filter.
pub const FILTERS: &[FilterEntry] = &[
    FilterEntry {
        name: "default",
        what: "the project's filter (general motion profile): accelerometer low-passed in an almost-inertial frame, gyro bias at rest and in motion",
        params: DefaultTiltParams::PARAMS,
        default_of: DefaultTiltParams::default_of,
    },
    FilterEntry {
        name: "vehicle",
        what: "the project's filter for a sensor fixed in a wheeled vehicle, X forward (= default with --motion-profile vehicle): estimates the speed from the no-side-slip constraint and removes turn and braking accelerations",
        params: VehicleTiltParams::PARAMS,
        default_of: VehicleTiltParams::default_of,
    },
    FilterEntry {
        name: "complementary",
        what: "the seed's complementary DCM filter, eq. (5)",
        params: ComplementaryParams::PARAMS,
        default_of: ComplementaryParams::default_of,
    },
    FilterEntry {
        name: "madgwick",
        what: "Madgwick's gradient-descent filter (6D)",
        params: MadgwickParams::PARAMS,
        default_of: MadgwickParams::default_of,
    },
    FilterEntry {
        name: "mahony",
        what: "Mahony's explicit complementary filter with integral (bias) term and anti-windup",
        params: MahonyParams::PARAMS,
        default_of: MahonyParams::default_of,
    },
    FilterEntry {
        name: "kalman",
        what: "multiplicative EKF on attitude with gyro-bias states",
        params: KalmanParams::PARAMS,
        default_of: KalmanParams::default_of,
    },
    FilterEntry {
        name: "accel-only",
        what: "tilt of each accelerometer sample (complementary k = 1)",
        params: &[],
        default_of: ComplementaryParams::default_of,
    },
    FilterEntry {
        name: "gyro-only",
        what: "gyro integration from the initial alignment (complementary k = 0)",
        params: GYRO_ONLY_PARAMS,
        default_of: ComplementaryParams::default_of,
    },
];

/// Every filter with its parameters and defaults, as `inclino filters` prints them.
pub fn filters_text() -> String {
    let mut s = String::new();
    for f in FILTERS {
        s += &format!("{}: {}\n", f.name, f.what);
        for p in entry_params(f) {
            s += &format!("    {:<30} {:<8} {}\n", p.name, p.default, p.doc);
        }
    }
    s
}

/// Every filter's parameters as Markdown tables (`inclino filters --markdown`; docs/filters.md
/// holds them, and a test checks that it holds these).
pub fn filters_markdown() -> String {
    let mut s = String::new();
    for f in FILTERS {
        s += &format!("### `{}`\n\n{}.\n\n", f.name, f.what);
        let params = entry_params(f);
        if params.is_empty() {
            s += "No parameters.\n\n";
            continue;
        }
        s += "| parameter | default | range | meaning |\n|---|---:|---|---|\n";
        for p in params {
            let r = p.param;
            let high = if r.takes_infinity() {
                "∞".to_string()
            } else if r.max >= 1e5 {
                format!("{:e}", r.max)
            } else {
                format!("{}", r.max)
            };
            let range = format!(
                "{} {} {}",
                r.min,
                if r.below_max {
                    "≤ · <"
                } else {
                    "≤ · ≤"
                },
                high
            );
            s += &format!(
                "| `{}` | {} | {} | {} |\n",
                p.name,
                p.default,
                range,
                p.doc.replace('|', "\\|")
            );
        }
        s += "\n";
    }
    s
}

/// A filter's parameters with their defaults.
fn entry_params(f: &FilterEntry) -> Vec<ParamInfo> {
    f.params
        .iter()
        .map(|p| ParamInfo {
            name: p.name,
            default: (f.default_of)(p.name).unwrap_or(f64::NAN),
            doc: p.doc,
            param: p,
        })
        .collect()
}

/// The filters that take a speed input (they say so: [`Filter::speed_aided`]).
pub fn speed_aided_filters() -> Vec<&'static str> {
    filters_that(|f| f.speed_aided().is_some())
}

/// The filters that estimate the gyro bias (and can start from a known one).
pub fn bias_estimating_filters() -> Vec<&'static str> {
    filters_that(|f| f.bias_estimating().is_some())
}

/// The names of the filters that, built with their defaults, have `capability`.
fn filters_that(capability: impl Fn(&dyn Filter) -> bool) -> Vec<&'static str> {
    FILTERS
        .iter()
        .filter(|f| {
            FilterChoice::named(f.name)
                .build()
                .is_ok_and(|b| capability(b.as_ref()))
        })
        .map(|f| f.name)
        .collect()
}

/// The names `--filter` takes.
pub fn filter_names() -> Vec<&'static str> {
    FILTERS.iter().map(|f| f.name).collect()
}

fn info(name: &str) -> Result<Vec<ParamInfo>> {
    FILTERS
        .iter()
        .find(|f| f.name == name)
        .map(entry_params)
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MotionProfile {
    /// Any motion (hand-held, robot arm, drone, a table): the inertial-frame filter.
    General,
    /// A sensor fixed in a wheeled vehicle, X forward: the vehicle estimator (`--filter
    /// vehicle`), which estimates the speed from the no-side-slip constraint.
    Vehicle,
}

impl MotionProfile {
    /// Every profile.
    pub const ALL: [Self; 2] = [Self::General, Self::Vehicle];

    /// The profile of that name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }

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

/// What a front end asks for: a filter, its motion profile and parameters, a configuration file,
/// how to run it. With the `clap` feature these are the command line's options of the same names
/// (`replay`, `evaluate`, `run` flatten them).
#[derive(Debug, Clone)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct FilterChoice {
    /// Attitude filter: default (the project's), vehicle (the project's, for a sensor fixed in a
    /// wheeled vehicle), complementary (the seed's), madgwick, mahony, kalman, accel-only,
    /// gyro-only. Default: `default`, or the `--filter-config` file's `filter`.
    #[cfg_attr(feature = "clap", arg(long, value_name = "NAME"))]
    pub filter: Option<String>,
    /// What the sensor is fixed to, for `default`: general (any motion) or vehicle (fixed in a
    /// wheeled vehicle, X forward; = `--filter vehicle`). Default: general.
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "PROFILE", value_parser = motion_profile_arg())
    )]
    pub motion_profile: Option<MotionProfile>,
    /// A filter parameter, `NAME=VALUE` (repeatable; `inclino filters` lists them).
    #[cfg_attr(feature = "clap", arg(long = "param", value_name = "NAME=VALUE"))]
    pub params: Vec<String>,
    /// Filter and parameters from a TOML file (`filter = "NAME"`, `[params]`); flags override it.
    #[cfg_attr(feature = "clap", arg(long, value_name = "FILE.toml"))]
    pub filter_config: Option<PathBuf>,
    /// Complementary gain per step (= --param k=K).
    #[cfg_attr(
        feature = "clap",
        arg(
            value_parser = crate::number_arg::finite,
            long,
            value_name = "K",
            conflicts_with = "tau",
            allow_negative_numbers = true
        )
    )]
    pub k: Option<f64>,
    /// Complementary time constant, s (= --param tau_s=S).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = crate::number_arg::finite)
    )]
    pub tau: Option<f64>,
    /// Madgwick gain β, rad/s (= --param beta=B).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "RAD_S", allow_negative_numbers = true, value_parser = crate::number_arg::finite)
    )]
    pub beta: Option<f64>,
    /// Poisson integrator of the complementary filter (and gyro-only, accel-only): rectangle,
    /// trapezoid or exponential (default).
    #[cfg_attr(feature = "clap", arg(long, value_name = "NAME"))]
    pub integrator: Option<String>,
    /// Acausal forward–backward smoothing of the whole log (logs only).
    #[cfg_attr(feature = "clap", arg(long))]
    pub offline: bool,
    /// Constant speed along body X, m/s, where the log has no `speed_m_s` column (vehicle
    /// logs: removes the longitudinal and centripetal accelerations; `default` and `vehicle`).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "M_S", allow_negative_numbers = true, value_parser = crate::number_arg::finite)
    )]
    pub speed_m_s: Option<f64>,
    /// Ignore a `speed_m_s` column in the log.
    #[cfg_attr(feature = "clap", arg(long))]
    pub no_speed: bool,
}

/// `--motion-profile`: `general` or `vehicle` (listed in the help).
#[cfg(feature = "clap")]
fn motion_profile_arg() -> impl clap::builder::TypedValueParser<Value = MotionProfile> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(MotionProfile::ALL.map(MotionProfile::name))
        .map(|name| MotionProfile::from_name(&name).unwrap_or(MotionProfile::General))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ConfigFile {
    filter: Option<String>,
    motion_profile: Option<MotionProfile>,
    #[serde(default)]
    params: BTreeMap<String, f64>,
}

/// What a GNSS receiver's speed tells a filter about itself, as [`FilterChoice::spec_with`]'s
/// defaults: measured from the carrier's Doppler shift, it has no scale error to estimate,
/// unlike a wheel speed (`run --gnss`, and the experiments' GNSS rows).
pub const GNSS_SPEED_DEFAULTS: [(&str, f64); 1] = [("speed_scale_sigma_pct", 0.0)];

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

impl Default for FilterChoice {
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

impl FilterChoice {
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
        self.spec_with(&[])
    }

    /// [`spec`](Self::spec), with defaults of its own for some parameters (such as
    /// [`GNSS_SPEED_DEFAULTS`]), which the file and
    /// the flags override: what the input tells about itself (a GNSS receiver's speed has no
    /// scale error). Names the filter does not have are ignored.
    pub fn spec_with(&self, input_defaults: &[(&str, f64)]) -> Result<FilterSpec> {
        // A flag overrides the file, as for every other setting.
        let mut name = self.filter.clone().unwrap_or_else(|| "default".into());
        let mut profile = self.motion_profile;
        let mut given: BTreeMap<String, f64> = BTreeMap::new();
        // The file's values, for messages that name the file they came from.
        let mut from_file: BTreeMap<String, f64> = BTreeMap::new();
        if let Some(p) = &self.filter_config {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read {}", p.display()))?;
            let cfg: ConfigFile = toml::from_str(&text).map_err(|e| {
                anyhow::anyhow!(
                    "{}: {}",
                    p.display(),
                    inclino_io::profile::one_line_toml_error(&text, &e)
                )
            })?;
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
        if let Some(v) = self.speed_m_s {
            let most = inclino_core::sample::PLAUSIBLE_SPEED_M_S;
            if v.abs() > most {
                bail!("--speed-m-s must be within ±{most} m/s, got {v}");
            }
        }
        let mut params = BTreeMap::new();
        for i in &infos {
            let input_default = input_defaults.iter().find(|(n, _)| *n == i.name);
            let v = given
                .get(i.name)
                .copied()
                .or(input_default.map(|(_, v)| *v))
                .unwrap_or(i.default);
            if let Err(e) = i.param.check(v) {
                bail!("{}filter `{name}`: {e}", file_of(i.name));
            }
            params.insert(i.name.to_string(), v);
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
        let spec = FilterSpec {
            name,
            params,
            integrator,
            profile,
        };
        if self.speed_m_s.is_some() && !spec.takes_speed() {
            bail!(
                "--speed-m-s: `{}` has no speed input (drop it, or use one of: {})",
                spec.name,
                speed_aided_filters().join(", ")
            );
        }
        Ok(spec)
    }

    /// Build the filter these options describe, refusing bad names and values.
    pub fn build(&self) -> Result<Box<dyn Filter + Send>> {
        Ok(self.spec()?.build())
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
    /// A filter's settings from these parameters: its defaults, each parameter set by name (the
    /// values were checked against the ranges when the spec was made).
    pub fn params_of<P: ParamTable>(&self) -> P {
        let mut p = P::default();
        for (name, &v) in &self.params {
            let set = p.set(name, v);
            debug_assert!(set.is_ok(), "{name} = {v}: {set:?}");
        }
        p
    }

    /// The `vehicle` filter's settings from these parameters.
    pub fn vehicle_params(&self) -> VehicleTiltParams {
        self.params_of()
    }

    /// Whether the filter takes a speed input.
    pub fn takes_speed(&self) -> bool {
        self.build().speed_aided().is_some()
    }

    /// The filter.
    pub fn build(&self) -> Box<dyn Filter + Send> {
        match self.name.as_str() {
            "default" => Box::new(DefaultTilt::new(self.params_of())),
            "vehicle" => Box::new(VehicleTilt::new(self.params_of())),
            "madgwick" => Box::new(Madgwick::new(self.params_of())),
            "mahony" => Box::new(Mahony::new(self.params_of())),
            "kalman" => Box::new(Kalman::new(self.params_of())),
            name => {
                let mut p: ComplementaryParams = self.params_of();
                p.integrator = self.integrator;
                match name {
                    "accel-only" => p.gain = Gain::PerStep(1.0),
                    "gyro-only" => p.gain = Gain::PerStep(0.0),
                    _ => {}
                }
                Box::new(Complementary::new(p))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vehicle(params: &[&str]) -> FilterChoice {
        FilterChoice {
            motion_profile: Some(MotionProfile::Vehicle),
            params: params.iter().map(|p| p.to_string()).collect(),
            ..FilterChoice::default()
        }
    }

    #[test]
    fn what_an_input_tells_about_itself_is_a_default_that_the_flags_override() {
        let gnss = [("speed_scale_sigma_pct", 0.0), ("no_such_parameter", 1.0)];
        let told = vehicle(&[]).spec_with(&gnss).unwrap();
        assert_eq!(told.params["speed_scale_sigma_pct"], 0.0);
        assert!(!told.params.contains_key("no_such_parameter"));
        let flag = vehicle(&["speed_scale_sigma_pct=2"])
            .spec_with(&gnss)
            .unwrap();
        assert_eq!(flag.params["speed_scale_sigma_pct"], 2.0);
        let plain = vehicle(&[]).spec().unwrap();
        assert_eq!(plain.params["speed_scale_sigma_pct"], 5.0);
    }
}

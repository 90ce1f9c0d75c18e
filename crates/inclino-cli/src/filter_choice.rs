//! The filter options of the commands (`--filter NAME` and its settings), handed to the runner
//! library as a [`FilterChoice`]; and the filter rows the experiments compare.
//!
//! Every filter has named numeric parameters in human units (seconds, °/s); they are set with
//! `--param NAME=VALUE` (repeatable), with the shortcuts `--k`, `--tau`, `--beta`, or from a
//! `--filter-config FILE.toml` (`filter = "NAME"` and a `[params]` table, which is what
//! `inclino tune` prints).
use std::path::PathBuf;

use clap::Args;
pub use inclino_runner::filter_choice::{
    filter_names, filters_markdown, filters_text, FilterChoice, MotionProfile,
};

/// `--motion-profile`: `general` or `vehicle` (listed in the help).
fn motion_profile() -> impl clap::builder::TypedValueParser<Value = MotionProfile> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(MotionProfile::ALL.map(MotionProfile::name))
        .map(|name| MotionProfile::from_name(&name).unwrap_or(MotionProfile::General))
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
    #[arg(long, value_name = "PROFILE", value_parser = motion_profile())]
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

impl FilterOptions {
    /// What these options ask the runner for.
    pub fn choice(&self) -> FilterChoice {
        FilterChoice {
            filter: self.filter.clone(),
            motion_profile: self.motion_profile,
            params: self.params.clone(),
            filter_config: self.filter_config.clone(),
            k: self.k,
            tau: self.tau,
            beta: self.beta,
            integrator: self.integrator.clone(),
            offline: self.offline,
            speed_m_s: self.speed_m_s,
            no_speed: self.no_speed,
        }
    }
}

/// Whether a row of the moving-vehicle experiment is given the drive's speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpeedInput {
    /// No speed input.
    None,
    /// The drive's exact, signed speed at every sample.
    Drive,
}

/// What the moving-vehicle experiment compares, with labels: the baselines, the seed's setting,
/// the project's `default` with each motion profile (the drive is a vehicle: `vehicle` is the
/// profile a user would choose; `general` shows what the platform knowledge is worth) and every
/// other filter at its defaults; then both profiles again with the drive's speed as input.
pub fn vehicle_experiment_filters() -> Vec<(String, FilterChoice, SpeedInput)> {
    let none = SpeedInput::None;
    let mut v: Vec<(String, FilterChoice, SpeedInput)> = vec![
        ("accel-only".into(), FilterChoice::named("accel-only"), none),
        ("gyro-only".into(), FilterChoice::named("gyro-only"), none),
        (
            "seed complementary, k = 0.05".into(),
            FilterChoice::seed(),
            none,
        ),
    ];
    let profiles = [MotionProfile::Vehicle, MotionProfile::General];
    for p in profiles {
        let o = FilterChoice::project_default_for(p);
        v.push((o.label(), o, none));
    }
    for name in filter_names() {
        if ![
            "accel-only",
            "gyro-only",
            "complementary",
            "default",
            "vehicle",
        ]
        .contains(&name)
        {
            v.push((name.to_string(), FilterChoice::named(name), none));
        }
    }
    for p in profiles {
        let o = FilterChoice::project_default_for(p);
        v.push((format!("{} + speed input", o.label()), o, SpeedInput::Drive));
    }
    v
}

/// The moving-vehicle experiment's rows fed by each speed source (name, model): the vehicle
/// profile told the source's age (`speed_delay_s`).
pub fn speed_source_experiment_filters(
    sources: &[(&str, inclino_sim::speed_sensor::SpeedSensor)],
) -> Vec<(String, FilterChoice)> {
    let vehicle = FilterChoice::project_default_for(MotionProfile::Vehicle);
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
                FilterChoice {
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
) -> Vec<(String, FilterChoice)> {
    let source = format!("GNSS speed ({} Hz, {} s late)", gnss.rate_hz, gnss.delay_s);
    let vehicle = FilterChoice::project_default_for(MotionProfile::Vehicle);
    let general = FilterChoice::project_default_for(MotionProfile::General);
    vec![
        (
            format!("{} + {source}, taken as current", vehicle.label()),
            vehicle,
        ),
        (format!("{} + {source}", general.label()), general),
    ]
}

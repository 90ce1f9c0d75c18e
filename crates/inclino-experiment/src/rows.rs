//! Which filter settings the experiments compare, with their labels: the baselines, the seed's
//! setting, the project's `default` with each motion profile (a drive is a vehicle: `vehicle` is
//! the profile a user would choose; `general` shows what the platform knowledge is worth), every
//! other filter at its defaults, and the rows fed a speed.
use inclino_runner::filter_choice::filter_names;
use inclino_runner::{FilterChoice, MotionProfile};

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
/// profile told the source's age (`speed_delay_s`) and, for GNSS, that its scale is exact.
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
            let held = if src.held { ", held on every row" } else { "" };
            (
                format!(
                    "{} + {name} speed ({} Hz, {} s late, {sign}{gaps}{held})",
                    vehicle.label(),
                    src.rate_hz,
                    src.delay_s
                ),
                FilterChoice {
                    params: source_params(src),
                    ..vehicle.clone()
                },
            )
        })
        .collect()
}

/// What the vehicle profile is told of a speed source: its age, and where its scale is exact
/// (GNSS) that there is none to estimate, as `run --gnss` tells it.
fn source_params(src: &inclino_sim::speed_sensor::SpeedSensor) -> Vec<String> {
    let mut params = vec![format!("speed_delay_s={}", src.delay_s)];
    if src.scale_exact {
        params.extend(gnss_params());
    }
    params
}

/// [`GNSS_SPEED_DEFAULTS`] as `--param` settings.
///
/// [`GNSS_SPEED_DEFAULTS`]: inclino_runner::filter_choice::GNSS_SPEED_DEFAULTS
fn gnss_params() -> Vec<String> {
    inclino_runner::filter_choice::GNSS_SPEED_DEFAULTS
        .iter()
        .map(|(name, value)| format!("{name}={value}"))
        .collect()
}

/// The moving-vehicle experiment's rows fed by a GNSS receiver's speed fixes (`gnss`) beside
/// [`speed_source_experiment_filters`]' (which tell the vehicle profile their age): the vehicle
/// profile not told (it measures the age, `speed_delay_max_s`), and not told with that
/// measurement off (each fix taken as current), and the general profile (which takes each fix
/// as the speed of now and holds it until the next).
pub fn gnss_experiment_filters(
    gnss: &inclino_sim::speed_sensor::SpeedSensor,
) -> Vec<(String, FilterChoice)> {
    let source = format!("GNSS speed ({} Hz, {} s late)", gnss.rate_hz, gnss.delay_s);
    let vehicle = FilterChoice::project_default_for(MotionProfile::Vehicle);
    let general = FilterChoice::project_default_for(MotionProfile::General);
    // (Told its scale is exact, as `run --gnss` tells it.)
    let current = gnss_params()
        .into_iter()
        .chain(["speed_delay_max_s=0".to_string()])
        .collect();
    vec![
        (
            format!("{} + {source}, its age not told", vehicle.label()),
            FilterChoice {
                params: gnss_params(),
                ..vehicle.clone()
            },
        ),
        (
            format!("{} + {source}, taken as current", vehicle.label()),
            FilterChoice {
                params: current,
                ..vehicle
            },
        ),
        (format!("{} + {source}", general.label()), general),
    ]
}

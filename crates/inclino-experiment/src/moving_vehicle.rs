//! The moving-vehicle test: every filter over simulated drives, scored against the truth from
//! the settling time on — pitch, roll and inclination RMSE and maxima, the share of samples whose
//! errors are within the reported 2σ, and, for drives that start in motion, how long after the
//! first turn the error settles below 0.5°.
use anyhow::{bail, Result};
use inclino_core::angles::{wrap_pi, EulerZyx};
use inclino_core::metrics::{inclination_error_rad, ErrorStats};
use inclino_core::Calibration;
use inclino_runner::scoring::SETTLE_S;
use inclino_runner::{FilterChoice, MotionProfile};
use inclino_sim::road::ROAD_VARIANTS;
use inclino_sim::scenario::ScenarioOptions;
use inclino_sim::speed_sensor::{SpeedSensor, SPEED_SOURCE_NAMES};
use inclino_sim::thermal::TemperatureProfile;
use inclino_sim::trajectory::VEHICLE_VARIANTS;
use serde::Serialize;

use crate::rows::{
    gnss_experiment_filters, speed_source_experiment_filters, vehicle_experiment_filters,
    SpeedInput,
};
use crate::simulated::{
    compensate, run_filter, simulate_run, warm_up_thermal_calibration, Progress, Run, SimSettings,
    SpeedFeed,
};
use crate::static_drift::AngleTrace;

/// The test: which drives, and the extra rows.
pub struct MovingVehicleTest {
    /// Drive: `vehicle`, `vehicle-gentle`, `vehicle-rough` (off-road), `town`, `hills`, `highway`.
    pub variant: String,
    /// Length of each drive, s (`None`: the scenario's).
    pub duration_s: Option<f64>,
    /// The drives' seeds (the sensor's too).
    pub seeds: Vec<u64>,
    /// Road drives: the speed at the start, m/s.
    pub start_speed_m_s: Option<f64>,
    /// Road drives: the sensor turned in the car, roll, pitch, yaw, degrees.
    pub mount_deg: Option<[f64; 3]>,
    /// Road drives: parameters of the road model changed by name
    /// (`inclino_sim::road::ROAD_PARAMS`).
    pub road_params: Vec<(String, f64)>,
    /// The die's temperature through each drive: the sensor drifts with it, and a last row runs
    /// the vehicle profile on the samples compensated by a thermal calibration of the same sensor
    /// fitted on a simulated warm-up.
    pub temperature: Option<TemperatureProfile>,
    /// What the wheel-speed sources (CAN, OBD-II) read for a true speed of 1 (1: exact; see
    /// [`SpeedSensor::scale`]); GNSS and the exact signed speed's rows stay exact.
    pub speed_scale: f64,
    /// Rows besides the experiment's own, fed no speed, and a second one fed the CAN speed
    /// where the filter takes a speed (its age not told).
    pub extra: Vec<(String, FilterChoice)>,
}

/// One row's figures over the drives.
#[derive(Debug, Clone, Serialize)]
pub struct VehicleRow {
    /// The row's label.
    pub filter: String,
    /// Mean over the drives of each drive's pitch RMSE, degrees.
    pub pitch_rmse_deg: f64,
    /// The largest pitch error of any drive, degrees.
    pub pitch_max_deg: f64,
    /// Mean of the drives' roll RMSE, degrees.
    pub roll_rmse_deg: f64,
    /// The largest roll error, degrees.
    pub roll_max_deg: f64,
    /// Mean of the drives' inclination RMSE, degrees.
    pub inclination_rmse_deg: f64,
    /// The worst drive's inclination RMSE, degrees.
    pub worst_drive_inclination_rmse_deg: f64,
    /// The largest inclination error, degrees.
    pub inclination_max_deg: f64,
    /// The share of scored samples whose roll and pitch errors are both within the reported 2σ
    /// (filters that report one).
    pub within_2sigma: Option<f64>,
    /// The longest time after the first turn until the error stays below 0.5° for 10 s, s
    /// (drives that start in motion).
    pub settle_after_first_turn_s: Option<f64>,
}

/// What the test measured.
pub struct MovingVehicleReport {
    /// One row per filter setting.
    pub rows: Vec<VehicleRow>,
    /// The drives start in motion.
    pub starts_in_motion: bool,
    /// The last drive, and each row's `(t_s, pitch_deg, roll_deg)` over it.
    pub last: Option<(Run, Vec<AngleTrace>)>,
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
    /// The longest time after the first turn until the error stays below 0.5° (drives that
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

impl MovingVehicleTest {
    /// Simulate every drive and run every row over it.
    pub fn run(&self, sim: &SimSettings, progress: Progress<'_>) -> Result<MovingVehicleReport> {
        let road = ROAD_VARIANTS.contains(&self.variant.as_str());
        if !(VEHICLE_VARIANTS.contains(&self.variant.as_str()) || road) {
            bail!(
                "unknown variant `{}`; valid variants: {}, {}",
                self.variant,
                VEHICLE_VARIANTS.join(", "),
                ROAD_VARIANTS.join(", ")
            );
        }
        if !road
            && (self.start_speed_m_s.is_some()
                || self.mount_deg.is_some()
                || !self.road_params.is_empty())
        {
            bail!(
                "--start-speed-m-s, --mount-deg and --road are options of the road drives (town, hills, highway)"
            );
        }
        // The speed sources, and the rows: the baselines, the profiles with the exact speed, the
        // vehicle profile fed by each source (told its age), and the GNSS rows of a source not
        // told its age and of the general profile.
        let sources: Vec<(&str, SpeedSensor)> = SPEED_SOURCE_NAMES
            .iter()
            .filter_map(|n| SpeedSensor::named(n).map(|s| (*n, s)))
            .map(|(n, s)| {
                let scale = if s.scale_exact { 1.0 } else { self.speed_scale };
                (n, SpeedSensor { scale, ..s })
            })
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
        if let Some((_, gnss)) = sources.get(gnss_index) {
            for (label, o) in gnss_experiment_filters(gnss) {
                settings.push((label, o, SpeedFeed::Source(gnss_index)));
            }
        }
        // Each extra row without a speed, and, where its filter takes one, with the CAN speed.
        let can_index = sources.iter().position(|(n, _)| *n == "can");
        for (label, o) in &self.extra {
            settings.push((label.clone(), o.clone(), SpeedFeed::None));
            if let (Some(i), true) = (can_index, o.spec()?.takes_speed()) {
                let with = format!("{label} + can speed");
                settings.push((with, o.clone(), SpeedFeed::Source(i)));
            }
        }
        let n_plain = settings.len();
        if self.temperature.is_some() {
            let v = FilterChoice::project_default_for(MotionProfile::Vehicle);
            settings.push((
                format!("{} + thermal calibration (a warm-up)", v.label()),
                v,
                SpeedFeed::None,
            ));
        }
        let mut stats: Vec<RowStats> = settings.iter().map(|_| RowStats::default()).collect();
        let mut last = None;
        let mut starts_in_motion = false;
        for &seed in &self.seeds {
            let o = ScenarioOptions {
                duration_s: self.duration_s,
                seed,
                start_speed_m_s: self.start_speed_m_s,
                road_mount_deg: self.mount_deg.unwrap_or([0.0; 3]),
                road_params: self.road_params.clone(),
                ..Default::default()
            };
            let drive_sim = SimSettings {
                seed,
                ..sim.clone()
            };
            let run = simulate_run(
                &self.variant,
                &o,
                &drive_sim,
                None,
                Calibration::default(),
                self.temperature.as_ref(),
                progress,
            )?;
            let compensated = match self.temperature {
                Some(_) => {
                    let (thermal, _) = warm_up_thermal_calibration(
                        &drive_sim,
                        None,
                        Calibration::default(),
                        progress,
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
            let mut traces = Vec::new();
            for (k, ((label, opts, feed), st)) in settings.iter().zip(stats.iter_mut()).enumerate()
            {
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
                    incl.push(if s.t_s < SETTLE_S { 0.0 } else { inclination });
                    if s.t_s < SETTLE_S {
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
                        st.settle_after_turn_s =
                            Some(st.settle_after_turn_s.map_or(t, |w| w.max(t)));
                    }
                }
                traces.push((label.clone(), trace));
            }
            last = Some((run, traces));
        }
        let rows = settings
            .iter()
            .zip(&stats)
            .map(|((label, _, _), st)| {
                let n = st.drives.max(1) as f64;
                VehicleRow {
                    filter: label.clone(),
                    pitch_rmse_deg: st.pitch_rms_sum / n,
                    pitch_max_deg: st.pitch_max,
                    roll_rmse_deg: st.roll_rms_sum / n,
                    roll_max_deg: st.roll_max,
                    inclination_rmse_deg: st.incl_rms_sum / n,
                    worst_drive_inclination_rmse_deg: st.worst_incl_rms,
                    inclination_max_deg: st.incl_max,
                    within_2sigma: (st.within_2sigma.1 > 0)
                        .then(|| st.within_2sigma.0 as f64 / st.within_2sigma.1 as f64),
                    settle_after_first_turn_s: st.settle_after_turn_s,
                }
            })
            .collect();
        Ok(MovingVehicleReport {
            rows,
            starts_in_motion,
            last,
        })
    }
}

//! The seed's 10-minute static test: the sensor still on a tilted table; the drift of each
//! filter's pitch and roll is the least-squares slope from the settling time on, times the length
//! of the test, with its 95 % interval under the noise ([`slope_with_ci`]).
use anyhow::{bail, Result};
use inclino_core::angles::EulerZyx;
use inclino_core::metrics::ErrorStats;
use inclino_core::{Calibration, ImuSample};
use inclino_runner::drift_fit::slope_with_ci;
use inclino_runner::scoring::SETTLE_S;
use inclino_runner::FilterChoice;
use inclino_sim::scenario::ScenarioOptions;
use inclino_sim::thermal::TemperatureProfile;
use serde::Serialize;

use crate::simulated::{
    compensate, run_filter, simulate_run, warm_up_thermal_calibration, Progress, Run, SimSettings,
    SpeedFeed,
};

/// The test: the table, the sensor's calibration, the temperature and the extra rows.
pub struct StaticDriftTest {
    /// Length, s (at least 30).
    pub duration_s: f64,
    /// Table roll, degrees.
    pub roll_deg: f64,
    /// Table pitch, degrees.
    pub pitch_deg: f64,
    /// The simulated raw sensor's calibration truth (K, R, offsets); `None`: the sensor profile's.
    pub truth_cal: Option<Calibration>,
    /// The calibration applied to its samples before the filters.
    pub apply_cal: Calibration,
    /// The die's temperature through the test: the sensor gets a temperature behaviour, and a
    /// row of the project default runs on samples compensated by a thermal calibration fitted on
    /// a 40-minute warm-up of the same sensor.
    pub temperature: Option<TemperatureProfile>,
    /// Rows besides the seed's setting, the project default and gyro-only.
    pub extra: Vec<(String, FilterChoice)>,
}

/// One filter's figures.
#[derive(Debug, Clone, Serialize)]
pub struct StaticRow {
    /// The row's label.
    pub filter: String,
    /// Pitch drift over the test (slope × length), degrees, and its 95 % interval.
    pub pitch_drift_deg: f64,
    /// 95 % interval of that drift, degrees.
    pub pitch_drift_ci95_deg: f64,
    /// Pitch drift rate, °/s.
    pub pitch_drift_rate_deg_s: f64,
    /// 95 % interval of that rate, °/s.
    pub pitch_drift_rate_ci95_deg_s: f64,
    /// Roll drift over the test, degrees.
    pub roll_drift_deg: f64,
    /// 95 % interval of that drift, degrees.
    pub roll_drift_ci95_deg: f64,
    /// Roll drift rate, °/s.
    pub roll_drift_rate_deg_s: f64,
    /// 95 % interval of that rate, °/s.
    pub roll_drift_rate_ci95_deg_s: f64,
    /// Mean pitch, degrees.
    pub pitch_mean_deg: f64,
    /// Mean roll, degrees.
    pub roll_mean_deg: f64,
    /// Mean pitch less the table's, degrees.
    pub pitch_mean_error_deg: f64,
    /// Mean roll less the table's, degrees.
    pub roll_mean_error_deg: f64,
    /// RMS of the pitch error, degrees.
    pub pitch_rmse_deg: f64,
    /// RMS of the roll error, degrees.
    pub roll_rmse_deg: f64,
}

/// A filter's label and its `(t_s, pitch_deg, roll_deg)` samples.
pub type AngleTrace = (String, Vec<(f64, f64, f64)>);

/// What the test measured.
pub struct StaticDriftReport {
    /// One row per filter setting.
    pub rows: Vec<StaticRow>,
    /// Each row's angles from the settling time on.
    pub traces: Vec<AngleTrace>,
    /// The simulated samples.
    pub run: Run,
}

impl StaticDriftTest {
    /// Simulate the test and run every row over it.
    pub fn run(&self, sim: &SimSettings, progress: Progress<'_>) -> Result<StaticDriftReport> {
        if !(self.duration_s.is_finite() && self.duration_s >= 30.0) {
            bail!("--duration must be at least 30 s, got {}", self.duration_s);
        }
        let o = ScenarioOptions {
            duration_s: Some(self.duration_s),
            seed: sim.seed,
            static_roll_pitch_deg: (self.roll_deg, self.pitch_deg),
            ..Default::default()
        };
        let run = simulate_run(
            "static",
            &o,
            sim,
            self.truth_cal,
            self.apply_cal,
            self.temperature.as_ref(),
            progress,
        )?;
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
        settings.extend(self.extra.iter().cloned());
        // With a temperature: the project default again on the samples compensated by a thermal
        // calibration of the same sensor, fitted on a 40-minute warm-up recording of it.
        let mut compensated: Option<Vec<ImuSample>> = None;
        if self.temperature.is_some() {
            let (thermal, (min_c, max_c)) =
                warm_up_thermal_calibration(sim, self.truth_cal, self.apply_cal, progress)?;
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
        let (true_roll, true_pitch) = (self.roll_deg, self.pitch_deg);
        let times: Vec<f64> = run.samples.iter().map(|s| s.t_s).collect();
        let idx: Vec<usize> = (0..times.len()).filter(|&i| times[i] >= SETTLE_S).collect();
        let mut rows = Vec::new();
        let mut traces = Vec::new();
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
            let d = self.duration_s;
            rows.push(StaticRow {
                filter: label.clone(),
                pitch_drift_deg: bp * d,
                pitch_drift_ci95_deg: cip * d,
                pitch_drift_rate_deg_s: bp,
                pitch_drift_rate_ci95_deg_s: cip,
                roll_drift_deg: br * d,
                roll_drift_ci95_deg: cir * d,
                roll_drift_rate_deg_s: br,
                roll_drift_rate_ci95_deg_s: cir,
                pitch_mean_deg: mean(&pitch),
                roll_mean_deg: mean(&roll),
                pitch_mean_error_deg: mean(&pitch) - true_pitch,
                roll_mean_error_deg: mean(&roll) - true_roll,
                pitch_rmse_deg: ep.rms(),
                roll_rmse_deg: er.rms(),
            });
            traces.push((
                label.clone(),
                t.iter()
                    .zip(&pitch)
                    .zip(&roll)
                    .map(|((&t, &p), &r)| (t, p, r))
                    .collect::<Vec<_>>(),
            ));
        }
        Ok(StaticDriftReport { rows, traces, run })
    }
}

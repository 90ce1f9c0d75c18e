//! Accuracy of a filter run against a log's truth: the BROAD metric.
//!
//! Inclination error over the rows that have truth, lie in a movement phase (when the sidecar
//! defines them) and come at least [`SETTLE_S`] after the first row.
use inclino_core::metrics::{inclination_error_rad, roll_pitch_errors_rad, ErrorStats};
use inclino_io::Sidecar;
use serde::Serialize;

use crate::log_run::Step;

/// Rows earlier than this after the first row are not scored (the filter settles), s.
pub const SETTLE_S: f64 = 10.0;

/// Accumulates the errors of one file.
pub struct Scorer {
    sidecar: Option<Sidecar>,
    t0_s: Option<f64>,
    inclination_deg: Vec<f32>,
    incl: ErrorStats,
    roll: ErrorStats,
    pitch: ErrorStats,
}

/// The scores of one file.
#[derive(Debug, Clone, Serialize)]
pub struct FileScore {
    /// The file.
    pub file: String,
    /// Inclination RMSE, degrees.
    pub inclination_rmse_deg: f64,
    /// 95th percentile of the inclination error, degrees.
    pub inclination_p95_deg: f64,
    /// Largest inclination error, degrees.
    pub inclination_max_deg: f64,
    /// Roll RMSE (ZYX), degrees.
    pub roll_rmse_deg: f64,
    /// Pitch RMSE (ZYX), degrees.
    pub pitch_rmse_deg: f64,
    /// Rows scored.
    pub scored_samples: u64,
    /// Whether the sidecar's movement phases selected the rows.
    pub movement_phases: bool,
}

impl Scorer {
    /// A scorer for a file with an optional sidecar.
    pub fn new(sidecar: Option<Sidecar>) -> Self {
        Self {
            sidecar,
            t0_s: None,
            inclination_deg: Vec::new(),
            incl: ErrorStats::default(),
            roll: ErrorStats::default(),
            pitch: ErrorStats::default(),
        }
    }

    /// Score one processed row; an estimate that is not a number, where a row is scored, is an
    /// error (a score that skipped it would look better than the filter is).
    pub fn add(&mut self, step: &Step) -> anyhow::Result<()> {
        let r = step.record;
        // A row without a time (skipped by the clock) neither starts the settling time nor is
        // scored.
        if !r.t_s.is_finite() {
            return Ok(());
        }
        let t0 = *self.t0_s.get_or_insert(r.t_s);
        let Some(truth) = r.truth else { return Ok(()) };
        if r.t_s - t0 < SETTLE_S {
            return Ok(());
        }
        if let Some(s) = &self.sidecar {
            if !s.in_movement(r.index) {
                return Ok(());
            }
        }
        if !step.attitude.coords.iter().all(|v| v.is_finite()) {
            anyhow::bail!(
                "line {}: the filter's estimate is not a number; refusing to score without it",
                r.line
            );
        }
        let e = inclination_error_rad(&truth, &step.attitude).to_degrees();
        self.incl.add(e);
        self.inclination_deg.push(e as f32);
        let (er, ep) = roll_pitch_errors_rad(&truth, &step.attitude);
        self.roll.add(er.to_degrees());
        self.pitch.add(ep.to_degrees());
        Ok(())
    }

    /// The scores; `None` when no row could be scored.
    pub fn finish(mut self, file: String) -> Option<FileScore> {
        if self.incl.count() == 0 {
            return None;
        }
        self.inclination_deg.sort_by(f32::total_cmp);
        let n = self.inclination_deg.len();
        let p95_idx = ((0.95 * n as f64).ceil() as usize).clamp(1, n) - 1;
        Some(FileScore {
            file,
            inclination_rmse_deg: self.incl.rms(),
            inclination_p95_deg: f64::from(self.inclination_deg[p95_idx]),
            inclination_max_deg: self.incl.max_abs(),
            roll_rmse_deg: self.roll.rms(),
            pitch_rmse_deg: self.pitch.rms(),
            scored_samples: self.incl.count(),
            movement_phases: self
                .sidecar
                .as_ref()
                .is_some_and(|s| s.movement_index_ranges.is_some()),
        })
    }
}

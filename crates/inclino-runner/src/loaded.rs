//! Logs held in memory, for the commands that run many filters over the same files (`compare`,
//! `tune`): each file is parsed once.
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use inclino_core::Calibration;
use inclino_io::{LogReader, LogRecord, Sidecar};
use rayon::prelude::*;

use crate::filter_choice::FilterChoice;
use crate::log_run::{run_log, Summary};
use crate::scoring::{FileScore, Scorer};

/// One log in memory.
pub struct LoadedLog {
    /// Its path, as given.
    pub name: String,
    /// Every row.
    pub records: Vec<LogRecord>,
    /// Its sidecar, if any.
    pub sidecar: Option<Sidecar>,
}

impl LoadedLog {
    /// Read a log and its sidecar.
    pub fn load(path: &Path) -> Result<Self> {
        let reader = LogReader::open(path)?;
        if !reader.has_truth() {
            bail!(
                "{}: no truth columns (qw,qx,qy,qz); scoring needs them",
                path.display()
            );
        }
        let records: Vec<LogRecord> = reader.collect::<Result<_, _>>()?;
        Ok(Self {
            name: path.display().to_string(),
            records,
            sidecar: Sidecar::load_for(path)?,
        })
    }

    /// This log as a filter switched on `start_s` after its first time stamp reads it (see
    /// [`switched_on_after`](crate::log_run::switched_on_after)); an error naming the log where
    /// it ends before.
    pub fn switched_on_after(self, start_s: f64) -> Result<Self> {
        if start_s <= 0.0 {
            return Ok(self);
        }
        let finite = || self.records.iter().map(|r| r.t_s).filter(|t| t.is_finite());
        let length_s =
            finite().next_back().unwrap_or(f64::NAN) - finite().next().unwrap_or(f64::NAN);
        let records: Vec<LogRecord> =
            crate::log_run::switched_on_after(self.records.iter().map(|r| Ok(*r)), start_s)
                .collect::<Result<_, _>>()?;
        if records.is_empty() {
            return Err(crate::log_run::ends_before_switch_on(
                &self.name, length_s, start_s,
            ));
        }
        Ok(Self { records, ..self })
    }

    /// Load several logs in parallel, keeping the order.
    pub fn load_all(paths: &[PathBuf]) -> Result<Vec<Self>> {
        paths.par_iter().map(|p| Self::load(p)).collect()
    }

    /// Score a filter setting on this log.
    pub fn score(&self, filter: &FilterChoice, calibration: &Calibration) -> Result<FileScore> {
        Ok(self.score_with_summary(filter, calibration)?.0)
    }

    /// Score a filter setting on this log, with what the run skipped and found in its input
    /// ([`Summary::report`] for stderr).
    pub fn score_with_summary(
        &self,
        filter: &FilterChoice,
        calibration: &Calibration,
    ) -> Result<(FileScore, Summary)> {
        let spec = filter.spec()?;
        let mut scorer = Scorer::new(self.sidecar.clone());
        let summary = run_log(
            self.records.iter().map(|r| Ok(*r)),
            &spec,
            calibration,
            crate::log_run::RunMode::for_choice(filter),
            |s| scorer.add(s),
        )
        .with_context(|| self.name.clone())?;
        let score = scorer
            .finish(self.name.clone())
            .with_context(|| format!("{}: no row with truth to score", self.name))?;
        Ok((score, summary))
    }
}

/// Score one setting on every log (in parallel); returns the per-file scores in order, each with
/// what its run found ([`LoadedLog::score_with_summary`]).
pub fn score_all(
    logs: &[LoadedLog],
    filter: &FilterChoice,
    calibration: &Calibration,
) -> Result<Vec<(FileScore, Summary)>> {
    logs.par_iter()
        .map(|l| l.score_with_summary(filter, calibration))
        .collect()
}

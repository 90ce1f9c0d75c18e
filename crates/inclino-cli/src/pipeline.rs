//! One log through one filter: calibration, time checks, NaN handling, and a summary of what was
//! skipped. Shared by `replay`, `evaluate` and the demo.
use std::fmt::Write as _;

use anyhow::Result;
use inclino_core::nalgebra::UnitQuaternion;
use inclino_core::sample_clock::{SampleClock, TimeStep};
use inclino_core::{Calibration, Filter, FilterStatus, UpdateOutcome};
use inclino_io::{LogReader, LogRecord};

/// What the pipeline skipped or re-aligned on, with the first line of each kind.
#[derive(Debug, Default, Clone)]
pub struct Summary {
    /// Rows read.
    pub rows: u64,
    /// Rows with a NaN or infinite sensor value (state held).
    pub non_finite: u64,
    /// First line of such a row.
    pub non_finite_first_line: Option<u64>,
    /// Rows whose time did not increase (skipped).
    pub bad_time: u64,
    /// First line of such a row.
    pub bad_time_first_line: Option<u64>,
    /// Gaps longer than the clock's limit (filter re-aligned), as (line, gap in s).
    pub gaps: Vec<(u64, f64)>,
}

impl Summary {
    /// A one-paragraph report for stderr, empty when nothing happened.
    pub fn report(&self, file: &str) -> String {
        let mut s = String::new();
        if self.non_finite > 0 {
            let _ = writeln!(
                s,
                "{file}: {} rows with NaN/infinite sensor values skipped, state held (first at line {})",
                self.non_finite,
                self.non_finite_first_line.unwrap_or(0)
            );
        }
        if self.bad_time > 0 {
            let _ = writeln!(
                s,
                "{file}: {} rows whose time did not increase skipped (first at line {})",
                self.bad_time,
                self.bad_time_first_line.unwrap_or(0)
            );
        }
        for (line, gap) in self.gaps.iter().take(5) {
            let _ = writeln!(
                s,
                "{file}:{line}: gap of {gap:.3} s in time stamps; filter re-aligned"
            );
        }
        if self.gaps.len() > 5 {
            let _ = writeln!(s, "{file}: {} more gaps", self.gaps.len() - 5);
        }
        s
    }
}

/// One processed row, handed to the consumer.
pub struct Step<'a> {
    /// The row as read.
    pub record: &'a LogRecord,
    /// The filter's attitude after the row (held when the row was skipped).
    pub attitude: UnitQuaternion<f64>,
    /// The filter's status after the row.
    pub status: FilterStatus,
}

/// Run every row of `reader` through `filter`, calling `consume` after each row. A read error
/// stops the run after everything before it was consumed, and is returned.
pub fn run_log(
    reader: LogReader,
    filter: &mut dyn Filter,
    calibration: &Calibration,
    mut consume: impl FnMut(&Step) -> Result<()>,
) -> Result<Summary> {
    let mut clock = SampleClock::default();
    let mut summary = Summary::default();
    for row in reader {
        let record = row?;
        summary.rows += 1;
        let dt_s = match clock.advance(record.t_s) {
            TimeStep::First => Some(0.0),
            TimeStep::Step { dt_s } => Some(dt_s),
            TimeStep::NotIncreasing { .. } => {
                summary.bad_time += 1;
                summary.bad_time_first_line.get_or_insert(record.line);
                None
            }
            TimeStep::Gap { dt_s } => {
                summary.gaps.push((record.line, dt_s));
                filter.reset();
                Some(0.0)
            }
        };
        if let Some(dt_s) = dt_s {
            let sample = calibration.apply(&record.gyro, &record.accel);
            if filter.update(&sample, dt_s) == UpdateOutcome::SkippedNonFinite {
                summary.non_finite += 1;
                summary.non_finite_first_line.get_or_insert(record.line);
            }
        }
        consume(&Step {
            record: &record,
            attitude: filter.attitude(),
            status: filter.status(),
        })?;
    }
    if summary.rows == 0 {
        anyhow::bail!("no data rows (the file has a header only)");
    }
    Ok(summary)
}

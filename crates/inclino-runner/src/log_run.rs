//! One log through one filter: calibration, time checks, NaN handling, speed input, the
//! offline smoother, and a summary of what was skipped. Shared by every command that runs a
//! filter over a log.
use std::fmt::Write as _;

use anyhow::Result;
use inclino_core::filters::offline::{forward_backward, SideInputs};
use inclino_core::nalgebra::{UnitQuaternion, Vector3};
use inclino_core::sample_clock::{SampleClock, TimeStep};
use inclino_core::{Calibration, Filter, FilterStatus, ImuSample, UpdateOutcome};
use inclino_io::{LogError, LogRecord};

use crate::filter_choice::FilterSpec;
use crate::input_checks::InputChecks;

/// How a log is run.
#[derive(Debug, Clone, Copy, Default)]
pub struct RunMode {
    /// Forward–backward smoothing (needs the whole log in memory).
    pub offline: bool,
    /// A constant speed along body X, m/s, used where the log has no `speed_m_s` column.
    pub speed_m_s: Option<f64>,
    /// Ignore the log's `speed_m_s` column.
    pub ignore_speed_column: bool,
    /// Ask the filter for its status after every row (`Step::status`; otherwise the default).
    pub status: bool,
}

impl RunMode {
    /// How a front end's choice asks logs to be run.
    pub fn for_choice(choice: &crate::filter_choice::FilterChoice) -> Self {
        Self {
            status: true,
            offline: choice.offline,
            speed_m_s: choice.speed_m_s,
            ignore_speed_column: choice.no_speed,
        }
    }
}

/// What the pipeline skipped or re-aligned on, with the first line of each kind.
#[derive(Debug, Default, Clone)]
pub struct Summary {
    /// Rows read.
    pub rows: u64,
    /// Rows with a NaN or infinite sensor value (state held).
    pub non_finite: u64,
    /// First line of such a row.
    pub non_finite_first_line: Option<u64>,
    /// Rows with a value beyond any MEMS IMU's range (state held).
    pub implausible: u64,
    /// First line of such a row.
    pub implausible_first_line: Option<u64>,
    /// Rows whose time did not increase (skipped).
    pub bad_time: u64,
    /// First line of such a row.
    pub bad_time_first_line: Option<u64>,
    /// Gaps longer than the clock's limit (filter re-aligned), as (line, gap in s).
    pub gaps: Vec<(u64, f64)>,
    /// Lines where the time came back to before the last gap (its stamp was corrupt; filter
    /// re-aligned).
    pub resumed: Vec<u64>,
    /// What the filter made of its speed input at the end (see [`SpeedScale`]).
    pub speed_scale: Option<SpeedScale>,
    /// What the samples the filter took say of the input (its units, the mount, the speed
    /// source): see [`InputChecks`].
    pub checks: InputChecks,
}

/// Gaps (at least this many, and after more than half of the rows) that make the report ask
/// whether the time stamps are in seconds.
pub const GAPS_UNIT_MIN: usize = 10;

/// A speed input's scale this many σ of its prior from 1 is suspect (see [`SpeedScale`]).
pub const SUSPECT_SCALE_SIGMA: f64 = 2.5;

/// A speed input's scale as the filter estimated it (`vehicle`): what the input reads for a
/// true speed of 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedScale {
    /// The estimate.
    pub scale: f64,
    /// Its 1σ.
    pub sigma: f64,
    /// Whether it stands [`SUSPECT_SCALE_SIGMA`] σ of its prior or more from 1 (12.5 % with
    /// the default prior; a speedometer may read up to 10 % high): the input disagrees with the
    /// motion by more than tyres or a speedometer do — a speed in km/h or mph given as m/s
    /// reads 3.6 or 2.24 times, and the estimate stops at 3σ.
    pub suspect: bool,
}

impl SpeedScale {
    /// The scale the filter `f` (built from `spec`) estimated, where it estimates one and was
    /// given a speed input.
    pub fn of(f: &dyn Filter, spec: &FilterSpec) -> Option<Self> {
        let (scale, sigma) = f.speed_aided()?.speed_input_scale()?;
        let prior = spec.params.get("speed_scale_sigma_pct").copied()? / 100.0;
        let far = SUSPECT_SCALE_SIGMA * prior;
        Some(Self {
            scale,
            sigma,
            suspect: far > 0.0 && (scale - 1.0).abs() >= far,
        })
    }

    /// The line for stderr.
    pub fn line(&self, file: &str) -> String {
        let mut s = format!(
            "{file}: the speed input reads {:.3} × the speed (1σ {:.3}; the vehicle profile's estimate)",
            self.scale, self.sigma
        );
        if self.suspect {
            s += ", far beyond its prior: the input disagrees with the motion by more than \
                  tyres or a speedometer do; check its unit (km/h or mph given as m/s?) and its source, \
                  and the IMU's units (a gyro in °/s given as rad/s makes every turn read as \
                  another speed), or run without it (--no-speed)";
        }
        s
    }
}

impl Summary {
    /// Count a sample the filter skipped (`outcome`), at `line`.
    pub fn count(&mut self, outcome: UpdateOutcome, line: u64) {
        let (n, first) = match outcome {
            UpdateOutcome::SkippedNonFinite => {
                (&mut self.non_finite, &mut self.non_finite_first_line)
            }
            UpdateOutcome::SkippedImplausible => {
                (&mut self.implausible, &mut self.implausible_first_line)
            }
            UpdateOutcome::Applied | UpdateOutcome::SkippedBadDt => return,
        };
        *n += 1;
        first.get_or_insert(line);
    }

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
        if self.implausible > 0 {
            let _ = writeln!(
                s,
                "{file}: {} rows with sensor values beyond any MEMS IMU's range (over {:.0} °/s or {:.0} m/s²) skipped, state held (first at line {})",
                self.implausible,
                inclino_core::sample::PLAUSIBLE_GYRO_RAD_S.to_degrees(),
                inclino_core::sample::PLAUSIBLE_ACCEL_M_S2,
                self.implausible_first_line.unwrap_or(0)
            );
        }
        if self.bad_time > 0 {
            let _ = writeln!(
                s,
                "{file}: {} rows whose time stamp did not increase or is not a number skipped (first at line {})",
                self.bad_time,
                self.bad_time_first_line.unwrap_or(0)
            );
        }
        for (line, gap) in self.gaps.iter().take(5) {
            let _ = writeln!(
                s,
                "{file}:{line}: gap of {} s in time stamps; filter re-aligned",
                seconds(*gap)
            );
        }
        for line in self.resumed.iter().take(5) {
            let _ = writeln!(
                s,
                "{file}:{line}: the time resumes from before the last gap (that gap's stamp was corrupt); filter re-aligned"
            );
        }
        if self.resumed.len() > 5 {
            let _ = writeln!(s, "{file}: {} more resumptions", self.resumed.len() - 5);
        }
        if self.gaps.len() > 5 {
            let _ = writeln!(s, "{file}: {} more gaps", self.gaps.len() - 5);
        }
        if self.gaps.len() >= GAPS_UNIT_MIN && 2 * self.gaps.len() as u64 > self.rows {
            let _ = writeln!(
                s,
                "{file}: {} of {} rows follow a gap: is `t_s` in seconds? (stamps in ms or µs read as s make every step a gap)",
                self.gaps.len(),
                self.rows
            );
        }
        s += &self.checks.report(file);
        // (Only a wrong input is news; the scale itself `run` prints.)
        if let Some(scale) = self.speed_scale.filter(|k| k.suspect) {
            let _ = writeln!(s, "{}", scale.line(file));
            s += &self.checks.negative_speed_report(file);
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

/// Run every row through the filter `spec` describes, calling `consume` after each row. A read
/// error stops the run after everything before it was consumed (causal mode), and is returned.
pub fn run_log(
    rows: impl Iterator<Item = Result<LogRecord, LogError>>,
    spec: &FilterSpec,
    calibration: &Calibration,
    mode: RunMode,
    consume: impl FnMut(&Step) -> Result<()>,
) -> Result<Summary> {
    if mode.offline {
        run_offline(rows, spec, calibration, mode, consume)
    } else {
        run_causal(rows, spec, calibration, mode, consume)
    }
}

/// The rows of a log from the moment the filter is switched on, `start_s` after the log's first
/// time stamp: a log recorded in a moving car read as by an instrument switched on (or
/// restarted) while driving. The rows before that moment are dropped, and with them a row whose
/// time is not a number; a read error is passed on wherever it comes. The scorer's settling time
/// counts from the first row kept.
pub fn switched_on_after(
    rows: impl Iterator<Item = Result<LogRecord, LogError>>,
    start_s: f64,
) -> impl Iterator<Item = Result<LogRecord, LogError>> {
    let mut first_t_s: Option<f64> = None;
    let mut on = start_s <= 0.0;
    rows.filter(move |row| {
        if on {
            return true;
        }
        let Ok(r) = row else { return true };
        if !r.t_s.is_finite() {
            return false;
        }
        let t0 = *first_t_s.get_or_insert(r.t_s);
        on = r.t_s - t0 >= start_s;
        on
    })
}

/// A moment to switch the filter on, s after a log's first time stamp: refused unless a finite
/// number of at least 0.
pub fn switch_on_moment(start_s: f64) -> anyhow::Result<f64> {
    if !(start_s.is_finite() && start_s >= 0.0) {
        anyhow::bail!("--start-s {start_s}: a time into the log, at least 0 s");
    }
    Ok(start_s)
}

/// The error for a log that ends, `length_s` after its first time stamp, before the moment
/// `start_s` its filter was to be switched on.
pub fn ends_before_switch_on(name: &str, length_s: f64, start_s: f64) -> anyhow::Error {
    // (1e308 as 1e308, not as 309 digits.)
    let start = if start_s.abs() < 1e6 {
        format!("{start_s}")
    } else {
        format!("{start_s:e}")
    };
    anyhow::anyhow!(
        "{name}: the log ends {length_s:.2} s after its first time stamp, before --start-s {start}"
    )
}

fn speed_of(r: &LogRecord, mode: &RunMode) -> Option<f64> {
    let col = if mode.ignore_speed_column {
        None
    } else {
        r.speed_m_s
    };
    col.or(mode.speed_m_s)
}

/// One filter fed sample by sample under the one time policy ([`SampleClock`]: a repeated or
/// NaN stamp is skipped, a gap re-aligns the filter, a corrupt stamp is resumed from), with the
/// calibration applied and every skip counted: what every causal run of the project does, from a
/// log, a live sensor or a simulation.
pub struct SampleFeed {
    filter: Box<dyn Filter + Send>,
    clock: SampleClock,
    summary: Summary,
    calibration: Calibration,
    identity: bool,
}

impl SampleFeed {
    /// A feed into `filter`, with `calibration` applied to every sample.
    pub fn new(filter: Box<dyn Filter + Send>, calibration: &Calibration) -> Self {
        Self {
            summary: Summary {
                checks: InputChecks::for_filter(filter.name()),
                ..Summary::default()
            },
            filter,
            clock: SampleClock::default(),
            calibration: *calibration,
            identity: calibration.is_identity(),
        }
    }

    /// Feed one row (sensor values as read, `line` for the reports) with the speed input of its
    /// time, if any. Returns the step the filter was given (0 for the first sample and after a
    /// gap, where the filter was reset), or `None` where the clock skipped the row.
    pub fn feed(
        &mut self,
        t_s: f64,
        gyro: &Vector3<f64>,
        accel: &Vector3<f64>,
        speed_m_s: Option<f64>,
        line: u64,
    ) -> Option<f64> {
        self.feed_at(t_s, gyro, accel, None, speed_m_s, line)
    }

    /// [`SampleFeed::feed`] for a row read at the die temperature `temp_c` (the calibration's
    /// thermal models then apply).
    pub fn feed_at(
        &mut self,
        t_s: f64,
        gyro: &Vector3<f64>,
        accel: &Vector3<f64>,
        temp_c: Option<f64>,
        speed_m_s: Option<f64>,
        line: u64,
    ) -> Option<f64> {
        self.summary.rows += 1;
        let dt_s = classify(&mut self.clock, t_s, line, &mut self.summary)?;
        if dt_s == 0.0 && self.summary.rows > 1 {
            self.filter.reset();
        }
        let sample = if self.identity {
            ImuSample::new(*gyro, *accel)
        } else {
            self.calibration.apply_at(gyro, accel, temp_c)
        };
        // (A log's speed column goes to the filters that take one, its temperature to those
        // whose bias follows it; `compare` runs every filter on the same log.)
        let outcome = inclino_core::filters::update_with_inputs(
            self.filter.as_mut(),
            &sample,
            dt_s,
            speed_m_s,
            temp_c,
        );
        self.summary.count(outcome, line);
        if outcome == UpdateOutcome::Applied {
            let checks = &mut self.summary.checks;
            checks.observe_accel(&sample.accel_m_s2);
            if speed_m_s.is_some() {
                let at_rest = self.filter.status().at_rest;
                checks.observe_speed(speed_m_s, at_rest, dt_s, line);
            }
        }
        Some(dt_s)
    }

    /// The filter.
    pub fn filter(&self) -> &(dyn Filter + Send) {
        self.filter.as_ref()
    }

    /// The filter, to change it between samples (its speed input, its time direction).
    pub fn filter_mut(&mut self) -> &mut (dyn Filter + Send) {
        self.filter.as_mut()
    }

    /// What was fed and skipped so far.
    pub fn summary(&self) -> &Summary {
        &self.summary
    }

    /// At the end of a run: what was fed and skipped, and what the filter (built from `spec`)
    /// made of its speed input.
    pub fn final_summary(&self, spec: &FilterSpec) -> Summary {
        Summary {
            speed_scale: SpeedScale::of(self.filter(), spec),
            ..self.summary.clone()
        }
    }
}

fn run_causal(
    rows: impl Iterator<Item = Result<LogRecord, LogError>>,
    spec: &FilterSpec,
    calibration: &Calibration,
    mode: RunMode,
    mut consume: impl FnMut(&Step) -> Result<()>,
) -> Result<Summary> {
    let mut feed = SampleFeed::new(spec.build(), calibration);
    for row in rows {
        let record = row?;
        let speed = speed_of(&record, &mode);
        feed.feed_at(
            record.t_s,
            &record.gyro,
            &record.accel,
            record.temp_c,
            speed,
            record.line,
        );
        let filter = feed.filter();
        consume(&Step {
            record: &record,
            attitude: filter.attitude(),
            status: if mode.status {
                filter.status()
            } else {
                FilterStatus::default()
            },
        })?;
    }
    if feed.summary.rows == 0 {
        anyhow::bail!("no data rows (the file has a header only)");
    }
    Ok(feed.final_summary(spec))
}

/// The clock's verdict on a row: `Some(dt)` to feed it (0 after a gap: re-align), `None` to skip.
fn classify(clock: &mut SampleClock, t_s: f64, line: u64, summary: &mut Summary) -> Option<f64> {
    match clock.advance(t_s) {
        TimeStep::First => Some(0.0),
        TimeStep::Step { dt_s } => Some(dt_s),
        TimeStep::NotIncreasing { .. } => {
            summary.bad_time += 1;
            summary.bad_time_first_line.get_or_insert(line);
            None
        }
        TimeStep::Gap { dt_s } => {
            summary.gaps.push((line, dt_s));
            Some(0.0)
        }
        TimeStep::Resumed { .. } => {
            summary.resumed.push(line);
            Some(0.0)
        }
    }
}

fn run_offline(
    rows: impl Iterator<Item = Result<LogRecord, LogError>>,
    spec: &FilterSpec,
    calibration: &Calibration,
    mode: RunMode,
    mut consume: impl FnMut(&Step) -> Result<()>,
) -> Result<Summary> {
    let records: Vec<LogRecord> = rows.collect::<Result<_, _>>()?;
    if records.is_empty() {
        anyhow::bail!("no data rows (the file has a header only)");
    }
    let mut summary = Summary {
        rows: records.len() as u64,
        checks: InputChecks::for_filter(spec.build().name()),
        ..Summary::default()
    };
    let mut clock = SampleClock::default();
    // Usable rows (finite, increasing time), split into segments at gaps.
    let mut segments: Vec<Vec<(usize, ImuSample, f64)>> = vec![Vec::new()];
    for (i, r) in records.iter().enumerate() {
        let Some(dt) = classify(&mut clock, r.t_s, r.line, &mut summary) else {
            continue;
        };
        let s = calibration.apply_at(&r.gyro, &r.accel, r.temp_c);
        // The filters' own guard, so that both passes skip what a causal run skips.
        if let Some(skip) = inclino_core::filters::reject_sample(&s, dt) {
            summary.count(skip, r.line);
            continue;
        }
        summary.checks.observe_accel(&s.accel_m_s2);
        if dt == 0.0 && !segments.last().is_some_and(|s| s.is_empty()) {
            segments.push(Vec::new());
        }
        if let Some(seg) = segments.last_mut() {
            seg.push((i, s, dt));
        }
    }
    let mut attitude: Vec<Option<UnitQuaternion<f64>>> = vec![None; records.len()];
    for seg in segments.iter().filter(|s| !s.is_empty()) {
        let samples: Vec<ImuSample> = seg.iter().map(|x| x.1).collect();
        let dts: Vec<f64> = seg.iter().map(|x| x.2).collect();
        let speeds: Vec<f64> = seg
            .iter()
            .map(|x| speed_of(&records[x.0], &mode).unwrap_or(f64::NAN))
            .collect();
        let temps: Vec<f64> = seg
            .iter()
            .map(|x| records[x.0].temp_c.unwrap_or(f64::NAN))
            .collect();
        let mut out = vec![UnitQuaternion::identity(); seg.len()];
        let mut w = vec![0.0; seg.len()];
        let (mut fwd, mut bwd) = (spec.build(), spec.build());
        forward_backward(
            &samples,
            &dts,
            SideInputs {
                speed_m_s: &speeds,
                temp_c: &temps,
            },
            fwd.as_mut(),
            bwd.as_mut(),
            &mut out,
            &mut w,
        );
        for (k, x) in seg.iter().enumerate() {
            attitude[x.0] = Some(out[k]);
        }
    }
    let status = FilterStatus {
        initialising: false,
        ..FilterStatus::default()
    };
    let mut held = UnitQuaternion::identity();
    for (r, a) in records.iter().zip(attitude) {
        if let Some(q) = a {
            held = q;
        }
        consume(&Step {
            record: r,
            attitude: held,
            status,
        })?;
    }
    Ok(summary)
}

/// A duration for a message: three decimals, or three significant digits where it is huge (a
/// corrupt stamp of 1e308 is no 309-digit number).
fn seconds(s: f64) -> String {
    if s.abs() < 1e6 {
        format!("{s:.3}")
    } else {
        format!("{s:.3e}")
    }
}

//! Time-stamp checks between consecutive samples of a log or a live stream.
//!
//! Policy (documented in docs/bad-input.md): a sample whose time does not increase is **skipped**;
//! a gap longer than `max_gap_s` (default 1 s) makes the filter **re-align** (reset, then align
//! again from the samples after the gap), because the attitude after an unobserved second is
//! unknown. A gap after which the time comes back to where it was before it (one corrupt,
//! far-future stamp) is **resumed**: the time continues from before the gap and the filter
//! re-aligns once more, so one bad stamp costs a re-alignment, not the rest of the log. All are
//! reported by the caller with the line number.

use crate::filters::Filter;

/// What happened between the previous accepted sample and this one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeStep {
    /// The first sample (or the first after a reset): feed it with `dt_s = 0`.
    First,
    /// A normal step of `dt_s` seconds.
    Step {
        /// Time since the previous accepted sample, s.
        dt_s: f64,
    },
    /// The time stamp is not after the previous one (or is not finite): skip the sample.
    NotIncreasing {
        /// The offending difference, s (≤ 0, or NaN).
        dt_s: f64,
    },
    /// A gap longer than allowed: reset the filter and start again from this sample.
    Gap {
        /// The length of the gap, s.
        dt_s: f64,
    },
    /// The time came back, within a normal step, to where it was before the last gap: the gap's
    /// stamp was corrupt. Reset the filter and start again from this sample.
    Resumed {
        /// The time since the last sample before the gap, s.
        dt_s: f64,
    },
}

impl TimeStep {
    /// The step to feed `filter` with under the policy above: `None` to skip the sample; 0 for
    /// the first sample, and after a gap, where `filter` is reset first.
    pub fn dt_for(self, filter: &mut dyn Filter) -> Option<f64> {
        match self {
            Self::First => Some(0.0),
            Self::Step { dt_s } => Some(dt_s),
            Self::NotIncreasing { .. } => None,
            Self::Gap { .. } | Self::Resumed { .. } => {
                filter.reset();
                Some(0.0)
            }
        }
    }
}

/// Tracks the last accepted time stamp.
#[derive(Debug, Clone, Copy)]
pub struct SampleClock {
    max_gap_s: f64,
    last_t_s: Option<f64>,
    /// The last accepted stamp before a gap, until a normal step after the gap confirms it.
    before_gap_t_s: Option<f64>,
}

impl SampleClock {
    /// Default largest gap treated as a normal step, s.
    pub const DEFAULT_MAX_GAP_S: f64 = 1.0;

    /// A clock that treats gaps above `max_gap_s` as [`TimeStep::Gap`].
    pub fn new(max_gap_s: f64) -> Self {
        Self {
            max_gap_s,
            last_t_s: None,
            before_gap_t_s: None,
        }
    }

    /// Classify the sample stamped `t_s` and, unless it is skipped, accept it.
    pub fn advance(&mut self, t_s: f64) -> TimeStep {
        let Some(last) = self.last_t_s else {
            if !t_s.is_finite() {
                return TimeStep::NotIncreasing { dt_s: f64::NAN };
            }
            self.last_t_s = Some(t_s);
            return TimeStep::First;
        };
        let dt_s = t_s - last;
        if !dt_s.is_finite() || dt_s <= 0.0 {
            if let Some(before) = self.before_gap_t_s {
                let since = t_s - before;
                if since > 0.0 && since <= self.max_gap_s {
                    self.last_t_s = Some(t_s);
                    self.before_gap_t_s = None;
                    return TimeStep::Resumed { dt_s: since };
                }
            }
            return TimeStep::NotIncreasing { dt_s };
        }
        self.last_t_s = Some(t_s);
        if dt_s > self.max_gap_s {
            self.before_gap_t_s = Some(last);
            TimeStep::Gap { dt_s }
        } else {
            self.before_gap_t_s = None;
            TimeStep::Step { dt_s }
        }
    }
}

impl Default for SampleClock {
    fn default() -> Self {
        Self::new(Self::DEFAULT_MAX_GAP_S)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_step_fed_to_a_filter_skips_repeats_and_resets_after_a_gap() {
        use crate::filters::complementary::Complementary;
        use crate::sample::ImuSample;
        let mut f = Complementary::default();
        let level = ImuSample::new(
            nalgebra::Vector3::zeros(),
            nalgebra::Vector3::new(0.0, 0.0, 9.81),
        );
        let mut c = SampleClock::default();
        // Steps of 1/128 s: exact in binary.
        for i in 0..200 {
            let dt = c.advance(f64::from(i) / 128.0).dt_for(&mut f);
            assert_eq!(dt, Some(if i == 0 { 0.0 } else { 1.0 / 128.0 }), "{i}");
            f.update(&level, dt.unwrap_or(0.0));
        }
        assert!(!f.status().initialising);
        assert_eq!(c.advance(1.0).dt_for(&mut f), None);
        assert!(!f.status().initialising);
        assert_eq!(c.advance(9.0).dt_for(&mut f), Some(0.0));
        assert!(f.status().initialising, "the gap re-aligns the filter");
    }

    #[test]
    fn classifies_steps_repeats_and_gaps() {
        let mut c = SampleClock::default();
        assert!(matches!(
            c.advance(f64::NAN),
            TimeStep::NotIncreasing { .. }
        ));
        assert_eq!(c.advance(0.0), TimeStep::First);
        assert_eq!(c.advance(0.01), TimeStep::Step { dt_s: 0.01 });
        assert!(matches!(c.advance(0.01), TimeStep::NotIncreasing { .. }));
        assert!(matches!(c.advance(0.005), TimeStep::NotIncreasing { .. }));
        assert!(matches!(
            c.advance(f64::NAN),
            TimeStep::NotIncreasing { .. }
        ));
        assert!(matches!(c.advance(5.0), TimeStep::Gap { dt_s } if (dt_s - 4.99).abs() < 1e-12));
        assert!(matches!(c.advance(5.01), TimeStep::Step { .. }));
        // After a confirmed gap, a return to before it is a repeat, not a resumption.
        assert!(matches!(c.advance(0.02), TimeStep::NotIncreasing { .. }));
    }

    #[test]
    fn one_corrupt_future_stamp_costs_a_realignment_not_the_rest_of_the_log() {
        let mut c = SampleClock::default();
        for i in 0..100 {
            c.advance(f64::from(i) * 0.01);
        }
        assert!(matches!(c.advance(1e9), TimeStep::Gap { .. }));
        assert!(
            matches!(c.advance(1.0), TimeStep::Resumed { dt_s } if (dt_s - 0.01).abs() < 1e-9),
            "the time continues from before the corrupt stamp"
        );
        assert!(matches!(c.advance(1.01), TimeStep::Step { .. }));
        // A real gap followed by its normal steps stays a gap.
        assert!(matches!(c.advance(100.0), TimeStep::Gap { .. }));
        assert!(matches!(c.advance(100.01), TimeStep::Step { .. }));
    }
}

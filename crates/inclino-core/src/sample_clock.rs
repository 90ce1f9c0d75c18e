//! Time-stamp checks between consecutive samples of a log or a live stream.
//!
//! Policy (documented in the README): a sample whose time does not increase is **skipped**;
//! a gap longer than `max_gap_s` (default 1 s) makes the filter **re-align** (reset, then align
//! again from the samples after the gap), because the attitude after an unobserved second is
//! unknown. Both are reported by the caller with the line number.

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
}

/// Tracks the last accepted time stamp.
#[derive(Debug, Clone, Copy)]
pub struct SampleClock {
    max_gap_s: f64,
    last_t_s: Option<f64>,
}

impl SampleClock {
    /// Default largest gap treated as a normal step, s.
    pub const DEFAULT_MAX_GAP_S: f64 = 1.0;

    /// A clock that treats gaps above `max_gap_s` as [`TimeStep::Gap`].
    pub fn new(max_gap_s: f64) -> Self {
        Self {
            max_gap_s,
            last_t_s: None,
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
            return TimeStep::NotIncreasing { dt_s };
        }
        self.last_t_s = Some(t_s);
        if dt_s > self.max_gap_s {
            TimeStep::Gap { dt_s }
        } else {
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
    }
}

//! Time-stamp checks between consecutive samples of a log or a live stream.
//!
//! Policy (documented in the README): a sample whose time does not increase is **skipped**;
//! a gap longer than `max_gap_s` (default 1 s) makes the filter **re-align** (reset, then align
//! again from the samples after the gap), because the attitude after an unobserved second is
//! unknown. Both are reported by the caller with the line number.

use crate::filter::Filter;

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

impl TimeStep {
    /// The step to feed `filter` with under the policy above: `None` to skip the sample; 0 for
    /// the first sample, and after a gap, where `filter` is reset first.
    pub fn dt_for(self, filter: &mut dyn Filter) -> Option<f64> {
        match self {
            Self::First => Some(0.0),
            Self::Step { dt_s } => Some(dt_s),
            Self::NotIncreasing { .. } => None,
            Self::Gap { .. } => {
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
    fn the_step_fed_to_a_filter_skips_repeats_and_resets_after_a_gap() {
        use crate::complementary::Complementary;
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
    }
}

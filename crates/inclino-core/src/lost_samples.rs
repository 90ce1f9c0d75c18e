//! Samples lost on the line: the rate a filter integrates over a step that is longer than the
//! usual sample interval.
//!
//! A serial line that drops a few bytes, a USB hiccup or a busy host loses samples, and the next
//! step is longer than the usual interval. A filter that integrates that one sample's rate over
//! the whole step integrates its noise and the sensor's vibration with it: the road's ±3 °/s at
//! 12 Hz over half a second is 1.8° of tilt. Instead:
//! * a step of up to [`GAP_STEPS`] usual intervals lost a sample or two: each lost one is taken
//!   as the mean of its neighbours (`ω_prev`, `ω`), so the rate over the step is
//!   `(ω u + (ω_prev + ω)/2 (h − u)) / h` for the usual interval `u`;
//! * a longer step is a **gap**: the best rate over it is the mean of the last half second before
//!   it (the caller's running mean), in which the vibration has averaged out. The one sample after
//!   a gap stands for none of the time before it, and a filter should not take it as a
//!   measurement of that time.
//!
//! The usual interval is the mean of the steps that are not gaps, so a sensor of any rate, and
//! one whose rate changes, is followed; [`GAPS_IN_A_ROW`] gaps in a row are a new, slower rate.
use nalgebra::Vector3;

/// A step longer than this many usual intervals is a gap.
pub const GAP_STEPS: f64 = 3.0;

/// A step longer than this many usual intervals lost samples (below it: the clock's jitter).
/// (A usual interval exists only after a first step, so the previous rate is then known.)
pub const LOST_STEPS: f64 = 1.5;

/// This many gaps in a row are not gaps but a slower rate: the usual interval starts again.
pub const GAPS_IN_A_ROW: u32 = 3;

/// What a step was.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepKind {
    /// The usual interval (or the first step).
    Regular,
    /// A sample or two lost: the rate over the step includes their mean.
    SamplesLost,
    /// A gap: the rate over the step is the mean before it.
    Gap,
}

/// The usual sample interval and the last rate, for the rate over a step.
#[derive(Debug, Clone, Copy, Default)]
pub struct LostSamples {
    /// The usual sample interval, s (0: none yet).
    pub usual_interval_s: f64,
    /// The last sample's rate, rad/s.
    pub prev_gyro_rad_s: Option<Vector3<f64>>,
    /// Gaps in a row so far.
    pub gaps_in_a_row: u32,
}

impl LostSamples {
    /// Classify a step of `dt_s` ending with the rate `gyro_rad_s`, and the rate to integrate
    /// over it; `mean_before_rad_s` is the caller's running mean of the rate before this sample.
    #[inline]
    pub fn step(
        &mut self,
        dt_s: f64,
        gyro_rad_s: &Vector3<f64>,
        mean_before_rad_s: &Vector3<f64>,
    ) -> (StepKind, Vector3<f64>) {
        let prev = self.prev_gyro_rad_s.replace(*gyro_rad_s);
        if self.gaps_in_a_row >= GAPS_IN_A_ROW {
            self.usual_interval_s = 0.0;
            self.gaps_in_a_row = 0;
        }
        let u = self.usual_interval_s;
        let kind = if u > 0.0 && dt_s > GAP_STEPS * u {
            self.gaps_in_a_row += 1;
            StepKind::Gap
        } else if u > 0.0 && dt_s > LOST_STEPS * u {
            StepKind::SamplesLost
        } else {
            StepKind::Regular
        };
        if kind != StepKind::Gap {
            self.gaps_in_a_row = 0;
            if dt_s > 0.0 {
                self.usual_interval_s = if u > 0.0 { u + (dt_s - u) * 0.01 } else { dt_s };
            }
        }
        let rate = match (kind, prev) {
            (StepKind::Gap, _) => *mean_before_rad_s,
            (StepKind::SamplesLost, Some(p)) => {
                (gyro_rad_s * u + (p + gyro_rad_s) * (0.5 * (dt_s - u))) / dt_s
            }
            _ => *gyro_rad_s,
        };
        (kind, rate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_usual_interval_is_followed_and_longer_steps_are_told_apart() {
        let mut l = LostSamples::default();
        let w = Vector3::new(0.1, 0.0, 0.0);
        let mean = Vector3::new(0.05, 0.0, 0.0);
        assert_eq!(l.step(0.0, &w, &mean).0, StepKind::Regular);
        for _ in 0..100 {
            assert_eq!(l.step(0.01, &w, &mean).0, StepKind::Regular);
        }
        assert!((l.usual_interval_s - 0.01).abs() < 1e-12);
        // Jitter is not a loss.
        assert_eq!(l.step(0.014, &w, &mean).0, StepKind::Regular);
        // One sample lost: the rate over the step is the mean of the two samples for its
        // first half and the sample for its second.
        let w2 = Vector3::new(0.3, 0.0, 0.0);
        let u = l.usual_interval_s;
        let (kind, rate) = l.step(0.02, &w2, &mean);
        assert_eq!(kind, StepKind::SamplesLost);
        let want = (0.3 * u + 0.2 * (0.02 - u)) / 0.02;
        assert!((rate.x - want).abs() < 1e-12, "{} vs {want}", rate.x);
        // A gap: the mean before it, and the usual interval is not moved by it.
        let before = l.usual_interval_s;
        assert_eq!(l.step(0.5, &w2, &mean), (StepKind::Gap, mean));
        assert_eq!(l.usual_interval_s, before);
    }

    #[test]
    fn a_slower_sensor_is_followed() {
        let mut l = LostSamples::default();
        let w = Vector3::zeros();
        for _ in 0..1000 {
            l.step(0.01, &w, &w);
        }
        // The sensor switched to 50 Hz: two steps are losses, then the interval follows.
        let kinds: usize = (0..1000)
            .filter(|_| l.step(0.02, &w, &w).0 == StepKind::SamplesLost)
            .count();
        assert!(kinds < 100, "{kinds} of 1000 steps taken as losses");
        assert!((l.usual_interval_s - 0.02).abs() < 1e-3);
        // Down to 10 Hz: three gaps, then the new rate is the usual one.
        let gaps = (0..100)
            .filter(|_| l.step(0.1, &w, &w).0 == StepKind::Gap)
            .count();
        assert_eq!(gaps, 3);
        assert!((l.usual_interval_s - 0.1).abs() < 1e-3);
    }
}

//! The gyro bias's uncertainty as the die temperature moves: a MEMS gyro's zero rate follows its
//! temperature (the MPU6050's datasheet: ±20 °/s over −40…85 °C; a typical part ±1 °/s over a
//! cab's 0–70 °C), so a bias estimated at one temperature is known less well at another. The
//! bias-estimating filters model that as a random walk over temperature: each °C the (smoothed)
//! die temperature moves adds `σ_T²` to the variance of each axis's bias, which makes the filter
//! learn the new bias from the motion at once instead of waiting for the next rest. A constant
//! temperature adds nothing; a filter never told a temperature behaves as without it.

/// Time constant of the temperature's smoothing, s: the sensor's reading noise (a few hundredths
/// of a °C) and a bad read are averaged out; a cab warms over minutes.
pub const SMOOTHING_S: f64 = 5.0;

/// The smoothed temperature must move this far from where it last added variance, °C, before it
/// adds again (what is left of the noise after smoothing never adds up).
pub const STEP_C: f64 = 0.2;

/// Readings outside this range, °C, are not a die temperature (a bad read): ignored.
pub const PLAUSIBLE_C: core::ops::RangeInclusive<f64> = -60.0..=150.0;

/// The temperature's part of a gyro-bias estimator's state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BiasThermalWalk {
    /// The reading given for the next sample, °C.
    pending_c: Option<f64>,
    /// The smoothed temperature, °C.
    smoothed_c: Option<f64>,
    /// Where the smoothed temperature last added variance, °C.
    reference_c: f64,
}

impl BiasThermalWalk {
    /// The die temperature read with the next sample, °C (not finite or implausible: ignored).
    pub fn set_temperature_c(&mut self, temp_c: f64) {
        if PLAUSIBLE_C.contains(&temp_c) {
            self.pending_c = Some(temp_c);
        }
    }

    /// The smoothed die temperature, °C, once one was given.
    pub fn temperature_c(&self) -> Option<f64> {
        self.smoothed_c
    }

    /// Take the reading given for this sample (`dt_s` after the previous one): the variance to
    /// add to each axis's bias, (rad/s)², for a walk of `walk_rad_s_rt_c` rad/s/√°C.
    #[inline]
    pub fn step(&mut self, dt_s: f64, walk_rad_s_rt_c: f64) -> f64 {
        let Some(t) = self.pending_c.take() else {
            return 0.0;
        };
        let smoothed = match self.smoothed_c {
            None => {
                self.reference_c = t;
                t
            }
            Some(s) => s + (t - s) * (dt_s / SMOOTHING_S).clamp(0.0, 1.0),
        };
        self.smoothed_c = Some(smoothed);
        let moved_c = (smoothed - self.reference_c).abs();
        if moved_c < STEP_C {
            return 0.0;
        }
        self.reference_c = smoothed;
        walk_rad_s_rt_c * walk_rad_s_rt_c * moved_c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_steady_temperature_adds_nothing_and_a_warm_up_adds_its_degrees() {
        let walk = 0.01;
        let mut w = BiasThermalWalk::default();
        // 10 minutes at 25 °C, with ±0.05 °C of reading noise: nothing.
        let mut added = 0.0;
        for i in 0..60_000 {
            let noise = 0.05 * if i % 2 == 0 { 1.0 } else { -1.0 };
            w.set_temperature_c(25.0 + noise);
            added += w.step(0.01, walk);
        }
        assert_eq!(added, 0.0);
        // A warm-up of 10 °C: 10 °C of walk, give or take the last step not yet taken.
        for i in 0..60_000 {
            w.set_temperature_c(25.0 + 10.0 * f64::from(i) / 60_000.0);
            added += w.step(0.01, walk);
        }
        let degrees = added / (walk * walk);
        assert!((9.5..=10.0).contains(&degrees), "{degrees}");
        // No reading: nothing; a bad read: ignored.
        assert_eq!(w.step(0.01, walk), 0.0);
        w.set_temperature_c(f64::NAN);
        w.set_temperature_c(-300.0);
        assert_eq!(w.step(0.01, walk), 0.0);
    }
}

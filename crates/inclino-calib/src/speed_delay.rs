//! How old a speed source's fixes are when they arrive (`inclino calibrate speed-delay`): the
//! `vehicle` filter compares each fix with its own speed estimate of the fix's time
//! (`speed_delay_s`); the mean square of those residuals over drives logged with the source is
//! smallest at the fixes' true age.
use inclino_core::filters::vehicle_tilt::{VehicleTilt, VehicleTiltParams, SPEED_HISTORY_S};
use inclino_core::filters::{Filter, Restorable, SpeedAided};
use inclino_core::sample_clock::TimeStep;
use inclino_core::ImuSample;

use crate::CalibError;

/// Fewest speed fixes over the drives.
pub const MIN_FIXES: usize = 20;
/// Most candidate ages (each runs the filter over every drive once).
pub const MOST_AGES: f64 = 1000.0;

/// A drive's usable samples: the calibrated sample, its time step, and the speed fix that arrived
/// with it.
#[derive(Debug, Clone, Default)]
pub struct Drive {
    samples: Vec<(ImuSample, TimeStep, Option<f64>)>,
    fixes: usize,
}

impl Drive {
    /// Add a sample with its time step and its fix; a step that does not increase, a non-finite
    /// sample, or a non-finite fix is left out (the time policy of every log).
    pub fn push(&mut self, sample: ImuSample, step: TimeStep, fix: Option<f64>) {
        if matches!(step, TimeStep::NotIncreasing { .. }) || !sample.is_finite() {
            return;
        }
        let fix = fix.filter(|v| v.is_finite());
        self.fixes += usize::from(fix.is_some());
        self.samples.push((sample, step, fix));
    }

    /// The speed fixes kept.
    pub fn fixes(&self) -> usize {
        self.fixes
    }
}

/// Mean square speed residual, (m/s)², and its count over the drives, with the fixes taken as
/// `age_s` old (0: current; the filter's own measurement of the age, `speed_delay_max_s`, is
/// off, so that each candidate is what it says).
pub fn mean_square_residual(
    drives: &[Drive],
    params: &VehicleTiltParams,
    age_s: f64,
) -> (f64, u64) {
    let params = VehicleTiltParams {
        speed_delay_s: age_s,
        speed_delay_max_s: 0.0,
        ..*params
    };
    let (mut sum, mut n) = (0.0, 0u64);
    for d in drives {
        // (A reset after a gap keeps the residuals: they are the run's.)
        let mut f = VehicleTilt::new(params);
        for &(s, step, fix) in &d.samples {
            let Some(dt) = step.dt_for(&mut f) else {
                continue;
            };
            if let Some(v) = fix {
                f.set_speed(v);
            }
            f.update(&s, dt);
        }
        let (a, b) = f.state().speed_residuals;
        sum += a;
        n += b;
    }
    (if n > 0 { sum / n as f64 } else { f64::NAN }, n)
}

/// The residual at each candidate age and the best one.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedDelayFit {
    /// `(age, s; mean square residual, (m/s)²)` from 0 to the longest age tried.
    pub ages: Vec<(f64, f64)>,
    /// The age with the smallest residual, s.
    pub best_age_s: f64,
    /// Its mean square residual, (m/s)².
    pub best_ms: f64,
    /// The mean square residual with the fixes taken as current, (m/s)².
    pub at_zero_ms: f64,
    /// Speed fixes over the drives.
    pub fixes: usize,
}

/// Refuse candidate ages the filter cannot compare with (beyond its speed history) or too many
/// of them; before any drive is read.
pub fn check_ages(step_s: f64, max_s: f64) -> Result<(), CalibError> {
    if !(step_s > 0.0 && (0.0..=SPEED_HISTORY_S + 1e-9).contains(&max_s)) {
        return Err(CalibError::Data(format!(
            "--step-s must be > 0 and --max-s within 0…{SPEED_HISTORY_S} s (the filter's speed history), got {step_s} and {max_s}"
        )));
    }
    if max_s / step_s > MOST_AGES {
        return Err(CalibError::Data(format!(
            "--max-s / --step-s is {:.0} candidate ages: at most {MOST_AGES} (a step of at least {} s here)",
            max_s / step_s,
            max_s / MOST_AGES
        )));
    }
    Ok(())
}

/// Try ages `0, step_s, 2 step_s, … max_s` and keep the best.
pub fn fit_speed_delay(
    drives: &[Drive],
    params: &VehicleTiltParams,
    step_s: f64,
    max_s: f64,
) -> Result<SpeedDelayFit, CalibError> {
    check_ages(step_s, max_s)?;
    let fixes: usize = drives.iter().map(Drive::fixes).sum();
    if fixes < MIN_FIXES {
        return Err(CalibError::Data(format!(
            "only {fixes} speed fixes in the logs: at least {MIN_FIXES} are needed (a few minutes of driving with speed changes)"
        )));
    }
    let steps = (max_s / step_s).round() as usize;
    let ages: Vec<(f64, f64)> = (0..=steps)
        .map(|k| {
            let age = (k as f64 * step_s).min(max_s);
            (age, mean_square_residual(drives, params, age).0)
        })
        .collect();
    let (best_age_s, best_ms) = ages
        .iter()
        .copied()
        .filter(|(_, r)| r.is_finite())
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .ok_or_else(|| CalibError::Data("no residuals (no fix was used)".into()))?;
    let at_zero_ms = ages.first().map_or(f64::NAN, |r| r.1);
    Ok(SpeedDelayFit {
        ages,
        best_age_s,
        best_ms,
        at_zero_ms,
        fixes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use inclino_core::nalgebra::Vector3;

    #[test]
    fn ages_beyond_the_history_and_too_few_fixes_are_refused() {
        assert!(check_ages(0.01, 1.0).is_ok());
        for (step, max) in [(0.0, 1.0), (0.01, -1.0), (0.01, 5.0), (f64::NAN, 1.0)] {
            let e = check_ages(step, max).unwrap_err().to_string();
            assert!(e.contains("speed history"), "{step} {max}: {e}");
        }
        assert!(check_ages(1e-4, 1.0)
            .unwrap_err()
            .to_string()
            .contains("candidate ages"));
        let mut d = Drive::default();
        let still = ImuSample::new(Vector3::zeros(), Vector3::new(0.0, 0.0, 9.81));
        d.push(still, TimeStep::First, Some(0.0));
        d.push(still, TimeStep::Step { dt_s: 0.01 }, Some(f64::NAN));
        d.push(still, TimeStep::NotIncreasing { dt_s: 0.0 }, Some(0.0));
        assert_eq!(d.fixes(), 1);
        let e = fit_speed_delay(&[d], &VehicleTiltParams::default(), 0.1, 0.5).unwrap_err();
        assert!(e.to_string().contains("only 1 speed fixes"), "{e}");
    }
}

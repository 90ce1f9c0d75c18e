//! The dials' accuracy against a source's truth, as the experiments score it.
use inclino_core::metrics::{inclination_error_rad, roll_pitch_errors_rad, ErrorStats};
use inclino_core::nalgebra::UnitQuaternion;

use inclino_runner::scoring::SETTLE_S;

/// The dials' accuracy against the source's truth (a simulation, or a log with truth columns),
/// from [`SETTLE_S`] after the first sample, as the experiments score it.
#[derive(Default)]
pub struct TruthScore {
    /// Pitch errors, degrees.
    pub pitch: ErrorStats,
    /// Roll errors, degrees.
    pub roll: ErrorStats,
    /// Inclination errors, degrees.
    pub inclination: ErrorStats,
}

impl TruthScore {
    /// Score an attitude `since_start_s` after the first sample.
    pub fn add(
        &mut self,
        since_start_s: f64,
        truth: &UnitQuaternion<f64>,
        q: &UnitQuaternion<f64>,
    ) {
        if since_start_s >= SETTLE_S {
            let (roll, pitch) = roll_pitch_errors_rad(truth, q);
            self.roll.add(roll.to_degrees());
            self.pitch.add(pitch.to_degrees());
            self.inclination
                .add(inclination_error_rad(truth, q).to_degrees());
        }
    }

    /// The closing line, where there was truth to score against.
    pub fn summary(&self) -> Option<String> {
        (self.inclination.count() > 0).then(|| {
            format!(
                "against the source's truth (t ≥ {} s, {} samples): pitch RMSE {:.3}° (max {:.3}°), \
                 roll RMSE {:.3}° (max {:.3}°), inclination RMSE {:.3}°",
                SETTLE_S,
                self.inclination.count(),
                self.pitch.rms(),
                self.pitch.max_abs(),
                self.roll.rms(),
                self.roll.max_abs(),
                self.inclination.rms()
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scores_after_the_settling_time_only() {
        let truth = UnitQuaternion::identity();
        let off = UnitQuaternion::from_euler_angles(0.0, 1f64.to_radians(), 0.0);
        let mut s = TruthScore::default();
        assert_eq!(s.summary(), None);
        s.add(
            SETTLE_S - 0.01,
            &truth,
            &UnitQuaternion::from_euler_angles(0.3, 0.0, 0.0),
        );
        for i in 0..10 {
            s.add(SETTLE_S + f64::from(i), &truth, &off);
        }
        assert_eq!(s.inclination.count(), 10);
        assert!((s.pitch.rms() - 1.0).abs() < 1e-9 && s.roll.rms() < 1e-9);
        let line = s.summary().unwrap();
        assert!(
            line.contains("10 samples") && line.contains("pitch RMSE 1.000°"),
            "{line}"
        );
    }
}

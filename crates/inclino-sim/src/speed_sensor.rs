//! A speed source as a vehicle has one: a GNSS receiver's speed over ground (or an OBD-II or CAN
//! speed), sampled at a few hertz, some fraction of a second old when it is read, with noise.
//!
//! The filters take a speed input per IMU sample ([`Filter::set_speed`]); a real source gives
//! one *fix* now and then. [`SpeedSensor::fixes`] turns a drive's exact speed into what such a
//! source delivers at each IMU sample: the fix that arrived since the previous sample, or NaN.
//!
//! [`Filter::set_speed`]: inclino_core::filter::Filter::set_speed
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// How the speed source samples, delays and disturbs the speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedSensor {
    /// Fixes per second, Hz (a GNSS receiver: 1–10).
    pub rate_hz: f64,
    /// Age of a fix when it arrives, s (GNSS: 0.1–0.5).
    pub delay_s: f64,
    /// 1σ white noise of a fix, m/s.
    pub noise_m_s: f64,
}

impl SpeedSensor {
    /// A typical GNSS receiver of a hobby build: 5 Hz, 0.2 s old, 0.05 m/s.
    pub fn gnss() -> Self {
        Self {
            rate_hz: 5.0,
            delay_s: 0.2,
            noise_m_s: 0.05,
        }
    }

    /// What the source delivers at each of the IMU samples `(t_s, exact speed m/s)` (increasing
    /// time): a fix measured at `k / rate_hz` arrives `delay_s` later, at the first sample at or
    /// after that time, as the speed of its measuring time (interpolated) plus noise; NaN at
    /// every other sample. Deterministic from `seed`.
    pub fn fixes(&self, samples: &[(f64, f64)], seed: u64) -> Vec<f64> {
        let mut out = vec![f64::NAN; samples.len()];
        let (Some(first), Some(last)) = (samples.first(), samples.last()) else {
            return out;
        };
        if !(self.rate_hz > 0.0 && self.rate_hz.is_finite()) {
            return out;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_5eed_u64);
        let period = 1.0 / self.rate_hz;
        let mut k = (first.0 / period).ceil();
        let mut at = 0usize;
        loop {
            let measured = k * period;
            let arrives = measured + self.delay_s;
            if arrives > last.0 {
                break;
            }
            while at < samples.len() && samples[at].0 < arrives {
                at += 1;
            }
            let noise: f64 = StandardNormal.sample(&mut rng);
            if let Some(slot) = out.get_mut(at) {
                *slot = speed_at(samples, measured) + self.noise_m_s * noise;
            }
            k += 1.0;
        }
        out
    }
}

/// The exact speed at `t_s`, linear between samples (held beyond them).
fn speed_at(samples: &[(f64, f64)], t_s: f64) -> f64 {
    let i = samples.partition_point(|s| s.0 < t_s);
    match (
        i.checked_sub(1).and_then(|j| samples.get(j)),
        samples.get(i),
    ) {
        (Some(a), Some(b)) if b.0 > a.0 => a.1 + (b.1 - a.1) * (t_s - a.0) / (b.0 - a.0),
        (_, Some(b)) => b.1,
        (Some(a), None) => a.1,
        (None, None) => f64::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixes_arrive_at_their_rate_late_and_carry_the_speed_of_their_time() {
        // 100 Hz for 10 s, speed = t (1 m/s²).
        let samples: Vec<(f64, f64)> = (0..1000)
            .map(|i| (i as f64 * 0.01, i as f64 * 0.01))
            .collect();
        let exact = SpeedSensor {
            rate_hz: 5.0,
            delay_s: 0.2,
            noise_m_s: 0.0,
        };
        let fixes = exact.fixes(&samples, 1);
        let got: Vec<(f64, f64)> = samples
            .iter()
            .zip(&fixes)
            .filter(|(_, f)| f.is_finite())
            .map(|(s, f)| (s.0, *f))
            .collect();
        // Measured at 0, 0.2, …, 9.6 s; the one of 9.8 s would arrive after the last sample.
        assert_eq!(got.len(), 49);
        for (t, v) in &got {
            // Each arrives 0.2 s after it was measured (at the first sample from then on), and
            // is the speed of then.
            let late = t - 0.2 - v;
            assert!((-1e-9..0.01 + 1e-9).contains(&late), "fix {v} at {t}");
        }
        let noisy = SpeedSensor::gnss().fixes(&samples, 7);
        let errors: Vec<f64> = samples
            .iter()
            .zip(&noisy)
            .filter(|(_, f)| f.is_finite())
            .map(|(s, f)| f - (s.0 - 0.2))
            .collect();
        let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
        assert!(rms > 0.02 && rms < 0.09, "noise rms {rms}");
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&noisy), bits(&SpeedSensor::gnss().fixes(&samples, 7)));
        assert!(SpeedSensor::gnss().fixes(&[], 1).is_empty());
    }
}

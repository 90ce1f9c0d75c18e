//! A speed source as a vehicle has one: a GNSS receiver's speed over ground (or an OBD-II or CAN
//! speed), sampled at a few hertz, some fraction of a second old when it is read, with noise.
//!
//! The filters take a speed input per IMU sample ([`SpeedAided::set_speed`]); a real source gives
//! one *fix* now and then. [`SpeedSensor::fixes`] turns a drive's exact speed into what such a
//! source delivers at each IMU sample: the fix that arrived since the previous sample, or NaN.
//!
//! [`SpeedAided::set_speed`]: inclino_core::filters::SpeedAided::set_speed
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
    /// Whether the source reports only the magnitude (GNSS speed over ground, OBD-II, most
    /// CAN speeds: reversing reads as forward).
    pub unsigned: bool,
    /// Resolution of a fix, m/s (0: none; OBD-II reports whole km/h, 0.278 m/s).
    pub quantum_m_s: f64,
    /// Dropouts: every `.0` s the source is silent for `.1` s (a GNSS receiver under a bridge or
    /// trees, a CAN gateway that stalls); `None`: never.
    pub dropout_s: Option<(f64, f64)>,
    /// What the source reads for a true speed of 1, its scale (1: exact). A wheel speed is
    /// off by its tyres' wear and pressure (a few per cent), and a speedometer's reading, which
    /// some OBD-II adapters relay, may read up to 10 % high by law.
    pub scale: f64,
    /// Whether the scale is exact by the way the source measures (a GNSS receiver's speed, from
    /// the carrier's Doppler shift), so that a filter is told there is none to estimate; a wheel
    /// speed's (CAN, OBD-II) is not.
    pub scale_exact: bool,
    /// Whether each fix is repeated on every IMU sample until the next one arrives (a logger
    /// that writes the last reading on every row), not NaN between fixes.
    pub held: bool,
}

/// The speed sources `inclino experiment vehicle` feeds, by name.
pub const SPEED_SOURCE_NAMES: [&str; 5] = ["can", "obd", "gnss", "gnss-dropouts", "gnss-held"];

impl SpeedSensor {
    /// A typical GNSS receiver of a hobby build: 5 Hz, 0.2 s old, 0.05 m/s, unsigned.
    pub fn gnss() -> Self {
        Self {
            rate_hz: 5.0,
            delay_s: 0.2,
            noise_m_s: 0.05,
            unsigned: true,
            quantum_m_s: 0.0,
            dropout_s: None,
            scale: 1.0,
            scale_exact: true,
            held: false,
        }
    }

    /// A car's CAN wheel speed: 20 Hz, 0.03 s old, 0.02 m/s noise, 0.01 m/s resolution,
    /// unsigned.
    pub fn can() -> Self {
        Self {
            rate_hz: 20.0,
            delay_s: 0.03,
            noise_m_s: 0.02,
            unsigned: true,
            quantum_m_s: 0.01,
            dropout_s: None,
            scale: 1.0,
            scale_exact: false,
            held: false,
        }
    }

    /// OBD-II PID 0x0D through an ELM327 adapter: about 10 Hz, 0.1 s old, whole km/h,
    /// unsigned.
    pub fn obd() -> Self {
        Self {
            rate_hz: 10.0,
            delay_s: 0.1,
            noise_m_s: 0.0,
            unsigned: true,
            quantum_m_s: 1.0 / 3.6,
            dropout_s: None,
            scale: 1.0,
            scale_exact: false,
            held: false,
        }
    }

    /// [`gnss`](Self::gnss) silent for 5 s every 30 s.
    pub fn gnss_with_dropouts() -> Self {
        Self {
            dropout_s: Some((30.0, 5.0)),
            ..Self::gnss()
        }
    }

    /// A phone's GNSS speed as a logging app writes it: [`gnss`](Self::gnss) at 1 Hz, the last
    /// fix repeated on every row until the next.
    pub fn gnss_held() -> Self {
        Self {
            rate_hz: 1.0,
            held: true,
            ..Self::gnss()
        }
    }

    /// A source by name (see [`SPEED_SOURCE_NAMES`]).
    pub fn named(name: &str) -> Option<Self> {
        Some(match name {
            "can" => Self::can(),
            "obd" => Self::obd(),
            "gnss" => Self::gnss(),
            "gnss-dropouts" => Self::gnss_with_dropouts(),
            "gnss-held" => Self::gnss_held(),
            _ => return None,
        })
    }

    /// What the source delivers at each of the IMU samples `(t_s, exact speed m/s)` (increasing
    /// time): a fix measured at `k / rate_hz` arrives `delay_s` later, at the first sample at or
    /// after that time, as the speed of its measuring time (interpolated) plus noise; at every
    /// other sample NaN, or the last fix where the source is [`held`](Self::held).
    /// Deterministic from `seed`.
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
            let silent = self
                .dropout_s
                .is_some_and(|(every, length)| every > 0.0 && measured % every >= every - length);
            if let (Some(slot), false) = (out.get_mut(at), silent) {
                let mut v = self.scale * speed_at(samples, measured) + self.noise_m_s * noise;
                if self.unsigned {
                    v = v.abs();
                }
                if self.quantum_m_s > 0.0 {
                    v = (v / self.quantum_m_s).round() * self.quantum_m_s;
                }
                *slot = v;
            }
            k += 1.0;
        }
        if self.held {
            let mut last = f64::NAN;
            for v in &mut out {
                if v.is_nan() {
                    *v = last;
                } else {
                    last = *v;
                }
            }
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
            unsigned: false,
            quantum_m_s: 0.0,
            dropout_s: None,
            scale: 1.0,
            scale_exact: true,
            held: false,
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

    #[test]
    fn an_unsigned_quantised_source_with_dropouts_reads_reversing_as_forward_and_falls_silent() {
        // −2 m/s (reversing) for 60 s at 100 Hz.
        let samples: Vec<(f64, f64)> = (0..6000).map(|i| (i as f64 * 0.01, -2.04)).collect();
        let obd = SpeedSensor::obd().fixes(&samples, 1);
        let got: Vec<f64> = obd.iter().copied().filter(|f| f.is_finite()).collect();
        assert!(!got.is_empty());
        for v in &got {
            // 2.04 m/s = 7.34 km/h, reported as 7 km/h.
            assert!((v - 7.0 / 3.6).abs() < 1e-12, "{v}");
        }
        let gaps = SpeedSensor::gnss_with_dropouts().fixes(&samples, 1);
        let silent = |from: f64, to: f64| {
            samples
                .iter()
                .zip(&gaps)
                .filter(|(s, f)| s.0 >= from && s.0 < to && f.is_finite())
                .count()
        };
        assert_eq!(silent(25.5, 30.0), 0, "fixes during the dropout");
        assert!(silent(31.0, 35.0) >= 19, "fixes after the dropout");
        assert!(SpeedSensor::named("can").is_some() && SpeedSensor::named("radar").is_none());
    }

    #[test]
    fn a_held_source_repeats_each_fix_on_every_sample_until_the_next() {
        // 100 Hz for 10 s, speed = t (1 m/s²).
        let samples: Vec<(f64, f64)> = (0..1000)
            .map(|i| (i as f64 * 0.01, i as f64 * 0.01))
            .collect();
        let held = SpeedSensor::gnss_held().fixes(&samples, 1);
        let sparse = SpeedSensor {
            held: false,
            ..SpeedSensor::gnss_held()
        }
        .fixes(&samples, 1);
        // NaN until the first fix (measured at 0 s, arriving 0.2 s later); then the last fix.
        let first = sparse.iter().position(|f| f.is_finite());
        assert_eq!(first, Some(20));
        assert!(held[..20].iter().all(|f| f.is_nan()));
        let mut last = f64::NAN;
        for (h, s) in held.iter().zip(&sparse).skip(20) {
            if s.is_finite() {
                last = *s;
            }
            assert_eq!(h.to_bits(), last.to_bits());
        }
        // 1 Hz: ten fixes, each held for 100 samples.
        let changes = held[20..].windows(2).filter(|w| w[0] != w[1]).count();
        assert_eq!(changes, 9, "ten fixes");
    }
}

//! Static (or steady) intervals of a continuous log.
//!
//! A sample is *steady* when, over a window centred on it (default 1 s), the summed variance of
//! the three gyro axes and that of the three accelerometer axes are both below their thresholds.
//! The thresholds adapt to the sensor: `threshold_factor` (default 9, i.e. 3× in standard
//! deviation) times the 10th percentile of the windowed variance over the file — the noise floor
//! of the quietest stretches. Runs of steady samples at least `min_duration_s` (default 1.5 s) long,
//! trimmed by half a window at each end, are the intervals. The thresholds are reported.
use nalgebra::Vector3;
use serde::Serialize;

use crate::series::RawSeries;

/// Detection settings.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct DetectorSettings {
    /// Window length, s.
    pub window_s: f64,
    /// Shortest interval kept, s.
    pub min_duration_s: f64,
    /// Threshold = factor × noise-floor variance.
    pub threshold_factor: f64,
}

impl Default for DetectorSettings {
    fn default() -> Self {
        Self {
            window_s: 1.0,
            min_duration_s: 1.5,
            threshold_factor: 9.0,
        }
    }
}

/// One steady interval.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Interval {
    /// First sample.
    pub start: usize,
    /// One past the last sample.
    pub end: usize,
    /// Mean raw gyro.
    pub gyro_mean: [f64; 3],
    /// Mean raw accelerometer.
    pub accel_mean: [f64; 3],
    /// Standard deviation of the raw gyro per axis.
    pub gyro_std: [f64; 3],
}

impl Interval {
    /// Mean raw gyro as a vector.
    pub fn gyro(&self) -> Vector3<f64> {
        Vector3::from(self.gyro_mean)
    }
    /// Mean raw accelerometer as a vector.
    pub fn accel(&self) -> Vector3<f64> {
        Vector3::from(self.accel_mean)
    }
    /// Samples in the interval.
    pub fn len(&self) -> usize {
        self.end - self.start
    }
    /// Empty interval.
    pub fn is_empty(&self) -> bool {
        self.end <= self.start
    }
}

/// What the detector found and the thresholds it used.
#[derive(Debug, Clone, Serialize)]
pub struct Detection {
    /// Settings used.
    pub settings: DetectorSettings,
    /// Gyro summed-variance threshold, raw units².
    pub gyro_variance_threshold: f64,
    /// Accelerometer summed-variance threshold, raw units².
    pub accel_variance_threshold: f64,
    /// The intervals, in time order.
    pub intervals: Vec<Interval>,
}

fn windowed_variance(v: &[Vector3<f64>], half: usize) -> Vec<f64> {
    let n = v.len();
    let mut s1 = vec![Vector3::zeros(); n + 1];
    let mut s2 = vec![Vector3::zeros(); n + 1];
    for i in 0..n {
        s1[i + 1] = s1[i] + v[i];
        s2[i + 1] = s2[i] + v[i].component_mul(&v[i]);
    }
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(half), (i + half + 1).min(n));
            let m = (b - a) as f64;
            let mean = (s1[b] - s1[a]) / m;
            let var = (s2[b] - s2[a]) / m - mean.component_mul(&mean);
            var.iter().map(|x| x.max(0.0)).sum()
        })
        .collect()
}

fn percentile(v: &[f64], p: f64) -> f64 {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return f64::NAN;
    }
    s.sort_by(f64::total_cmp);
    s[((p * (s.len() - 1) as f64).round() as usize).min(s.len() - 1)]
}

/// Summarise samples `[a, b)` of a series.
pub fn summarise(s: &RawSeries, a: usize, b: usize) -> Interval {
    let n = (b - a).max(1) as f64;
    let g: Vector3<f64> = s.gyro[a..b].iter().sum::<Vector3<f64>>() / n;
    let acc: Vector3<f64> = s.accel[a..b].iter().sum::<Vector3<f64>>() / n;
    let var: Vector3<f64> = s.gyro[a..b]
        .iter()
        .map(|x| (x - g).component_mul(&(x - g)))
        .sum::<Vector3<f64>>()
        / n;
    Interval {
        start: a,
        end: b,
        gyro_mean: g.into(),
        accel_mean: acc.into(),
        gyro_std: var.map(f64::sqrt).into(),
    }
}

/// The static intervals of a recording of poses (the default detector), refused when there is
/// none.
pub fn static_poses(s: &RawSeries) -> Result<Detection, crate::CalibError> {
    let d = detect(s, DetectorSettings::default());
    if d.intervals.is_empty() {
        return Err(crate::CalibError::Data(format!(
            "{}: no static interval found; hold the device still for at least 2 s in each pose",
            s.name
        )));
    }
    Ok(d)
}

/// Find the steady intervals of a series.
pub fn detect(s: &RawSeries, settings: DetectorSettings) -> Detection {
    let dt = s.dt_s();
    let half = if dt.is_finite() && dt > 0.0 {
        ((settings.window_s / dt) / 2.0).round().max(1.0) as usize
    } else {
        1
    };
    let vg = windowed_variance(&s.gyro, half);
    let va = windowed_variance(&s.accel, half);
    // A tiny floor keeps ideal (noise-free) data workable.
    let tg = (percentile(&vg, 0.1) * settings.threshold_factor).max(1e-18);
    let ta = (percentile(&va, 0.1) * settings.threshold_factor).max(1e-18);
    let min_len = if dt > 0.0 {
        (settings.min_duration_s / dt).ceil() as usize
    } else {
        usize::MAX
    };
    let mut intervals = Vec::new();
    let mut i = 0;
    let n = s.len();
    while i < n {
        if vg[i] <= tg && va[i] <= ta {
            let start = i;
            while i < n && vg[i] <= tg && va[i] <= ta {
                i += 1;
            }
            let (a, b) = (start + half, i.saturating_sub(half));
            if b > a && b - a >= min_len {
                intervals.push(summarise(s, a, b));
            }
        } else {
            i += 1;
        }
    }
    Detection {
        settings,
        gyro_variance_threshold: tg,
        accel_variance_threshold: ta,
        intervals,
    }
}

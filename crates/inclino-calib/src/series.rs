//! A log in memory, raw sensor units.
use inclino_core::sample::{PLAUSIBLE_ACCEL_M_S2, PLAUSIBLE_GYRO_RAD_S};
use nalgebra::Vector3;

/// Ten times the range of a 16-bit sensor register: the largest raw value a sample may hold.
pub const RAW_PLAUSIBLE: f64 = 10.0 * 32768.0;

/// The units a series holds, for what a sample may plausibly be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeriesUnits {
    /// rad/s and m/s²: beyond the MPU6050's ±2000 °/s and ±16 g with a margin of 10, no sample.
    Si,
    /// Raw register counts: beyond ten times a 16-bit register's range, no sample.
    Raw,
}

impl SeriesUnits {
    /// The largest gyro and accelerometer value a sample may hold.
    pub fn limits(self) -> (f64, f64) {
        match self {
            Self::Si => (PLAUSIBLE_GYRO_RAD_S, PLAUSIBLE_ACCEL_M_S2),
            Self::Raw => (RAW_PLAUSIBLE, RAW_PLAUSIBLE),
        }
    }
}

/// The rows a [`RawSeries`] left out: how many, and the first (the id it was given with).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Skipped {
    /// Rows left out.
    pub count: u64,
    /// The first of them.
    pub first: Option<u64>,
}

/// Time stamps and the raw gyro and accelerometer triads of one log.
#[derive(Debug, Clone, Default)]
pub struct RawSeries {
    /// Name for messages.
    pub name: String,
    /// Time, s.
    pub t_s: Vec<f64>,
    /// Raw gyro.
    pub gyro: Vec<Vector3<f64>>,
    /// Raw accelerometer.
    pub accel: Vec<Vector3<f64>>,
}

impl RawSeries {
    /// The usable rows `(id, t_s, gyro, accel)` (the id names a row in [`Skipped`]: its line, its
    /// index): a finite time and triads a sensor can give ([`SeriesUnits::limits`]); the others
    /// are left out and counted.
    pub fn from_rows(
        name: impl Into<String>,
        rows: impl IntoIterator<Item = (u64, f64, Vector3<f64>, Vector3<f64>)>,
        units: SeriesUnits,
    ) -> (Self, Skipped) {
        let (gyro_limit, accel_limit) = units.limits();
        let mut s = Self {
            name: name.into(),
            ..Self::default()
        };
        let mut skipped = Skipped::default();
        for (id, t_s, gyro, accel) in rows {
            let usable = t_s.is_finite()
                && gyro.iter().all(|v| v.abs() <= gyro_limit)
                && accel.iter().all(|v| v.abs() <= accel_limit);
            if usable {
                s.t_s.push(t_s);
                s.gyro.push(gyro);
                s.accel.push(accel);
            } else {
                skipped.count += 1;
                skipped.first.get_or_insert(id);
            }
        }
        (s, skipped)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// No samples.
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// Mean sample interval, s.
    pub fn dt_s(&self) -> f64 {
        if self.len() < 2 {
            return f64::NAN;
        }
        (self.t_s[self.len() - 1] - self.t_s[0]) / (self.len() - 1) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_no_sensor_can_give_are_left_out_and_counted() {
        let ok = (Vector3::zeros(), Vector3::new(0.0, 0.0, 9.81));
        let rows = vec![
            (0, 0.0, ok.0, ok.1),
            (1, f64::NAN, ok.0, ok.1),
            (2, 0.02, Vector3::new(f64::NAN, 0.0, 0.0), ok.1),
            (3, 0.03, ok.0, Vector3::new(0.0, 0.0, 1e6)),
            (4, 0.04, ok.0, ok.1),
        ];
        let (s, skipped) = RawSeries::from_rows("log", rows.clone(), SeriesUnits::Si);
        assert_eq!(s.t_s, vec![0.0, 0.04]);
        assert_eq!(
            skipped,
            Skipped {
                count: 3,
                first: Some(1)
            }
        );
        // In raw counts 1e6 is still beyond a 16-bit register's range tenfold; 1e5 is not.
        let (s, skipped) = RawSeries::from_rows(
            "raw",
            [(0, 0.0, ok.0, Vector3::new(0.0, 0.0, 1e5))],
            SeriesUnits::Raw,
        );
        assert_eq!((s.len(), skipped.count), (1, 0));
    }
}

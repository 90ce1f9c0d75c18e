//! What a run's samples say of its input, beyond what the filter skips: an accelerometer not in
//! m/s², a sensor far from level in its mount under the vehicle profile, a speed source that reads
//! 0 while the vehicle moves, one whose forward is negative. Each is one line of the run's report
//! ([`Summary::report`](crate::log_run::Summary::report)) naming the file and what to do; the run
//! itself goes on.
use std::fmt::Write as _;

use inclino_core::nalgebra::Vector3;

/// What the samples the filter took say of the input (see the module).
#[derive(Debug, Default, Clone)]
pub struct InputChecks {
    /// The filter's name (`Filter::name`), where the run knows it.
    pub filter: Option<&'static str>,
    /// The magnitude of the accelerometer (after the calibration): sum, m/s², and count (see
    /// [`ACCEL_UNIT_RANGE_G`]).
    pub accel_magnitude: (f64, u64),
    /// The accelerometer (after the calibration) summed, m/s²: its mean is where gravity sits in
    /// the sensor (see [`MOUNT_TILT_SUSPECT_DEG`]).
    pub accel_sum_m_s2: [f64; 3],
    /// Speed inputs fed (finite), and how many of them negative.
    pub speed_inputs: (u64, u64),
    /// How long the speed input has read 0 while the filter saw no rest (see
    /// [`STOPPED_SPEED_S`]).
    pub zero_speed_moving: ZeroSpeedMoving,
}

/// A sensor whose mean accelerometer stands this far from its Z axis over a drive is not about
/// level in the vehicle, as the vehicle profile takes it to be (roads' grades and a mount's few
/// degrees are well inside; the real drive's phone sits 3.5° from level on average, and turned
/// 30° in its mount it scores 1.1–1.5° instead of 0.63°): the report says to measure the mount.
pub const MOUNT_TILT_SUSPECT_DEG: f64 = 25.0;

/// A speed input that reads 0 for this long on end while the filter sees no rest is reported: a
/// source that has stopped (a CAN message no longer decoded, a logger writing 0 for "none").
/// (The simulated town and hill drives, seeds 1–10, which stop, creep and reverse with their
/// exact speed, have no such stretch.)
pub const STOPPED_SPEED_S: f64 = 30.0;

/// The longest stretch of a speed input reading 0 while the filter saw no rest.
#[derive(Debug, Default, Clone, Copy, PartialEq)]
pub struct ZeroSpeedMoving {
    /// The current stretch, s, and the line it began at.
    pub current: (f64, u64),
    /// The longest stretch, s, and the line it began at.
    pub longest: (f64, u64),
}

impl ZeroSpeedMoving {
    /// After a sample `dt_s` long at `line`: the speed input of its row (`None`: no reading on
    /// it) and whether the filter saw the vehicle at rest.
    pub fn observe(&mut self, speed_m_s: Option<f64>, at_rest: bool, dt_s: f64, line: u64) {
        match speed_m_s.filter(|v| !v.is_nan()) {
            _ if at_rest => self.current = (0.0, 0),
            Some(v) if v != 0.0 => self.current = (0.0, 0),
            Some(_) if self.current.0 == 0.0 => self.current = (dt_s, line),
            // (A row without a reading continues the stretch; it does not start one.)
            None if self.current.0 == 0.0 => {}
            _ => self.current.0 += dt_s,
        }
        if self.current.0 > self.longest.0 {
            self.longest = self.current;
        }
    }
}

/// The mean accelerometer magnitude, in g, within which a log's unit is taken as m/s²: over any
/// stretch that is not a free fall it is gravity's (a car's 1.0, a hand-held sensor shaken hard
/// 1.3); a log in g reads 0.1 here. Outside, the report says to check the unit.
pub const ACCEL_UNIT_RANGE_G: (f64, f64) = (0.5, 3.0);

/// Samples before the accelerometer's unit is judged (see [`ACCEL_UNIT_RANGE_G`]).
pub const ACCEL_UNIT_MIN_SAMPLES: u64 = 50;

impl InputChecks {
    /// The checks of a run of the filter named `filter` (`Filter::name`).
    pub fn for_filter(filter: &'static str) -> Self {
        Self {
            filter: Some(filter),
            ..Self::default()
        }
    }

    /// Add a sample the filter took to the accelerometer's mean magnitude.
    pub fn observe_accel(&mut self, accel_m_s2: &Vector3<f64>) {
        let m = accel_m_s2.norm();
        if m.is_finite() {
            self.accel_magnitude.0 += m;
            self.accel_magnitude.1 += 1;
            for (sum, a) in self.accel_sum_m_s2.iter_mut().zip(accel_m_s2.iter()) {
                *sum += a;
            }
        }
    }

    /// How far the mean accelerometer stands from the sensor's Z axis, °, where the filter is
    /// the vehicle profile and it is [`MOUNT_TILT_SUSPECT_DEG`] or more, over at least
    /// [`ACCEL_UNIT_MIN_SAMPLES`] samples: a sensor not about level in the vehicle, and its
    /// mean accelerometer, m/s².
    pub fn mount_tilt_suspect(&self) -> Option<(f64, Vector3<f64>)> {
        let n = self.accel_magnitude.1;
        if self.filter != Some("vehicle") || n < ACCEL_UNIT_MIN_SAMPLES {
            return None;
        }
        let mean = Vector3::from(self.accel_sum_m_s2) / n as f64;
        let tilt_deg = (mean.z / mean.norm()).clamp(-1.0, 1.0).acos().to_degrees();
        (tilt_deg >= MOUNT_TILT_SUSPECT_DEG).then_some((tilt_deg, mean))
    }

    /// The accelerometer's mean magnitude, m/s², where it is outside [`ACCEL_UNIT_RANGE_G`]
    /// over at least [`ACCEL_UNIT_MIN_SAMPLES`] samples: a log whose unit is not m/s².
    pub fn accel_unit_suspect(&self) -> Option<f64> {
        let (sum, n) = self.accel_magnitude;
        if n < ACCEL_UNIT_MIN_SAMPLES {
            return None;
        }
        let mean = sum / n as f64;
        let g = inclino_core::STANDARD_GRAVITY_M_S2;
        let (low, high) = ACCEL_UNIT_RANGE_G;
        (mean < low * g || mean > high * g).then_some(mean)
    }

    /// Add a sample's speed input (`None`: no reading on its row), `dt_s` long at `line`, and
    /// whether the filter saw the vehicle at rest.
    pub fn observe_speed(&mut self, speed_m_s: Option<f64>, at_rest: bool, dt_s: f64, line: u64) {
        if let Some(v) = speed_m_s.filter(|v| v.is_finite()) {
            self.speed_inputs.0 += 1;
            self.speed_inputs.1 += u64::from(v < 0.0);
        }
        self.zero_speed_moving
            .observe(speed_m_s, at_rest, dt_s, line);
    }

    /// The lines for the run's report (empty when nothing is suspect).
    pub fn report(&self, file: &str) -> String {
        let mut s = String::new();
        if let Some(mean) = self.accel_unit_suspect() {
            let _ = writeln!(
                s,
                "{file}: the accelerometer reads {mean:.3} m/s² on average, where gravity alone is {:.2}: check its unit (inclino takes m/s²; a log in g reads about 1: multiply by 9.80665, or scale it with a --calibration profile), and that it is the accelerometer's reading with gravity, not a phone's linear acceleration without it",
                inclino_core::STANDARD_GRAVITY_M_S2
            );
        }
        if let Some((tilt_deg, mean)) = self.mount_tilt_suspect() {
            let _ = writeln!(
                s,
                "{file}: the sensor sits {tilt_deg:.0}° from level on average (mean accelerometer {:.2}, {:.2}, {:.2} m/s²), where the vehicle profile takes it to be about level in the vehicle, X forward: measure its mount with `inclino level` and pass the profile with --calibration",
                mean.x, mean.y, mean.z
            );
        }
        let (stopped_s, from_line) = self.zero_speed_moving.longest;
        if stopped_s >= STOPPED_SPEED_S {
            let _ = writeln!(
                s,
                "{file}:{from_line}: the speed input reads 0 for {stopped_s:.0} s on end from here while the IMU shows no rest: a speed source that has stopped? check it, or run without it (--no-speed)"
            );
        }
        s
    }

    /// The line for a speed input whose scale the filter found far off
    /// ([`SpeedScale::suspect`](crate::log_run::SpeedScale::suspect)) where most of its values
    /// are negative: a signed source whose forward is negative (empty otherwise).
    pub fn negative_speed_report(&self, file: &str) -> String {
        let (n, negative) = self.speed_inputs;
        if 2 * negative <= n {
            return String::new();
        }
        format!(
            "{file}: {:.0} % of the speed input's values are negative, which the vehicle profile takes as driving in reverse: a source that reads forward as negative? negate the column, or give its magnitude (an unsigned speed takes its sign from the motion)\n",
            100.0 * negative as f64 / n as f64
        )
    }
}

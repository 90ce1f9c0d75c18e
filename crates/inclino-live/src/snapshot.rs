//! The instrument's state at one update, as every live output sends it.
use inclino_core::tilt_alarm::{PeakHold, TiltAlarm};
use serde::Serialize;

/// What the instrument shows now. Angles in degrees, roll positive right side down, pitch
/// positive nose up (the Euler ZYX angles of the attitude), after the "level here" zero.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct LiveSnapshot {
    /// The sample's time stamp, s (the source's clock).
    pub t_s: f64,
    /// Roll, °.
    pub roll_deg: f64,
    /// Pitch, °.
    pub pitch_deg: f64,
    /// 1σ of roll, ° (`null`: the filter does not estimate it).
    pub roll_sigma_deg: Option<f64>,
    /// 1σ of pitch, °.
    pub pitch_sigma_deg: Option<f64>,
    /// Still aligning.
    pub initialising: bool,
    /// At rest.
    pub at_rest: bool,
    /// The accelerometer was not used.
    pub accel_rejected: bool,
    /// The peaks since the last reset: roll left/right, pitch down/up, °.
    pub peak_roll_deg: (f64, f64),
    /// Pitch down (negative) and up (positive), °.
    pub peak_pitch_deg: (f64, f64),
    /// The roll alarm sounds.
    pub alarm_roll: bool,
    /// The pitch alarm sounds.
    pub alarm_pitch: bool,
    /// The alarm thresholds, ° (`null`: off).
    pub alarm_roll_deg: Option<f64>,
    /// The pitch threshold, °.
    pub alarm_pitch_deg: Option<f64>,
    /// Samples per second over the last second.
    pub rate_hz: f64,
    /// Gaps in the source's samples so far.
    pub gaps: u64,
    /// The source's name.
    pub source: String,
}

impl LiveSnapshot {
    /// Take the alarm's and the peaks' state.
    pub fn with_alarm(mut self, alarm: &TiltAlarm, peaks: &PeakHold) -> Self {
        let p = alarm.params();
        self.alarm_roll = alarm.roll.active;
        self.alarm_pitch = alarm.pitch.active;
        self.alarm_roll_deg = p.roll_deg.is_finite().then_some(p.roll_deg);
        self.alarm_pitch_deg = p.pitch_deg.is_finite().then_some(p.pitch_deg);
        self.peak_roll_deg = peaks.roll_deg;
        self.peak_pitch_deg = peaks.pitch_deg;
        self
    }

    /// One JSON object (non-finite numbers as `null`).
    pub fn json(&self) -> String {
        serde_json::to_string(self).unwrap_or_else(|_| "{}".into())
    }

    /// [`LiveSnapshot::json`] on one line, ending in `\n`.
    pub fn json_line(&self) -> String {
        let mut s = self.json();
        s.push('\n');
        s
    }
}

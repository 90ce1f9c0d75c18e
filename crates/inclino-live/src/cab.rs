//! The instrument in the cab, beside its dials: the "level here" zero, the peaks held since the
//! last reset, the tilt alarm, and every live output (the web display, JSON lines, NMEA XDR), fed
//! once per filter update. A front end (`inclino run`'s loop) gives it each estimate and shows
//! what it returns.
use anyhow::Result;
use inclino_core::tilt_alarm::{PeakHold, TiltAlarm, TiltAlarmParams};
use inclino_core::FilterStatus;

use crate::live_output::{LiveOutput, OutputFormat};
use crate::snapshot::LiveSnapshot;
use crate::web_display::{WebCommand, WebDisplay};

/// What to open.
#[derive(Debug, Clone)]
pub struct CabOptions {
    /// Serve the web display here (`HOST:PORT`).
    pub web: Option<String>,
    /// Updates a second to each web client, Hz (default 20).
    pub web_rate_hz: f64,
    /// The tilt alarm's settings.
    pub alarm: TiltAlarmParams,
    /// JSON-lines outputs (`udp://HOST:PORT` or a serial port).
    pub json_out: Vec<String>,
    /// NMEA XDR outputs.
    pub nmea_out: Vec<String>,
    /// Messages a second on each of those outputs, Hz (default 10).
    pub out_rate_hz: f64,
}

impl Default for CabOptions {
    fn default() -> Self {
        Self {
            web: None,
            web_rate_hz: 20.0,
            alarm: TiltAlarmParams::default(),
            json_out: Vec::new(),
            nmea_out: Vec::new(),
            out_rate_hz: 10.0,
        }
    }
}

/// One update's result, for the dials and the views.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CabFrame {
    /// Roll after the "level here" zero, °.
    pub roll_deg: f64,
    /// Pitch after the zero, °.
    pub pitch_deg: f64,
    /// The alarm sounds.
    pub alarm: bool,
    /// The alarm started or stopped with this update.
    pub alarm_changed: bool,
}

/// The cab's state and outputs.
pub struct Cab {
    web: Option<WebDisplay>,
    outputs: Vec<LiveOutput>,
    alarm: TiltAlarm,
    peaks: PeakHold,
    zero_deg: (f64, f64),
    last_raw_deg: (f64, f64),
    levelled: Option<(f64, f64)>,
}

impl Cab {
    /// Open every output (a bad address or a missing port is an error here, before the run).
    pub fn open(o: &CabOptions) -> Result<Self> {
        let mut outputs = Vec::new();
        for t in &o.json_out {
            outputs.push(LiveOutput::open(t, OutputFormat::JsonLines, o.out_rate_hz)?);
        }
        for t in &o.nmea_out {
            outputs.push(LiveOutput::open(t, OutputFormat::NmeaXdr, o.out_rate_hz)?);
        }
        let web = match &o.web {
            Some(addr) => Some(WebDisplay::start(addr, o.web_rate_hz)?),
            None => None,
        };
        Ok(Self {
            web,
            outputs,
            alarm: TiltAlarm::new(o.alarm),
            peaks: PeakHold::default(),
            zero_deg: (0.0, 0.0),
            last_raw_deg: (0.0, 0.0),
            levelled: None,
        })
    }

    /// The web display, when one runs.
    pub fn web(&self) -> Option<&WebDisplay> {
        self.web.as_ref()
    }

    /// The alarm.
    pub fn alarm(&self) -> &TiltAlarm {
        &self.alarm
    }

    /// The peaks since the last reset (after the zero).
    pub fn peaks(&self) -> &PeakHold {
        &self.peaks
    }

    /// The "level here" zero, roll and pitch, °.
    pub fn zero_deg(&self) -> (f64, f64) {
        self.zero_deg
    }

    /// Take the last estimate as level (the peaks start again from there).
    pub fn level_here(&mut self) {
        self.zero_deg = self.last_raw_deg;
        self.levelled = Some(self.zero_deg);
        self.peaks.reset();
    }

    /// The zero (roll, pitch, °, in the filter's own angles) if "level here" was taken since the
    /// last call: what a front end saves into the profile's `[mount]`.
    pub fn take_levelled(&mut self) -> Option<(f64, f64)> {
        self.levelled.take()
    }

    /// Forget the peaks.
    pub fn reset_peaks(&mut self) {
        self.peaks.reset();
    }

    /// One filter update `dt_s` after the previous: its Euler roll and pitch (°) and status.
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        t_s: f64,
        dt_s: f64,
        roll_deg: f64,
        pitch_deg: f64,
        status: &FilterStatus,
        rate_hz: f64,
        gaps: u64,
        source: &str,
    ) -> CabFrame {
        self.last_raw_deg = (roll_deg, pitch_deg);
        let commands = self.web.as_ref().map(WebDisplay::take_commands);
        for c in commands.into_iter().flatten() {
            match c {
                WebCommand::LevelHere => self.level_here(),
                WebCommand::ResetPeaks => self.reset_peaks(),
            }
        }
        let (roll, pitch) = (roll_deg - self.zero_deg.0, pitch_deg - self.zero_deg.1);
        let (rs, ps) = (
            status.roll_sigma_rad.to_degrees(),
            status.pitch_sigma_rad.to_degrees(),
        );
        if !status.initialising {
            self.peaks.update(roll, pitch);
        }
        let was_on = self.alarm.active();
        let on = self.alarm.update(roll, pitch, rs, ps, dt_s);
        let changed = on != was_on;
        // The state is built only for a stamp some output takes (most samples none does).
        let wanted = self.web.as_ref().is_some_and(|w| w.wants(t_s))
            || self.outputs.iter().any(|o| o.wants(t_s));
        if wanted {
            let finite = |v: f64| v.is_finite().then_some(v);
            let snap = LiveSnapshot {
                t_s,
                roll_deg: roll,
                pitch_deg: pitch,
                roll_sigma_deg: finite(rs),
                pitch_sigma_deg: finite(ps),
                initialising: status.initialising,
                at_rest: status.at_rest,
                accel_rejected: status.accel_rejected,
                rate_hz,
                gaps,
                source: source.to_string(),
                ..Default::default()
            }
            .with_alarm(&self.alarm, &self.peaks);
            if let Some(w) = self.web.as_mut() {
                w.publish(&snap);
            }
            for o in &mut self.outputs {
                o.send(&snap);
            }
        }
        CabFrame {
            roll_deg: roll,
            pitch_deg: pitch,
            alarm: on,
            alarm_changed: changed,
        }
    }

    /// What the outputs did, one line each, for the end of the run.
    pub fn reports(&self) -> Vec<String> {
        self.outputs.iter().map(LiveOutput::report).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn status() -> FilterStatus {
        FilterStatus {
            initialising: false,
            roll_sigma_rad: 0.2f64.to_radians(),
            pitch_sigma_rad: 0.2f64.to_radians(),
            ..Default::default()
        }
    }

    #[test]
    fn level_here_zeroes_the_angles_and_the_alarm_counts_from_the_zero() {
        let mut cab = Cab::open(&CabOptions {
            alarm: TiltAlarmParams {
                roll_deg: 10.0,
                ..Default::default()
            },
            ..Default::default()
        })
        .unwrap();
        let st = status();
        // Parked on a 3° cross-fall: level here.
        cab.update(0.0, 0.01, 3.0, -1.0, &st, 100.0, 0, "sim");
        cab.level_here();
        let f = cab.update(0.01, 0.01, 3.0, -1.0, &st, 100.0, 0, "sim");
        assert_eq!((f.roll_deg, f.pitch_deg), (0.0, 0.0));
        assert_eq!(cab.take_levelled(), Some((3.0, -1.0)));
        assert_eq!(cab.take_levelled(), None);
        // 12° raw is 9° from the zero, +0.2° σ: under 10°, no alarm.
        for i in 0..100 {
            assert!(
                !cab.update(
                    0.02 + f64::from(i) * 0.01,
                    0.01,
                    12.0,
                    -1.0,
                    &st,
                    100.0,
                    0,
                    "sim"
                )
                .alarm
            );
        }
        // 13.5° raw: over, and after the hold time it sounds, once changed.
        let mut changes = 0;
        for i in 0..100 {
            let f = cab.update(
                1.1 + f64::from(i) * 0.01,
                0.01,
                13.5,
                -1.0,
                &st,
                100.0,
                0,
                "sim",
            );
            changes += usize::from(f.alarm_changed);
        }
        assert!(cab.alarm().active() && changes == 1);
        assert_eq!(cab.peaks().roll_deg, (0.0, 10.5));
        cab.reset_peaks();
        assert_eq!(cab.peaks().roll_deg, (0.0, 0.0));
    }
}

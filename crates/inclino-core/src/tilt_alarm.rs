//! The tilt alarm of a cab instrument: a warning before the rollover angle, per axis, that a bump
//! does not sound and a value hovering at the threshold does not toggle.
//!
//! The rule, per axis (roll and pitch): the angle is **over** when `|angle| + k σ ≥ threshold`
//! (σ the filter's reported 1σ, `k` = [`TiltAlarmParams::sigma_factor`]; an unknown σ counts as
//! 0): the alarm warns as soon as the true angle may be at the threshold, not only when the
//! estimate is. The alarm **sounds** once the angle has been over for
//! [`TiltAlarmParams::hold_s`] without a break, and **clears** once `|angle| + k σ` falls below
//! `threshold − hysteresis_deg`. Angles are the Euler roll and pitch of the attitude (ZYX), in
//! degrees at the interface; a threshold of infinity turns that axis off.

/// Settings of the alarm, in degrees and seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TiltAlarmParams {
    /// Roll warning threshold, ° (default infinite: off).
    pub roll_deg: f64,
    /// Pitch warning threshold, ° (default infinite: off).
    pub pitch_deg: f64,
    /// How far below the threshold the angle must come back to clear the alarm, ° (default 2).
    pub hysteresis_deg: f64,
    /// How long the angle must stay over before the alarm sounds, s (default 0.5: a bump or a
    /// pothole is over in less).
    pub hold_s: f64,
    /// How many σ of the estimate are added to the angle (default 1).
    pub sigma_factor: f64,
}

impl Default for TiltAlarmParams {
    fn default() -> Self {
        Self {
            roll_deg: f64::INFINITY,
            pitch_deg: f64::INFINITY,
            hysteresis_deg: 2.0,
            hold_s: 0.5,
            sigma_factor: 1.0,
        }
    }
}

/// One axis's state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AxisAlarm {
    /// How long the angle has been over without a break, s.
    pub over_s: f64,
    /// Sounding.
    pub active: bool,
}

impl AxisAlarm {
    fn update(
        &mut self,
        angle_deg: f64,
        sigma_deg: f64,
        threshold_deg: f64,
        p: &TiltAlarmParams,
        dt_s: f64,
    ) {
        if !threshold_deg.is_finite() || !angle_deg.is_finite() {
            *self = Self::default();
            return;
        }
        let sigma = if sigma_deg.is_finite() {
            sigma_deg.max(0.0)
        } else {
            0.0
        };
        let reach = angle_deg.abs() + p.sigma_factor * sigma;
        if reach >= threshold_deg {
            self.over_s += dt_s.max(0.0);
            if self.over_s >= p.hold_s {
                self.active = true;
            }
        } else {
            self.over_s = 0.0;
            if reach < threshold_deg - p.hysteresis_deg {
                self.active = false;
            }
        }
    }
}

/// The alarm: roll and pitch.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TiltAlarm {
    params: TiltAlarmParams,
    /// Roll.
    pub roll: AxisAlarm,
    /// Pitch.
    pub pitch: AxisAlarm,
}

impl TiltAlarm {
    /// An alarm with these settings, silent.
    pub fn new(params: TiltAlarmParams) -> Self {
        Self {
            params,
            ..Default::default()
        }
    }

    /// The settings.
    pub fn params(&self) -> &TiltAlarmParams {
        &self.params
    }

    /// Whether either axis has a threshold.
    pub fn armed(&self) -> bool {
        self.params.roll_deg.is_finite() || self.params.pitch_deg.is_finite()
    }

    /// One estimate, `dt_s` after the previous: roll and pitch, their 1σ, degrees. Returns
    /// whether the alarm sounds (either axis).
    pub fn update(
        &mut self,
        roll_deg: f64,
        pitch_deg: f64,
        roll_sigma_deg: f64,
        pitch_sigma_deg: f64,
        dt_s: f64,
    ) -> bool {
        let p = self.params;
        self.roll
            .update(roll_deg, roll_sigma_deg, p.roll_deg, &p, dt_s);
        self.pitch
            .update(pitch_deg, pitch_sigma_deg, p.pitch_deg, &p, dt_s);
        self.active()
    }

    /// Whether the alarm sounds.
    pub fn active(&self) -> bool {
        self.roll.active || self.pitch.active
    }
}

/// The largest roll and pitch either way since the last reset, degrees (what a clinometer's
/// "max" needles show).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeakHold {
    /// Most roll to the left (negative) and to the right (positive), °.
    pub roll_deg: (f64, f64),
    /// Most pitch down (negative) and up (positive), °.
    pub pitch_deg: (f64, f64),
}

impl Default for PeakHold {
    fn default() -> Self {
        Self {
            roll_deg: (0.0, 0.0),
            pitch_deg: (0.0, 0.0),
        }
    }
}

impl PeakHold {
    /// Take one estimate (non-finite values are ignored).
    pub fn update(&mut self, roll_deg: f64, pitch_deg: f64) {
        let take = |peak: &mut (f64, f64), v: f64| {
            if v.is_finite() {
                peak.0 = peak.0.min(v);
                peak.1 = peak.1.max(v);
            }
        };
        take(&mut self.roll_deg, roll_deg);
        take(&mut self.pitch_deg, pitch_deg);
    }

    /// Forget the peaks.
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn alarm(roll_deg: f64) -> TiltAlarm {
        TiltAlarm::new(TiltAlarmParams {
            roll_deg,
            ..Default::default()
        })
    }

    #[test]
    fn a_bump_does_not_sound_it_and_a_held_tilt_does() {
        let mut a = alarm(25.0);
        // 0.3 s at 30°: a bump.
        for _ in 0..30 {
            assert!(!a.update(30.0, 0.0, 0.5, 0.5, 0.01));
        }
        assert!(!a.update(10.0, 0.0, 0.5, 0.5, 0.01));
        // Held: it sounds after 0.5 s, not before.
        for i in 0..60 {
            let on = a.update(-26.0, 0.0, 0.5, 0.5, 0.01);
            assert_eq!(on, i >= 49, "sample {i}");
        }
        assert!(a.roll.active && !a.pitch.active);
    }

    #[test]
    fn it_clears_only_below_the_hysteresis_and_counts_the_sigma() {
        let mut a = alarm(25.0);
        // 24.2° with 1σ 1°: the true angle may be at 25°: over.
        for _ in 0..60 {
            a.update(24.2, 0.0, 1.0, 0.0, 0.01);
        }
        assert!(a.active());
        // Just under the threshold: still sounding (no toggling at the edge).
        a.update(23.5, 0.0, 0.2, 0.0, 0.01);
        assert!(a.active());
        // Below threshold − hysteresis: clear.
        a.update(22.0, 0.0, 0.5, 0.0, 0.01);
        assert!(!a.active());
        // An unknown σ counts as 0; a NaN angle silences it; no threshold, no alarm.
        let mut b = alarm(25.0);
        for _ in 0..60 {
            b.update(24.9, 0.0, f64::NAN, 0.0, 0.01);
        }
        assert!(!b.active());
        let mut c = TiltAlarm::new(TiltAlarmParams::default());
        for _ in 0..100 {
            c.update(80.0, 80.0, 0.0, 0.0, 0.01);
        }
        assert!(!c.active() && !c.armed());
    }

    #[test]
    fn peaks_hold_both_ways_until_reset() {
        let mut p = PeakHold::default();
        for (r, q) in [(3.0, -1.0), (-7.5, 4.0), (1.0, f64::NAN), (2.0, -2.5)] {
            p.update(r, q);
        }
        assert_eq!(p.roll_deg, (-7.5, 3.0));
        assert_eq!(p.pitch_deg, (-2.5, 4.0));
        p.reset();
        assert_eq!(p, PeakHold::default());
    }
}

//! Tilt → servo dial mapping: the instrument's two pointers (seed: HK15178 servos on D9, D10).
//!
//! `dial = zero_deg + scale × tilt`, clamped to the servo's travel, with a dead-band (the
//! pointer does not chase changes smaller than `dead_band_deg`) and a slew limit (at most
//! `max_slew_deg_s` of pointer travel per second), then turned into a pulse width by the servo's
//! linear law `pulse = min_us + (max_us − min_us) × dial / range_deg`.
use core::f64::consts::PI;

/// Mapping settings of one dial. Defaults: ±60° of tilt over ±90° of pointer travel around the
/// 90° centre, a 544–2400 µs servo over 180° (the Arduino Servo library's defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DialParams {
    /// Pointer angle for zero tilt, degrees of servo travel (default 90).
    pub zero_deg: f64,
    /// Pointer degrees per degree of tilt (default 1.5: ±60° of tilt fills ±90° of travel).
    pub scale: f64,
    /// Pointer travel, degrees (default 180).
    pub range_deg: f64,
    /// Pulse width at 0° of travel, µs (default 544).
    pub min_us: f64,
    /// Pulse width at `range_deg`, µs (default 2400).
    pub max_us: f64,
    /// Changes smaller than this are not passed on, pointer degrees (default 0.5).
    pub dead_band_deg: f64,
    /// Largest pointer speed, °/s (default 360; 0 = unlimited).
    pub max_slew_deg_s: f64,
}

impl Default for DialParams {
    fn default() -> Self {
        Self {
            zero_deg: 90.0,
            scale: 1.5,
            range_deg: 180.0,
            min_us: 544.0,
            max_us: 2400.0,
            dead_band_deg: 0.5,
            max_slew_deg_s: 360.0,
        }
    }
}

impl DialParams {
    /// The tilt (degrees) shown at the ends of the travel: `(lowest, highest)`.
    pub fn tilt_range_deg(&self) -> (f64, f64) {
        let a = (0.0 - self.zero_deg) / self.scale;
        let b = (self.range_deg - self.zero_deg) / self.scale;
        if a < b {
            (a, b)
        } else {
            (b, a)
        }
    }

    /// Pointer angle (servo degrees) for a tilt, clamped to the travel.
    pub fn pointer_deg(&self, tilt_deg: f64) -> f64 {
        let p = self.zero_deg + self.scale * tilt_deg;
        if p.is_nan() {
            self.zero_deg
        } else {
            p.clamp(0.0, self.range_deg)
        }
    }

    /// Pulse width for a pointer angle, µs.
    pub fn pulse_us(&self, pointer_deg: f64) -> f64 {
        self.min_us
            + (self.max_us - self.min_us) * pointer_deg.clamp(0.0, self.range_deg) / self.range_deg
    }

    /// Pointer angle of a pulse width (the inverse of [`DialParams::pulse_us`]).
    pub fn pointer_of_pulse(&self, pulse_us: f64) -> f64 {
        (pulse_us - self.min_us) / (self.max_us - self.min_us) * self.range_deg
    }
}

/// One dial with its pointer state.
#[derive(Debug, Clone, Copy)]
pub struct Dial {
    params: DialParams,
    pointer_deg: Option<f64>,
}

impl Dial {
    /// A dial; its pointer jumps to the first tilt it is given.
    pub fn new(params: DialParams) -> Self {
        Self {
            params,
            pointer_deg: None,
        }
    }

    /// The settings.
    pub fn params(&self) -> &DialParams {
        &self.params
    }

    /// Move towards `tilt_rad` over `dt_s`; returns the pointer angle (servo degrees) and
    /// whether it changed (so a caller only sends a servo command when needed).
    pub fn update(&mut self, tilt_rad: f64, dt_s: f64) -> (f64, bool) {
        let target = self.params.pointer_deg(tilt_rad * 180.0 / PI);
        let Some(current) = self.pointer_deg else {
            self.pointer_deg = Some(target);
            return (target, true);
        };
        let mut delta = target - current;
        if delta.abs() < self.params.dead_band_deg {
            return (current, false);
        }
        if self.params.max_slew_deg_s > 0.0 && dt_s > 0.0 {
            let max = self.params.max_slew_deg_s * dt_s;
            delta = delta.clamp(-max, max);
        }
        let next = current + delta;
        self.pointer_deg = Some(next);
        (next, true)
    }

    /// The current pointer angle, if any.
    pub fn pointer_deg(&self) -> Option<f64> {
        self.pointer_deg
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_negative_scale_turns_the_pointer_the_other_way() {
        let p = DialParams {
            scale: -1.5,
            ..Default::default()
        };
        assert_eq!(p.pointer_deg(10.0), 75.0);
        assert_eq!(p.pointer_deg(-10.0), 105.0);
        assert_eq!(p.tilt_range_deg(), (-60.0, 60.0));
    }

    #[test]
    fn mapping_clamp_dead_band_and_slew() {
        let p = DialParams::default();
        assert_eq!(p.pointer_deg(0.0), 90.0);
        assert_eq!(p.pointer_deg(60.0), 180.0);
        assert_eq!(p.pointer_deg(-75.0), 0.0);
        assert_eq!(p.pointer_deg(f64::NAN), 90.0);
        assert_eq!(p.tilt_range_deg(), (-60.0, 60.0));
        assert_eq!(p.pulse_us(90.0), 1472.0);
        assert!((p.pointer_of_pulse(p.pulse_us(33.3)) - 33.3).abs() < 1e-12);
        let mut d = Dial::new(p);
        assert_eq!(d.update(0.0, 0.01), (90.0, true));
        // A 0.2° tilt change is 0.3° of pointer: inside the dead-band.
        assert_eq!(d.update(0.2f64.to_radians(), 0.01), (90.0, false));
        // A 30° step is limited to 3.6° in 10 ms at 360 °/s.
        let (p1, moved) = d.update(30f64.to_radians(), 0.01);
        assert!(moved && (p1 - 93.6).abs() < 1e-9);
    }
}

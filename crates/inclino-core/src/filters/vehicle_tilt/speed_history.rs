//! The filter's recent speed estimates, for a speed input that arrives late.
/// Spacing of the speed history, s.
pub(super) const SPEED_HISTORY_STEP_S: f64 = 0.01;
pub(super) const SPEED_HISTORY_LEN: usize = 128;
/// The longest `speed_delay_s` the history is sure to cover, s (entries are at least a step
/// apart, so at rates that do not divide it the history reaches further back).
pub const SPEED_HISTORY_S: f64 = SPEED_HISTORY_STEP_S * (SPEED_HISTORY_LEN - 1) as f64;

/// The filter's recent speed estimates, one every [`SPEED_HISTORY_STEP_S`], so that a late
/// speed input is compared with the estimate of the time it was measured.
#[derive(Debug, Clone)]
pub(super) struct SpeedHistory {
    /// `(time since start, s; speed, m/s)`, a ring; `len` entries valid, `next` is written next.
    pub(super) entries: [(f64, f64); SPEED_HISTORY_LEN],
    pub(super) len: usize,
    pub(super) next: usize,
    /// Time since start, s.
    pub(super) time_s: f64,
}

impl SpeedHistory {
    pub(super) fn new() -> Self {
        Self {
            entries: [(0.0, 0.0); SPEED_HISTORY_LEN],
            len: 0,
            next: 0,
            time_s: 0.0,
        }
    }

    /// Advance the clock by `dt_s` and record `speed_m_s` if the last entry is a step old.
    pub(super) fn push(&mut self, dt_s: f64, speed_m_s: f64) {
        self.time_s += dt_s;
        let newest = (self.next + SPEED_HISTORY_LEN - 1) % SPEED_HISTORY_LEN;
        // (The tolerance keeps a rate that divides the step, 100 Hz, from skipping a sample
        // now and then by the clock's rounding.)
        if self.len == 0 || self.time_s - self.entries[newest].0 >= SPEED_HISTORY_STEP_S - 1e-9 {
            self.entries[self.next] = (self.time_s, speed_m_s);
            self.next = (self.next + 1) % SPEED_HISTORY_LEN;
            self.len = (self.len + 1).min(SPEED_HISTORY_LEN);
        }
    }

    /// Move the recorded estimates by a correction of the speed of now, `delta_m_s`, less what
    /// the correction of the tilt and the offset says of the acceleration since, `rate_m_s2`
    /// (an estimate `τ` old moves by `delta_m_s + rate_m_s2 τ`): a late input compared with
    /// the uncorrected past would show the same error again at every sample until the
    /// correction's moment had aged past the delay.
    pub(super) fn shift(&mut self, delta_m_s: f64, rate_m_s2: f64) {
        for k in 1..=self.len {
            let entry = &mut self.entries[(self.next + SPEED_HISTORY_LEN - k) % SPEED_HISTORY_LEN];
            entry.1 += delta_m_s + rate_m_s2 * (self.time_s - entry.0);
        }
    }

    /// How much of `age_s` the history does not reach back to, s (0 where it does).
    pub(super) fn uncovered_s(&self, age_s: f64) -> f64 {
        if self.len == 0 {
            return age_s.max(0.0);
        }
        let oldest = self.entries[(self.next + SPEED_HISTORY_LEN - self.len) % SPEED_HISTORY_LEN].0;
        (oldest - (self.time_s - age_s)).max(0.0)
    }

    /// The speed estimate `age_s` ago (linear between entries; `now_m_s` where the history is
    /// newer, the oldest entry where it does not reach back so far).
    pub(super) fn at_age(&self, age_s: f64, now_m_s: f64) -> f64 {
        let t = self.time_s - age_s;
        let (mut later_t, mut later_v) = (self.time_s, now_m_s);
        for k in 1..=self.len {
            let (et, ev) = self.entries[(self.next + SPEED_HISTORY_LEN - k) % SPEED_HISTORY_LEN];
            if et <= t {
                let span = later_t - et;
                return if span > 0.0 {
                    ev + (later_v - ev) * (t - et) / span
                } else {
                    ev
                };
            }
            (later_t, later_v) = (et, ev);
        }
        later_v
    }
}

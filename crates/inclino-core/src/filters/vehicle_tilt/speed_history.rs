//! The filter's recent speed estimates, for a speed input that arrives late.
/// Spacing of the speed history, s.
pub(super) const SPEED_HISTORY_STEP_S: f64 = 0.01;
pub(super) const SPEED_HISTORY_LEN: usize = 128;
/// The longest `speed_delay_s` the history is sure to cover, s (entries are at least a step
/// apart, so at rates that do not divide it the history reaches further back).
pub const SPEED_HISTORY_S: f64 = SPEED_HISTORY_STEP_S * (SPEED_HISTORY_LEN - 1) as f64;

/// A ring of `(time, s; value)` entries at least [`SPEED_HISTORY_STEP_S`] apart, newest last:
/// the recent past of a signal, for what a late input is compared with.
#[derive(Debug, Clone, Copy)]
pub(super) struct TimeRing<const N: usize> {
    /// The entries; `len` valid, `next` is written next.
    pub(super) entries: [(f64, f64); N],
    pub(super) len: usize,
    pub(super) next: usize,
}

impl<const N: usize> TimeRing<N> {
    pub(super) fn new() -> Self {
        Self {
            entries: [(0.0, 0.0); N],
            len: 0,
            next: 0,
        }
    }

    /// Record `value` at `time_s` if the newest entry is a step older.
    pub(super) fn push(&mut self, time_s: f64, value: f64) {
        let newest = (self.next + N - 1) % N;
        // (The tolerance keeps a rate that divides the step, 100 Hz, from skipping a sample
        // now and then by the clock's rounding.)
        if self.len == 0 || time_s - self.entries[newest].0 >= SPEED_HISTORY_STEP_S - 1e-9 {
            self.entries[self.next] = (time_s, value);
            self.next = (self.next + 1) % N;
            self.len = (self.len + 1).min(N);
        }
    }

    /// The entries, newest first, to be changed.
    pub(super) fn newest_first_mut(&mut self) -> impl Iterator<Item = &mut (f64, f64)> + '_ {
        let (next, len) = (self.next, self.len);
        let (newer, older) = self.entries.split_at_mut(next);
        newer
            .iter_mut()
            .rev()
            .chain(older.iter_mut().rev())
            .take(len)
    }

    /// The oldest entry's time, s (`None`: empty).
    pub(super) fn oldest_s(&self) -> Option<f64> {
        (self.len > 0).then(|| self.entries[(self.next + N - self.len) % N].0)
    }

    /// The `k`-th newest entry (`k` from 1 to `len`).
    fn newest(&self, k: usize) -> (f64, f64) {
        self.entries[(self.next + N - k) % N]
    }

    /// The least `k` (1 to `len`) whose entry is at or before `time_s` (`len + 1`: none), by
    /// bisection (the times fall with `k`).
    fn first_at_or_before(&self, time_s: f64) -> usize {
        let (mut lo, mut hi) = (1, self.len + 1);
        while lo < hi {
            let mid = (lo + hi) / 2;
            if self.newest(mid).0 <= time_s {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
        lo
    }

    /// The newest entry at or before `time_s`.
    pub(super) fn at_or_before(&self, time_s: f64) -> Option<(f64, f64)> {
        let k = self.first_at_or_before(time_s);
        (k <= self.len).then(|| self.newest(k))
    }

    /// The value at `time_s`, linear between entries and between the newest and `now`
    /// (`(time, value)`); `Err` with the oldest value (`now`'s where empty) where the ring does
    /// not reach back so far.
    pub(super) fn at(&self, time_s: f64, now: (f64, f64)) -> Result<f64, f64> {
        let k = self.first_at_or_before(time_s);
        if k > self.len {
            return Err(if self.len == 0 {
                now.1
            } else {
                self.newest(self.len).1
            });
        }
        let (et, ev) = self.newest(k);
        let (later_t, later_v) = if k == 1 { now } else { self.newest(k - 1) };
        let span = later_t - et;
        Ok(if span > 0.0 {
            ev + (later_v - ev) * (time_s - et) / span
        } else {
            ev
        })
    }
}

/// The filter's recent speed estimates, one every [`SPEED_HISTORY_STEP_S`], so that a late
/// speed input is compared with the estimate of the time it was measured.
#[derive(Debug, Clone)]
pub(super) struct SpeedHistory {
    /// `(time since start, s; speed, m/s)`.
    pub(super) ring: TimeRing<SPEED_HISTORY_LEN>,
    /// Time since start, s.
    pub(super) time_s: f64,
}

impl SpeedHistory {
    pub(super) fn new() -> Self {
        Self {
            ring: TimeRing::new(),
            time_s: 0.0,
        }
    }

    /// Advance the clock by `dt_s` and record `speed_m_s` if the last entry is a step old.
    pub(super) fn push(&mut self, dt_s: f64, speed_m_s: f64) {
        self.time_s += dt_s;
        self.ring.push(self.time_s, speed_m_s);
    }

    /// Move the recorded estimates by a correction of the speed of now, `delta_m_s`, less what
    /// the correction of the tilt and the offset says of the acceleration since, `rate_m_s2`
    /// (an estimate `τ` old moves by `delta_m_s + rate_m_s2 τ`): a late input compared with
    /// the uncorrected past would show the same error again at every sample until the
    /// correction's moment had aged past the delay.
    pub(super) fn shift(&mut self, delta_m_s: f64, rate_m_s2: f64) {
        let now = self.time_s;
        for entry in self.ring.newest_first_mut() {
            entry.1 += delta_m_s + rate_m_s2 * (now - entry.0);
        }
    }

    /// How much of `age_s` the history does not reach back to, s (0 where it does).
    pub(super) fn uncovered_s(&self, age_s: f64) -> f64 {
        match self.ring.oldest_s() {
            None => age_s.max(0.0),
            Some(oldest) => (oldest - (self.time_s - age_s)).max(0.0),
        }
    }

    /// The speed estimate `age_s` ago (linear between entries; `now_m_s` where the history is
    /// newer, the oldest entry where it does not reach back so far).
    pub(super) fn at_age(&self, age_s: f64, now_m_s: f64) -> f64 {
        let at = self.ring.at(self.time_s - age_s, (self.time_s, now_m_s));
        at.unwrap_or_else(|oldest| oldest)
    }
}

//! Playing samples at the pace of their time stamps.
use std::time::{Duration, Instant};

/// Plays samples at `speed` times their time stamps' pace (0: as fast as possible). Every wait
/// is bounded by one step: a stamp that goes back, jumps ahead by more than
/// [`Pacer::MAX_STEP_S`] or is not a number is not waited for — the clock starts again from it
/// (the filter's own clock reports the gap).
pub struct Pacer {
    speed: f64,
    /// The longest wait, one step's at this speed.
    most: Duration,
    /// When the anchor stamp was played, and the anchor and last stamps, s.
    anchor: Option<(Instant, f64, f64)>,
}

impl Pacer {
    /// The longest step between stamps that is waited for, s.
    pub const MAX_STEP_S: f64 = 1.0;

    /// A pacer at `speed` times real time (0: as fast as possible).
    pub fn new(speed: f64) -> Self {
        Self {
            speed,
            most: Duration::try_from_secs_f64(Self::MAX_STEP_S / speed)
                .unwrap_or(Duration::from_secs(1)),
            anchor: None,
        }
    }

    /// Wait until the sample stamped `t_s` is due.
    pub fn wait(&mut self, t_s: f64) {
        if !(self.speed > 0.0 && t_s.is_finite()) {
            return;
        }
        let now = Instant::now();
        let Some((at, t0, last)) = self.anchor else {
            self.anchor = Some((now, t_s, t_s));
            return;
        };
        let step = t_s - last;
        if !(0.0..=Self::MAX_STEP_S).contains(&step) {
            self.anchor = Some((now, t_s, t_s));
            return;
        }
        self.anchor = Some((at, t0, t_s));
        let due_s = (t_s - t0) / self.speed;
        let Ok(due) = Duration::try_from_secs_f64(due_s) else {
            return;
        };
        if let Some(wait) = (at + due).checked_duration_since(now) {
            // (Never more than a step's wait at a time.)
            std::thread::sleep(wait.min(self.most));
        }
    }
}

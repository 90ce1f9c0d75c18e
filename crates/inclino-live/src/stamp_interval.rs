//! At most one message per interval of the source's time stamps (not the wall clock: a log played
//! at 4× sends as many messages per second of the drive as one played in real time).

/// Lets a time stamp through once `interval_s` has passed since the last one let through; a
/// stamp that went back (a log restarted, a reconnection) restarts the interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StampInterval {
    interval_s: f64,
    last_t_s: Option<f64>,
}

impl StampInterval {
    /// One message per `interval_s` seconds.
    pub fn new(interval_s: f64) -> Self {
        Self {
            interval_s,
            last_t_s: None,
        }
    }

    /// Whether `t_s` is due (nothing changes).
    pub fn due(&self, t_s: f64) -> bool {
        self.last_t_s
            .is_none_or(|last| !(0.0..self.interval_s - 1e-9).contains(&(t_s - last)))
    }

    /// Whether `t_s` is due; if it is, it becomes the last one let through.
    pub fn take(&mut self, t_s: f64) -> bool {
        let due = self.due(t_s);
        if due {
            self.last_t_s = Some(t_s);
        }
        due
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_stamp_per_interval_and_a_stamp_that_went_back_restarts() {
        let mut s = StampInterval::new(0.1);
        let passed: Vec<u32> = (0..35).filter(|&i| s.take(f64::from(i) * 0.01)).collect();
        assert_eq!(passed, [0, 10, 20, 30]);
        assert!(s.take(0.05), "back in time: let through");
        assert!(!s.take(0.06));
    }
}

//! Smooth building blocks for trajectories: every channel is C² so the rates and specific forces
//! derived from it are continuous.

/// Quintic smoothstep `S(x) = 6x⁵ − 15x⁴ + 10x³` on [0, 1] (0 before, 1 after) and its
/// derivative with respect to x.
#[inline]
pub fn smoothstep(x: f64) -> (f64, f64) {
    if x <= 0.0 {
        (0.0, 0.0)
    } else if x >= 1.0 {
        (1.0, 0.0)
    } else {
        let x2 = x * x;
        (
            x2 * x * (10.0 + x * (-15.0 + 6.0 * x)),
            30.0 * x2 * (1.0 - x) * (1.0 - x),
        )
    }
}

/// A bump `64 x³ (1 − x)³` on [0, 1] (peak 1 at x = ½, zero with zero slope at both ends) and its
/// derivative.
#[inline]
pub fn bump(x: f64) -> (f64, f64) {
    if x <= 0.0 || x >= 1.0 {
        (0.0, 0.0)
    } else {
        let (a, b) = (x * (1.0 - x), 1.0 - 2.0 * x);
        (64.0 * a * a * a, 192.0 * a * a * b)
    }
}

/// One smooth transition of a channel from `from` to `to` over `[t0, t0 + dur]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    /// Start, s.
    pub t0_s: f64,
    /// Duration, s (> 0).
    pub dur_s: f64,
    /// Value before.
    pub from: f64,
    /// Value after.
    pub to: f64,
}

/// A channel made of consecutive, non-overlapping smooth transitions (value and time derivative).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Channel {
    initial: f64,
    transitions: Vec<Transition>,
}

impl Channel {
    /// A channel that starts at `initial`.
    pub fn new(initial: f64) -> Self {
        Self {
            initial,
            transitions: Vec::new(),
        }
    }

    /// The value after the last transition.
    pub fn last(&self) -> f64 {
        self.transitions.last().map_or(self.initial, |t| t.to)
    }

    /// End time of the last transition.
    pub fn end_s(&self) -> f64 {
        self.transitions
            .last()
            .map_or(f64::NEG_INFINITY, |t| t.t0_s + t.dur_s)
    }

    /// Move to `to` over `[t0, t0 + dur]` (starting no earlier than the previous transition ends).
    pub fn go_to(&mut self, t0_s: f64, dur_s: f64, to: f64) {
        let t0_s = t0_s.max(self.end_s());
        let from = self.last();
        self.transitions.push(Transition {
            t0_s,
            dur_s: dur_s.max(1e-3),
            from,
            to,
        });
    }

    /// Value and time derivative at `t_s`.
    pub fn eval(&self, t_s: f64) -> (f64, f64) {
        // The last transition that starts at or before t.
        let i = self.transitions.partition_point(|tr| tr.t0_s <= t_s);
        if i == 0 {
            return (self.initial, 0.0);
        }
        let tr = &self.transitions[i - 1];
        let (s, ds) = smoothstep((t_s - tr.t0_s) / tr.dur_s);
        (
            tr.from + (tr.to - tr.from) * s,
            (tr.to - tr.from) * ds / tr.dur_s,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_finite_differences() {
        let mut c = Channel::new(1.0);
        c.go_to(2.0, 3.0, 4.0);
        c.go_to(6.0, 1.0, -2.0);
        for t in [0.0, 2.5, 3.9, 5.5, 6.3, 6.99, 9.0] {
            let h = 1e-6;
            let fd = (c.eval(t + h).0 - c.eval(t - h).0) / (2.0 * h);
            assert!((fd - c.eval(t).1).abs() < 1e-6, "t = {t}");
        }
        assert_eq!(c.eval(10.0).0, -2.0);
        for x in [0.1, 0.5, 0.77] {
            let h = 1e-7;
            let fd = (bump(x + h).0 - bump(x - h).0) / (2.0 * h);
            assert!((fd - bump(x).1).abs() < 1e-5);
        }
        assert!((bump(0.5).0 - 1.0).abs() < 1e-15);
    }
}

//! The age of a speed input, measured while driving, for a source whose age is not declared
//! (`speed_delay_s` 0, the default).
//!
//! A GNSS receiver's speed is 0.1–0.5 s old when it arrives; taken as the speed of now, every
//! acceleration reads as a speed error that the filter can only explain by a pitch. The filter's
//! own estimate cannot tell the age: it is corrected by the inputs at the age it assumes, and
//! follows them there. The IMU alone can: over a window of about a second, the input's change is
//! the change of the speed that the IMU integrates (`v̇ dt`, no correction), as it was the
//! input's age ago. For each candidate age (0 to 0.5 s in steps of 0.05 s) the mean square of
//! the difference is kept over the last minutes, and the filter's age moves towards the least
//! one (interpolated between candidates), once the inputs at speed have lasted
//! [`DELAY_SEARCH_WARM_S`]. A constant speed says nothing of the age, and changes nothing; the
//! integral's drift over a window (a tilt error of 0.1° makes 0.02 m/s) is the same at every
//! age.
use super::speed_history::TimeRing;

/// Spacing of the candidate ages, s.
pub const DELAY_SEARCH_STEP_S: f64 = 0.05;
/// How many candidate ages: 0, [`DELAY_SEARCH_STEP_S`], … 0.5 s.
pub const DELAY_SEARCH_AGES: usize = 11;
/// The input's change is taken over at least this long, s (from its latest value at least
/// this old), and at most [`DELAY_SEARCH_WINDOW_MAX_S`] (a source silent for longer is not
/// compared across the gap).
pub const DELAY_SEARCH_WINDOW_S: f64 = 1.0;
/// The longest window, s.
pub const DELAY_SEARCH_WINDOW_MAX_S: f64 = 1.4;
/// The mean squares' memory, s.
pub const DELAY_SEARCH_MEMORY_S: f64 = 120.0;
/// Inputs at speed before the age found is used, s.
pub const DELAY_SEARCH_WARM_S: f64 = 10.0;
/// The least candidate is taken only where its mean square is below age 0's by more than this
/// squared, m/s: what a current input's own small differences (the IMU's tilt error in a
/// braking's dive) make is not an age. (An exact speed of now on a slow reversing manoeuvre,
/// `an_unsigned_speed_while_reversing_takes_the_sign_of_the_estimate`, shows 0.009 m/s towards
/// 0.3 s.)
pub const DELAY_SEARCH_CONTRAST_M_S: f64 = 0.015;
/// The input's change is compared at most once per this, s (inputs faster than one per
/// `SPEED_STEP_S` are worth one).
pub const DELAY_SEARCH_COMPARE_S: f64 = 0.05;
/// Time constant of the age's move towards the least candidate, s.
pub const DELAY_SEARCH_ADOPT_S: f64 = 5.0;

/// Entries of the IMU's and the inputs' recent past: the oldest age and the longest window,
/// at the speed history's 0.01 s.
const RING_LEN: usize = 200;

/// The speed input's age as measured, with what it is measured from.
#[derive(Debug, Clone, Copy)]
pub struct DelaySearch {
    /// The recent past of the speed the IMU integrates (the filter's `imu_speed_m_s`).
    imu: TimeRing<RING_LEN>,
    /// The signed inputs' recent past, m/s.
    inputs: TimeRing<RING_LEN>,
    /// For each candidate age, the mean square difference between the input's change and the
    /// IMU's of that long before, (m/s)².
    pub mean_square_m2_s2: [f64; DELAY_SEARCH_AGES],
    /// Inputs at speed so far, s.
    pub evidence_s: f64,
    /// When the input's change was last compared, s.
    pub compared_s: f64,
    /// The age the filter takes, s.
    pub age_s: f64,
}

impl DelaySearch {
    /// A search that starts at `age_s`.
    pub fn new(age_s: f64) -> Self {
        Self {
            imu: TimeRing::new(),
            inputs: TimeRing::new(),
            mean_square_m2_s2: [0.0; DELAY_SEARCH_AGES],
            evidence_s: 0.0,
            compared_s: f64::NEG_INFINITY,
            age_s,
        }
    }

    /// A sample's `now`: the time since the switch-on, s, and the speed the IMU integrates,
    /// m/s (the filter's `time_s` and `imu_speed_m_s`).
    pub fn record(&mut self, now: (f64, f64)) {
        self.imu.push(now.0, now.1);
    }

    /// A speed input at speed, signed as the filter takes it, m/s, at `now` (as in
    /// [`record`](Self::record)); `scale` the input's scale estimate. Moves
    /// [`age_s`](Self::age_s) up to `max_s`.
    pub fn observe(&mut self, now: (f64, f64), signed_m_s: f64, scale: f64, max_s: f64) {
        let now_s = now.0;
        self.inputs.push(now_s, signed_m_s);
        if now_s - self.compared_s < DELAY_SEARCH_COMPARE_S - 1e-9 {
            return;
        }
        let since_s = (now_s - self.compared_s).min(1.0);
        self.compared_s = now_s;
        let Some((then, before)) = self.inputs.at_or_before(now_s - DELAY_SEARCH_WINDOW_S) else {
            return;
        };
        if now_s - then > DELAY_SEARCH_WINDOW_MAX_S {
            return;
        }
        let change = signed_m_s - before;
        let mut square = [0.0; DELAY_SEARCH_AGES];
        for (j, sq) in square.iter_mut().enumerate() {
            let age = j as f64 * DELAY_SEARCH_STEP_S;
            let (Ok(late), Ok(early)) =
                (self.imu.at(now_s - age, now), self.imu.at(then - age, now))
            else {
                return;
            };
            let e = change - scale * (late - early);
            *sq = e * e;
        }
        let w = (since_s / DELAY_SEARCH_MEMORY_S).min(1.0);
        for (m, sq) in self.mean_square_m2_s2.iter_mut().zip(square) {
            *m += (sq - *m) * w;
        }
        self.evidence_s += since_s;
        if self.evidence_s >= DELAY_SEARCH_WARM_S {
            let least = self.least_age_s();
            let m = &self.mean_square_m2_s2;
            let least_ms = m.iter().copied().fold(f64::INFINITY, f64::min);
            let toward = if m[0] - least_ms > DELAY_SEARCH_CONTRAST_M_S * DELAY_SEARCH_CONTRAST_M_S
            {
                least.min(max_s)
            } else {
                0.0
            };
            self.age_s += (toward - self.age_s) * (since_s / DELAY_SEARCH_ADOPT_S).min(1.0);
        }
    }

    /// The candidate age of the least mean square, s, refined by a parabola through it and its
    /// neighbours.
    pub fn least_age_s(&self) -> f64 {
        let m = &self.mean_square_m2_s2;
        let j = (1..DELAY_SEARCH_AGES).fold(0, |j, i| if m[i] < m[j] { i } else { j });
        let mut age = j as f64 * DELAY_SEARCH_STEP_S;
        if j > 0 && j + 1 < DELAY_SEARCH_AGES {
            let (a, b, c) = (m[j - 1], m[j], m[j + 1]);
            let curvature = a - 2.0 * b + c;
            if curvature > 0.0 {
                age += 0.5 * (a - c) / curvature * DELAY_SEARCH_STEP_S;
            }
        }
        age
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Drive 300 s at 100 Hz at `speed(t)`, the IMU integrating it exactly, a 10 Hz input
    /// `age_s` old; the age found.
    fn found_age(age_s: f64, speed: impl Fn(f64) -> f64) -> f64 {
        let mut search = DelaySearch::new(0.0);
        let dt = 0.01;
        let (mut time_s, mut imu_speed_m_s) = (0.0, 0.0);
        for i in 1..=30_000 {
            let t = i as f64 * dt;
            time_s += dt;
            imu_speed_m_s += speed(t) - speed(t - dt);
            search.record((time_s, imu_speed_m_s));
            if i % 10 == 0 {
                search.observe((time_s, imu_speed_m_s), speed(t - age_s), 1.0, 0.5);
            }
        }
        search.age_s
    }

    #[test]
    fn the_age_of_an_input_is_found_from_the_imus_speed_changes() {
        // Speeding up and slowing down by up to 1 m/s² around 10 m/s.
        let drive = |t: f64| 10.0 + 4.0 * libm::sin(0.25 * t);
        for age_s in [0.0, 0.1, 0.2, 0.33, 0.5] {
            let got = found_age(age_s, drive);
            assert!((got - age_s).abs() < 0.01, "{age_s} s old: found {got} s");
        }
        // An input older than the longest age looked for: the longest.
        assert!((found_age(0.8, drive) - 0.5).abs() < 1e-9);
    }

    #[test]
    fn a_constant_speed_says_nothing_of_the_age() {
        let got = found_age(0.3, |_| 20.0);
        assert_eq!(got, 0.0);
    }
}

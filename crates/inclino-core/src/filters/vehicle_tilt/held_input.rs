//! A speed input written on every row until the source's next reading: a phone's 1 Hz GNSS
//! speed in a 100 Hz log, or any source slower than the IMU that its logger holds.
//!
//! Taken as new on each row, a held reading is counted a hundred times and read as the speed of
//! now when it is up to a second older, which pulls the estimate back towards the past for as
//! long as the car accelerates. A reading that repeats because the speed does (a cruise,
//! OBD-II's whole km/h) says something new, that the speed is still the same. The two are told
//! apart by the source's own pace: the shortest time between two changes of its value is its
//! update interval, and a repeat within that interval of the reading's first row is the same
//! reading, held. It is skipped, as a `NaN` between fixes would be. A repeat later than that is
//! a new reading of the same value, unless the source is one held on every row and the IMU says
//! the speed has changed since by more than half the source's resolution (the smallest step
//! seen between its values) and [`HELD_INPUT_STALE_M_S`]: a logger that holds the last fix
//! through an outage (a tunnel, a receiver that lost its fix). A repeated 0 is a vehicle
//! stopped, and always new.

/// The longest update interval a source is taken to have, s: a value that stayed the same for
/// longer does not tell the source's pace (a cruise, a stop), and its run is not counted.
pub const HELD_INPUT_MAX_INTERVAL_S: f64 = 1.5;

/// How far the speed the IMU integrates (no corrections) must have moved since a held value
/// first appeared, beyond half the source's resolution, m/s, for a repeat after the source's
/// interval to be taken as stale: more than its drift over a cruise of some 30 s (a 0.1° tilt
/// error makes 0.017 m/s²), less than a second of town driving's acceleration.
pub const HELD_INPUT_STALE_M_S: f64 = 0.5;

/// The speed input's last value, since when it has been held, and the source's update interval
/// (the shortest run of a value).
#[derive(Debug, Clone, Copy)]
pub struct HeldInput {
    /// The last input's value, m/s (NaN: none yet).
    pub value_m_s: f64,
    /// When that value first appeared, s.
    pub first_s: f64,
    /// When the last input arrived, s.
    pub last_s: f64,
    /// Whether that value followed a change (not the first value after the switch-on), so that
    /// its run is a whole update interval.
    pub whole_run: bool,
    /// The shortest whole run seen, s (infinite: none yet; runs longer than
    /// [`HELD_INPUT_MAX_INTERVAL_S`] are not counted).
    pub shortest_run_s: f64,
    /// The speed the IMU integrates (the filter's `imu_speed_m_s`) when that value first
    /// appeared, m/s.
    pub first_imu_speed_m_s: f64,
    /// Whether the last input taken repeated an earlier one's value (and was not skipped).
    pub repeat: bool,
    /// The smallest step seen between two successive values, m/s (infinite: none yet).
    pub resolution_m_s: f64,
}

impl Default for HeldInput {
    fn default() -> Self {
        Self {
            value_m_s: f64::NAN,
            first_s: 0.0,
            last_s: 0.0,
            whole_run: false,
            shortest_run_s: f64::INFINITY,
            first_imu_speed_m_s: 0.0,
            repeat: false,
            resolution_m_s: f64::INFINITY,
        }
    }
}

impl HeldInput {
    /// Take the input `speed_m_s` of now, on a sample `dt_s` after the previous one, and tell
    /// whether it is a held repeat of the last reading (to be skipped). `now` is the time since
    /// the switch-on, s, and the speed the IMU integrates, m/s (the filter's `time_s` and
    /// `imu_speed_m_s`).
    pub fn is_held(&mut self, speed_m_s: f64, dt_s: f64, now: (f64, f64)) -> bool {
        let (now_s, imu_speed_m_s) = now;
        let spacing_s = now_s - self.last_s;
        self.last_s = now_s;
        let run_s = now_s - self.first_s;
        if speed_m_s.to_bits() == self.value_m_s.to_bits() && speed_m_s != 0.0 {
            self.repeat = true;
            // Held: on the row after the last input (a source that is `NaN` between its
            // readings repeats a value only by reading it again), and within the interval (with
            // half a row of margin: the next reading arrives at a row, not at the interval's
            // exact end), or after it where the IMU says the value is stale.
            let next_row = spacing_s <= 1.5 * dt_s;
            if !(next_row && self.shortest_run_s.is_finite()) {
                return false;
            }
            let within = run_s + 0.5 * spacing_s < self.shortest_run_s;
            let imu_change_m_s = imu_speed_m_s - self.first_imu_speed_m_s;
            let moved = libm::fabs(imu_change_m_s) - 0.5 * self.resolution_m_s;
            return within || moved > HELD_INPUT_STALE_M_S;
        }
        let step = libm::fabs(speed_m_s - self.value_m_s);
        if step > 0.0 {
            self.resolution_m_s = self.resolution_m_s.min(step);
        }
        if self.whole_run && run_s <= HELD_INPUT_MAX_INTERVAL_S {
            self.shortest_run_s = self.shortest_run_s.min(run_s);
        }
        self.whole_run = self.value_m_s.is_finite();
        self.value_m_s = speed_m_s;
        self.first_s = now_s;
        self.first_imu_speed_m_s = imu_speed_m_s;
        self.repeat = false;
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feed `n` rows of `input(row)` (`None`: no input on that row) a 100 Hz log, the IMU
    /// seeing no change of speed, and check `taken(row, whether it was taken)` on each.
    fn feed(n: usize, input: impl Fn(usize) -> Option<f64>, taken: impl Fn(usize, bool)) {
        feed_moving(n, |_| 0.0, input, taken);
    }

    /// As [`feed`], the IMU seeing the speed change by `imu(row)` over each row, m/s.
    fn feed_moving(
        n: usize,
        imu: impl Fn(usize) -> f64,
        input: impl Fn(usize) -> Option<f64>,
        taken: impl Fn(usize, bool),
    ) {
        let mut held = HeldInput::default();
        let (mut now_s, mut imu_speed_m_s) = (0.0, 0.0);
        for i in 0..n {
            now_s += 0.01;
            imu_speed_m_s += imu(i);
            let v = input(i);
            let took = v.is_some_and(|v| !held.is_held(v, 0.01, (now_s, imu_speed_m_s)));
            taken(i, took);
        }
    }

    #[test]
    fn a_reading_held_on_every_row_is_taken_once_from_its_third_value_on() {
        // A 1 Hz source accelerating 1 m/s², its value written on every row of a 100 Hz log.
        // The first value's run is not whole (the log may begin inside it) and the second's
        // ends with the source's interval unknown: every row of both is taken. From the third
        // value on, its first row only.
        feed(
            500,
            |i| Some(5.0 + (i / 100) as f64),
            |i, took| assert_eq!(took, i < 200 || i % 100 == 0, "row {i}"),
        );
    }

    #[test]
    fn a_repeat_that_is_a_new_reading_is_taken() {
        // A 10 Hz source with empty rows between and 1 Hz changes (a quantised speed): each of
        // its inputs is a reading, the repeated values too.
        feed(
            500,
            |i| (i % 10 == 0).then_some(5.0 + (i / 100) as f64),
            |i, took| assert_eq!(took, i % 10 == 0, "row {i}"),
        );
        // A source that changes on every row, then cruises at one value: its interval is a
        // row, and the cruise's repeats are new readings.
        feed(
            500,
            |i| Some(5.0 + 0.01 * i.min(200) as f64),
            |i, took| assert!(took, "row {i}"),
        );
        // A stopped vehicle's 0, after a 1 Hz source held on every row: always taken.
        feed(
            500,
            |i| Some(if i < 300 { (1 + i / 100) as f64 } else { 0.0 }),
            |i, took| assert!(took || i < 300, "row {i}"),
        );
    }

    #[test]
    fn a_value_that_stays_for_seconds_does_not_set_the_interval() {
        // Values that each last 2 s (longer than HELD_INPUT_MAX_INTERVAL_S): no interval is
        // learnt, and every repeat is taken.
        feed(
            1000,
            |i| Some(5.0 + (i / 200) as f64),
            |i, took| assert!(took, "row {i}"),
        );
    }

    #[test]
    fn a_fix_held_through_an_outage_is_stale_once_the_imu_says_the_speed_moved() {
        // A 1 Hz source held on every row, steps of 0.5 m/s, the IMU seeing 0.4 m/s²; it loses
        // its fix at 5 s and its logger holds the last value to 10 s. Within the interval (to
        // 6 s) the repeats are the same reading; after it they are taken as new until the IMU's
        // change since the value appeared exceeds half the resolution (0.25 m/s) and 0.5 m/s,
        // after 1.875 s.
        feed_moving(
            1000,
            |_| 0.004,
            |i| Some(5.0 + 0.5 * (i.min(500) / 100) as f64),
            |i, took| {
                if i >= 200 {
                    let expected = (i % 100 == 0 && i <= 500) || (600..=687).contains(&i);
                    assert_eq!(took, expected, "row {i}");
                }
            },
        );
        // The same outage at a constant speed (a cruise): the repeats are new readings.
        feed(
            1000,
            |i| Some(5.0 + 0.5 * (i.min(300) / 100) as f64),
            |i, took| assert_eq!(took, i < 200 || i % 100 == 0 || i >= 400, "row {i}"),
        );
    }
}

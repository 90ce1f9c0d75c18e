//! Rests of the vehicle: the detector's verdict checked against the state (a smooth braking is
//! no rest), its early end, and its measurements taken one window late.
use super::*;

/// Length of a rest window, s: longer than the rest's exit takes to notice a pull-away.
pub const REST_WINDOW_S: f64 = 0.5;

/// A window of a rest: the means it measured.
#[derive(Debug, Clone, Copy)]
pub(super) struct RestWindow {
    /// Mean specific force over the unsaturated samples, m/s² (`None`: all saturated).
    pub(super) accel_m_s2: Option<Vector3<f64>>,
    /// Mean rate, rad/s.
    pub(super) gyro_rad_s: Vector3<f64>,
    /// Length, s.
    pub(super) length_s: f64,
    /// Mean sample interval, s.
    pub(super) sample_s: f64,
}

/// The rest's measurements, taken one window late: a window's means are used only once the
/// next window is complete and still at rest. The last moments of a rest — a car that has just
/// begun to pull away, before the exit test sees it — never reach the state: at rest every
/// sample is a confident measurement of tilt and bias, and a pull-away's first 0.1 m/s² read as
/// 0.6° of pitch and its squat as gyro bias.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct RestWindows {
    pub(super) accel_sum: Vector3<f64>,
    pub(super) accel_n: u32,
    pub(super) gyro_sum: Vector3<f64>,
    pub(super) n: u32,
    pub(super) length_s: f64,
    pub(super) pending: Option<RestWindow>,
}

impl RestWindows {
    /// Add a sample at rest; a window to measure with when one is due.
    pub(super) fn add(
        &mut self,
        sample: &ImuSample,
        saturated: bool,
        dt_s: f64,
    ) -> Option<RestWindow> {
        if !saturated {
            self.accel_sum += sample.accel_m_s2;
            self.accel_n += 1;
        }
        self.gyro_sum += sample.gyro_rad_s;
        self.n += 1;
        self.length_s += dt_s;
        if self.length_s < REST_WINDOW_S {
            return None;
        }
        let done = RestWindow {
            accel_m_s2: (self.accel_n > 0).then(|| self.accel_sum / f64::from(self.accel_n)),
            gyro_rad_s: self.gyro_sum / f64::from(self.n),
            length_s: self.length_s,
            sample_s: self.length_s / f64::from(self.n),
        };
        let pending = self.pending.replace(done);
        *self = Self {
            pending: self.pending,
            ..Self::default()
        };
        pending
    }

    /// The rest ended: what was not yet used is dropped.
    pub(super) fn clear(&mut self) {
        *self = Self::default();
    }
}

/// What a rest is compared with to see it end.
#[derive(Debug, Clone, Copy)]
pub(super) struct RestReference {
    /// Mean specific force over the rest, m/s².
    pub(super) accel_m_s2: Vector3<f64>,
    /// Squared departure from it that ends the rest: `rest_exit_m_s2²`, or 16× the scatter seen
    /// while steady (4σ) where the vehicle shakes more, (m/s²)².
    pub(super) exit_sq: f64,
    /// Mean rate over the rest, rad/s.
    pub(super) gyro_rad_s: Vector3<f64>,
    /// Squared departure of the gyro from it that ends the rest, (rad/s)².
    pub(super) gyro_exit_sq: f64,
}

impl VehicleTiltState {
    /// The sensor as the rest detector sees it: the accelerometer low-passed once over
    /// [`REST_LOW_PASS_S`] (what is left of the road's shaking tells a car cruising on a
    /// straight from one at rest), the gyro twice (an engine's rotational shaking averages out;
    /// a car's turn lasts seconds).
    pub(super) fn rest_input(&self) -> ImuSample {
        let (once, gyro_twice) = &self.rest_input_lp;
        let (a, w) = (once.value(), gyro_twice.value());
        ImuSample::new(Vector3::from(w), Vector3::new(a[0], a[1], a[2]))
    }
}

impl VehicleTilt {
    /// The rest detector on the sensor as [`VehicleTiltState::rest_input`] gives it (an idling
    /// engine's shaking is no motion), and the early end of a rest when the specific force
    /// leaves its mean over the rest (`rest_exit_m_s2`).
    pub(super) fn update_rest(&mut self, sample: &ImuSample, dt_s: f64) -> bool {
        let (a, w) = (sample.accel_m_s2, sample.gyro_rad_s);
        let (once, gyro_twice) = &mut self.state.rest_input_lp;
        let y = once.step([a.x, a.y, a.z, w.x, w.y, w.z], dt_s);
        gyro_twice.step([y[3], y[4], y[5]], dt_s);
        let seen = self.state.rest_input();
        let (f, gyro) = (seen.accel_m_s2, seen.gyro_rad_s);
        let at_rest = self.state.rest.update(&gyro, &f, dt_s);
        // The scatter of the accelerometer about its mean while steady (an idling engine's
        // shaking), so that the exit test looks for a departure well beyond it.
        let scatter = &mut self.state.steady_scatter;
        if self.state.rest.steady_s() == 0.0 {
            *scatter = (0.0, 0.0, 0);
            self.state.steady_since_start &= dt_s == 0.0;
        } else {
            scatter.0 += (f - self.state.rest.mean_accel_m_s2()).norm_squared();
            scatter.1 += (gyro - self.state.rest.mean_gyro_rad_s()).norm_squared();
            scatter.2 += 1;
        }
        if !at_rest {
            self.state.rest_reference = None;
            return false;
        }
        let (sum, sum_gyro, n) = *scatter;
        if self.state.rest_reference.is_none() && self.state.aligned && !self.rest_is_plausible() {
            // Steady, but not standing still: braking smoothly, or cruising on a smooth road.
            return false;
        }
        let exit_sq = sq(self.params.rest_exit_m_s2);
        let gyro_exit_sq = self.coefficients.rest_exit_gyro_sq;
        let n = f64::from(n.max(1));
        let reference = self
            .state
            .rest_reference
            .get_or_insert_with(|| RestReference {
                accel_m_s2: self.state.rest.mean_accel_m_s2(),
                exit_sq: exit_sq.max((16.0 * sum / n).min(REST_EXIT_MOST * exit_sq)),
                gyro_rad_s: self.state.rest.mean_gyro_rad_s(),
                gyro_exit_sq: gyro_exit_sq
                    .max((16.0 * sum_gyro / n).min(REST_EXIT_MOST * gyro_exit_sq)),
            });
        // A speed input that says the vehicle moves ends the rest too.
        let moving = self
            .state
            .speed_input_m_s
            .is_some_and(|v| v.abs() > REST_SPEED_MARGIN_M_S);
        if moving
            || (f - reference.accel_m_s2).norm_squared() >= reference.exit_sq
            || (gyro - reference.gyro_rad_s).norm_squared() >= reference.gyro_exit_sq
        {
            self.state.rest.restart();
            self.state.rest_reference = None;
            self.state.steady_scatter = (0.0, 0.0, 0);
            return false;
        }
        // Slow means (10 s): they follow the sensor's drift at rest, not a motion.
        let k = (dt_s / 10.0).min(1.0);
        reference.accel_m_s2 += (f - reference.accel_m_s2) * k;
        reference.gyro_rad_s += (gyro - reference.gyro_rad_s) * k;
        true
    }

    /// Whether a rest the detector reports agrees with the state (see `rest_gate_m_s2`): the
    /// speed estimate near 0, the gyro's mean near the bias (a car at rest does not turn; the
    /// detector lets a slow 1 °/s through, a long curve or a crest; switched on in a parked
    /// vehicle, see [`BIAS_AT_SWITCH_ON_DEG_S`]), and the accelerometer's mean near the gravity
    /// of the attitude.
    pub(super) fn rest_is_plausible(&self) -> bool {
        let p = &self.state.covariance;
        let v = self.state.speed_m_s;
        if v.abs() > 3.0 * libm::sqrt(p[(DV, DV)].max(0.0)) + REST_SPEED_MARGIN_M_S {
            return false;
        }
        let turn = self.state.rest.mean_gyro_rad_s() - self.state.bias_rad_s;
        let bias_var = p[(DB, DB)]
            .max(p[(DB + 1, DB + 1)])
            .max(p[(DB + 2, DB + 2)]);
        let mut bound_sq = 9.0 * bias_var + self.coefficients.rest_exit_gyro_sq;
        if self.state.steady_since_start {
            bound_sq = bound_sq.max(sq(BIAS_AT_SWITCH_ON_DEG_S.to_radians()));
        }
        if turn.norm_squared() > bound_sq {
            return false;
        }
        if self.state.rest.steady_s() >= self.params.rest_min_s + 3.0 {
            return true;
        }
        let c = dcm_from_quaternion(&self.state.q);
        let gravity =
            Vector3::new(c[(2, 0)], c[(2, 1)], c[(2, 2)]) * G + self.state.accel_offset_m_s2;
        let miss_sq = (self.state.rest.mean_accel_m_s2() - gravity).norm_squared();
        miss_sq <= 9.0 * G * G * (p[(0, 0)] + p[(1, 1)]) + sq(self.params.rest_gate_m_s2)
    }
}

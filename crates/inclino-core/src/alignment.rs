//! Initial alignment: the attitude from the mean specific force over a window.
use nalgebra::{Matrix3, Vector3};

use crate::accel_dcm::dcm_from_accel;

/// Accumulates the accelerometer over the alignment window (default 0.5 s, the seed reading).
///
/// While it accumulates, [`Alignment::current`] already gives the tilt of the running mean, so a
/// filter has an answer from its first sample.
#[derive(Debug, Clone, Copy)]
pub struct Alignment {
    window_s: f64,
    elapsed_s: f64,
    sum_m_s2: Vector3<f64>,
    count: u32,
}

impl Alignment {
    /// A new accumulator for a window of `window_s` seconds (0 aligns on the first sample).
    pub fn new(window_s: f64) -> Self {
        Self {
            window_s: window_s.max(0.0),
            elapsed_s: 0.0,
            sum_m_s2: Vector3::zeros(),
            count: 0,
        }
    }

    /// Add one sample of specific force (m/s²) taken `dt_s` after the previous one. Returns `true`
    /// once the window is complete (this sample included).
    pub fn add(&mut self, accel_m_s2: &Vector3<f64>, dt_s: f64) -> bool {
        if accel_m_s2.iter().all(|v| v.is_finite()) {
            self.sum_m_s2 += accel_m_s2;
            self.count += 1;
            if self.count > 1 {
                self.elapsed_s += dt_s.max(0.0);
            }
        }
        self.is_complete()
    }

    /// True when the window has been covered by at least one sample.
    pub fn is_complete(&self) -> bool {
        self.count > 0 && self.elapsed_s + 1e-12 >= self.window_s
    }

    /// The mean specific force so far (m/s²), if any sample was accepted.
    pub fn mean_m_s2(&self) -> Option<Vector3<f64>> {
        (self.count > 0).then(|| self.sum_m_s2 / f64::from(self.count))
    }

    /// The level attitude (yaw 0) of the mean so far.
    pub fn current(&self) -> Option<Matrix3<f64>> {
        dcm_from_accel(&self.mean_m_s2()?, &Matrix3::identity())
    }

    /// One sample of a filter's alignment phase: add it (see [`Alignment::add`]); whether the
    /// window is now complete, and the level attitude of the mean so far.
    pub fn step_dcm(
        &mut self,
        accel_m_s2: &Vector3<f64>,
        dt_s: f64,
    ) -> (bool, Option<Matrix3<f64>>) {
        let done = self.add(accel_m_s2, dt_s);
        (done, self.current())
    }

    /// [`Alignment::step_dcm`] with the attitude as a unit quaternion (body → level).
    pub fn step(
        &mut self,
        accel_m_s2: &Vector3<f64>,
        dt_s: f64,
    ) -> (bool, Option<nalgebra::UnitQuaternion<f64>>) {
        let (done, c) = self.step_dcm(accel_m_s2, dt_s);
        (done, c.map(|c| crate::rotation::quaternion_from_dcm(&c)))
    }

    /// Start over.
    pub fn reset(&mut self) {
        *self = Self::new(self.window_s);
    }
}

/// The level attitude (yaw 0) of a single specific-force sample, as a unit quaternion; `None`
/// when the sample gives no direction (free fall, not finite). The alignment of the filters that
/// start from their first sample (Madgwick, Mahony).
pub fn attitude_from_one_sample(
    accel_m_s2: &Vector3<f64>,
) -> Option<nalgebra::UnitQuaternion<f64>> {
    dcm_from_accel(accel_m_s2, &Matrix3::identity())
        .map(|c| crate::rotation::quaternion_from_dcm(&c))
}

//! How the sensor sits in the vehicle (`inclino level`): its roll and pitch from the mean specific
//! force at rest (one position on level ground, or two with the vehicle turned round on the spot,
//! which removes the ground's slope: [`Mount::level`](inclino_core::mount::Mount::level)), and
//! its yaw from a drive, by the `vehicle` filter's estimate of the direction of travel.
use inclino_core::filters::vehicle_tilt::{VehicleTilt, VehicleTiltParams};
use inclino_core::filters::{Filter, Restorable};
use inclino_core::nalgebra::Vector3;
use inclino_core::sample_clock::SampleClock;
use inclino_core::{Calibration, ImuSample, STANDARD_GRAVITY_M_S2 as G};

use crate::CalibError;

/// Largest standard deviation of the accelerometer (norm over the axes) accepted as rest, m/s².
pub const MAX_ACCEL_STD_M_S2: f64 = 0.5;
/// Largest standard deviation of the gyro (norm over the axes) accepted as rest, °/s.
pub const MAX_GYRO_STD_DEG_S: f64 = 2.0;
/// Fewest samples a rest must have.
pub const MIN_REST_SAMPLES: usize = 50;

/// The sums of a recording at rest, one calibrated sample at a time.
#[derive(Debug, Clone, Default)]
pub struct RestMean {
    n: usize,
    sum_f: Vector3<f64>,
    sum_ff: Vector3<f64>,
    sum_w: Vector3<f64>,
    sum_ww: Vector3<f64>,
}

/// The mean specific force of a recording at rest, in sensor axes, with its 1σ tilt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticMean {
    /// Mean specific force, m/s².
    pub accel_m_s2: Vector3<f64>,
    /// 1σ of its direction, rad (white-noise standard error: optimistic for slow vibration).
    pub tilt_sigma_rad: f64,
    /// Samples averaged.
    pub n: usize,
}

impl RestMean {
    /// Add a calibrated sample (a non-finite one is skipped).
    pub fn add(&mut self, s: &ImuSample) {
        if !s.is_finite() {
            return;
        }
        self.n += 1;
        self.sum_f += s.accel_m_s2;
        self.sum_ff += s.accel_m_s2.component_mul(&s.accel_m_s2);
        self.sum_w += s.gyro_rad_s;
        self.sum_ww += s.gyro_rad_s.component_mul(&s.gyro_rad_s);
    }

    /// The mean, refused where the record is too short, was not at rest, or does not measure
    /// gravity (the messages say what to record).
    pub fn finish(&self) -> Result<StaticMean, CalibError> {
        let n = self.n;
        if n < MIN_REST_SAMPLES {
            return Err(CalibError::Data(format!(
                "{n} usable rows in the chosen time range; record at least a few seconds at rest"
            )));
        }
        let nf = n as f64;
        let std = |sum: &Vector3<f64>, sum_sq: &Vector3<f64>| {
            let mean = sum / nf;
            // √(Σ per-axis variance): the scatter of the vector about its mean.
            (sum_sq / nf - mean.component_mul(&mean))
                .map(|v| v.max(0.0))
                .sum()
                .sqrt()
        };
        let (accel_std, gyro_std) = (
            std(&self.sum_f, &self.sum_ff),
            std(&self.sum_w, &self.sum_ww).to_degrees(),
        );
        if accel_std > MAX_ACCEL_STD_M_S2 || gyro_std > MAX_GYRO_STD_DEG_S {
            return Err(CalibError::Data(format!(
                "the sensor was not at rest (accelerometer scatter {accel_std:.2} m/s², gyro \
                 {gyro_std:.2} °/s; at most {MAX_ACCEL_STD_M_S2} and {MAX_GYRO_STD_DEG_S}): record \
                 the vehicle standing still, or choose a still part with --from-s/--to-s"
            )));
        }
        let mean = self.sum_f / nf;
        if (mean.norm() - G).abs() > 0.1 * G {
            return Err(CalibError::Data(format!(
                "the mean acceleration is {:.2} m/s², not gravity: is the calibration right?",
                mean.norm()
            )));
        }
        Ok(StaticMean {
            accel_m_s2: mean,
            tilt_sigma_rad: accel_std / nf.sqrt() / G,
            n,
        })
    }
}

/// One row of a drive as logged: time stamp (s), gyro and accelerometer as the log has them
/// (before the calibration).
pub type DriveRow = (f64, Vector3<f64>, Vector3<f64>);

/// What a drive tells of the mount: the sensor's yaw in the vehicle and the pitch that the
/// levelled mount still leaves against the direction of travel, with their 1σ, rad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveFit {
    /// The sensor's yaw in the vehicle, rad.
    pub yaw_rad: f64,
    /// Its 1σ, rad.
    pub yaw_sigma_rad: f64,
    /// The sensor's pitch against the direction of travel with `cal` applied, rad: 0 where the
    /// levelling squared it (a level taken on a slope, or a load that tilts the body, shows
    /// here).
    pub pitch_left_rad: f64,
    /// Its 1σ, rad.
    pub pitch_left_sigma_rad: f64,
}

/// The mount from the `vehicle` filter's estimate of the direction of travel over a drive, with
/// `cal` (the levelled roll and pitch) applied. The filter's estimate is linearised about its
/// prior (0 ± 5°): a mount turned further is found in a few passes, each starting from the last
/// one's yaw, until it moves by less than 0.02°.
pub fn drive_mount(rows: &[DriveRow], cal: &Calibration) -> Result<DriveFit, CalibError> {
    let mut yaw = cal.mount.angles().yaw_rad;
    for _ in 0..6 {
        let pass = drive_pass(
            rows,
            &Calibration {
                mount: cal.mount.with_yaw(yaw),
                ..*cal
            },
        )?;
        // The samples were turned by `yaw` already: the pass sees what is left.
        yaw += pass.yaw_rad;
        if pass.yaw_rad.abs() < 0.02f64.to_radians() {
            return Ok(DriveFit {
                yaw_rad: yaw,
                ..pass
            });
        }
    }
    Err(CalibError::Data(
        "the yaw estimate from the drive does not settle; drive with more turns, braking and \
         accelerating, or give --yaw-deg"
            .into(),
    ))
}

/// One pass of [`drive_mount`]: the residual yaw and pitch and their 1σ, rad.
fn drive_pass(rows: &[DriveRow], cal: &Calibration) -> Result<DriveFit, CalibError> {
    let mut f = VehicleTilt::new(VehicleTiltParams::default());
    let mut clock = SampleClock::default();
    let mut moving_s = 0.0;
    for (t_s, gyro, accel) in rows {
        // The time policy of every log: skip a stamp that does not increase, re-align after a
        // gap (the filter keeps what it learnt of the mount).
        let Some(dt) = clock.advance(*t_s).dt_for(&mut f) else {
            continue;
        };
        f.update(&cal.apply(gyro, accel), dt);
        if !f.status().at_rest {
            moving_s += dt;
        }
    }
    let st = f.state();
    let (yaw, sigma) = (st.mount_yaw_in_vehicle_rad(), st.mount_yaw_sigma_rad());
    // The prior is 5°: an estimate that has not narrowed much did not see the motion it needs.
    if moving_s < 30.0 || sigma > 2f64.to_radians() {
        return Err(CalibError::Data(format!(
            "the drive does not show the direction of travel well enough ({moving_s:.0} s of \
             motion, yaw ± {:.1}°): drive for a minute or more with turns, braking and \
             accelerating, or give --yaw-deg",
            sigma.to_degrees()
        )));
    }
    Ok(DriveFit {
        yaw_rad: yaw,
        yaw_sigma_rad: sigma,
        pitch_left_rad: st.mount_pitch_in_vehicle_rad(),
        pitch_left_sigma_rad: st.mount_pitch_sigma_rad(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_still_sensor_gives_its_gravity_and_a_moving_one_is_refused() {
        let mut m = RestMean::default();
        let g = Vector3::new(0.1, -0.2, 9.8);
        for i in 0..200 {
            let wiggle = if i % 2 == 0 { 0.01 } else { -0.01 };
            m.add(&ImuSample::new(
                Vector3::zeros(),
                g + Vector3::new(wiggle, 0.0, 0.0),
            ));
        }
        m.add(&ImuSample::new(
            Vector3::zeros(),
            Vector3::new(f64::NAN, 0.0, 0.0),
        ));
        let s = m.finish().unwrap();
        assert_eq!(s.n, 200);
        assert!((s.accel_m_s2 - g).norm() < 1e-12);
        assert!(s.tilt_sigma_rad > 0.0 && s.tilt_sigma_rad < 1e-4);
        let mut shaken = RestMean::default();
        for i in 0..200 {
            let a = if i % 2 == 0 { 2.0 } else { -2.0 };
            shaken.add(&ImuSample::new(
                Vector3::zeros(),
                g + Vector3::new(a, 0.0, 0.0),
            ));
        }
        let e = shaken.finish().unwrap_err().to_string();
        assert!(
            e.contains("not at rest") && e.contains("scatter 2.00"),
            "{e}"
        );
        let e = RestMean::default().finish().unwrap_err().to_string();
        assert!(e.contains("0 usable rows"), "{e}");
    }
}

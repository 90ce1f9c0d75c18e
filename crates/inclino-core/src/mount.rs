//! How the sensor sits in the vehicle, and levelling it.
//!
//! An IMU is rarely fixed square to the vehicle: a bracket tilted by a degree makes every pitch
//! and roll on the dials a degree off, on a moving base as at rest. The mount is the rotation
//! `C_vehicle_from_sensor` (`v_vehicle = C v_sensor`), given as yaw–pitch–roll angles of the
//! sensor against the vehicle in the convention of [`EulerZyx`]: a sensor whose X points 2°
//! below the vehicle's X has pitch 2°. Samples rotated into vehicle axes make every filter
//! estimate the vehicle's attitude.
//!
//! ## Levelling
//! At rest the accelerometer measures gravity, so the up direction in sensor axes `u_s` gives
//! the mount's roll and pitch once the vehicle stands level (its yaw is not observable at rest:
//! the `vehicle` filter estimates it while driving, or give it). The ground is rarely level
//! either. Measure twice, the vehicle turned round on the same spot: the vehicle's own up
//! direction (the slope's normal) is `u_v = [x, y, z]` in the first position and `[−x, −y, z]`
//! in the second, so `u_s1 + u_s2 = C_sensor_from_vehicle · [0, 0, 2z]` points along the
//! vehicle's Z, whatever the slope; half the angle between `u_s1` and `u_s2` is the slope.
use nalgebra::{Matrix3, Vector3};

use crate::angles::EulerZyx;
use crate::sample::ImuSample;

/// The sensor's orientation in the vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mount {
    c_vehicle_from_sensor: Matrix3<f64>,
    angles: EulerZyx,
    identity: bool,
}

impl Default for Mount {
    /// The sensor square to the vehicle.
    fn default() -> Self {
        Self::from_angles(EulerZyx::default())
    }
}

/// What levelling found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Levelling {
    /// The mount (roll and pitch measured, yaw 0).
    pub mount: Mount,
    /// Tilt of the ground under the vehicle, rad (from two positions; `None` from one).
    pub ground_slope_rad: Option<f64>,
}

impl Mount {
    /// The mount with the sensor's roll, pitch and yaw against the vehicle (rad, ZYX).
    pub fn from_angles(angles: EulerZyx) -> Self {
        Self {
            c_vehicle_from_sensor: angles.to_dcm(),
            angles,
            identity: angles == EulerZyx::default(),
        }
    }

    /// The mount from roll, pitch and yaw in degrees.
    pub fn from_degrees(roll_deg: f64, pitch_deg: f64, yaw_deg: f64) -> Self {
        Self::from_angles(EulerZyx::new(
            roll_deg.to_radians(),
            pitch_deg.to_radians(),
            yaw_deg.to_radians(),
        ))
    }

    /// The sensor's roll, pitch and yaw against the vehicle, rad.
    pub fn angles(&self) -> EulerZyx {
        self.angles
    }

    /// `C_vehicle_from_sensor`.
    pub fn c_vehicle_from_sensor(&self) -> &Matrix3<f64> {
        &self.c_vehicle_from_sensor
    }

    /// True for a sensor square to the vehicle (nothing to rotate).
    pub fn is_identity(&self) -> bool {
        self.identity
    }

    /// A sample in sensor axes turned into vehicle axes.
    #[inline]
    pub fn to_vehicle(&self, s: &ImuSample) -> ImuSample {
        if self.identity {
            return *s;
        }
        let c = &self.c_vehicle_from_sensor;
        ImuSample::new(c * s.gyro_rad_s, c * s.accel_m_s2)
    }

    /// A sample in vehicle axes as the mounted sensor sees it.
    #[inline]
    pub fn to_sensor(&self, s: &ImuSample) -> ImuSample {
        if self.identity {
            return *s;
        }
        let c = self.c_vehicle_from_sensor.transpose();
        ImuSample::new(c * s.gyro_rad_s, c * s.accel_m_s2)
    }

    /// The mount that makes the vehicle level where it now shows roll `roll_rad` and pitch
    /// `pitch_rad` through this mount ("level here"): the vehicle frame turned by that tilt,
    /// `C_vehicle'_from_sensor = R_y(pitch) R_x(roll) C_vehicle_from_sensor` (the heading is not
    /// a tilt and is left as it is).
    pub fn levelled_at(&self, roll_rad: f64, pitch_rad: f64) -> Self {
        let tilt = EulerZyx::new(roll_rad, pitch_rad, 0.0).to_dcm();
        Self::from_angles(EulerZyx::from_dcm(&(tilt * self.c_vehicle_from_sensor)))
    }

    /// The same mount with another yaw, rad (levelling cannot see the yaw).
    pub fn with_yaw(&self, yaw_rad: f64) -> Self {
        Self::from_angles(EulerZyx::new(
            self.angles.roll_rad,
            self.angles.pitch_rad,
            yaw_rad,
        ))
    }

    /// Level from the mean specific force at rest in sensor axes (m/s², any length), with the
    /// vehicle standing on level ground (`second = None`), or on the same spot of any ground once
    /// in each direction (`second`, the vehicle turned round). `None` when a vector is zero or
    /// not finite, or the two point apart by more than 90° (not one vehicle turned round).
    pub fn level(first: &Vector3<f64>, second: Option<&Vector3<f64>>) -> Option<Levelling> {
        let unit = |v: &Vector3<f64>| {
            let n = v.norm();
            (n.is_finite() && n > 0.0).then(|| v / n)
        };
        let u1 = unit(first)?;
        let (up, slope) = match second {
            None => (u1, None),
            Some(s) => {
                let u2 = unit(s)?;
                if u1.dot(&u2) <= 0.0 {
                    return None;
                }
                let half = 0.5 * libm::atan2(u1.cross(&u2).norm(), u1.dot(&u2));
                (unit(&(u1 + u2))?, Some(half))
            }
        };
        // The third row of C_vehicle_from_sensor is the vehicle's up in sensor axes; its roll and
        // pitch follow as for any attitude.
        let roll = libm::atan2(up.y, up.z);
        let pitch = libm::atan2(-up.x, libm::hypot(up.y, up.z));
        Some(Levelling {
            mount: Self::from_angles(EulerZyx::new(roll, pitch, 0.0)),
            ground_slope_rad: slope,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::up_in_body;
    use proptest::prelude::*;

    const G: f64 = crate::STANDARD_GRAVITY_M_S2;

    /// The specific force the mounted sensor measures at rest, the vehicle at `c_level_from_vehicle`.
    fn at_rest(mount: &Mount, c_level_from_vehicle: &Matrix3<f64>) -> Vector3<f64> {
        let f_vehicle = up_in_body(c_level_from_vehicle) * G;
        mount
            .to_sensor(&ImuSample::new(Vector3::zeros(), f_vehicle))
            .accel_m_s2
    }

    #[test]
    fn a_mounted_sensor_reads_the_vehicle_attitude_after_the_rotation() {
        let mount = Mount::from_degrees(1.5, -2.0, 30.0);
        let vehicle = EulerZyx::new(0.1, -0.2, 0.3).to_dcm();
        let truth = ImuSample::new(Vector3::new(0.1, -0.4, 0.2), up_in_body(&vehicle) * G);
        let sensor = mount.to_sensor(&truth);
        assert!((sensor.accel_m_s2 - truth.accel_m_s2).norm() > 0.1);
        let back = mount.to_vehicle(&sensor);
        assert!((back.gyro_rad_s - truth.gyro_rad_s).norm() < 1e-15);
        assert!((back.accel_m_s2 - truth.accel_m_s2).norm() < 1e-14);
        // The sensor's attitude is the vehicle's times the mount.
        let c_sensor = vehicle * mount.c_vehicle_from_sensor();
        assert!((up_in_body(&c_sensor) * G - sensor.accel_m_s2).norm() < 1e-13);
        assert!(Mount::default().is_identity());
        assert_eq!(Mount::default().to_vehicle(&truth), truth);
    }

    #[test]
    fn level_ground_gives_the_mount_and_a_bad_pair_is_refused() {
        let mount = Mount::from_degrees(2.0, -3.0, 0.0);
        let l = Mount::level(&at_rest(&mount, &Matrix3::identity()), None).unwrap();
        let a = l.mount.angles();
        assert!((a.roll_rad.to_degrees() - 2.0).abs() < 1e-12);
        assert!((a.pitch_rad.to_degrees() + 3.0).abs() < 1e-12);
        assert_eq!(l.ground_slope_rad, None);
        let f = Vector3::new(0.0, 0.0, G);
        assert!(Mount::level(&Vector3::zeros(), None).is_none());
        assert!(Mount::level(&Vector3::new(f64::NAN, 0.0, 1.0), None).is_none());
        assert!(Mount::level(&f, Some(&-f)).is_none());
    }

    proptest! {
        /// Any mount (yaw included) on any slope up to 15°, measured once each way: the mount's
        /// roll and pitch and the slope come back exactly.
        #[test]
        fn two_positions_cancel_the_slope(
            roll in -10.0..10.0f64, pitch in -10.0..10.0f64, yaw in -180.0..180.0f64,
            slope_roll in -10.0..10.0f64, slope_pitch in -10.0..10.0f64, heading in -180.0..180.0f64,
        ) {
            let mount = Mount::from_degrees(roll, pitch, yaw);
            let slope = EulerZyx::new(slope_roll.to_radians(), slope_pitch.to_radians(), 0.0).to_dcm();
            let turn = |h: f64| EulerZyx::new(0.0, 0.0, h.to_radians()).to_dcm();
            // The vehicle sits on the slope, turned by `heading`, then round by 180°.
            let first = at_rest(&mount, &(slope * turn(heading)));
            let second = at_rest(&mount, &(slope * turn(heading + 180.0)));
            let l = Mount::level(&first, Some(&second)).unwrap();
            let (a, want) = (l.mount.angles(), mount.angles());
            prop_assert!((a.roll_rad - want.roll_rad).abs() < 1e-12);
            prop_assert!((a.pitch_rad - want.pitch_rad).abs() < 1e-12);
            let tilt = libm::acos(up_in_body(&slope).z.min(1.0));
            prop_assert!((l.ground_slope_rad.unwrap() - tilt).abs() < 1e-9);
        }
    }

    #[test]
    fn levelled_here_the_same_gravity_reads_level() {
        // A bracket already in the profile, and the vehicle parked showing 3° of roll and −2° of
        // pitch through it: levelled there, the same gravity reads level.
        let old = Mount::from_degrees(1.0, 4.0, 10.0);
        let c_level_from_vehicle =
            EulerZyx::new(3f64.to_radians(), -2f64.to_radians(), 0.7).to_dcm();
        let g_level = Vector3::new(0.0, 0.0, 9.81);
        let f_sensor =
            old.c_vehicle_from_sensor().transpose() * c_level_from_vehicle.transpose() * g_level;
        let new = old.levelled_at(3f64.to_radians(), -2f64.to_radians());
        let f_vehicle = new.c_vehicle_from_sensor() * f_sensor;
        assert!((f_vehicle - g_level).norm() < 1e-9, "{f_vehicle}");
        // Level already: nothing changes.
        let same = old.levelled_at(0.0, 0.0);
        assert!((same.c_vehicle_from_sensor() - old.c_vehicle_from_sensor()).norm() < 1e-12);
    }
}

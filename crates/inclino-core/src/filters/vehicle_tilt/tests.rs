//! The vehicle filter against drives with known answers.
use super::*;
use crate::angles::EulerZyx;
use crate::metrics::inclination_error_rad;
use crate::rotation::{dcm_from_rotation_vector, quaternion_from_dcm, up_in_body};

const DT: f64 = 0.01;

/// A drive: accelerate, a long constant-rate turn, brake; the specific force is exactly
/// `[v̇, v ω_z, −v ω_y] + g u`, plus the road's vertical vibration (growing with speed; a
/// vibration-free drive at constant speed is indistinguishable from rest for any IMU).
fn drive(
    bias: Vector3<f64>,
    tilt: (f64, f64),
) -> impl Iterator<Item = (f64, ImuSample, Matrix3<f64>, f64)> {
    let c0 = EulerZyx::new(tilt.0, tilt.1, 0.0).to_dcm();
    let mut c = c0;
    let mut v = 0.0;
    (0..12_000).map(move |i| {
        let t = i as f64 * DT;
        let v_dot = if (10.0..15.0).contains(&t) {
            2.0
        } else if (100.0..105.0).contains(&t) {
            -2.0
        } else {
            0.0
        };
        // Turning about the level vertical: the body rate is Cᵀ e_z ω.
        let yaw_rate = if (30.0..60.0).contains(&t) { 0.3 } else { 0.0 };
        let w = c.transpose() * Vector3::z() * yaw_rate;
        let road = 1.5 * v / (v + 2.0) * (2.0 * core::f64::consts::PI * 9.0 * t).sin();
        let f = Vector3::new(v_dot, v * w.z, -v * w.y) + up_in_body(&c) * (G + road);
        let s = ImuSample::new(w + bias, f);
        let out = (t, s, c, v);
        c *= dcm_from_rotation_vector(&(w * DT));
        v += v_dot * DT;
        out
    })
}

/// A drive on a road tilted by `tilt` (roll, pitch) with the speed `v(t)` and yaw rate
/// `r(t)` given as functions (value, derivative), the sensor `lever_m` ahead of the rear
/// axle: `f = [v̇ − L r², v r + L ṙ, 0] + g u` plus the road's vertical vibration.
fn road_drive(
    n: usize,
    tilt: (f64, f64),
    lever_m: f64,
    v: impl Fn(f64) -> (f64, f64),
    r: impl Fn(f64) -> (f64, f64),
) -> impl Iterator<Item = (f64, ImuSample, Matrix3<f64>, f64)> {
    road_drive_sampled(DT, n, tilt, (lever_m, 0.0), v, r)
}

/// [`road_drive`] sampled every `dt` s, the sensor `lever_m.0` ahead of the rear axle and
/// `lever_m.1` left of its centre: `f_x` has `−L_y ṙ` more and `f_y` `−L_y r²`.
fn road_drive_sampled(
    dt: f64,
    n: usize,
    tilt: (f64, f64),
    (lever_m, left_m): (f64, f64),
    v: impl Fn(f64) -> (f64, f64),
    r: impl Fn(f64) -> (f64, f64),
) -> impl Iterator<Item = (f64, ImuSample, Matrix3<f64>, f64)> {
    let mut c = EulerZyx::new(tilt.0, tilt.1, 0.0).to_dcm();
    (0..n).map(move |i| {
        let t = i as f64 * dt;
        let ((speed, accel), (yaw, yaw_dot)) = (v(t), r(t));
        let w = c.transpose() * Vector3::z() * yaw;
        let road =
            1.5 * speed.abs() / (speed.abs() + 2.0) * (2.0 * core::f64::consts::PI * 9.0 * t).sin();
        let yaw_accel = yaw_dot * (c.transpose() * Vector3::z()).z;
        let f = Vector3::new(
            accel - lever_m * w.z * w.z - left_m * yaw_accel,
            speed * w.z + lever_m * yaw_accel - left_m * w.z * w.z,
            -speed * w.y,
        ) + up_in_body(&c) * (G + road);
        let out = (t, ImuSample::new(w, f), c, speed);
        c *= dcm_from_rotation_vector(&(w * dt));
        out
    })
}

/// Stop-and-go trips from 5 s on, one every `trip_s`: 2 m/s² to 10 m/s, `cruise_s` at 10 m/s,
/// 2 m/s² back to a stop, then standing (speed, acceleration).
fn stop_and_go_speed(t: f64, trip_s: f64, cruise_s: f64) -> (f64, f64) {
    match (t - 5.0).rem_euclid(trip_s) {
        _ if t < 5.0 => (0.0, 0.0),
        x if x < 5.0 => (2.0 * x, 2.0),
        x if x < 5.0 + cruise_s => (10.0, 0.0),
        x if x < 10.0 + cruise_s => (10.0 - 2.0 * (x - (5.0 + cruise_s)), -2.0),
        _ => (0.0, 0.0),
    }
}

/// A smooth pulse of `peak` over `[t0, t0 + len]` (value, derivative).
fn pulse(t: f64, t0: f64, len: f64, peak: f64) -> (f64, f64) {
    let x = (t - t0) / len;
    if !(0.0..1.0).contains(&x) {
        return (0.0, 0.0);
    }
    let s = libm::sin(core::f64::consts::PI * x);
    let c = libm::cos(core::f64::consts::PI * x);
    (
        peak * s * s,
        peak * 2.0 * s * c * core::f64::consts::PI / len,
    )
}

#[test]
fn switched_on_at_speed_it_finds_the_speed_in_the_turns_and_says_so_until_then() {
    // The log starts at 10 m/s on a road pitched 3° (no rest to align on), turns left and
    // right from 20 s; the speed is unknown at first and `initialising` says so.
    let turns = |t: f64| {
        let (a, da) = pulse(t, 20.0, 8.0, 0.25);
        let (b, db) = pulse(t, 35.0, 8.0, -0.25);
        (a + b, da + db)
    };
    let mut f = VehicleTilt::default();
    let (mut init_before, mut init_after, mut worst_late) = (0, 0, 0.0f64);
    for (t, s, c, v) in road_drive(6000, (0.0, 3f64.to_radians()), 0.0, |_| (10.0, 0.0), turns) {
        f.update(&s, if t == 0.0 { 0.0 } else { DT });
        if t > 1.0 && t < 15.0 {
            init_before += usize::from(f.status().initialising);
        }
        if t > 50.0 {
            init_after += usize::from(f.status().initialising);
            worst_late = worst_late.max(inclination_error_rad(
                &quaternion_from_dcm(&c),
                &f.attitude(),
            ));
            assert!(
                (f.state().speed_m_s - v).abs() < 0.5,
                "speed {} at {t}",
                f.state().speed_m_s
            );
        }
    }
    assert!(
        init_before > 1300,
        "initialising for {init_before} samples before the turns"
    );
    assert_eq!(init_after, 0, "still initialising after the turns");
    assert!(
        worst_late.to_degrees() < 0.5,
        "tilt error after the turns {}°",
        worst_late.to_degrees()
    );
}

/// Switched on at 20 m/s on a highway: a gentle curve (`v ω_z` up to 0.2 m/s²) during which the
/// car slips sideways (`v β̇` of 0.1 m/s² for 4 s). Taken as a pure no-slip turn, the curve
/// commits the unknown speed, and the pitch with it, to the slip; with the slip's rate as model
/// error while the speed is unknown, the next curve (without slip) corrects the speed, which is
/// still held as unknown, and the pitch with it. A drive that starts at rest knows its speed
/// within its first rest: there the setting changes nothing that shows.
#[test]
fn while_the_speed_is_unknown_a_curves_side_slip_does_not_commit_it() {
    let curve = |t: f64| {
        let (a, da) = pulse(t, 5.0, 8.0, 0.01);
        let (b, db) = pulse(t, 18.0, 8.0, -0.01);
        (a + b, da + db)
    };
    let slip = |t: f64| if (7.0..11.0).contains(&t) { 0.1 } else { 0.0 };
    let worst_pitch_error = |slip_rate_deg_s: f64| {
        let mut f = VehicleTilt::new(VehicleTiltParams {
            unknown_speed_slip_rate_deg_s: slip_rate_deg_s,
            ..VehicleTiltParams::default()
        });
        let mut worst = 0.0f64;
        for (t, mut s, c, _) in road_drive(4000, (0.0, 0.0), 0.0, |_| (20.0, 0.0), curve) {
            s.accel_m_s2.y += slip(t);
            f.update(&s, if t == 0.0 { 0.0 } else { DT });
            if t > 12.0 {
                let truth = EulerZyx::from_dcm(&c).pitch_rad;
                let est = EulerZyx::from_quaternion(&f.attitude()).pitch_rad;
                worst = worst.max((est - truth).abs().to_degrees());
            }
        }
        worst
    };
    let with_rate = VehicleTiltParams::default().unknown_speed_slip_rate_deg_s;
    let (without, with) = (worst_pitch_error(0.0), worst_pitch_error(with_rate));
    // (Measured: 3.2° with the default 1 °/s, 4.9° without; 2 °/s gives 1.3°, but costs the
    // simulated highway joined at speed and the real minute more than it saves them.)
    assert!(
        with < 0.75 * without,
        "pitch error after the curve: {with}° with the slip's rate, {without}° without"
    );

    // From rest the speed is known at once: identical estimates.
    let run = |slip_rate_deg_s: f64| {
        let mut f = VehicleTilt::new(VehicleTiltParams {
            unknown_speed_slip_rate_deg_s: slip_rate_deg_s,
            ..VehicleTiltParams::default()
        });
        drive(Vector3::zeros(), (0.02, -0.01))
            .map(|(_, s, _, _)| {
                f.update(&s, DT);
                f.attitude()
            })
            .last()
    };
    let (a, b) = (run(0.0).unwrap(), run(with_rate).unwrap());
    let d = inclination_error_rad(&a, &b).to_degrees();
    assert!(d < 1e-6, "from rest the estimates differ by {d}°");
}

#[test]
fn switched_on_parked_with_a_bias_far_outside_its_prior_it_measures_the_bias_at_once() {
    // A calibrated gyro (prior 1σ 0.1 °/s) whose bias has since moved by 0.7 °/s (an MPU6050
    // on a warm day): a gyro mean 7σ from the bias estimate looks like a turn, but a vehicle
    // that has not moved since it was switched on is not turning. The first 10 s are parked.
    let bias = Vector3::new(0.3, -0.5, 0.4).map(f64::to_radians);
    let mut f = VehicleTilt::default();
    let mut worst = 0.0f64;
    for (t, s, c, _) in drive(bias, (0.02, -0.03)) {
        f.update(&s, if t == 0.0 { 0.0 } else { DT });
        if (9.0..9.0 + DT).contains(&t) {
            assert!(f.status().at_rest, "parked at switch-on is a rest");
            let miss = (f.gyro_bias() - bias).abs().max().to_degrees();
            assert!(miss < 0.02, "bias after the first rest off by {miss} °/s");
        }
        if t > 5.0 {
            let err = inclination_error_rad(&quaternion_from_dcm(&c), &f.attitude());
            worst = worst.max(err);
        }
    }
    assert!(
        worst.to_degrees() < 0.3,
        "tilt error {}°",
        worst.to_degrees()
    );
}

#[test]
fn braking_steadily_to_a_stop_is_not_taken_for_a_rest_on_a_slope() {
    // 10 m/s, then 2 m/s² of steady braking from 20 s to a standstill at 25 s (smooth, no
    // vibration at low speed to speak of): the detector sees a steady sensor for seconds;
    // taken for rest, the deceleration would read as 11.5° of pitch.
    let speed = |t: f64| match t {
        t if t < 20.0 => (10.0, 0.0),
        t if t < 25.0 => (10.0 - 2.0 * (t - 20.0), -2.0),
        _ => (0.0, 0.0),
    };
    let mut f = VehicleTilt::default();
    let mut worst = 0.0f64;
    let turns = |t: f64| pulse(t, 5.0, 8.0, 0.2);
    for (t, s, c, _) in road_drive(3500, (0.0, 0.0), 0.0, speed, turns) {
        f.update(&s, if t == 0.0 { 0.0 } else { DT });
        if t > 15.0 {
            worst = worst.max(inclination_error_rad(
                &quaternion_from_dcm(&c),
                &f.attitude(),
            ));
        }
    }
    assert!(
        worst.to_degrees() < 0.5,
        "tilt error while stopping {}°",
        worst.to_degrees()
    );
    assert!(f.status().at_rest, "the standstill is a rest");
}

#[test]
fn an_unsigned_speed_while_reversing_takes_the_sign_of_the_estimate() {
    // At rest, then reversing at 2 m/s for 20 s with a turn, then forward: the speed input
    // is the magnitude only, as GNSS and OBD-II give it.
    let speed = |t: f64| {
        let (a, da) = pulse(t, 10.0, 30.0, -2.0);
        let (b, db) = pulse(t, 45.0, 30.0, 4.0);
        (a + b, da + db)
    };
    let turns = |t: f64| pulse(t, 18.0, 10.0, 0.15);
    let mut f = VehicleTilt::default();
    let (mut worst, mut sign_ok) = (0.0f64, true);
    for (t, s, c, v) in road_drive(8000, (0.02, -0.03), 0.0, speed, turns) {
        if t > 0.0 && (t * 5.0).fract() < 1e-6 {
            f.set_speed(v.abs());
        }
        f.update(&s, if t == 0.0 { 0.0 } else { DT });
        if v.abs() > 0.5 {
            sign_ok &= f.state().speed_m_s.signum() == v.signum();
        }
        if t > 5.0 {
            worst = worst.max(inclination_error_rad(
                &quaternion_from_dcm(&c),
                &f.attitude(),
            ));
        }
    }
    assert!(sign_ok, "the speed estimate took the wrong sign");
    assert!(
        worst.to_degrees() < 0.5,
        "tilt error {}°",
        worst.to_degrees()
    );
}

#[test]
fn a_sensor_ahead_of_the_rear_axle_is_found_in_the_turns() {
    // 1.5 m ahead of the rear axle, 6 m/s through three sharp turns (0.5 rad/s).
    let turns = |t: f64| {
        let (a, da) = pulse(t, 15.0, 6.0, 0.5);
        let (b, db) = pulse(t, 30.0, 6.0, -0.5);
        let (c, dc) = pulse(t, 45.0, 6.0, 0.5);
        (a + b + c, da + db + dc)
    };
    let speed = |t: f64| pulse(t, 8.0, 60.0, 6.0);
    let run = |sigma_m: f64| {
        let mut f = VehicleTilt::new(VehicleTiltParams {
            lever_arm_sigma_m: sigma_m,
            ..VehicleTiltParams::default()
        });
        let mut err = crate::metrics::ErrorStats::default();
        for (t, s, c, _) in road_drive(7500, (0.0, 0.0), 1.5, speed, turns) {
            f.update(&s, if t == 0.0 { 0.0 } else { DT });
            if t > 10.0 {
                err.add(inclination_error_rad(
                    &quaternion_from_dcm(&c),
                    &f.attitude(),
                ));
            }
        }
        (err.rms().to_degrees(), f.state().lever_arm_m)
    };
    let ((estimated, lever), (ignored, _)) = (run(1.5), run(0.0));
    assert!((lever - 1.5).abs() < 0.3, "lever arm {lever} m");
    assert!(
        estimated < 0.5 * ignored,
        "{estimated}° estimated, {ignored}° ignored"
    );
}

/// The largest tilt error from 20 s of a drive — parked for 10 s, then 10 m/s with two turns —
/// whose gyro the sensor's vibration shakes while it moves (±3 °/s at 12 Hz about X and Y at
/// speed, a few hundredths of a degree of attitude), with the samples `lost` drops.
fn worst_tilt_with_lost_samples(lost: impl Fn(usize) -> bool) -> f64 {
    let mut f = VehicleTilt::default();
    let mut worst = 0.0f64;
    let mut last_t = None;
    let speed = |t: f64| match t {
        t if t < 10.0 => (0.0, 0.0),
        t if t < 15.0 => (2.0 * (t - 10.0), 2.0),
        _ => (10.0, 0.0),
    };
    let turns = |t: f64| {
        let (a, da) = pulse(t, 18.0, 6.0, 0.2);
        let (b, db) = pulse(t, 40.0, 6.0, -0.2);
        (a + b, da + db)
    };
    let drive = road_drive(6000, (0.01, -0.02), 0.0, speed, turns);
    for (i, (t, mut s, c, v)) in drive.enumerate() {
        if lost(i) {
            continue;
        }
        let shake =
            v / (v + 2.0) * 3f64.to_radians() * libm::sin(2.0 * core::f64::consts::PI * 12.0 * t);
        s.gyro_rad_s += Vector3::new(shake, -shake, 0.0);
        f.update(&s, last_t.map_or(0.0, |l| t - l));
        last_t = Some(t);
        if t > 20.0 {
            let err = inclination_error_rad(&quaternion_from_dcm(&c), &f.attitude());
            worst = worst.max(err);
        }
    }
    worst.to_degrees()
}

#[test]
fn samples_lost_on_the_line_cost_no_tilt() {
    // Every 20th sample lost (5 %), and 0.52 s lost at 30 s while driving: the samples a short
    // gap lost are taken as the mean of their neighbours, a long gap is crossed on the mean
    // rate and specific force before it, with the state's 1σ grown for what the vehicle did
    // meanwhile.
    let all = worst_tilt_with_lost_samples(|_| false);
    let every_20th = worst_tilt_with_lost_samples(|i| i % 20 == 7);
    let half_second = worst_tilt_with_lost_samples(|i| (3000..3052).contains(&i));
    assert!(all < 0.1, "no sample lost: {all}°");
    // (Integrated over the gap, the one sample after it tilts the estimate by 1.8°.)
    assert!(
        half_second < 0.25,
        "0.5 s lost: {half_second}° ({all}° with all)"
    );
    assert!(
        every_20th < all + 0.05,
        "5 % lost: {every_20th}° ({all}° with all)"
    );
}

#[test]
fn a_long_turn_on_a_flat_road_does_not_read_as_tilt() {
    // 10 m/s in a 0.3 rad/s turn: 3 m/s² sideways for 30 s, which a free-platform filter
    // reads as 17° of roll.
    let bias = Vector3::new(0.002, -0.003, 0.004);
    let mut f = VehicleTilt::default();
    let mut worst = 0.0f64;
    let mut speed_err = 0.0f64;
    for (t, s, c, v) in drive(bias, (0.0, 0.0)) {
        f.update(&s, if t == 0.0 { 0.0 } else { DT });
        if t > 9.0 {
            worst = worst.max(inclination_error_rad(
                &quaternion_from_dcm(&c),
                &f.attitude(),
            ));
        }
        if (40.0..60.0).contains(&t) {
            speed_err = speed_err.max((f.state().speed_m_s - v).abs());
        }
    }
    assert!(
        worst.to_degrees() < 0.3,
        "worst tilt error {}°",
        worst.to_degrees()
    );
    assert!(speed_err < 0.2, "speed error in the turn {speed_err} m/s");
    assert!((f.state().bias_rad_s - bias).amax() < 2e-4);
    assert!(f.status().at_rest);
}

#[test]
fn pulling_away_smoothly_ends_the_rest_at_once_and_is_not_read_as_tilt() {
    // Level road, 5 s at rest, then the acceleration ramps up over 1.5 s to 1.2 m/s²; no
    // rotation (and no vibration yet: a running vehicle's would end the rest later on). The
    // rest detector alone does not notice this start at all; meanwhile the rest measurement
    // takes the acceleration for a pitch.
    let run = |exit: f64| {
        let mut f = VehicleTilt::new(VehicleTiltParams {
            rest_exit_m_s2: exit,
            ..VehicleTiltParams::default()
        });
        let (mut worst, mut left_rest_s) = (0.0f64, None);
        for i in 0..640 {
            let t = i as f64 * DT;
            let a = 1.2 * ((t - 5.0) / 1.5).clamp(0.0, 1.0);
            let s = ImuSample::new(Vector3::zeros(), Vector3::new(a, 0.0, G));
            f.update(&s, if i == 0 { 0.0 } else { DT });
            if t > 5.0 && left_rest_s.is_none() && !f.status().at_rest {
                left_rest_s = Some(t - 5.0);
            }
            let up = crate::metrics::up_in_body_from_quaternion(&f.attitude());
            worst = worst.max(libm::acos(up.z.min(1.0)));
        }
        (worst.to_degrees(), left_rest_s.unwrap_or(f64::NAN))
    };
    let (with_exit, after) = run(0.2);
    let (detector_only, late) = run(f64::INFINITY);
    assert!(after < 0.3, "rest left {after} s after pulling away");
    // (The detector alone never notices this start: NaN.)
    assert!(
        late.is_nan() || late > 0.5,
        "the detector alone left rest after {late} s"
    );
    assert!(with_exit < 0.1, "tilt error {with_exit}°");
    // Without the exit test the rest goes on while the vehicle accelerates (the detector
    // alone never ends it here), and the error is several times larger.
    assert!(
        detector_only > 3.0 * with_exit,
        "tilt error {with_exit}° with the exit, {detector_only}° without"
    );
}

#[test]
fn an_idling_engine_shaking_the_sensor_does_not_hide_or_end_the_rest() {
    // Standing still, the accelerometer shaken by 0.8 m/s² per axis and the gyro by 5 °/s
    // (three tones each, 23–37 Hz): several times the detector's and the exit test's thresholds,
    // but no motion of the vehicle. The rest is found and holds, and the bias it measures
    // is the gyro's (the tones average out).
    let mut f = VehicleTilt::default();
    let (mut at_rest, mut counted) = (0, 0);
    for i in 0..2000 {
        let t = i as f64 * DT;
        let tones = |amp: f64, phase: f64| {
            let tone = |hz: f64, p: f64| amp * libm::sin(2.0 * core::f64::consts::PI * hz * t + p);
            Vector3::new(
                tone(23.0, phase),
                tone(31.0, phase + 1.0),
                tone(37.0, phase + 2.0),
            )
        };
        let shake = tones(0.8, 0.0);
        let rate = tones(5f64.to_radians(), 0.5);
        let s = ImuSample::new(rate, Vector3::new(0.0, 0.0, G) + shake);
        f.update(&s, if i == 0 { 0.0 } else { DT });
        if t > 3.0 {
            counted += 1;
            at_rest += usize::from(f.status().at_rest);
        }
    }
    assert_eq!(at_rest, counted, "at rest {at_rest} of {counted} samples");
    // (The shaking itself moves the integrated speed by its amplitude over 2π·23 Hz: 6 mm/s.)
    let v = f.state().speed_m_s;
    assert!(v.abs() < 0.01, "speed {v} m/s");
    let bias = f.state().bias_rad_s.amax().to_degrees();
    assert!(bias < 0.05, "bias {bias} °/s");
}

#[test]
fn on_rough_ground_the_lateral_noise_follows_the_residuals() {
    // The drive with a sideways shake of 1.5 m/s² at 1.3 Hz (body roll on the suspension,
    // not modelled): the fixed 0.3 m/s² reads it as roll; the residuals' own mean square
    // weighs it down.
    // The pitch axis's bias walks as the others' here, so that the comparison sees the lateral
    // noise alone (the tighter default walk takes up part of the shake's pitch on its own).
    let run_with = |adapt_s: f64, pitch_walk: f64| {
        let mut f = VehicleTilt::new(VehicleTiltParams {
            lateral_adapt_s: adapt_s,
            pitch_bias_walk_deg_s_rt_s: pitch_walk,
            ..VehicleTiltParams::default()
        });
        let mut err = crate::metrics::ErrorStats::default();
        for (t, mut s, c, v) in drive(Vector3::zeros(), (0.0, 0.0)) {
            let shake = 1.5 * v / (v + 2.0) * libm::sin(2.0 * core::f64::consts::PI * 1.3 * t);
            s.accel_m_s2.y += shake;
            f.update(&s, if t == 0.0 { 0.0 } else { DT });
            if t > 10.0 {
                err.add(inclination_error_rad(
                    &quaternion_from_dcm(&c),
                    &f.attitude(),
                ));
            }
        }
        (
            err.rms().to_degrees(),
            f.state().lateral_residual_mean_square,
        )
    };
    let run = |adapt_s: f64| run_with(adapt_s, VehicleTiltParams::default().bias_walk_deg_s_rt_s);
    let ((adaptive, ms), (fixed, _)) = (run(5.0), run(0.0));
    // The defaults do at least as well as that.
    let (default, _) = run_with(5.0, VehicleTiltParams::default().pitch_bias_walk_deg_s_rt_s);
    assert!(
        default <= adaptive,
        "defaults {default}°, adaptive {adaptive}°"
    );
    assert!(ms > 0.3 * 0.3, "mean square residual {ms}");
    assert!(
        adaptive < 0.5 * fixed,
        "adaptive {adaptive}°, fixed {fixed}°"
    );
}

#[test]
fn a_mount_turned_in_yaw_is_estimated_from_the_braking_and_the_turns() {
    // The sensor sits turned by 8° about its Z against the direction of travel.
    let yaw = 8f64.to_radians();
    let r = EulerZyx::new(0.0, 0.0, yaw).to_dcm();
    let mut f = VehicleTilt::default();
    let mut worst = 0.0f64;
    for (t, s, c, _) in drive(Vector3::zeros(), (0.0, 0.0)) {
        let sensor = ImuSample::new(r.transpose() * s.gyro_rad_s, r.transpose() * s.accel_m_s2);
        f.update(&sensor, if t == 0.0 { 0.0 } else { DT });
        if t > 9.0 {
            let truth = quaternion_from_dcm(&(c * r));
            worst = worst.max(inclination_error_rad(&truth, &f.attitude()));
        }
    }
    // The travel direction, in sensor axes, is at −8°.
    let est = f.state().mount_yaw_rad.to_degrees();
    assert!((est + 8.0).abs() < 0.5, "mount yaw {est}°");
    assert!(
        worst.to_degrees() < 0.3,
        "worst tilt error {}°",
        worst.to_degrees()
    );
}

/// The `drive` seen by a sensor turned in the car by `mount` (`C_vehicle_from_sensor`), the
/// truth the sensor's attitude.
fn drive_turned(mount: Matrix3<f64>) -> impl Iterator<Item = (f64, ImuSample, Matrix3<f64>, f64)> {
    drive(Vector3::zeros(), (0.0, 0.0)).map(move |(t, s, c, v)| {
        let m = mount.transpose();
        (
            t,
            ImuSample::new(m * s.gyro_rad_s, m * s.accel_m_s2),
            c * mount,
            v,
        )
    })
}

#[test]
fn a_mount_pitched_against_the_car_is_estimated_from_the_changes_of_speed() {
    // A windscreen bracket: the sensor's X 5° below the car's, so the direction of travel is
    // 5° above the sensor's X, and every acceleration shows 9 % of itself on the sensor's Z.
    let mount = EulerZyx::new(0.0, 5f64.to_radians(), 0.0).to_dcm();
    let run = |params: VehicleTiltParams| {
        let mut f = VehicleTilt::new(params);
        let mut worst = 0.0f64;
        for (t, s, c, _) in drive_turned(mount) {
            f.update(&s, if t == 0.0 { 0.0 } else { DT });
            if t > 9.0 {
                worst = worst.max(inclination_error_rad(
                    &quaternion_from_dcm(&c),
                    &f.attitude(),
                ));
            }
        }
        (worst.to_degrees(), f.state().mount_pitch_rad.to_degrees())
    };
    let (worst, est) = run(VehicleTiltParams::default());
    assert!((est - 5.0).abs() < 0.5, "mount pitch {est}°");
    assert!(worst < 0.3, "worst tilt error {worst}°");
    // Taken as square, the vertical channel reads those accelerations as crests (measured:
    // 0.037° against 0.027°; the sensor's error states take up a part of it).
    let (square, _) = run(VehicleTiltParams {
        mount_pitch_sigma_deg: 0.0,
        ..VehicleTiltParams::default()
    });
    assert!(square > 1.3 * worst, "square {square}°, estimated {worst}°");
}

#[test]
fn a_parked_car_rocked_by_its_passengers_does_not_move_the_mount_pitch() {
    // Standing, the body rocks on its suspension (people getting in): the sensor swings fore
    // and aft and up and down together, 0.6 m/s² at 1.2 Hz for 30 s, which is no travel.
    let mut f = VehicleTilt::default();
    let w = 2.0 * core::f64::consts::PI * 1.2;
    for i in 0..6000 {
        let t = i as f64 * DT;
        let a = if (10.0..40.0).contains(&t) {
            0.6 * libm::sin(w * t)
        } else {
            0.0
        };
        let s = ImuSample::new(Vector3::zeros(), Vector3::new(a, 0.0, G + 0.8 * a));
        f.update(&s, if i == 0 { 0.0 } else { DT });
    }
    let est = f.state().mount_pitch_rad.to_degrees();
    assert!(est.abs() < 0.5, "mount pitch {est}°");
}

#[test]
fn a_sensor_vibrating_in_yaw_on_its_mount_does_not_pull_the_speed_down() {
    // The sensor shakes about its Z by up to 0.05° at 13 Hz (a bracket's resonance, growing
    // with the speed; ten times the yaw vibration of the real drive's phone): its yaw rate
    // carries up to ±0.07 rad/s that the car's velocity does not follow. Taken as turns (no
    // low-pass), they pull the speed towards 0 on the straights (8.1 m/s for 10 at 99 s).
    let w = 2.0 * core::f64::consts::PI * 13.0;
    let mut f = VehicleTilt::default();
    let mut worst = 0.0f64;
    for (t, s, c, v) in drive(Vector3::zeros(), (0.0, 0.0)) {
        let amp = 0.05f64.to_radians() * v / (v + 2.0);
        let shake = EulerZyx::new(0.0, 0.0, amp * libm::sin(w * t)).to_dcm();
        let gyro = s.gyro_rad_s + Vector3::z() * amp * w * libm::cos(w * t);
        f.update(
            &ImuSample::new(gyro, shake.transpose() * s.accel_m_s2),
            if t == 0.0 { 0.0 } else { DT },
        );
        if t > 9.0 {
            let truth = quaternion_from_dcm(&(c * shake));
            worst = worst.max(inclination_error_rad(&truth, &f.attitude()));
        }
        if (t - 99.0).abs() < DT / 2.0 {
            // 40 s after the turn, at 10 m/s.
            let speed = f.state().speed_m_s;
            assert!((speed - v).abs() < 1.0, "speed {speed} m/s, truth {v}");
        }
    }
    assert!(f.status().at_rest, "the stop at the end is a rest");
    assert!(
        worst.to_degrees() < 0.3,
        "worst tilt error {}°",
        worst.to_degrees()
    );
}

#[test]
fn a_tilted_mount_is_measured_at_rest_and_kept_through_the_drive() {
    let mut f = VehicleTilt::default();
    let mut worst = 0.0f64;
    for (t, s, c, _) in drive(Vector3::zeros(), (0.05, -0.08)) {
        f.update(&s, if t == 0.0 { 0.0 } else { DT });
        if t > 9.0 {
            worst = worst.max(inclination_error_rad(
                &quaternion_from_dcm(&c),
                &f.attitude(),
            ));
        }
    }
    assert!(
        worst.to_degrees() < 0.3,
        "worst tilt error {}°",
        worst.to_degrees()
    );
    let st = f.status();
    assert!(st.roll_sigma_rad > 0.0 && st.roll_sigma_rad.to_degrees() < 0.5);
}

/// A level straight road: 5 s at rest, then ±2 m/s² for 4 s at a time, 120 s at 100 Hz, with
/// the road's vertical vibration while moving (without it a steady acceleration looks like rest
/// to any IMU). `input(sample, t, speed)` is the speed input of each sample (`None`: none).
/// The worst tilt error over the drive and from `from_s` on, °.
fn straight_road(
    f: &mut VehicleTilt,
    from_s: f64,
    mut input: impl FnMut(usize, f64, f64) -> Option<f64>,
) -> (f64, f64) {
    let accel = |t: f64| match t {
        t if t < 5.0 => 0.0,
        t => [2.0, 0.0, -2.0, 0.0][((t - 5.0) / 4.0) as usize % 4],
    };
    let (mut speed, mut worst, mut worst_from) = (0.0f64, 0.0f64, 0.0f64);
    for i in 0..12_000 {
        let t = i as f64 * DT;
        let a = accel(t);
        speed += a * DT;
        if let Some(v) = input(i, t, speed) {
            f.set_speed(v);
        }
        let bump = if t > 5.0 {
            0.8 * libm::sin(2.0 * core::f64::consts::PI * 11.0 * t)
        } else {
            0.0
        };
        f.update(
            &ImuSample::new(Vector3::zeros(), Vector3::new(a, 0.0, G + bump)),
            if i == 0 { 0.0 } else { DT },
        );
        let up = crate::metrics::up_in_body_from_quaternion(&f.attitude());
        let e = libm::acos(up.z.min(1.0)).to_degrees();
        worst = worst.max(e);
        if t > from_s {
            worst_from = worst_from.max(e);
        }
    }
    (worst, worst_from)
}

#[test]
fn a_late_speed_input_is_compared_with_the_estimate_of_its_own_time() {
    // The straight road (`straight_road`). Speed fixes at 5 Hz, each 0.3 s old when it
    // arrives: compared with the speed of now they differ by 0.6 m/s whenever the vehicle
    // accelerates, which the filter can only explain as a pitch.
    // (`run(declared age, longest age looked for)`: the worst tilt error, over the whole
    // drive and from 60 s on, and the age the filter takes at the end.)
    let run = |delay_s: f64, max_s: f64| {
        let mut f = VehicleTilt::new(VehicleTiltParams {
            speed_delay_s: delay_s,
            speed_delay_max_s: max_s,
            ..VehicleTiltParams::default()
        });
        let mut past = [0.0f64; 30];
        let (worst, worst_late) = straight_road(&mut f, 60.0, |i, t, speed| {
            past[i % 30] = speed;
            // The speed of 0.3 s (30 samples) ago.
            (i % 20 == 0 && t > 5.0).then(|| past[(i + 1) % 30])
        });
        (worst, worst_late, f.state().delay_search.age_s)
    };
    // Measured: 0.44° taken as current, 0.032° with the delay declared.
    let (as_current, _, _) = run(0.0, 0.0);
    let (compensated, _, _) = run(0.3, 0.5);
    assert!(
        compensated < 0.1,
        "tilt error with the delay {compensated}°"
    );
    assert!(
        as_current > 3.0 * compensated,
        "tilt error without {as_current}°"
    );
    // Not declared, the age is measured (DelaySearch): after the first accelerations the
    // filter is nearly as good as told. (Measured: age 0.288 s, 0.055° from 60 s on, 0.34° at
    // worst while it was being found.)
    let (_, measured_late, age_s) = run(0.0, 0.5);
    assert!((age_s - 0.3).abs() < 0.03, "age found {age_s} s");
    assert!(
        measured_late < 0.1,
        "tilt error from 60 s with the age measured {measured_late}°"
    );
}

#[test]
fn a_late_speed_input_at_every_sample_from_a_start_at_speed_converges() {
    // Switched on at 10 m/s on a level straight road, then ±1 m/s² for 4 s at a time; the
    // speed at every sample, 0.3 s old. Each input shows the error of the estimate 0.3 s ago:
    // were a correction not carried into that past, the next 30 inputs would show it again
    // and push the speed past the truth, and it would swing (the real highway minute with its
    // CAN speed declared 0.2 s late went to 172° so).
    let mut f = VehicleTilt::new(VehicleTiltParams {
        speed_delay_s: 0.3,
        ..VehicleTiltParams::default()
    });
    let accel = |t: f64| [1.0, 0.0, -1.0, 0.0][(t / 4.0) as usize % 4];
    let (mut speed, mut worst_tilt, mut worst_speed) = (10.0f64, 0.0f64, 0.0f64);
    let mut past = [10.0f64; 30];
    for i in 0..6000 {
        let t = i as f64 * DT;
        let a = accel(t);
        speed += a * DT;
        // The speed of 0.3 s (30 samples) ago.
        f.set_speed(past[i % 30]);
        past[i % 30] = speed;
        let bump = 0.8 * libm::sin(2.0 * core::f64::consts::PI * 11.0 * t);
        f.update(
            &ImuSample::new(Vector3::zeros(), Vector3::new(a, 0.0, G + bump)),
            if i == 0 { 0.0 } else { DT },
        );
        if t > 10.0 {
            let up = crate::metrics::up_in_body_from_quaternion(&f.attitude());
            worst_tilt = worst_tilt.max(libm::acos(up.z.min(1.0)).to_degrees());
            worst_speed = worst_speed.max((f.state().speed_m_s - speed).abs());
        }
    }
    // Measured: 0.055° and 0.10 m/s at worst (the scale estimate 1.007); with the past left
    // uncorrected 23° and 2.9 m/s.
    assert!(worst_tilt < 0.2, "tilt error {worst_tilt}°");
    assert!(worst_speed < 0.3, "speed error {worst_speed} m/s");
}

/// Worst tilt error, °, and the final scale estimate over a stop-and-go drive with turns on a
/// tilted road, fed an unsigned speed at 20 Hz that reads `scale` times the truth.
fn stop_and_go_with_a_scaled_speed(scale: f64, params: VehicleTiltParams) -> (f64, f64) {
    let mut f = VehicleTilt::new(params);
    // Four trips, 50 s apart: 2 m/s² to 10 m/s, 25 s of cruising with a left and a right
    // turn (3 m/s²), 2 m/s² back to a stop.
    let v = |t: f64| stop_and_go_speed(t, 50.0, 25.0);
    let r = |t: f64| {
        let trip = ((t - 5.0) / 50.0).floor() * 50.0 + 5.0;
        let (a, da) = pulse(t, trip + 8.0, 8.0, 0.3);
        let (b, db) = pulse(t, trip + 19.0, 8.0, -0.3);
        (a + b, da + db)
    };
    let mut worst = 0.0f64;
    for (i, (t, s, c, speed)) in road_drive(20_000, (0.04, -0.06), 0.0, v, r).enumerate() {
        if i % 5 == 0 {
            f.set_speed(scale * speed.abs());
        }
        f.update(&s, if i == 0 { 0.0 } else { DT });
        if t > 10.0 {
            let err = inclination_error_rad(&f.attitude(), &quaternion_from_dcm(&c));
            worst = worst.max(err.to_degrees());
        }
    }
    let k = f.state().speed_input_scale;
    // A re-alignment (after a gap in the samples) keeps it: it belongs to the vehicle.
    f.reset();
    assert_eq!(f.state().speed_input_scale, k);
    (worst, k)
}

#[test]
fn a_speed_input_that_reads_high_is_rescaled_from_the_turns_and_stops() {
    // A speed reading 6 % high, taken as exact, puts 6 % of every change of speed and of
    // every turn's `v ω_z` into the tilt.
    let (worst, k) = stop_and_go_with_a_scaled_speed(1.06, VehicleTiltParams::default());
    let exact = VehicleTiltParams {
        speed_scale_sigma_pct: 0.0,
        ..VehicleTiltParams::default()
    };
    let (worst_taken_as_exact, _) = stop_and_go_with_a_scaled_speed(1.06, exact);
    let (worst_true_speed, _) = stop_and_go_with_a_scaled_speed(1.0, VehicleTiltParams::default());
    // Measured: 0.079° at worst and the scale 1.0596; 1.09° taken as exact; 0.027° with the
    // true speed (the sensor's own error states take a part of the first trip's scale error
    // before the scale has been learnt: 0.035° without them).
    assert!((k - 1.06).abs() < 0.005, "scale estimate {k}");
    assert!(
        worst < 0.1 && worst_taken_as_exact > 10.0 * worst,
        "worst tilt {worst}° (the input taken as exact {worst_taken_as_exact}°, a true one {worst_true_speed}°)"
    );
}

#[test]
fn the_speed_history_interpolates_and_holds_at_its_ends() {
    let mut h = SpeedHistory::new();
    for i in 1..=500 {
        // 1 m/s per second for 5 s.
        h.push(DT, i as f64 * DT);
    }
    assert!(
        (h.at_age(0.5, 5.0) - 4.5).abs() < 1e-9,
        "{}",
        h.at_age(0.5, 5.0)
    );
    assert!(
        (h.at_age(0.255, 5.0) - 4.745).abs() < 1e-9,
        "{}",
        h.at_age(0.255, 5.0)
    );
    assert_eq!(h.at_age(0.0, 5.0), 5.0);
    // Beyond the history: its oldest entry, and how far it falls short.
    let oldest = 5.0 - SPEED_HISTORY_S;
    assert!((h.at_age(3.0, 5.0) - oldest).abs() < 1e-6);
    assert_eq!(h.uncovered_s(0.5), 0.0);
    assert!((h.uncovered_s(3.0) - (3.0 - SPEED_HISTORY_S)).abs() < 1e-6);
    assert_eq!(SpeedHistory::new().uncovered_s(0.3), 0.3);
    // A correction of 1 m/s now, and of 2 m/s² in the acceleration since: 0.5 s ago 2 m/s.
    h.shift(1.0, 2.0);
    assert!(
        (h.at_age(0.5, 6.0) - 6.5).abs() < 1e-9,
        "{}",
        h.at_age(0.5, 6.0)
    );
}

#[test]
fn a_nonsense_setting_of_a_prior_does_not_panic() {
    // The parameter table refuses these; a program that builds the settings itself may not.
    let set: [fn(&mut VehicleTiltParams, f64); 8] = [
        |p, v| p.speed_scale_sigma_pct = v,
        |p, v| p.accel_offset_sigma_m_s2 = v,
        |p, v| p.gyro_g_sensitivity_sigma_deg_s_per_g = v,
        |p, v| p.gyro_yaw_coupling_sigma_deg = v,
        |p, v| p.lever_arm_m = v,
        |p, v| p.lever_arm_sigma_m = v,
        |p, v| p.lever_arm_left_m = v,
        |p, v| p.lever_arm_left_sigma_m = v,
    ];
    for (set, value) in set
        .iter()
        .flat_map(|s| [-5.0, f64::NAN, f64::INFINITY].map(|v| (s, v)))
    {
        let mut params = VehicleTiltParams::default();
        set(&mut params, value);
        let mut f = VehicleTilt::new(params);
        for i in 0..300 {
            f.set_speed(if i > 100 { 5.0 } else { 0.0 });
            let w = Vector3::new(0.0, 0.0, if i > 150 { 0.3 } else { 0.0 });
            let s = ImuSample::new(w, Vector3::new(0.5, 1.5, G));
            f.update(&s, if i == 0 { 0.0 } else { DT });
        }
        let _ = f.status();
    }
}

#[test]
fn carried_by_hand_the_sensors_error_estimates_stay_within_their_bounds() {
    // Rates and accelerations no vehicle makes (the constraint false): the estimates of the
    // sensor's own errors would fit any value; they stay within 3σ of their priors.
    let p = VehicleTiltParams::default();
    let mut f = VehicleTilt::new(p);
    for i in 0..12_000 {
        let t = i as f64 * DT;
        let w = Vector3::new(
            2.0 * libm::sin(1.3 * t),
            1.5 * libm::sin(0.7 * t + 1.0),
            3.0 * libm::sin(0.9 * t),
        );
        let a = Vector3::new(
            3.0 * libm::sin(2.1 * t),
            2.0 * libm::cos(1.7 * t),
            G + libm::sin(3.0 * t),
        );
        f.update(&ImuSample::new(w, a), if i == 0 { 0.0 } else { DT });
    }
    let st = f.state();
    let most = SENSOR_ERROR_MOST_SIGMA * (1.0 + 1e-12);
    for i in 0..2 {
        assert!(st.accel_offset_m_s2[i].abs() <= most * p.accel_offset_sigma_m_s2);
        assert!(
            st.gyro_g_sensitivity[i].abs()
                <= most * p.gyro_g_sensitivity_sigma_deg_s_per_g.to_radians() / G
        );
        assert!(st.gyro_yaw_coupling[i].abs() <= most * p.gyro_yaw_coupling_sigma_deg.to_radians());
    }
    assert!(f.attitude().coords.iter().all(|x| x.is_finite()));
}

#[test]
fn a_speed_input_is_used_and_nan_or_saturation_never_breaks_the_state() {
    let mut f = VehicleTilt::new(VehicleTiltParams {
        accel_saturation_m_s2: 15.0,
        ..Default::default()
    });
    let up = Vector3::new(0.0, 0.0, G);
    for i in 0..200 {
        f.update(
            &ImuSample::new(Vector3::zeros(), up),
            if i == 0 { 0.0 } else { DT },
        );
    }
    // A speed input of 3 m/s while the accelerometer says nothing happened: the speed follows
    // it, and the input's scale takes up part of the disagreement (at most 3σ of its prior).
    for _ in 0..300 {
        f.set_speed(3.0);
        f.update(&ImuSample::new(Vector3::new(0.0, 0.0, 0.2), up), DT);
    }
    let k = f.state().speed_input_scale;
    assert!(k <= 1.15 + 1e-12, "scale {k}");
    assert!(
        (f.state().speed_m_s * k - 3.0).abs() < 0.1,
        "{}",
        f.state().speed_m_s
    );
    f.update(&ImuSample::new(Vector3::new(f64::NAN, 0.0, 0.0), up), DT);
    f.update(
        &ImuSample::new(Vector3::zeros(), Vector3::new(20.0, 0.0, G)),
        DT,
    );
    assert!(f.status().accel_rejected);
    f.update(&ImuSample::new(Vector3::zeros(), up), 10.0);
    assert!(f.attitude().coords.iter().all(|x| x.is_finite()));
    assert!(f.status().pitch_sigma_rad.is_finite());
}

#[test]
fn the_lateral_channel_is_worth_the_same_per_second_at_any_sample_rate() {
    // Switched on at 10 m/s, one left turn: the speed it learns from the turn, and how sure it
    // is, do not depend on how often the sensor is read (the lateral model error is correlated
    // over seconds, so 200 samples a second do not measure it twice as often as 100).
    let turn = |t: f64| pulse(t, 5.0, 8.0, 0.2);
    let sigma_after_turn = |rate_hz: f64| {
        let dt = 1.0 / rate_hz;
        let n = (15.0 * rate_hz) as usize;
        let mut f = VehicleTilt::default();
        for (t, s, _, _) in road_drive_sampled(dt, n, (0.0, 0.0), (0.0, 0.0), |_| (10.0, 0.0), turn)
        {
            f.update(&s, if t == 0.0 { 0.0 } else { dt });
        }
        f.state().covariance[(DV, DV)].sqrt()
    };
    let (at_100, at_200, at_50) = (
        sigma_after_turn(100.0),
        sigma_after_turn(200.0),
        sigma_after_turn(50.0),
    );
    assert!(at_100 < 5.0, "the turn told it the speed: 1σ {at_100} m/s");
    for (rate, sigma) in [(200, at_200), (50, at_50)] {
        assert!(
            (sigma / at_100 - 1.0).abs() < 0.05,
            "speed 1σ after the turn: {sigma} m/s at {rate} Hz, {at_100} m/s at 100 Hz"
        );
    }
}

#[test]
fn switched_on_at_speed_with_an_unsigned_speed_the_turns_and_speed_changes_tell_forward_from_reverse(
) {
    // Switched on while driving at 8–12 m/s (no rest), a GNSS-like unsigned speed at 5 Hz, a
    // left and a right curve and a change of speed: forward, and the same drive in reverse
    // (the speed negated). The input's sign is a guess at first; both drives end with the
    // right sign and the tilt right.
    let turns = |t: f64| {
        let (a, da) = pulse(t, 10.0, 8.0, 0.12);
        let (b, db) = pulse(t, 25.0, 8.0, -0.12);
        (a + b, da + db)
    };
    for direction in [-1.0, 1.0] {
        let speed = move |t: f64| {
            let (dv, ddv) = pulse(t, 5.0, 20.0, 4.0);
            (direction * (8.0 + dv), direction * ddv)
        };
        let mut f = VehicleTilt::default();
        let (mut tested, mut worst_late) = (false, 0.0f64);
        for (t, s, c, v) in road_drive(6000, (0.03, -0.02), 0.0, speed, turns) {
            if (t * 5.0).fract() < 1e-6 {
                f.set_speed(v.abs());
            }
            f.update(&s, if t == 0.0 { 0.0 } else { DT });
            if f.speed_sign_test_nats().is_some() {
                tested = true;
                assert!(
                    f.status().initialising,
                    "initialising while the sign is tested"
                );
            }
            if t > 40.0 {
                assert!(
                    (f.state().speed_m_s - v).abs() < 1.0,
                    "direction {direction}: speed {} at {t} s, truly {v}",
                    f.state().speed_m_s
                );
                worst_late = worst_late.max(inclination_error_rad(
                    &quaternion_from_dcm(&c),
                    &f.attitude(),
                ));
            }
        }
        assert!(tested, "the sign was tested");
        assert!(f.speed_sign_test_nats().is_none(), "the test ended");
        assert!(
            worst_late.to_degrees() < 0.5,
            "direction {direction}: tilt error {}°",
            worst_late.to_degrees()
        );
    }
}

proptest::proptest! {
    /// The sparse `Φ P Φᵀ` is the dense one, for any covariance and any transition of the
    /// filter's shape (and any other).
    #[test]
    fn the_sparse_covariance_propagation_is_the_dense_product(
        seed in proptest::collection::vec(-1.0f64..1.0, N * N * 2),
    ) {
        let l = Cov::from_fn(|i, j| seed[i * N + j]);
        let p = l * l.transpose();
        let mut phi = Cov::identity();
        for (i, x) in seed[N * N..].iter().enumerate() {
            // A sparse transition: a third of the entries off the diagonal.
            if i % 3 == 0 {
                phi[(i / N, i % N)] += 0.01 * x;
            }
        }
        let dense = phi * p * phi.transpose();
        let sparse = sandwich(&phi, &p);
        proptest::prop_assert!((dense - sparse).abs().max() < 1e-12 * (1.0 + dense.abs().max()));
    }
}

/// The sensor's residual errors after its calibration, applied to a sample: the accelerometer
/// offset `offset_m_s2` (body X, Y) and the X and Y gyros' g-sensitivity `g_rad_s_per_m_s2`.
fn with_sensor_errors(
    s: &ImuSample,
    offset_m_s2: [f64; 2],
    g_rad_s_per_m_s2: [f64; 2],
) -> ImuSample {
    let (w, f) = (s.gyro_rad_s, s.accel_m_s2);
    ImuSample::new(
        w + Vector3::new(g_rad_s_per_m_s2[0] * f.x, g_rad_s_per_m_s2[1] * f.y, 0.0),
        f + Vector3::new(offset_m_s2[0], offset_m_s2[1], 0.0),
    )
}

/// The town loop's yaw rate (value, derivative), rad/s: two turns in each 40 s trip from 5 s
/// on, of up to 0.3 and 0.25 rad/s either way, their signs changing from trip to trip.
fn town_loop_turns(t: f64) -> (f64, f64) {
    let k = ((t - 5.0) / 40.0).floor();
    let trip = k * 40.0 + 5.0;
    let (a, da) = pulse(t, trip + 7.0, 8.0, 0.3 * libm::sin(1.7 * k + 1.0));
    let (b, db) = pulse(t, trip + 16.0, 8.0, 0.25 * libm::cos(2.3 * k));
    (a + b, da + db)
}

/// Ten trips of 40 s from rest on a road tilted (2°, −3°), each with two turns of up to 69°
/// either way (the heading goes round), the sensor with an accelerometer offset and a
/// g-sensitivity (see [`with_sensor_errors`]): the inclination RMSE over the last five trips,
/// °, and the filter.
fn town_loop_with_sensor_errors(
    offset_m_s2: [f64; 2],
    g_rad_s_per_m_s2: [f64; 2],
    params: VehicleTiltParams,
) -> (f64, VehicleTilt) {
    let v = |t: f64| stop_and_go_speed(t, 40.0, 20.0);
    let mut f = VehicleTilt::new(params);
    let (mut sum_sq, mut n) = (0.0, 0);
    let tilt = (2f64.to_radians(), -3f64.to_radians());
    for (i, (t, s, c, _)) in road_drive(40_500, tilt, 0.0, v, town_loop_turns).enumerate() {
        f.update(
            &with_sensor_errors(&s, offset_m_s2, g_rad_s_per_m_s2),
            if i == 0 { 0.0 } else { DT },
        );
        if t > 205.0 {
            sum_sq += sq(inclination_error_rad(
                &f.attitude(),
                &quaternion_from_dcm(&c),
            ));
            n += 1;
        }
    }
    (libm::sqrt(sum_sq / f64::from(n)).to_degrees(), f)
}

/// The settings with the sensor's own error states off.
fn blind_to_the_sensors_errors() -> VehicleTiltParams {
    VehicleTiltParams {
        accel_offset_sigma_m_s2: 0.0,
        gyro_g_sensitivity_sigma_deg_s_per_g: 0.0,
        gyro_yaw_coupling_sigma_deg: 0.0,
        ..VehicleTiltParams::default()
    }
}

#[test]
fn an_accelerometer_offset_is_told_from_a_tilt_by_the_turns_and_kept_through_a_reset() {
    // 6 and −5 mg: 0.35° and 0.29° of tilt at any one heading.
    let offset = [0.06, -0.05];
    let (rmse, mut f) =
        town_loop_with_sensor_errors(offset, [0.0; 2], VehicleTiltParams::default());
    let (blind, _) = town_loop_with_sensor_errors(offset, [0.0; 2], blind_to_the_sensors_errors());
    // Measured: 0.161° against 0.452°, the offset found as 0.041, −0.030 m/s² (1σ 0.029, 0.031).
    assert!(rmse < 0.5 * blind, "{rmse}° against {blind}° blind to it");
    let found = f.state().accel_offset_m_s2;
    for i in 0..2 {
        assert!((found[i] - offset[i]).abs() < 0.025, "offset found {found}");
    }
    f.reset();
    assert_eq!(f.state().accel_offset_m_s2, found);
}

#[test]
fn a_gyros_g_sensitivity_about_x_is_found_in_the_brakings() {
    // 0.1 °/s per g: each braking from 10 m/s turns the roll by 0.1° unless it is known.
    let g = 0.1f64.to_radians() / G;
    let (rmse, f) = town_loop_with_sensor_errors([0.0; 2], [g, 0.0], VehicleTiltParams::default());
    let (blind, _) =
        town_loop_with_sensor_errors([0.0; 2], [g, 0.0], blind_to_the_sensors_errors());
    let found = f.state().gyro_g_sensitivity[0] / g;
    // Measured: 0.95 of it, 0.008° against 0.040° blind to it (0.007° without the error).
    // (About Y only a turn's lateral g shows it, and far less of it is found in ten trips.)
    assert!((found - 1.0).abs() < 0.2, "found {found} of it");
    assert!(rmse < 0.5 * blind, "{rmse}° against {blind}° blind to it");
}

#[test]
fn a_sensor_off_the_centreline_is_found_in_the_turns_with_a_speed_input() {
    // A box 0.3 m right of the centre, 1 m ahead of the rear axle, in stop-and-go town driving
    // with two corners per trip (0.25–0.3 rad/s at 10 m/s) and a 20 Hz wheel speed: at each
    // corner's entry and exit `−L_y ω̇_z` along X, which the speed input would read as pitch.
    let v = |t: f64| stop_and_go_speed(t, 40.0, 20.0);
    let run = |left_sigma_m: f64| {
        let mut f = VehicleTilt::new(VehicleTiltParams {
            lever_arm_left_sigma_m: left_sigma_m,
            ..VehicleTiltParams::default()
        });
        let (mut sum_sq, mut n) = (0.0, 0);
        let tilt = (2f64.to_radians(), -3f64.to_radians());
        let drive = road_drive_sampled(DT, 40_500, tilt, (1.0, -0.3), v, town_loop_turns);
        for (i, (t, s, c, speed)) in drive.enumerate() {
            if i % 5 == 0 {
                f.set_speed(speed.abs());
            }
            f.update(&s, if i == 0 { 0.0 } else { DT });
            if t > 205.0 {
                sum_sq += sq(inclination_error_rad(
                    &f.attitude(),
                    &quaternion_from_dcm(&c),
                ));
                n += 1;
            }
        }
        let rms = libm::sqrt(sum_sq / f64::from(n)).to_degrees();
        (rms, f.state().lever_arm_left_m)
    };
    let ((estimated, left), (ignored, _)) = (run(0.3), run(0.0));
    // (Measured: 0.013° against 0.071° ignored, found at −0.28 m.)
    assert!((left + 0.3).abs() < 0.05, "left of the centre {left} m");
    assert!(
        estimated < 0.5 * ignored,
        "{estimated}° estimated, {ignored}° ignored"
    );
}

#[test]
fn to_a_car_on_the_level_a_gyro_misaligned_to_z_and_an_accelerometer_offset_are_one() {
    // An X gyro that reads m of the yaw rate turns the tilt in every turn as far as an offset
    // of g m along Y would, at every heading: the turns measure the offset less g m, and the
    // offset itself no better than the two priors' share of it.
    let offset = [0.06, -0.05];
    let with = VehicleTiltParams::default();
    let without = VehicleTiltParams {
        gyro_yaw_coupling_sigma_deg: 0.0,
        ..with
    };
    let (sigma_b, sigma_gm) = (
        with.accel_offset_sigma_m_s2,
        G * with.gyro_yaw_coupling_sigma_deg.to_radians(),
    );
    let shared = sigma_b * sigma_gm / libm::sqrt(sq(sigma_b) + sq(sigma_gm));
    let (rmse_with, f) = town_loop_with_sensor_errors(offset, [0.0; 2], with);
    let (rmse_without, g) = town_loop_with_sensor_errors(offset, [0.0; 2], without);
    let sigma = |f: &VehicleTilt, i: usize| libm::sqrt(f.state().covariance[(DA + i, DA + i)]);
    // Measured: 1σ 0.029 and 0.031 m/s² with the misalignment's state (the share 0.028), the
    // offset found as 0.041, -0.030; without it 0.009 and 0.017, found as 0.058, -0.044, and
    // the inclination RMSE 0.161° against 0.042°. (The default keeps the state: a gyro that is
    // misaligned, as every one is a little, would otherwise turn the tilt in each turn.)
    for (i, truth) in offset.iter().enumerate() {
        assert!(sigma(&f, i) > 0.95 * shared, "1σ {} with it", sigma(&f, i));
        assert!(
            sigma(&g, i) < 0.7 * shared,
            "1σ {} without it",
            sigma(&g, i)
        );
        let found = g.state().accel_offset_m_s2[i];
        assert!((found - truth).abs() < 0.01, "found {found} of {truth}");
    }
    assert!(
        rmse_without < 0.5 * rmse_with,
        "{rmse_without}° against {rmse_with}°"
    );
}

#[test]
fn a_speed_input_noisier_than_declared_is_found_so_and_weighed_for_it() {
    // The straight road (`straight_road`). A 5 Hz speed of now that scatters by 0.5 m/s (a
    // phone's GNSS), declared at 0.05 m/s. (Measured: its variance found 0.22 (m/s)², 0.47 m/s;
    // the worst tilt error from 30 s on 0.36°, and 1.22° with the declared variance kept; with
    // an exact speed, variance 0 and no error to speak of.)
    let run = |noise_m_s: f64| {
        let mut f = VehicleTilt::default();
        // A uniform deviate on ±√3 (1σ 1) from an xorshift generator.
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut deviate = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state as f64 / u64::MAX as f64 * 2.0 - 1.0) * libm::sqrt(3.0)
        };
        let (_, worst) = straight_road(&mut f, 30.0, |i, t, speed| {
            (i % 20 == 0 && t > 5.0).then(|| (speed + noise_m_s * deviate()).abs())
        });
        (worst, f.state().speed_noise.variance_m2_s2)
    };
    let (noisy, variance) = run(0.5);
    assert!(
        (0.15..0.35).contains(&variance),
        "noise variance found {variance} (m/s)²"
    );
    assert!(
        noisy < 0.5,
        "worst tilt error with the noisy speed {noisy}°"
    );
    let (exact, variance) = run(0.0);
    assert!(
        variance < 0.01,
        "an exact speed's variance found {variance}"
    );
    assert!(
        exact < 0.1,
        "worst tilt error with the exact speed {exact}°"
    );
}

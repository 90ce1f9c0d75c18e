//! The trajectories against their analytic answers.
use super::*;
use inclino_core::rotation::orthogonality_error;

/// `Cᵀ dC/dt = [ω×]` by central differences, for every trajectory.
fn check_rate_consistency(tr: &dyn Trajectory, times: &[f64]) {
    for &t in times {
        let h = 1e-5;
        let dc =
            (tr.state(t + h).c_level_from_body - tr.state(t - h).c_level_from_body) / (2.0 * h);
        let s = tr.state(t);
        let w = s.c_level_from_body.transpose() * dc;
        let wv = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
        assert!(
            (wv - s.gyro_rad_s).amax() < 1e-5 * (1.0 + s.gyro_rad_s.norm()),
            "{} at {t}: {wv:?} vs {:?}",
            tr.name(),
            s.gyro_rad_s
        );
        assert!(orthogonality_error(&s.c_level_from_body) < 1e-13);
    }
}

#[test]
fn every_trajectory_has_consistent_rates() {
    let times: Vec<f64> = (0..200).map(|i| 0.37 + i as f64 * 1.43).collect();
    for v in VEHICLE_VARIANTS {
        let tr = Vehicle::new(VehicleParams::variant(v).unwrap(), 7);
        check_rate_consistency(&tr, &times);
    }
    check_rate_consistency(
        &Turntable {
            axis: 1,
            rate_deg_s: -90.0,
            duration_s: 40.0,
            rest_s: 5.0,
            ramp_s: 1.0,
        },
        &[0.5, 5.3, 5.9, 10.0, 34.4, 34.9, 39.0],
    );
    let p = Positions::new(Some(12), 3, 4.0, 2.0);
    let tt: Vec<f64> = (0..60).map(|i| 0.1 + i as f64 * 1.17).collect();
    check_rate_consistency(&p, &tt);
}

#[test]
fn vehicle_specific_force_is_the_acceleration_of_the_moving_sensor() {
    // Integrate the level-frame velocity v C e_x + bounce and compare its derivative with
    // C f − g e_z, by central differences of the analytic velocity.
    let tr = Vehicle::new(VehicleParams::variant("vehicle").unwrap(), 1);
    for t in [30.0, 77.7, 123.4, 200.0] {
        let h = 1e-5;
        let vel = |t: f64| {
            let s = tr.state(t);
            s.c_level_from_body * Vector3::x() * s.speed_m_s.unwrap()
        };
        let a_n = (vel(t + h) - vel(t - h)) / (2.0 * h);
        let s = tr.state(t);
        let f_n = s.c_level_from_body * s.accel_m_s2 - Vector3::z() * G;
        // The bounce adds a vertical term not in the horizontal velocity.
        let (v, v_dot) = tr.speed.eval(t);
        let (env, _) = Vehicle::envelope(v, v_dot);
        let z = tr.params.bounce_m_s2 * env * (2.0 * PI * 2.1 * t).sin();
        assert!(
            (a_n + Vector3::z() * z - f_n).amax() < 1e-4,
            "t = {t}: {a_n:?} vs {f_n:?}"
        );
    }
}

#[test]
fn vehicle_reaches_the_documented_tilts() {
    let tr = Vehicle::new(VehicleParams::variant("vehicle").unwrap(), 42);
    let (mut pmax, mut rmax) = (0.0f64, 0.0f64);
    let mut t = 0.0;
    while t < tr.duration_s() {
        let e = EulerZyx::from_dcm(&tr.state(t).c_level_from_body);
        pmax = pmax.max(e.pitch_rad.abs().to_degrees());
        rmax = rmax.max(e.roll_rad.abs().to_degrees());
        t += 0.05;
    }
    assert!(pmax > 58.0 && pmax < 66.0, "{pmax}");
    assert!(rmax > 43.0 && rmax < 50.0, "{rmax}");
}

#[test]
fn turntable_turns_at_the_rate() {
    let tr = Turntable {
        axis: 0,
        rate_deg_s: 30.0,
        duration_s: 30.0,
        rest_s: 5.0,
        ramp_s: 1.0,
    };
    let s = tr.state(15.0);
    assert!((s.gyro_rad_s - Vector3::x() * 30f64.to_radians()).amax() < 1e-15);
    assert!((s.accel_m_s2 - Vector3::x() * G).amax() < 1e-12);
    // Angle continuity: increments of the rate equal the change of attitude.
    let d: Vector3<f64> = (0..22_000)
        .map(|i| tr.increment(4.0 + i as f64 * 1e-3, 4.0 + (i + 1) as f64 * 1e-3))
        .sum();
    let expected = (tr.rate_and_angle(26.0).1 - tr.rate_and_angle(4.0).1).abs();
    assert!((d.norm() - expected).abs() < 1e-9);
}

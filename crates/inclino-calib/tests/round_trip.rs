//! Round trip: simulate an MPU6050 with a known calibration (the seed's and 20 random ones),
//! estimate it back, compare.
use inclino_calib::accel_fit::{fit_known, fit_unknown};
use inclino_calib::gyro_fit::{fit_rotations, fit_turntable, TurntableRun};
use inclino_calib::static_detect::{detect, DetectorSettings};
use inclino_calib::RawSeries;
use inclino_core::calibration::Sensor as Triad;
use inclino_core::nalgebra::{Matrix3, Vector3};
use inclino_core::{Calibration, SensorModel};
use inclino_sim::scenario::{build, simulate, ScenarioOptions};
use inclino_sim::sensor::{Sensor, SensorProfile};
use rand::{Rng, SeedableRng};

fn record(
    scenario: &str,
    o: &ScenarioOptions,
    cal: Calibration,
    seed: u64,
) -> (RawSeries, serde_json::Value) {
    let tr = build(scenario, o).unwrap();
    let mut sensor = Sensor::new(
        SensorProfile::builtin("mpu6050").unwrap(),
        100.0,
        seed,
        Some(cal),
        false,
    );
    let mut s = RawSeries {
        name: format!("{scenario}#{seed}"),
        ..Default::default()
    };
    simulate(tr.as_ref(), &mut sensor, 100.0, |x| -> Result<(), ()> {
        s.t_s.push(x.t_s);
        s.gyro.push(x.output.gyro);
        s.accel.push(x.output.accel);
        Ok(())
    })
    .unwrap();
    (s, tr.metadata())
}

fn random_profile(rng: &mut impl Rng) -> Calibration {
    let perm = [
        [0, 1, 2],
        [1, 0, 2],
        [2, 1, 0],
        [0, 2, 1],
        [1, 2, 0],
        [2, 0, 1],
    ][rng.gen_range(0..6)];
    let sign = |rng: &mut dyn rand::RngCore| if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
    let mut k = Matrix3::zeros();
    for (i, &j) in perm.iter().enumerate() {
        k[(i, j)] = sign(rng) * (1.0 + rng.gen_range(-0.05..0.05));
    }
    let mis = |rng: &mut dyn rand::RngCore| {
        let mut m = Matrix3::identity();
        for i in 0..3 {
            for j in 0..3 {
                if i != j {
                    m[(i, j)] = rand::Rng::gen_range(rng, -3f64..3.0).to_radians();
                }
            }
        }
        m
    };
    let k = k * mis(rng);
    let g = 9.80665;
    let ua0 = Vector3::new(
        rng.gen_range(-0.05..0.05),
        rng.gen_range(-0.05..0.05),
        rng.gen_range(-0.08..0.08),
    ) * g;
    let mut r = Matrix3::from_diagonal(&Vector3::new(
        1.0 + rng.gen_range(-0.05..0.05),
        1.0 + rng.gen_range(-0.05..0.05),
        1.0 + rng.gen_range(-0.05..0.05),
    )) * (180.0 / std::f64::consts::PI);
    r *= mis(rng);
    let uw0 = Vector3::new(
        rng.gen_range(-20.0..20.0),
        rng.gen_range(-20.0..20.0),
        rng.gen_range(-20.0..20.0),
    );
    Calibration {
        accelerometer: SensorModel::new(Triad::Accelerometer, k, ua0).unwrap(),
        gyroscope: SensorModel::new(Triad::Gyroscope, r, uw0).unwrap(),
        gyro_g_sensitivity: Default::default(),
        mount: Default::default(),
        accel_thermal: None,
        gyro_thermal: None,
    }
}

fn ups(meta: &serde_json::Value) -> Vec<Vector3<f64>> {
    meta["poses"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            Vector3::new(
                p["up_body"][0].as_f64().unwrap(),
                p["up_body"][1].as_f64().unwrap(),
                p["up_body"][2].as_f64().unwrap(),
            )
        })
        .collect()
}

/// `E = K_est K_true⁻¹ − I`: diagonal = relative scale errors, off-diagonal = misalignments (rad).
fn errors(est: &[[f64; 3]; 3], truth: &Matrix3<f64>) -> Matrix3<f64> {
    let e = Matrix3::from_fn(|i, j| est[i][j]);
    e * truth.try_inverse().unwrap() - Matrix3::identity()
}

fn check_matrix(what: &str, e: &Matrix3<f64>, sigma_rel: f64) {
    for i in 0..3 {
        for j in 0..3 {
            let tol = if i == j { 0.001 } else { 0.05f64.to_radians() };
            assert!(
                e[(i, j)].abs() <= tol.max(3.0 * sigma_rel),
                "{what}: E[{i}{j}] = {:.2e} (tolerance {tol:.1e}, 3σ {:.1e})",
                e[(i, j)],
                3.0 * sigma_rel
            );
        }
    }
}

fn accel_round_trip(cal: Calibration, seed: u64) {
    let o = ScenarioOptions {
        poses: Some(12),
        seed,
        ..Default::default()
    };
    let (s, meta) = record("positions", &o, cal, seed);
    let d = detect(&s, DetectorSettings::default());
    let means: Vec<Vector3<f64>> = d.intervals.iter().map(|i| i.accel()).collect();
    let fit = fit_known(&means, &ups(&meta)).unwrap();
    let k = cal.accelerometer.scale();
    let sig = fit
        .scale_sigma
        .iter()
        .flatten()
        .fold(0.0f64, |a, b| a.max(*b))
        / k.amax();
    let e = errors(&fit.scale, k);
    let off_err = (Vector3::from(fit.offset) - cal.accelerometer.offset()).amax();
    eprintln!(
        "accel seed {seed}: max scale err {:.2e}, max misalignment {:.4}°, offset err {:.4} m/s² (σ {:.4})",
        (0..3).map(|i| e[(i, i)].abs()).fold(0.0, f64::max),
        (0..9).filter(|p| p / 3 != p % 3).map(|p| e[(p / 3, p % 3)].abs()).fold(0.0, f64::max).to_degrees(),
        off_err,
        fit.offset_sigma.iter().fold(0.0f64, |a, b| a.max(*b))
    );
    check_matrix(&format!("K (seed {seed})"), &e, sig);
    for j in 0..3 {
        let err = (fit.offset[j] - cal.accelerometer.offset()[j]).abs();
        assert!(
            err <= 0.01_f64.max(3.0 * fit.offset_sigma[j]),
            "U_a0[{j}] seed {seed}: error {err:.4} m/s² (σ {:.4})",
            fit.offset_sigma[j]
        );
    }
}

fn gyro_round_trip(cal: Calibration, seed: u64) {
    let mut runs = Vec::new();
    for axis in 0..3 {
        for (i, rate) in [90.0, -90.0, 45.0, -180.0].iter().enumerate() {
            let o = ScenarioOptions {
                turntable: (axis, *rate),
                duration_s: Some(30.0),
                seed,
                ..Default::default()
            };
            let (s, _) = record("turntable", &o, cal, seed * 100 + (axis * 10 + i) as u64);
            runs.push(TurntableRun {
                series: s,
                axis,
                rate_deg_s: *rate,
            });
        }
    }
    let fit = fit_turntable(&runs).unwrap();
    let r = cal.gyroscope.scale();
    let sig = fit
        .scale_sigma
        .iter()
        .flatten()
        .fold(0.0f64, |a, b| a.max(*b))
        / r.amax();
    let e = errors(&fit.scale, r);
    let off_err = (Vector3::from(fit.offset) - cal.gyroscope.offset()).amax();
    eprintln!(
        "gyro seed {seed}: max scale err {:.2e}, max misalignment {:.4}°, offset err {:.4} °/s (σ {:.4})",
        (0..3).map(|i| e[(i, i)].abs()).fold(0.0, f64::max),
        (0..9).filter(|p| p / 3 != p % 3).map(|p| e[(p / 3, p % 3)].abs()).fold(0.0, f64::max).to_degrees(),
        off_err,
        fit.offset_sigma.iter().fold(0.0f64, |a, b| a.max(*b))
    );
    check_matrix(&format!("R (seed {seed})"), &e, sig);
    for j in 0..3 {
        let err = (fit.offset[j] - cal.gyroscope.offset()[j]).abs();
        assert!(
            err <= 0.01_f64.max(3.0 * fit.offset_sigma[j]),
            "U_w0[{j}] seed {seed}: error {err:.4} °/s (σ {:.4})",
            fit.offset_sigma[j]
        );
    }
}

#[test]
fn seed_profile_round_trips() {
    accel_round_trip(Calibration::seed_kpi_2020(), 1);
    gyro_round_trip(Calibration::seed_kpi_2020(), 1);
}

#[test]
fn twenty_random_profiles_round_trip() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2026);
    for seed in 0..20u64 {
        let cal = random_profile(&mut rng);
        accel_round_trip(cal, 10 + seed);
        gyro_round_trip(cal, 10 + seed);
    }
}

#[test]
fn unknown_poses_recover_k_up_to_a_rotation() {
    let cal = Calibration::seed_kpi_2020();
    let o = ScenarioOptions {
        poses: Some(16),
        seed: 4,
        ..Default::default()
    };
    let (s, _) = record("positions", &o, cal, 4);
    let d = detect(&s, DetectorSettings::default());
    let means: Vec<Vector3<f64>> = d.intervals.iter().map(|i| i.accel()).collect();
    let fit = fit_unknown(&means).unwrap();
    // K Kᵀ is invariant to the body-frame rotation left free.
    let k = Matrix3::from_fn(|i, j| fit.scale[i][j]);
    let kt = cal.accelerometer.scale();
    let e = k * k.transpose() - kt * kt.transpose();
    assert!(e.amax() < 2e-3, "K Kᵀ differs by {:.2e}", e.amax());
    for j in 0..3 {
        assert!(
            (fit.offset[j] - cal.accelerometer.offset()[j]).abs() < 0.01,
            "offset {j}: {}",
            fit.offset[j]
        );
    }
    // The convention: K⁻¹ upper-triangular.
    let t = k.try_inverse().unwrap();
    assert!(t[(1, 0)].abs() < 1e-12 && t[(2, 0)].abs() < 1e-12 && t[(2, 1)].abs() < 1e-12);
}

#[test]
fn hand_rotations_calibrate_the_gyro_without_a_turntable() {
    let cal = Calibration::seed_kpi_2020();
    let o = ScenarioOptions {
        poses: Some(12),
        seed: 7,
        hold_move_s: (4.0, 2.0),
        ..Default::default()
    };
    let (s, _) = record("positions", &o, cal, 7);
    let acc = cal.accelerometer;
    let fit = fit_rotations(&[s], &|u| acc.apply(u).normalize()).unwrap();
    let e = errors(&fit.scale, cal.gyroscope.scale());
    assert!(e.amax() < 0.01, "R from rotations: E = {e:.2e}");
    for j in 0..3 {
        assert!(
            (fit.offset[j] - cal.gyroscope.offset()[j]).abs() < 0.05,
            "offset {j}"
        );
    }
}

#[test]
fn bad_data_says_what_to_record() {
    let cal = Calibration::seed_kpi_2020();
    // All poses with Z up (one hemisphere).
    let means: Vec<Vector3<f64>> = (0..8)
        .map(|i| Vector3::new(0.1 * i as f64, 0.0, 9.8))
        .collect();
    let ups: Vec<Vector3<f64>> = (0..8)
        .map(|i| Vector3::new(0.01 * i as f64, 0.0, 1.0))
        .collect();
    let e = fit_known(&means, &ups).unwrap_err().to_string();
    assert!(e.contains("Z down") && e.contains("record"), "{e}");
    let e = fit_unknown(&means[..5]).unwrap_err().to_string();
    assert!(e.contains("at least 9"), "{e}");
    // A file with no static interval: a turntable that never stops.
    let o = ScenarioOptions {
        turntable: (2, 90.0),
        duration_s: Some(20.0),
        ..Default::default()
    };
    let (mut s, _) = record("turntable", &o, cal, 3);
    let n = s.len();
    for (i, g) in s.gyro.iter_mut().enumerate() {
        // Make the rate ramp all the time: never constant.
        g.z += 50.0 * (i as f64 / n as f64);
    }
    let e = fit_turntable(&[TurntableRun {
        series: s,
        axis: 2,
        rate_deg_s: 90.0,
    }])
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("not constant")
            || e.contains("no interval at a constant rate")
            || e.contains("no steady"),
        "{e}"
    );
}

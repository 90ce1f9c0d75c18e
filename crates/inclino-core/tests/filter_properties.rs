//! Properties every filter keeps under random rates and tilts: a unit quaternion, no NaN, and
//! a finite status, whatever the input (including NaN samples and long steps).
use inclino_core::angles::EulerZyx;
use inclino_core::filters::default_tilt::DefaultTilt;
use inclino_core::filters::kalman::Kalman;
use inclino_core::filters::madgwick::Madgwick;
use inclino_core::filters::mahony::Mahony;
use inclino_core::filters::vehicle_tilt::{VehicleTilt, VehicleTiltParams};
use inclino_core::filters::Restorable;
use inclino_core::metrics::inclination_error_rad;
use inclino_core::nalgebra::Vector3;
use inclino_core::rotation::up_in_body;
use inclino_core::{Complementary, Filter, ImuSample};
use proptest::prelude::*;

fn filters() -> Vec<Box<dyn Filter>> {
    vec![
        Box::new(DefaultTilt::default()),
        Box::new(Complementary::default()),
        Box::new(Madgwick::new(Default::default())),
        Box::new(Mahony::new(Default::default())),
        Box::new(Kalman::new(Default::default())),
        Box::new(VehicleTilt::default()),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn unit_quaternion_and_no_nan(
        roll in -3.1f64..3.1, pitch in -1.5f64..1.5,
        w in prop::array::uniform3(-20.0f64..20.0),
        acc_noise in prop::array::uniform3(-30.0f64..30.0),
        dt in prop::sample::select(vec![0.0005f64, 0.0035, 0.01, 0.1, 2.0]),
        nan_at in 0usize..200,
    ) {
        let up = up_in_body(&EulerZyx::new(roll, pitch, 0.0).to_dcm());
        for mut f in filters() {
            for i in 0..200 {
                let mut s = ImuSample::new(
                    Vector3::from(w) * (i as f64 * 0.01).sin(),
                    up * 9.81 + Vector3::from(acc_noise) * ((i % 7) as f64 / 7.0),
                );
                if i == nan_at {
                    s.gyro_rad_s.x = f64::NAN;
                }
                f.update(&s, if i == 0 { 0.0 } else { dt });
                let q = f.attitude();
                prop_assert!(q.coords.iter().all(|v| v.is_finite()), "{} at {i}", f.name());
                prop_assert!((q.norm() - 1.0).abs() < 1e-9, "{}: |q| = {}", f.name(), q.norm());
                let st = f.status();
                prop_assert!(st.accel_weight.is_finite());
                prop_assert!(st.roll_sigma_rad.is_nan() || st.roll_sigma_rad >= 0.0);
            }
        }
    }
}

/// Every filter with the sensor's full scale set (±2 g, 19.6 m/s²): a burst of clipped samples
/// (a shock that saturates two axes, pointing 45° away from the vertical) is flagged and not used.
#[test]
fn saturated_samples_are_flagged_and_not_used() {
    use inclino_core::filters::default_tilt::DefaultTiltParams;
    use inclino_core::filters::kalman::KalmanParams;
    use inclino_core::filters::madgwick::MadgwickParams;
    use inclino_core::filters::mahony::MahonyParams;
    use inclino_core::filters::vehicle_tilt::VehicleTiltParams;
    use inclino_core::ComplementaryParams;
    let fs = 19.6;
    let filters: Vec<Box<dyn Filter>> = vec![
        Box::new(DefaultTilt::new(DefaultTiltParams {
            accel_saturation_m_s2: fs,
            ..Default::default()
        })),
        Box::new(VehicleTilt::new(VehicleTiltParams {
            accel_saturation_m_s2: fs,
            ..Default::default()
        })),
        Box::new(Complementary::new(ComplementaryParams {
            accel_saturation_m_s2: fs,
            ..Default::default()
        })),
        Box::new(Madgwick::new(MadgwickParams {
            accel_saturation_m_s2: fs,
            ..Default::default()
        })),
        Box::new(Mahony::new(MahonyParams {
            accel_saturation_m_s2: fs,
            ..Default::default()
        })),
        Box::new(Kalman::new(KalmanParams {
            accel_saturation_m_s2: fs,
            ..Default::default()
        })),
    ];
    let level = ImuSample::new(Vector3::new(1e-4, 0.0, 0.0), Vector3::new(0.0, 0.0, 9.81));
    let clipped = ImuSample::new(Vector3::new(1e-4, 0.0, 0.0), Vector3::new(fs, 0.0, fs));
    for mut f in filters {
        for i in 0..300 {
            f.update(&level, if i == 0 { 0.0 } else { 0.01 });
        }
        let before = f.attitude();
        let mut worst = 0.0f64;
        for _ in 0..50 {
            f.update(&clipped, 0.01);
            assert!(f.status().accel_rejected, "{}: not flagged", f.name());
            assert_eq!(f.status().accel_weight, 0.0, "{}", f.name());
            worst = worst.max(inclination_error_rad(&before, &f.attitude()));
        }
        // The gyro alone turns the body by 0.5 s × 1e-4 rad/s = 0.003°.
        assert!(
            worst.to_degrees() < 0.005,
            "{}: tilt moved {}°",
            f.name(),
            worst.to_degrees()
        );
        f.update(&level, 0.01);
        assert!(!f.status().accel_rejected, "{}: still flagged", f.name());
    }
}

/// Adversarial values: huge, subnormal, zero, infinite, NaN, in any field, with any step
/// (including 0, 1e-300 and 1e6 s). No filter's attitude or status ever becomes NaN (a single
/// finite `1e200` once turned most of them NaN for the rest of the run).
fn adversarial() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -30.0f64..30.0,
        1 => prop::sample::select(vec![
            1e300, -1e300, 1e200, 1e20, f64::MAX, f64::MIN_POSITIVE, 5e-324, -5e-324, 0.0, -0.0,
            f64::INFINITY, f64::NEG_INFINITY, f64::NAN, 349.0, 350.0, 1569.0, 1570.0,
        ]),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]
    #[test]
    fn no_input_makes_any_filter_nan(
        samples in prop::collection::vec(
            (prop::array::uniform6(adversarial()),
             prop::sample::select(vec![0.0f64, 1e-300, 0.001, 0.01, 0.5, 1e6, -0.01, f64::NAN])),
            1..120,
        ),
    ) {
        for mut f in filters() {
            // A sane start, so that the adversarial part meets an aligned filter too.
            for i in 0..60 {
                f.update(&ImuSample::new(Vector3::zeros(), Vector3::new(0.0, 0.0, 9.81)),
                    if i == 0 { 0.0 } else { 0.01 });
            }
            for (i, (v, dt)) in samples.iter().enumerate() {
                let s = ImuSample::new(Vector3::new(v[0], v[1], v[2]), Vector3::new(v[3], v[4], v[5]));
                if let Some(a) = f.speed_aided_mut() {
                    a.set_speed(v[0]);
                }
                f.update(&s, *dt);
                let q = f.attitude();
                prop_assert!(q.coords.iter().all(|x| x.is_finite()), "{} at {i}: {s:?} dt {dt}", f.name());
                let st = f.status();
                prop_assert!(st.accel_weight.is_finite(), "{}", f.name());
                prop_assert!(st.roll_sigma_rad.is_nan() || st.roll_sigma_rad >= 0.0, "{}", f.name());
                prop_assert!(st.pitch_sigma_rad.is_nan() || st.pitch_sigma_rad >= 0.0, "{}", f.name());
            }
        }
    }
}

/// Each filter says what it can do: a speed input only where it uses one, a bias only where it
/// estimates one, and a given bias is the one it then reports.
#[test]
fn capabilities_are_what_the_filters_do() {
    let expect = [
        ("default", true, true, true),
        ("complementary", false, false, false),
        ("madgwick", false, false, false),
        ("mahony", false, false, false),
        ("kalman", false, true, false),
        ("vehicle", true, true, true),
    ];
    for (mut f, (name, speed, bias, reversible)) in filters().into_iter().zip(expect) {
        assert_eq!(f.name(), name);
        assert_eq!(f.speed_aided().is_some(), speed, "{name}: speed aid");
        assert_eq!(f.speed_aided_mut().is_some(), speed, "{name}: speed aid");
        assert_eq!(f.bias_estimating().is_some(), bias, "{name}: bias");
        assert_eq!(
            f.time_reversible_mut().is_some(),
            reversible,
            "{name}: time order"
        );
        if let Some(b) = f.bias_estimating_mut() {
            let given = Vector3::new(0.01, -0.02, 0.003);
            b.set_gyro_bias(given, 0.001);
            assert_eq!(
                f.bias_estimating().map(|b| b.gyro_bias()),
                Some(given),
                "{name}"
            );
        }
    }
    // Only the vehicle filter keeps its own speed estimate.
    let v = VehicleTilt::default();
    assert_eq!(
        v.speed_aided().and_then(|s| s.speed_estimate_m_s()),
        Some(0.0)
    );
    let d = DefaultTilt::default();
    assert_eq!(d.speed_aided().and_then(|s| s.speed_estimate_m_s()), None);
}

/// Samples of a motion with everything a filter keeps state for: a rest (bias, rest detection),
/// tilting and turning (the low-passes, the covariance), a speed input, a saturated sample, and a
/// die temperature warming by 15 °C: (sample, dt, speed, temperature).
fn eventful_log() -> Vec<(ImuSample, f64, f64, f64)> {
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut noise = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let dt = 0.01;
    (0..3000)
        .map(|i| {
            let t = i as f64 * dt;
            let moving = t > 6.0;
            let (w, a) = if moving {
                let w = Vector3::new(0.3 * (0.7 * t).sin(), 0.2 * (0.5 * t).cos(), 0.1);
                let a = Vector3::new(0.8 * (0.3 * t).sin(), 0.5 * (0.9 * t).cos(), 9.8);
                (w, a)
            } else {
                (Vector3::zeros(), Vector3::new(0.1, -0.2, 9.8))
            };
            let w = w + Vector3::new(
                0.002 + 0.003 * noise(),
                -0.001 + 0.003 * noise(),
                0.003 * noise(),
            );
            let mut a = a + Vector3::new(0.05 * noise(), 0.05 * noise(), 0.05 * noise());
            if i == 2000 {
                a.x = 1e3;
            }
            let speed = if moving { 5.0 + (0.2 * t).sin() } else { 0.0 };
            let temp_c = 20.0 + 15.0 * (1.0 - (-t / 10.0).exp()) + 0.05 * noise();
            (
                ImuSample::new(w, a),
                if i == 0 { 0.0 } else { dt },
                speed,
                temp_c,
            )
        })
        .collect()
}

/// What a run shows: the attitude and the status, as bits (NaN equal to NaN).
fn trace(f: &dyn Filter) -> [u64; 10] {
    let q = f.attitude();
    let s = f.status();
    [
        q.w.to_bits(),
        q.i.to_bits(),
        q.j.to_bits(),
        q.k.to_bits(),
        u64::from(s.initialising),
        u64::from(s.at_rest),
        u64::from(s.accel_rejected),
        s.accel_weight.to_bits(),
        s.roll_sigma_rad.to_bits(),
        s.pitch_sigma_rad.to_bits(),
    ]
}

/// Run `log` in one go, and again with the state saved at `cut` and restored into a fresh filter:
/// the outputs must be the same to the bit.
fn resumes_bit_for_bit<F: Filter + Restorable>(make: impl Fn() -> F, cut: usize) {
    let log = eventful_log();
    let feed = |f: &mut F, (s, dt, v, temp_c): &(ImuSample, f64, f64, f64)| {
        if let Some(a) = f.speed_aided_mut() {
            a.set_speed(*v);
        }
        if let Some(b) = f.bias_estimating_mut() {
            b.set_temperature_c(*temp_c);
        }
        f.update(s, *dt);
        trace(f)
    };
    let mut whole = make();
    let expected: Vec<_> = log.iter().map(|x| feed(&mut whole, x)).collect();
    let mut first = make();
    let mut got: Vec<_> = log[..cut].iter().map(|x| feed(&mut first, x)).collect();
    let saved = first.state().clone();
    drop(first);
    let mut second = make();
    second.restore(saved);
    got.extend(log[cut..].iter().map(|x| feed(&mut second, x)));
    let name = second.name();
    for (i, (e, g)) in expected.iter().zip(&got).enumerate() {
        assert_eq!(e, g, "{name}: sample {i} differs after a restore at {cut}");
    }
}

#[test]
fn every_filter_resumes_from_a_saved_state_bit_for_bit() {
    // During the alignment, at rest, and in motion.
    for cut in [20, 400, 1700] {
        resumes_bit_for_bit(DefaultTilt::default, cut);
        resumes_bit_for_bit(Complementary::default, cut);
        resumes_bit_for_bit(|| Madgwick::new(Default::default()), cut);
        resumes_bit_for_bit(|| Mahony::new(Default::default()), cut);
        resumes_bit_for_bit(|| Kalman::new(Default::default()), cut);
        resumes_bit_for_bit(VehicleTilt::default, cut);
        // A late speed input: the filter's speed history is state too.
        resumes_bit_for_bit(
            || {
                VehicleTilt::new(VehicleTiltParams {
                    speed_delay_s: 0.2,
                    ..Default::default()
                })
            },
            cut,
        );
    }
}

/// Run `log` through `f`, telling it the temperature when `told`; the traces.
fn run_told(
    mut f: Box<dyn Filter>,
    log: &[(ImuSample, f64, f64, f64)],
    told: bool,
) -> Vec<[u64; 10]> {
    log.iter()
        .map(|(s, dt, _, temp_c)| {
            if let (true, Some(b)) = (told, f.bias_estimating_mut()) {
                b.set_temperature_c(*temp_c);
            }
            f.update(s, *dt);
            trace(f.as_ref())
        })
        .collect()
}

#[test]
fn a_moving_temperature_makes_the_bias_less_known_and_a_steady_one_changes_nothing() {
    use inclino_core::filters::default_tilt::DefaultTiltParams;
    use inclino_core::filters::kalman::KalmanParams;
    let warming = eventful_log();
    // The same log at a steady 25 °C (the reading's noise only).
    let steady: Vec<_> = warming
        .iter()
        .enumerate()
        .map(|(i, &(s, dt, v, _))| (s, dt, v, 25.0 + if i % 2 == 0 { 0.04 } else { -0.04 }))
        .collect();
    type WithWalk = fn(f64) -> Box<dyn Filter>;
    let makers: [(&str, WithWalk); 3] = [
        ("default", |w| {
            Box::new(DefaultTilt::new(DefaultTiltParams {
                bias_thermal_walk_deg_s_rt_c: w,
                ..Default::default()
            }))
        }),
        ("kalman", |w| {
            Box::new(Kalman::new(KalmanParams {
                bias_thermal_walk_deg_s_rt_c: w,
                ..Default::default()
            }))
        }),
        ("vehicle", |w| {
            Box::new(VehicleTilt::new(VehicleTiltParams {
                bias_thermal_walk_deg_s_rt_c: w,
                ..Default::default()
            }))
        }),
    ];
    for (name, make) in makers {
        let untold = run_told(make(0.05), &warming, false);
        assert_eq!(
            run_told(make(0.05), &steady, true),
            untold,
            "{name}: steady"
        );
        assert_eq!(
            run_told(make(0.0), &warming, true),
            untold,
            "{name}: walk 0"
        );
        // Warming by 15 °C: each axis's bias is less known, and so is the tilt it drifts.
        let told = run_told(make(0.05), &warming, true);
        let sigma = |t: &[u64; 10]| f64::from_bits(t[8]).hypot(f64::from_bits(t[9]));
        let (a, b) = (sigma(&told[2999]), sigma(&untold[2999]));
        assert!(a > b, "{name}: 1σ {a} told, {b} not told");
    }
}

//! The one time policy as every causal run applies it: a repeated or NaN stamp is skipped and
//! counted, a gap re-aligns the filter, a corrupt far-future stamp is resumed from, and a sample
//! no sensor can give is skipped by the filter and counted; a filter chosen by name is built with
//! its parameters, and an out-of-range one is refused naming it.
use inclino_core::nalgebra::Vector3;
use inclino_core::Calibration;
use inclino_runner::log_run::SampleFeed;
use inclino_runner::{FilterChoice, FilterSpec};

fn level() -> (Vector3<f64>, Vector3<f64>) {
    (Vector3::zeros(), Vector3::new(0.0, 0.0, 9.81))
}

#[test]
fn the_feed_applies_the_time_policy_and_counts_every_skip() {
    let calibration = Calibration::default();
    let spec: FilterSpec = FilterChoice::named("complementary").spec().unwrap();
    let mut feed = SampleFeed::new(spec.build(), &calibration);
    let (g, a) = level();
    let mut line = 1;
    let mut feed_at = |feed: &mut SampleFeed, t: f64, a: &Vector3<f64>| {
        line += 1;
        feed.feed(t, &g, a, None, line)
    };
    for i in 0..200 {
        assert!(feed_at(&mut feed, f64::from(i) * 0.01, &a).is_some());
    }
    assert!(!feed.filter().status().initialising, "aligned after 2 s");
    assert_eq!(feed_at(&mut feed, 1.0, &a), None, "a repeat is skipped");
    assert_eq!(
        feed_at(&mut feed, f64::NAN, &a),
        None,
        "a NaN stamp is skipped"
    );
    assert_eq!(feed_at(&mut feed, 1e9, &a), Some(0.0), "a gap re-aligns");
    assert!(feed.filter().status().initialising);
    assert_eq!(
        feed_at(&mut feed, 2.0, &a),
        Some(0.0),
        "the time resumes, re-aligning"
    );
    let huge = Vector3::new(0.0, 0.0, 1e300);
    assert!(
        feed_at(&mut feed, 2.01, &huge).is_some(),
        "the clock takes it..."
    );
    let s = feed.summary();
    assert_eq!(s.rows, 205);
    assert_eq!(s.bad_time, 2);
    assert_eq!(s.gaps.len(), 1);
    assert_eq!(s.resumed, vec![205], "the line of the resumption");
    assert_eq!(s.implausible, 1, "...and the filter skips it: {s:?}");
    assert!(feed
        .filter()
        .attitude()
        .coords
        .iter()
        .all(|v| v.is_finite()));
}

#[test]
fn a_filter_by_name_takes_its_parameters_and_refuses_one_out_of_range() {
    let choice = FilterChoice {
        params: vec!["beta=0.1".into()],
        ..FilterChoice::named("madgwick")
    };
    let spec = choice.spec().unwrap();
    assert_eq!(spec.params["beta"], 0.1);
    assert_eq!(spec.build().name(), "madgwick");
    let bad = FilterChoice {
        params: vec!["beta=inf".into()],
        ..FilterChoice::named("madgwick")
    };
    let e = bad.spec().unwrap_err().to_string();
    assert!(e.contains("`beta`") && e.contains("finite"), "{e}");
    let unknown = FilterChoice::named("kalmann")
        .spec()
        .unwrap_err()
        .to_string();
    assert!(unknown.contains("valid filters"), "{unknown}");
}

/// A log in g, not m/s², is told by its accelerometer's mean magnitude: about 1 where gravity
/// alone is 9.81.
#[test]
fn an_accelerometer_in_g_is_reported_and_one_in_m_s2_is_not() {
    let calibration = Calibration::default();
    let spec: FilterSpec = FilterChoice::named("complementary").spec().unwrap();
    let (g, a) = level();
    for (accel, suspect) in [(a, false), (a / 9.81, true)] {
        let mut feed = SampleFeed::new(spec.build(), &calibration);
        for i in 0..200 {
            feed.feed(f64::from(i) * 0.01, &g, &accel, None, 2 + i as u64);
        }
        let s = feed.summary();
        assert_eq!(s.checks.accel_unit_suspect().is_some(), suspect, "{s:?}");
        assert_eq!(s.report("log.csv").contains("check its unit"), suspect);
    }
}

/// Time stamps in ms read as s make every step a gap: the report asks whether `t_s` is in
/// seconds; a log with one gap does not.
#[test]
fn stamps_in_milliseconds_are_asked_about_and_one_gap_is_not() {
    let calibration = Calibration::default();
    let spec: FilterSpec = FilterChoice::named("complementary").spec().unwrap();
    let (g, a) = level();
    for (step_s, gap_at, asked) in [(10.0, None, true), (0.01, Some(100), false)] {
        let mut feed = SampleFeed::new(spec.build(), &calibration);
        let mut t = 0.0;
        for i in 0..200u64 {
            t += if gap_at == Some(i) { 5.0 } else { step_s };
            feed.feed(t, &g, &a, None, 2 + i);
        }
        let report = feed.summary().report("log.csv");
        assert_eq!(report.contains("is `t_s` in seconds?"), asked, "{report}");
    }
}

/// A speed input that reads 0 while the filter sees no rest is timed from the row it began at: a
/// rest ends the stretch, a non-zero reading ends it, a row without a reading continues it.
#[test]
fn a_speed_reading_zero_while_moving_is_timed_from_where_it_began() {
    use inclino_runner::input_checks::ZeroSpeedMoving;
    let mut z = ZeroSpeedMoving::default();
    z.observe(Some(0.0), true, 1.0, 2); // at rest: nothing
    z.observe(Some(0.0), false, 1.0, 3); // begins
    z.observe(None, false, 1.0, 4);
    z.observe(Some(0.0), false, 1.0, 5);
    assert_eq!(z.longest, (3.0, 3));
    z.observe(Some(4.0), false, 1.0, 6); // a reading: over
    z.observe(None, false, 1.0, 7); // no reading starts none
    z.observe(Some(0.0), false, 1.0, 8);
    z.observe(Some(0.0), true, 1.0, 9); // a rest: over
    assert_eq!(z.current, (0.0, 0));
    assert_eq!(z.longest, (3.0, 3));
}

/// Gravity 30° from the sensor's Z axis on average: the vehicle profile, which takes the sensor
/// to be about level in the vehicle, is reported as not; a level one is not, and no other filter
/// is.
#[test]
fn a_sensor_far_from_level_is_reported_for_the_vehicle_profile_only() {
    let calibration = Calibration::default();
    let tilted = Vector3::new(0.0, 9.81 * 0.5, 9.81 * 0.75f64.sqrt());
    for (name, accel, reported) in [
        ("vehicle", tilted, true),
        ("vehicle", level().1, false),
        ("complementary", tilted, false),
    ] {
        let spec: FilterSpec = FilterChoice::named(name).spec().unwrap();
        let mut feed = SampleFeed::new(spec.build(), &calibration);
        for i in 0..200u64 {
            feed.feed(i as f64 * 0.01, &Vector3::zeros(), &accel, None, 2 + i);
        }
        let s = feed.summary();
        assert_eq!(
            s.checks.mount_tilt_suspect().is_some(),
            reported,
            "{name}: {s:?}"
        );
        assert_eq!(s.report("log.csv").contains("inclino level"), reported);
    }
}

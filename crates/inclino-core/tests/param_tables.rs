//! Every filter's parameter table: each parameter reads back what was set, its default is the
//! type's `Default`, a value out of its range is refused with the parameter's name, an unknown name
//! is refused, and infinity is taken only where the doc says what it means.
use inclino_core::filters::complementary::GYRO_ONLY_PARAMS;
use inclino_core::filters::default_tilt::DefaultTiltParams;
use inclino_core::filters::kalman::KalmanParams;
use inclino_core::filters::madgwick::MadgwickParams;
use inclino_core::filters::mahony::MahonyParams;
use inclino_core::filters::vehicle_tilt::VehicleTiltParams;
use inclino_core::param_table::{ParamError, ParamTable};
use inclino_core::ComplementaryParams;
use proptest::prelude::*;

fn check_table<P: ParamTable + PartialEq + core::fmt::Debug>() {
    assert!(!P::PARAMS.is_empty());
    for (i, p) in P::PARAMS.iter().enumerate() {
        assert!(
            P::PARAMS[..i].iter().all(|q| q.name != p.name),
            "{} listed twice",
            p.name
        );
        let default = P::default_of(p.name).expect("every listed parameter reads");
        assert!(
            p.check(default).is_ok(),
            "{}: the default {default} is in range",
            p.name
        );
        let mut s = P::default();
        s.set(p.name, default).unwrap();
        assert_eq!(
            s,
            P::default(),
            "{}: setting the default changes nothing",
            p.name
        );
        assert!(matches!(
            s.set(p.name, f64::NAN),
            Err(ParamError::BelowMin { .. })
        ));
        assert!(matches!(
            s.set(p.name, -1.0),
            Err(ParamError::BelowMin { .. })
        ));
        let inf = s.set(p.name, f64::INFINITY);
        assert_eq!(inf.is_ok(), p.doc.contains("(inf:"), "{}: infinity", p.name);
        assert!(s.set(p.name, 1e300).is_err(), "{}: 1e300", p.name);
        let e = s.set(p.name, 1e300).unwrap_err().to_string();
        assert!(e.contains(p.name), "{e}");
    }
    assert_eq!(
        P::default().set("no_such_parameter", 1.0),
        Err(ParamError::Unknown)
    );
    assert_eq!(P::default().get("no_such_parameter"), None);
}

#[test]
fn every_table_is_consistent() {
    check_table::<DefaultTiltParams>();
    check_table::<VehicleTiltParams>();
    check_table::<ComplementaryParams>();
    check_table::<MadgwickParams>();
    check_table::<MahonyParams>();
    check_table::<KalmanParams>();
    assert!(GYRO_ONLY_PARAMS
        .iter()
        .all(|p| ComplementaryParams::param(p.name) == Some(p)));
}

#[test]
fn a_time_constant_overrides_the_per_step_gain_in_either_order() {
    use inclino_core::Gain;
    for order in [["k", "tau_s"], ["tau_s", "k"]] {
        let mut p = ComplementaryParams::default();
        for name in order {
            p.set(name, if name == "k" { 0.2 } else { 3.0 }).unwrap();
        }
        assert_eq!(p.gain, Gain::TimeConstant { tau_s: 3.0 }, "{order:?}");
    }
    let mut p = ComplementaryParams::default();
    p.set("k", 0.2).unwrap();
    p.set("tau_s", 0.0).unwrap();
    assert_eq!(p.gain, Gain::PerStep(0.2));
    assert!(p.set("k", 1.0).is_err(), "k < 1");
}

proptest! {
    /// Any value in range reads back exactly; any other is refused and changes nothing.
    #[test]
    fn values_read_back_or_are_refused(i in 0usize..26, v in prop::num::f64::ANY) {
        let mut s = VehicleTiltParams::default();
        let p = VehicleTiltParams::PARAMS[i % VehicleTiltParams::PARAMS.len()];
        match s.set(p.name, v) {
            Ok(()) if p.name == "speed_signed" => prop_assert_eq!(s.get(p.name), Some(if v > 0.0 { 1.0 } else { 0.0 })),
            Ok(()) => prop_assert_eq!(s.get(p.name), Some(v)),
            Err(_) => prop_assert_eq!(s, VehicleTiltParams::default()),
        }
    }
}

//! The forward–backward smoother tells both passes a log's die temperature, as a causal run
//! tells its filter: a bias-estimating filter's thermal walk acts in both.
use inclino_core::nalgebra::Vector3;
use inclino_core::Calibration;
use inclino_io::LogRecord;
use inclino_runner::{run_log, FilterChoice, RunMode};

/// A still, tilted sensor with a gyro bias, 60 s at 100 Hz, its die warming by `warming_c` over
/// the log (`None`: no temperature column).
fn log(warming_c: Option<f64>) -> Vec<LogRecord> {
    (0..6000u64)
        .map(|i| {
            let t = i as f64 * 0.01;
            let wobble = 0.2 * (1.3 * t).sin();
            LogRecord {
                index: i,
                line: i + 2,
                t_s: t,
                gyro: Vector3::new(0.002 + 0.01 * wobble, -0.001, 0.0005),
                accel: Vector3::new(0.8, -0.5, 9.75),
                truth: None,
                speed_m_s: None,
                temp_c: warming_c.map(|w| 20.0 + w * t / 60.0),
            }
        })
        .collect()
}

fn smoothed(records: &[LogRecord], offline: bool) -> Vec<[f64; 4]> {
    let spec = FilterChoice::named("kalman").spec().unwrap();
    let mut out = Vec::new();
    let mode = RunMode {
        offline,
        ..RunMode::default()
    };
    run_log(
        records.iter().cloned().map(Ok),
        &spec,
        &Calibration::default(),
        mode,
        |step| {
            let q = step.attitude;
            out.push([q.w, q.i, q.j, q.k]);
            Ok(())
        },
    )
    .unwrap();
    out
}

#[test]
fn the_smoother_is_told_the_temperature_as_a_causal_run_is() {
    let (none, steady, warming) = (log(None), log(Some(0.0)), log(Some(15.0)));
    for offline in [false, true] {
        // A steady temperature changes nothing; a warming one moves the bias's uncertainty.
        assert_eq!(smoothed(&none, offline), smoothed(&steady, offline));
        assert_ne!(
            smoothed(&none, offline),
            smoothed(&warming, offline),
            "offline {offline}: the temperature did not reach the filter"
        );
    }
}

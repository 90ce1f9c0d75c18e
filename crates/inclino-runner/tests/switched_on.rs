//! A log read from the moment the filter is switched on: the rows before it are dropped, a read
//! error is never dropped, and the time counts from the log's first stamp.
use inclino_core::nalgebra::Vector3;
use inclino_io::{LogError, LogRecord};
use inclino_runner::switched_on_after;

fn row(index: u64, t_s: f64) -> Result<LogRecord, LogError> {
    Ok(LogRecord {
        index,
        line: index + 2,
        t_s,
        gyro: Vector3::zeros(),
        accel: Vector3::new(0.0, 0.0, 9.81),
        truth: None,
        speed_m_s: None,
        temp_c: None,
    })
}

fn not_a_number(line: u64) -> Result<LogRecord, LogError> {
    Err(LogError::NotANumber {
        path: "drive.csv".into(),
        line,
        column: "ax_m_s2".into(),
        text: "1,5".into(),
    })
}

/// What comes through: each row's time (a NaN written as the text "NaN"), each error's line.
fn kept(rows: Vec<Result<LogRecord, LogError>>, start_s: f64) -> Vec<Result<String, u64>> {
    switched_on_after(rows.into_iter(), start_s)
        .map(|r| match r {
            Ok(r) => Ok(format!("{}", r.t_s)),
            Err(LogError::NotANumber { line, .. }) => Err(line),
            Err(e) => panic!("{e}"),
        })
        .collect()
}

fn ok(t: &str) -> Result<String, u64> {
    Ok(t.to_string())
}

#[test]
fn the_rows_before_the_switch_on_are_dropped_and_the_time_counts_from_the_first_stamp() {
    // A log whose clock starts at 100 s (a device's uptime), switched on 2 s into it.
    let rows = (0..8).map(|i| row(i, 100.0 + 0.5 * i as f64)).collect();
    assert_eq!(
        kept(rows, 2.0),
        vec![ok("102"), ok("102.5"), ok("103"), ok("103.5")]
    );
}

#[test]
fn a_read_error_is_never_dropped_and_a_stamp_that_is_not_a_number_only_before_the_start() {
    let rows = || {
        vec![
            row(0, f64::NAN),
            not_a_number(3),
            row(2, 0.0),
            row(3, f64::NAN),
            row(4, 1.0),
            row(5, f64::NAN),
            not_a_number(8),
            row(7, 2.0),
        ]
    };
    // Switched on at 1 s: the NaN stamps before it go, the errors and everything after stay (the
    // time policy of the run, not this, deals with a NaN stamp after it).
    assert_eq!(
        kept(rows(), 1.0),
        vec![Err(3), ok("1"), ok("NaN"), Err(8), ok("2")]
    );
    // At 0 every row is kept.
    assert_eq!(
        kept(rows(), 0.0),
        vec![
            ok("NaN"),
            Err(3),
            ok("0"),
            ok("NaN"),
            ok("1"),
            ok("NaN"),
            Err(8),
            ok("2")
        ]
    );
}

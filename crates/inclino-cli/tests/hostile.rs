//! Every command against the hostile-input corpus in `tests/hostile` (its README lists what each
//! file is and what must happen). Whatever the input: exit 0 or 1, never a panic, an abort or a
//! hang; an error is one line `inclino: error: …` naming the file; a score or table never holds
//! `NaN`; no input is changed.
use std::path::{Path, PathBuf};
use std::time::Duration;

use assert_cmd::Command;

fn corpus() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/hostile")
}

fn files(ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(corpus())
        .expect("tests/hostile exists")
        .map(|e| e.expect("readable").path())
        .filter(|p| p.to_string_lossy().ends_with(ext))
        .collect();
    v.sort();
    v
}

/// What one run did.
struct Outcome {
    code: i32,
    stdout: String,
    stderr: String,
}

fn run(args: &[&str]) -> Outcome {
    let out = Command::cargo_bin("inclino")
        .expect("binary built")
        .args(args)
        .timeout(Duration::from_secs(120))
        .output()
        .expect("runs");
    Outcome {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into(),
        stderr: String::from_utf8_lossy(&out.stderr).into(),
    }
}

/// The invariants every run must hold; returns the run for more specific checks.
fn check(args: &[&str], input: &Path) -> Outcome {
    let before = std::fs::read(input).expect("input readable");
    let o = run(args);
    let what = format!("{args:?}");
    assert!(
        o.code == 0 || o.code == 1,
        "{what}: exit {} (a panic is 101, an abort 134, a signal -1)\n{}",
        o.code,
        o.stderr
    );
    assert!(!o.stderr.contains("panicked"), "{what}: {}", o.stderr);
    if o.code == 1 {
        let errors: Vec<&str> = o
            .stderr
            .lines()
            .filter(|l| l.starts_with("inclino: error: "))
            .collect();
        assert_eq!(errors.len(), 1, "{what}: one error line\n{}", o.stderr);
        assert!(
            o.stderr.trim_end().ends_with(errors[0]),
            "{what}: the error is the last line\n{}",
            o.stderr
        );
    }
    assert!(
        !o.stdout.contains("NaN") && !o.stdout.contains("inf |"),
        "{what}: a NaN in the output\n{}",
        o.stdout
    );
    assert_eq!(
        std::fs::read(input).expect("input still there"),
        before,
        "{what}: the input changed"
    );
    o
}

#[test]
fn every_command_survives_every_hostile_log() {
    let dir = tempfile::tempdir().unwrap();
    let out = |name: &str| dir.path().join(name).to_string_lossy().to_string();
    let (replayed, level, log) = (out("o.csv"), out("level.toml"), out("log.csv"));
    let logs: Vec<PathBuf> = files(".csv").into_iter().chain(files(".csv.gz")).collect();
    assert!(logs.len() >= 30, "the corpus is there: {}", logs.len());
    for f in &logs {
        let p = f.to_str().unwrap();
        for args in [
            vec!["evaluate", p],
            vec!["evaluate", p, "--motion-profile", "vehicle", "--json"],
            vec!["evaluate", p, "--offline"],
            vec!["replay", p, "-o", &replayed, "--with-status"],
            vec!["compare", p],
            vec!["allan", p],
            vec!["level", p, "-o", &level],
            vec!["calibrate", "accel", p],
            vec![
                "run", "--replay", p, "--speed", "0", "--no-tui", "--log", &log,
            ],
            vec![
                "tune",
                p,
                "--filter",
                "complementary",
                "--param",
                "k=0.01:0.2",
                "--sweeps",
                "1",
            ],
        ] {
            check(&args, f);
        }
    }
}

#[test]
fn every_hostile_profile_and_filter_config_is_refused_on_one_line() {
    let good = corpus().join("bom_crlf.csv");
    let good = good.to_str().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let replayed = dir.path().join("o.csv").to_string_lossy().to_string();
    for f in files(".toml") {
        let p = f.to_str().unwrap();
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        let flag = if name.starts_with("profile_") {
            "--calibration"
        } else {
            "--filter-config"
        };
        let runs = if name.starts_with("sensor_") {
            vec![vec![
                "simulate",
                "static",
                "--duration",
                "1",
                "--sensor",
                p,
                "-o",
                &replayed,
            ]]
        } else {
            vec![
                vec!["evaluate", good, flag, p],
                vec!["replay", good, "-o", &replayed, flag, p],
                vec!["run", "--replay", good, "--speed", "0", "--no-tui", flag, p],
            ]
        };
        for args in runs {
            let o = check(&args, &f);
            assert_eq!(o.code, 1, "{args:?} is refused\n{}{}", o.stdout, o.stderr);
            assert!(
                o.stderr.contains(&name),
                "{args:?} names the file: {}",
                o.stderr
            );
        }
        assert!(!Path::new(&replayed).exists(), "{name}: nothing written");
    }
}

/// The corpus is also a table of what happens (see its README): the rows a reader keeps, or the
/// error it gives, for the logs where that is the point.
#[test]
fn the_corpus_readme_table_holds_for_evaluate() {
    let expect: &[(&str, Result<&str, &str>)] = &[
        ("empty.csv", Err("empty file")),
        ("header_only.csv", Err("no data rows")),
        ("garbage.csv", Err("missing column `t_s`")),
        ("long_binary_header.csv", Err("missing column `t_s`")),
        ("binary_after_header.csv", Err("binary_after_header.csv:2:")),
        (
            "decimal_comma.csv",
            Err("decimal_comma.csv:302: row has 12 fields"),
        ),
        (
            "extra_field.csv",
            Err("extra_field.csv:302: row has 12 fields"),
        ),
        (
            "missing_field.csv",
            Err("missing_field.csv:302: row has 10 fields"),
        ),
        ("duplicate_column.csv", Err("`ax_m_s2` appears twice")),
        ("missing_column.csv", Err("missing column `gz_rad_s`")),
        (
            "not_a_number.csv",
            Err("not_a_number.csv:302: field `az_m_s2`"),
        ),
        (
            "partial_truth.csv",
            Err("partial_truth.csv:602: truth quaternion is only partly"),
        ),
        (
            "huge_truth.csv",
            Err("huge_truth.csv:602: truth quaternion"),
        ),
        ("only_sensor_columns.csv", Err("no truth columns")),
        ("bad_sidecar.csv", Err("bad_sidecar.json")),
        (
            "sidecar_wrong_shape.csv",
            Err("`movement_phases.index_ranges` must be"),
        ),
        (
            "sidecar_out_of_range.csv",
            Err("no row with truth to score"),
        ),
        ("damaged.csv.gz", Err("damaged.csv.gz:735:")),
        ("bom_crlf.csv", Ok("")),
        ("quoted_fields.csv", Ok("")),
        ("blank_lines.csv", Ok("")),
        (
            "nan_and_inf_values.csv",
            Ok("NaN/infinite sensor values skipped"),
        ),
        ("huge_values.csv", Ok("beyond any MEMS IMU's range")),
        ("subnormal_values.csv", Ok("")),
        (
            "time_backwards.csv",
            Ok("1 rows whose time stamp did not increase"),
        ),
        (
            "nan_first_stamp.csv",
            Ok("or is not a number skipped (first at line 2)"),
        ),
        (
            "corrupt_future_stamp.csv",
            Ok("corrupt_future_stamp.csv:303: the time resumes"),
        ),
        ("huge_stamp.csv", Ok("gap of 1.000e308 s")),
        ("gap_1h.csv", Ok("gap_1h.csv:302: gap of 3600.020 s")),
        (
            "every_row_twice.csv",
            Ok("700 rows whose time stamp did not increase"),
        ),
        (
            "cut_by_power_loss.csv.gz",
            Ok("the compressed log ends early"),
        ),
        ("not_gzip.csv.gz", Ok("")),
    ];
    for (name, want) in expect {
        let f = corpus().join(name);
        let o = check(&["evaluate", f.to_str().unwrap()], &f);
        match want {
            Err(says) => assert!(
                o.code == 1 && o.stderr.contains(says),
                "{name}: an error saying {says}\n{}",
                o.stderr
            ),
            Ok(says) => assert!(
                o.code == 0 && o.stderr.contains(says) && o.stdout.contains("Mean inclination"),
                "{name}: a score, and a note saying {says}\n{}{}",
                o.stdout,
                o.stderr
            ),
        }
    }
}

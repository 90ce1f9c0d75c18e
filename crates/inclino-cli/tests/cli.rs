//! The `inclino` command as a user sees it: outputs, exit codes, and messages on bad input.
mod common;
use common::csv_rows;
use std::path::PathBuf;

use assert_cmd::Command;

fn inclino() -> Command {
    Command::cargo_bin("inclino").expect("binary built")
}

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/broad")
        .join(name)
}

const HEADER: &str = "t_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2,qw,qx,qy,qz";

/// A small static log: level, truth identity, `n` rows at 100 Hz, with optional edits.
fn static_log(n: usize, edit: impl Fn(usize, f64) -> Option<String>) -> String {
    let mut s = format!("{HEADER}\n");
    for i in 0..n {
        let t = i as f64 * 0.01;
        match edit(i, t) {
            Some(row) => s += &row,
            None => s += &format!("{t},0,0,0,0,0,9.81,1,0,0,0"),
        }
        s.push('\n');
    }
    s
}

fn write_tmp(dir: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
    let p = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn demo_runs_on_the_built_in_trial() {
    let out = inclino()
        .arg("demo")
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8(out).unwrap();
    assert!(
        text.contains("k = 0.05") && text.contains("tau = 3 s"),
        "{text}"
    );
}

#[test]
fn evaluate_pins_the_seed_filter_on_the_vendored_trials() {
    let files = [
        "01_undisturbed_slow_rotation_A.csv.gz",
        "15_undisturbed_fast_translation_A.csv.gz",
        "24_disturbed_tapping_A.csv.gz",
    ];
    let out = inclino()
        .arg("evaluate")
        .args(files.iter().map(|f| data(f)))
        .args(["--filter", "complementary", "--json"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
    let per_file: Vec<f64> = v["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["inclination_rmse_deg"].as_f64().unwrap())
        .collect();
    // Regression values measured with the seed setting (k = 0.05 per step, exponential step,
    // alignment over 0.5 s); the same code scores 20.22° on all 14 dev trials, as the dataset
    // notes report for the seed filter. Tolerance: 0.5 % (CPU-independent f64 arithmetic).
    for (got, want) in per_file.iter().zip([2.7579, 58.9526, 4.1332]) {
        assert!((got - want).abs() < 0.005 * want, "{got} vs {want}");
    }
    let mean = v["mean_inclination_rmse_deg"].as_f64().unwrap();
    assert!((mean - per_file.iter().sum::<f64>() / 3.0).abs() < 1e-9);
}

#[test]
fn replay_writes_the_attitude_csv() {
    let dir = tempfile::tempdir().unwrap();
    let input = write_tmp(&dir, "s.csv", &static_log(300, |_, _| None));
    let out = dir.path().join("out.csv");
    inclino()
        .args(["replay"])
        .arg(&input)
        .arg("-o")
        .arg(&out)
        .assert()
        .success();
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t_s,qw,qx,qy,qz,roll_deg,pitch_deg"));
    assert_eq!(lines.count(), 300);
    // To stdout with `-o -`.
    let out = inclino()
        .args(["replay"])
        .arg(&input)
        .args(["-o", "-", "--filter", "complementary", "--tau", "2"])
        .assert()
        .success();
    let stdout = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    let last = csv_rows(&stdout).pop().unwrap();
    assert_eq!(last[0], 2.99);
    assert!((last[1] - 1.0).abs() < 1e-12 && last[5].abs() < 1e-9 && last[6].abs() < 1e-9);
}

#[test]
fn a_missing_column_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let input = write_tmp(
        &dir,
        "m.csv",
        "t_s,gx_rad_s,gy_rad_s,ax_m_s2,ay_m_s2,az_m_s2\n0,0,0,0,0,9.8\n",
    );
    let a = inclino()
        .arg("replay")
        .arg(&input)
        .args(["-o", "-"])
        .assert()
        .failure();
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    assert!(err.contains("missing column `gz_rad_s`"), "{err}");
    assert_eq!(err.lines().count(), 1, "one-line message: {err}");
}

#[test]
fn a_non_number_names_line_and_field_and_keeps_the_rows_before_it() {
    let dir = tempfile::tempdir().unwrap();
    let text = static_log(50, |i, t| {
        (i == 20).then(|| format!("{t},0,abc,0,0,0,9.81,1,0,0,0"))
    });
    let input = write_tmp(&dir, "bad.csv", &text);
    let out = dir.path().join("o.csv");
    let a = inclino()
        .arg("replay")
        .arg(&input)
        .arg("-o")
        .arg(&out)
        .assert()
        .failure();
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    assert!(
        err.contains("bad.csv:22") && err.contains("`gy_rad_s`") && err.contains("`abc`"),
        "{err}"
    );
    // Header + the 20 good rows before line 22 are on disk, beside the output that a complete
    // run would have written.
    let partial = dir.path().join("o.csv.partial");
    assert_eq!(
        std::fs::read_to_string(&partial).unwrap().lines().count(),
        21
    );
    assert!(err.contains("o.csv.partial"), "{err}");
    assert!(!out.exists());
}

#[test]
fn nan_rows_are_skipped_and_counted() {
    let dir = tempfile::tempdir().unwrap();
    let text = static_log(100, |i, t| {
        (i % 10 == 5).then(|| format!("{t},NaN,0,0,0,0,9.81,1,0,0,0"))
    });
    let input = write_tmp(&dir, "nan.csv", &text);
    let a = inclino()
        .arg("replay")
        .arg(&input)
        .args(["-o", "-"])
        .assert()
        .success();
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    assert!(
        err.contains("10 rows with NaN") && err.contains("line 7"),
        "{err}"
    );
    let stdout = String::from_utf8(a.get_output().stdout.clone()).unwrap();
    assert!(!stdout.contains("NaN"), "state never became NaN");
}

#[test]
fn time_going_backwards_and_gaps_are_reported_with_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let text = static_log(100, |i, t| match i {
        30 => Some("0.1,0,0,0,0,0,9.81,1,0,0,0".into()),
        60 => Some(format!("{},0,0,0,0,0,9.81,1,0,0,0", t + 5.0)),
        61..=99 => Some(format!("{},0,0,0,0,0,9.81,1,0,0,0", t + 5.0)),
        _ => None,
    });
    let input = write_tmp(&dir, "t.csv", &text);
    let a = inclino()
        .arg("replay")
        .arg(&input)
        .args(["-o", "-"])
        .assert()
        .success();
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    assert!(
        err.contains("1 rows whose time stamp did not increase") && err.contains("line 32"),
        "{err}"
    );
    assert!(
        err.contains("t.csv:62: gap of 5.010 s") && err.contains("re-aligned"),
        "{err}"
    );
}

#[test]
fn empty_and_header_only_files_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let empty = write_tmp(&dir, "e.csv", "");
    let a = inclino()
        .arg("replay")
        .arg(&empty)
        .args(["-o", "-"])
        .assert()
        .failure();
    assert!(String::from_utf8_lossy(&a.get_output().stderr).contains("empty file"));
    let header = write_tmp(&dir, "h.csv", &format!("{HEADER}\n"));
    let a = inclino()
        .arg("replay")
        .arg(&header)
        .args(["-o", "-"])
        .assert()
        .failure();
    assert!(String::from_utf8_lossy(&a.get_output().stderr).contains("no data rows"));
}

#[test]
fn unknown_filter_and_integrator_list_the_valid_ones() {
    let a = inclino()
        .args(["evaluate"])
        .arg(data("01_undisturbed_slow_rotation_A.csv.gz"))
        .args(["--filter", "kalmann"])
        .assert()
        .failure();
    let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
    assert!(
        err.contains("unknown filter `kalmann`") && err.contains("complementary"),
        "{err}"
    );
    let a = inclino()
        .args(["evaluate"])
        .arg(data("01_undisturbed_slow_rotation_A.csv.gz"))
        .args(["--integrator", "rk9"])
        .assert()
        .failure();
    let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
    assert!(err.contains("rectangle, trapezoid, exponential"), "{err}");
    let a = inclino()
        .args(["evaluate"])
        .arg(data("01_undisturbed_slow_rotation_A.csv.gz"))
        .args(["--filter", "complementary", "--tau=-1"])
        .assert()
        .failure();
    assert!(String::from_utf8_lossy(&a.get_output().stderr).contains("--tau must be a positive"));
}

#[test]
fn a_calibration_profile_is_applied_and_a_bad_one_refused() {
    let dir = tempfile::tempdir().unwrap();
    let profile =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../profiles/seed-kpi-2020.toml");
    // Raw seed-sensor output for a level, still device: U_a = K·[0,0,g] + U_a0, U_ω = U_ω0.
    let g = 9.81;
    let (ax, ay, az) = (-0.05 * g - 0.05, -0.01 * g + 0.11, 1.01 * g + 0.41);
    let text = static_log(200, |_, t| {
        Some(format!("{t},0.034,0.038,0.001,{ax},{ay},{az},1,0,0,0"))
    });
    let input = write_tmp(&dir, "raw.csv", &text);
    let a = inclino()
        .arg("replay")
        .arg(&input)
        .args(["-o", "-", "--calibration"])
        .arg(&profile)
        .assert()
        .success();
    let stdout = String::from_utf8(a.get_output().stdout.clone()).unwrap();
    let last = csv_rows(&stdout).pop().unwrap();
    assert!(
        last[5].abs() < 1e-9 && last[6].abs() < 1e-9,
        "level after calibration: {last:?}"
    );
    let bad = write_tmp(
        &dir,
        "bad.toml",
        "[accelerometer]\nscale = [[1,0,0],[0,1,0]]\noffset=[0,0,0]\n",
    );
    let a = inclino()
        .arg("replay")
        .arg(&input)
        .args(["-o", "-", "--calibration"])
        .arg(&bad)
        .assert()
        .failure();
    let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
    assert!(err.contains("bad.toml"), "{err}");
}

#[test]
fn coning_study_prints_every_algorithm_and_json_has_the_documented_keys() {
    let out = inclino()
        .args(["coning", "--json"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
    let algs = v["algorithms"].as_array().unwrap();
    assert_eq!(algs.len(), 22);
    for a in algs {
        for key in ["name", "order", "coefficient", "c4", "n4"] {
            assert!(a.get(key).is_some(), "{key} in {a}");
        }
    }
    let rv2 = algs.iter().find(|a| a["name"] == "rv2").unwrap();
    assert!((rv2["order"].as_f64().unwrap() - 4.0).abs() < 0.05);
    let dir = tempfile::tempdir().unwrap();
    let a = inclino()
        .args(["coning", "--algorithms", "rv1,rv2", "--plot"])
        .arg(dir.path())
        .assert()
        .success();
    assert!(String::from_utf8_lossy(&a.get_output().stdout).contains("| rv2 | 2 | 4.0000"));
    assert!(dir
        .path()
        .join("c_eff_vs_amplitude_rv2_family.svg")
        .exists());
}

#[test]
fn coning_drift_reports_the_final_error() {
    let a = inclino()
        .args([
            "coning",
            "drift",
            "--alg",
            "rv1",
            "--amplitude-deg",
            "1",
            "--freq-hz",
            "1",
            "--rate-hz",
            "100",
            "--duration",
            "10",
            "--json",
        ])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&a.get_output().stdout).unwrap();
    let e = v["error_rad"].as_array().unwrap();
    // rv1 drifts along the cone axis at ε = −(1/12) Ω sin²a (ΩT)²: over 10 s, ≈ −2.6e-6 rad on x.
    let om = 2.0 * std::f64::consts::PI;
    let want = -1.0 / 12.0 * om * 1f64.to_radians().sin().powi(2) * (om / 100.0).powi(2) * 10.0;
    let x = e[0].as_f64().unwrap();
    assert!((x - want).abs() < 0.02 * want.abs(), "{x} vs {want}");
    assert!(v["orthogonality_error"].as_f64().unwrap() < 1e-14);
    // Without normalisation the Euler DCM grows.
    let a = inclino()
        .args([
            "coning",
            "drift",
            "--alg",
            "eul",
            "--amplitude-deg",
            "10",
            "--freq-hz",
            "1",
            "--rate-hz",
            "100",
            "--duration",
            "10",
            "--no-normalise",
            "--json",
        ])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&a.get_output().stdout).unwrap();
    assert!(v["orthogonality_error"].as_f64().unwrap() > 1e-4);
}

#[test]
fn coning_refuses_bad_input() {
    let run = |args: &[&str]| {
        let a = inclino()
            .args(["coning", "drift"])
            .args(args)
            .assert()
            .failure();
        String::from_utf8_lossy(&a.get_output().stderr).to_string()
    };
    let base = ["--freq-hz", "1", "--rate-hz", "100", "--duration", "1"];
    let e = run(&[&["--alg", "rv9", "--amplitude-deg", "1"][..], &base[..]].concat());
    assert!(
        e.contains("unknown algorithm `rv9`") && e.contains("rv2x4") && e.contains("qrk4"),
        "{e}"
    );
    let e = run(&[&["--alg", "rv2", "--amplitude-deg", "90"][..], &base[..]].concat());
    assert!(e.contains("between 0 and 90"), "{e}");
    let e = run(&[
        "--alg",
        "rv2",
        "--amplitude-deg",
        "1",
        "--freq-hz",
        "1",
        "--rate-hz",
        "0",
        "--duration",
        "1",
    ]);
    assert!(e.contains("--rate-hz must be a positive number"), "{e}");
    let e = run(&[
        "--alg",
        "rv2",
        "--amplitude-deg",
        "1",
        "--freq-hz",
        "1",
        "--rate-hz",
        "-5",
        "--duration",
        "1",
    ]);
    assert!(e.contains("--rate-hz must be a positive number"), "{e}");
    let e = run(&[
        "--alg",
        "rv2",
        "--amplitude-deg",
        "1",
        "--freq-hz",
        "1",
        "--rate-hz",
        "nan",
        "--duration",
        "1",
    ]);
    assert!(e.contains("--rate-hz") && e.contains("finite"), "{e}");
}

fn json_of(a: &assert_cmd::assert::Assert) -> serde_json::Value {
    serde_json::from_slice(&a.get_output().stdout).expect("JSON on stdout")
}

#[test]
fn simulate_writes_a_log_that_evaluate_and_allan_read() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("drive.csv.gz");
    inclino()
        .args([
            "simulate",
            "vehicle-gentle",
            "--duration",
            "120",
            "--seed",
            "5",
            "-o",
        ])
        .arg(&out)
        .assert()
        .success();
    let side: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("drive.json")).unwrap())
            .unwrap();
    assert_eq!(side["scenario"], "vehicle-gentle");
    assert_eq!(side["units"], "si");
    assert!(side["drawn_errors"]["gyro_bias_rad_s"].is_array());
    let v = json_of(
        &inclino()
            .arg("evaluate")
            .arg(&out)
            .args(["--json"])
            .assert()
            .success(),
    );
    assert!(v["mean_inclination_rmse_deg"].as_f64().unwrap().is_finite());
    // Same seed, same bytes.
    let again = dir.path().join("again.csv.gz");
    inclino()
        .args([
            "simulate",
            "vehicle-gentle",
            "--duration",
            "120",
            "--seed",
            "5",
            "-o",
        ])
        .arg(&again)
        .assert()
        .success();
    assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(&again).unwrap());
    // A static log for allan.
    let st = dir.path().join("static.csv");
    inclino()
        .args(["simulate", "static", "--duration", "300", "-o"])
        .arg(&st)
        .assert()
        .success();
    let v = json_of(
        &inclino()
            .arg("allan")
            .arg(&st)
            .arg("--json")
            .assert()
            .success(),
    );
    let gx = v["axes"][0]["noise_density_deg_s_rt_hz"].as_f64().unwrap();
    assert!((gx / 0.005 - 1.0).abs() < 0.15, "{gx}");
}

#[test]
fn positions_sidecar_lists_the_poses_and_calibration_truth_gives_raw_columns() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pos.csv");
    let profile =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../profiles/seed-kpi-2020.toml");
    inclino()
        .args([
            "simulate",
            "positions",
            "--poses",
            "six",
            "--calibration-truth",
        ])
        .arg(&profile)
        .arg("-o")
        .arg(&out)
        .assert()
        .success();
    let side: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("pos.json")).unwrap())
            .unwrap();
    let poses = side["trajectory"]["poses"].as_array().unwrap();
    assert_eq!(poses.len(), 6);
    assert_eq!(poses[0]["up_body"][0].as_f64().unwrap().round(), 1.0);
    assert!(poses[0]["index_range"].is_array());
    assert_eq!(side["units"], "raw");
    assert_eq!(
        side["calibration_truth"]["accelerometer"]["offset"][2],
        0.41
    );
    let header = std::fs::read_to_string(&out)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string();
    assert!(
        header.starts_with("t_s,gx_raw,gy_raw,gz_raw,ax_raw"),
        "{header}"
    );
    // Through eqs (1)-(2) the first pose (X up) reads back about +g on X.
    let a = inclino()
        .arg("replay")
        .arg(&out)
        .args(["-o", "-", "--calibration"])
        .arg(&profile)
        .assert()
        .success();
    let stdout = String::from_utf8(a.get_output().stdout.clone()).unwrap();
    let row = csv_rows(&stdout).swap_remove(299);
    assert!(
        (row[6] + 90.0).abs() < 1.0,
        "pitch with X up is −90° in our convention: {row:?}"
    );
}

#[test]
fn experiments_print_json_with_units_in_the_keys() {
    let v = json_of(
        &inclino()
            .args(["experiment", "static", "--duration", "120", "--json"])
            .assert()
            .success(),
    );
    let f = &v["filters"][0];
    for k in [
        "pitch_drift_deg",
        "roll_drift_rate_deg_s",
        "pitch_drift_ci95_deg",
        "pitch_mean_error_deg",
    ] {
        assert!(f[k].as_f64().is_some(), "{k}");
    }
    let v = json_of(
        &inclino()
            .args(["experiment", "vehicle", "--duration", "90", "--json"])
            .assert()
            .success(),
    );
    let names: Vec<&str> = v["filters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["filter"].as_str().unwrap())
        .collect();
    assert!(
        names.contains(&"accel-only") && names.iter().any(|n| n.starts_with("seed")),
        "{names:?}"
    );
    assert!(v["filters"][0]["pitch_rmse_deg"].as_f64().unwrap() > 0.0);
    // Any filter setting can be added as a row.
    let v = json_of(
        &inclino()
            .args(["experiment", "vehicle", "--duration", "60", "--json"])
            .args(["--filter", "kalman", "--param", "rejection=0.3"])
            .assert()
            .success(),
    );
    assert!(
        v["filters"]
            .as_array()
            .unwrap()
            .iter()
            .any(|f| f["filter"] == "kalman rejection=0.3"),
        "{v}"
    );
}

#[test]
fn simulator_refuses_bad_input() {
    let err = |args: &[&str]| {
        let a = inclino().args(args).assert().failure();
        String::from_utf8_lossy(&a.get_output().stderr).to_string()
    };
    let e = err(&["simulate", "static", "--mount-deg", "1", "-o", "/tmp/x.csv"]);
    assert!(e.contains("--mount-deg") && e.contains("ROLL,PITCH"), "{e}");
    let e = err(&[
        "simulate",
        "static",
        "--mount-deg",
        "1,95",
        "-o",
        "/tmp/x.csv",
    ]);
    assert!(e.contains("--mount-deg") && e.contains("90"), "{e}");
    let e = err(&["simulate", "boat", "-o", "/tmp/x.csv"]);
    assert!(
        e.contains("unknown scenario `boat`") && e.contains("turntable"),
        "{e}"
    );
    let e = err(&["simulate", "static", "--duration", "-5", "-o", "/tmp/x.csv"]);
    assert!(e.contains("--duration must be a positive"), "{e}");
    let e = err(&["simulate", "static", "--rate", "0", "-o", "/tmp/x.csv"]);
    assert!(e.contains("--rate must be a positive"), "{e}");
    let dir = tempfile::tempdir().unwrap();
    let bad = write_tmp(
        &dir,
        "s.toml",
        &std::fs::read_to_string(
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../profiles/sensor-mpu6050.toml"),
        )
        .unwrap()
        .replace("full_scale_deg_s = 250.0", "full_scale_deg_s = 300.0"),
    );
    let e = err(&[
        "simulate",
        "static",
        "--sensor",
        bad.to_str().unwrap(),
        "-o",
        "/tmp/x.csv",
    ]);
    assert!(
        e.contains("s.toml") && e.contains("gyroscope.full_scale_deg_s"),
        "{e}"
    );
    let e = err(&["experiment", "vehicle", "--variant", "tank"]);
    assert!(e.contains("valid variants"), "{e}");
}

/// The vendored real drive (comma2k19, a car on a highway, the log starting at speed): every
/// filter pinned, and the vehicle profile with and without the car's CAN speed.
#[test]
fn every_filter_is_pinned_on_the_vendored_real_drive() {
    let drive = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/vehicle/comma2k19_rav4_highway_60s.csv.gz");
    let v = json_of(
        &inclino()
            .arg("compare")
            .arg(&drive)
            .arg("--json")
            .assert()
            .success(),
    );
    // `compare` feeds the log's CAN speed to the filters that take one (default, vehicle).
    let pins = [
        ("vehicle", 0.6657),
        ("default", 0.9083),
        ("default:offline", 0.6173),
        ("madgwick", 2.6875),
        ("mahony", 2.6855),
        ("kalman", 3.4123),
        ("complementary", 3.4717),
        ("accel-only", 5.3467),
    ];
    for (filter, want) in pins {
        let got = v["files"][0]["inclination_rmse_deg"][filter]
            .as_f64()
            .unwrap();
        assert!(
            (got - want).abs() <= 0.01 * want,
            "{filter}: {got} vs {want}"
        );
    }
    // Without a speed, switched on at 8 m/s: the speed comes from the turns and the road's
    // crests; the vehicle profile still beats every free-platform filter.
    let v = json_of(
        &inclino()
            .arg("evaluate")
            .arg(&drive)
            .args(["--motion-profile", "vehicle", "--no-speed", "--json"])
            .assert()
            .success(),
    );
    let got = v["files"][0]["inclination_rmse_deg"].as_f64().unwrap();
    assert!(
        (got - 1.2352).abs() <= 0.01 * 1.2352,
        "vehicle without speed: {got}"
    );
}

/// The vehicle profile's 1σ is honest on the real drive: roll and pitch errors within the reported
/// 2σ for at least 90 % of the scored samples (from 10 s), with and without the CAN speed; and
/// without a speed, on a highway with hardly a turn, it says it is still initialising.
#[test]
fn the_vehicle_profiles_sigma_is_honest_on_the_real_drive() {
    use inclino_core::angles::EulerZyx;
    let drive = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/vehicle/comma2k19_rav4_highway_60s.csv.gz");
    let truth: Vec<_> = inclino_io::LogReader::open(&drive)
        .unwrap()
        .map(|r| r.unwrap())
        .collect();
    let dir = tempfile::tempdir().unwrap();
    for speed in [true, false] {
        let out = dir.path().join("out.csv");
        let mut cmd = inclino();
        cmd.arg("replay")
            .arg(&drive)
            .args(["--motion-profile", "vehicle", "--with-status", "-o"])
            .arg(&out);
        if !speed {
            cmd.arg("--no-speed");
        }
        cmd.assert().success();
        let text = std::fs::read_to_string(&out).unwrap();
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
        let (roll, pitch, sr, sp, init) = (
            col("roll_deg"),
            col("pitch_deg"),
            col("roll_sigma_deg"),
            col("pitch_sigma_deg"),
            col("initialising"),
        );
        let rows = csv_rows(&text);
        assert_eq!(rows.len(), truth.len());
        let (mut within, mut scored, mut initialising) = (0, 0, 0);
        for (row, rec) in rows.iter().zip(&truth) {
            if rec.t_s < 10.0 {
                continue;
            }
            let t = EulerZyx::from_quaternion(&rec.truth.unwrap());
            let dr = (row[roll] - t.roll_rad.to_degrees()).abs();
            let dp = (row[pitch] - t.pitch_rad.to_degrees()).abs();
            scored += 1;
            within += usize::from(dr <= 2.0 * row[sr] && dp <= 2.0 * row[sp]);
            initialising += usize::from(row[init] > 0.5);
        }
        let share = within as f64 / scored as f64;
        assert!(share >= 0.9, "speed {speed}: {share} within 2σ");
        if speed {
            assert_eq!(initialising, 0, "initialising with the CAN speed");
        } else {
            assert_eq!(
                initialising, scored,
                "the speed is never known without a speed here"
            );
        }
    }
}

/// Each filter's behaviour pinned on the vendored BROAD trials: inclination RMSE measured with
/// the shipped defaults (one parameter set for every file), tolerance 1 % (f64 arithmetic is the
/// same on every x86-64 / aarch64 machine; the slack covers libm differences).
#[test]
fn every_filter_is_pinned_on_the_vendored_trials() {
    let files = [
        "01_undisturbed_slow_rotation_A.csv.gz",
        "15_undisturbed_fast_translation_A.csv.gz",
        "24_disturbed_tapping_A.csv.gz",
    ];
    let out = inclino()
        .arg("compare")
        .args(files.iter().map(|f| data(f)))
        .args([
            "--filters",
            "default,default:offline,madgwick,mahony,kalman,vehicle",
            "--json",
        ])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
    let pins: [(&str, [f64; 3]); 6] = [
        ("default", [0.6093, 0.4625, 0.4601]),
        ("default:offline", [0.4482, 0.3883, 0.3071]),
        ("madgwick", [0.7223, 3.2661, 1.306]),
        ("mahony", [0.5948, 6.9934, 0.8693]),
        ("kalman", [0.784, 0.5748, 0.6409]),
        // Hand-held motion breaks the vehicle constraint: pinned, not recommended.
        ("vehicle", [0.9454, 13.076, 0.8553]),
    ];
    for (filter, want) in pins {
        for (i, w) in want.iter().enumerate() {
            let got = v["files"][i]["inclination_rmse_deg"][filter]
                .as_f64()
                .unwrap();
            assert!(
                (got - w).abs() <= 0.01 * w,
                "{filter} on {}: {got} vs {w}",
                files[i]
            );
        }
    }
}

#[test]
fn replay_with_status_appends_the_health_columns() {
    let a = inclino()
        .arg("replay")
        .arg(data("24_disturbed_tapping_A.csv.gz"))
        .args(["--filter", "default", "--with-status", "-o", "-"])
        .assert()
        .success();
    let text = String::from_utf8(a.get_output().stdout.clone()).unwrap();
    assert_eq!(
        text.lines().next(),
        Some("t_s,qw,qx,qy,qz,roll_deg,pitch_deg,initialising,at_rest,accel_rejected,accel_weight,roll_sigma_deg,pitch_sigma_deg")
    );
    let rows = csv_rows(&text);
    // The trial starts at rest: the filter says so after its rest window, and its 1σ is finite.
    assert_eq!(rows[2000][8], 1.0, "at rest at t = 7 s");
    assert!(rows
        .iter()
        .skip(1000)
        .all(|r| r[11].is_finite() && r[11] > 0.0 && r[11] < 10.0));
    assert!(rows.iter().any(|r| r[8] == 0.0), "in motion somewhere");
}

#[test]
fn saturated_accelerometer_samples_are_flagged() {
    let dir = tempfile::tempdir().unwrap();
    let text = static_log(600, |i, t| {
        (300..320)
            .contains(&i)
            .then(|| format!("{t},0,0,0,19.6,0,9.81,1,0,0,0"))
    });
    let input = write_tmp(&dir, "sat.csv", &text);
    let a = inclino()
        .arg("replay")
        .arg(&input)
        .args([
            "--filter",
            "default",
            "--param",
            "accel_saturation_m_s2=19.6",
            "--with-status",
            "-o",
            "-",
        ])
        .assert()
        .success();
    let text = String::from_utf8(a.get_output().stdout.clone()).unwrap();
    let rows = csv_rows(&text);
    assert!(
        rows[305][9] == 1.0 && rows[305][10] == 0.0,
        "flagged and not used: {:?}",
        rows[305]
    );
    assert!(rows[400][9] == 0.0);
    // Not used: the tilt did not move towards the 63° the saturated samples suggest.
    assert!(
        rows[330][5].abs() < 0.01 && rows[330][6].abs() < 0.01,
        "{:?}",
        rows[330]
    );
}

#[test]
fn nan_and_long_gaps_never_leave_any_filter_nan() {
    let dir = tempfile::tempdir().unwrap();
    let text = static_log(400, |i, t| match i {
        100..=110 => Some(format!("{t},NaN,0,inf,0,NaN,9.81,1,0,0,0")),
        200..=399 => Some(format!("{},0.01,0,0,0,1,9.7,1,0,0,0", t + 10.0)),
        _ => None,
    });
    let input = write_tmp(&dir, "holes.csv", &text);
    for f in [
        "default",
        "complementary",
        "madgwick",
        "mahony",
        "kalman",
        "accel-only",
        "gyro-only",
    ] {
        for offline in [false, true] {
            let mut cmd = inclino();
            cmd.arg("replay")
                .arg(&input)
                .args(["--filter", f, "-o", "-"]);
            if offline {
                cmd.arg("--offline");
            }
            let a = cmd.assert().success();
            let text = String::from_utf8(a.get_output().stdout.clone()).unwrap();
            assert!(
                !text.to_lowercase().contains("nan"),
                "{f} offline={offline}"
            );
            assert_eq!(text.lines().count(), 401, "{f}: one row per input row");
        }
    }
}

#[test]
fn on_the_simulated_drive_the_vehicle_profile_meets_the_target_and_the_speed_input_improves_it() {
    let a = inclino()
        .args(["experiment", "vehicle", "--json"])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&a.get_output().stdout).unwrap();
    let row = |name: &str| {
        v["filters"]
            .as_array()
            .unwrap()
            .iter()
            .find(|f| f["filter"] == name)
            .cloned()
            .unwrap_or_else(|| panic!("no row `{name}`"))
    };
    let get = |r: &serde_json::Value, k: &str| r[k].as_f64().unwrap();
    let vehicle = row("default (vehicle profile)");
    let general = row("default (general profile)");
    // The target of the issue: pitch and roll RMSE ≤ 0.3°, max ≤ 1°, without any speed input;
    // the general profile cannot tell a turn from a tilt (several degrees).
    for k in ["pitch_rmse_deg", "roll_rmse_deg"] {
        assert!(get(&vehicle, k) <= 0.3, "{k} {}", get(&vehicle, k));
        assert!(get(&vehicle, k) < 0.2 * get(&general, k), "{k}");
    }
    for k in ["pitch_max_deg", "roll_max_deg"] {
        assert!(get(&vehicle, k) <= 1.0, "{k} {}", get(&vehicle, k));
    }
    // With the drive's speed as input, both profiles do better than without.
    for (profile, without) in [("vehicle", &vehicle), ("general", &general)] {
        let with = row(&format!("default ({profile} profile) + speed input"));
        for k in ["inclination_rmse_deg", "pitch_max_deg", "roll_max_deg"] {
            assert!(get(&with, k) < get(without, k), "{profile} {k}");
        }
        for k in ["pitch_rmse_deg", "roll_rmse_deg"] {
            assert!(get(&with, k) <= 0.3, "{profile} {k} with speed");
        }
    }
}

#[test]
fn the_motion_profile_chooses_what_default_runs() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("drive.csv");
    inclino()
        .args(["simulate", "vehicle", "--duration", "60", "-o"])
        .arg(&log)
        .assert()
        .success();
    let replay = |args: &[&str]| {
        let a = inclino()
            .arg("replay")
            .arg(&log)
            .args(["--no-speed", "-o", "-"])
            .args(args)
            .assert()
            .success();
        String::from_utf8(a.get_output().stdout.clone()).unwrap()
    };
    let vehicle = replay(&["--filter", "vehicle"]);
    assert_eq!(replay(&["--motion-profile", "vehicle"]), vehicle);
    let cfg = dir.path().join("car.toml");
    std::fs::write(&cfg, "filter = \"default\"\nmotion_profile = \"vehicle\"\n").unwrap();
    assert_eq!(replay(&["--filter-config", cfg.to_str().unwrap()]), vehicle);
    assert_eq!(
        replay(&["--motion-profile", "general"]),
        replay(&["--filter", "default"])
    );
    assert_ne!(replay(&[]), vehicle);
    let err = |args: &[&str]| {
        let a = inclino()
            .arg("replay")
            .arg(&log)
            .args(["-o", "-"])
            .args(args)
            .assert()
            .failure();
        String::from_utf8_lossy(&a.get_output().stderr).to_string()
    };
    let e = err(&["--filter", "madgwick", "--motion-profile", "vehicle"]);
    assert!(
        e.contains("--motion-profile") && e.contains("madgwick"),
        "{e}"
    );
    let e = err(&["--motion-profile", "boat"]);
    assert!(e.contains("general") && e.contains("vehicle"), "{e}");
}

#[test]
fn calibrate_round_trip_then_the_static_test_reads_the_table_tilt() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    let seed_profile =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../profiles/seed-kpi-2020.toml");
    inclino()
        .args([
            "simulate",
            "positions",
            "--poses",
            "12",
            "--seed",
            "3",
            "--calibration-truth",
        ])
        .arg(&seed_profile)
        .arg("-o")
        .arg(p("pos.csv"))
        .assert()
        .success();
    let mut runs = Vec::new();
    for (i, (axis, rate)) in [
        ("x", "90"),
        ("x", "-90"),
        ("y", "90"),
        ("y", "-90"),
        ("z", "90"),
        ("z", "-45"),
    ]
    .iter()
    .enumerate()
    {
        let f = p(&format!("tt{i}.csv"));
        inclino()
            .args([
                "simulate",
                "turntable",
                "--axis",
                axis,
                "--rate-deg-s",
                rate,
                "--duration",
                "25",
                "--seed",
                &format!("{}", 20 + i),
                "--calibration-truth",
            ])
            .arg(&seed_profile)
            .arg("-o")
            .arg(&f)
            .assert()
            .success();
        runs.push(format!("{}:{axis}:{rate}", f.display()));
    }
    let mut cmd = inclino();
    cmd.args(["calibrate", "all", "--accel"])
        .arg(p("pos.csv"))
        .arg("--poses")
        .arg(p("pos.json"));
    for r in &runs {
        cmd.args(["--turntable", r]);
    }
    cmd.arg("-o").arg(p("rec.toml")).arg("--json");
    let v = json_of(&cmd.assert().success());
    let k = &v["profile"]["accelerometer"]["scale"];
    assert!((k[0][1].as_f64().unwrap() - 1.01).abs() < 0.002, "K01 {k}");
    assert!((k[1][0].as_f64().unwrap() + 0.99).abs() < 0.002, "K10 {k}");
    let r = &v["profile"]["gyroscope"]["scale"];
    assert!((r[0][0].as_f64().unwrap() - 58.159).abs() < 0.06, "R00 {r}");
    assert!((v["profile"]["gyroscope"]["offset"][0].as_f64().unwrap() - 0.034).abs() < 0.01);
    // The profile loads and the static test with it reads the table's tilt within 0.05°.
    let st = json_of(
        &inclino()
            .args([
                "experiment",
                "static",
                "--duration",
                "120",
                "--sensor",
                "mpu6050",
                "--json",
                "--calibration-truth",
            ])
            .arg(&seed_profile)
            .arg("--calibration")
            .arg(p("rec.toml"))
            .assert()
            .success(),
    );
    let d = &st["filters"][1];
    assert!(
        d["pitch_mean_error_deg"].as_f64().unwrap().abs() < 0.05
            && d["roll_mean_error_deg"].as_f64().unwrap().abs() < 0.05,
        "{d}"
    );
    // Uncalibrated (identity): the raw °/s gyro and the swapped accelerometer axes ruin it.
    let st = json_of(
        &inclino()
            .args([
                "experiment",
                "static",
                "--duration",
                "120",
                "--sensor",
                "mpu6050",
                "--json",
                "--calibration-truth",
            ])
            .arg(&seed_profile)
            .assert()
            .success(),
    );
    assert!(
        st["filters"][1]["pitch_mean_error_deg"]
            .as_f64()
            .unwrap()
            .abs()
            > 1.0
    );
}

#[test]
fn calibrate_refuses_data_that_cannot_determine_the_answer() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    let err = |cmd: &mut Command| {
        String::from_utf8_lossy(&cmd.assert().failure().get_output().stderr).to_string()
    };
    // Too few poses without known poses.
    inclino()
        .args(["simulate", "positions", "--poses", "4", "-o"])
        .arg(p("few.csv"))
        .assert()
        .success();
    let e = err(inclino().args(["calibrate", "accel"]).arg(p("few.csv")));
    assert!(e.contains("at least 9"), "{e}");
    // Poses all on one hemisphere (the same Z-up pose listed for each interval).
    std::fs::write(p("ups.json"), "[[0,0,1],[0.1,0,1],[0,0.1,1],[0.1,0.1,1]]").unwrap();
    let e = err(inclino()
        .args(["calibrate", "accel"])
        .arg(p("few.csv"))
        .arg("--poses")
        .arg(p("ups.json")));
    assert!(
        e.contains("record at least 6") || e.contains("Z down"),
        "{e}"
    );
    // A file with no static interval at all: a long coning motion.
    inclino()
        .args(["simulate", "coning", "--duration", "20", "-o"])
        .arg(p("cone.csv"))
        .assert()
        .success();
    let e = err(inclino().args(["calibrate", "accel"]).arg(p("cone.csv")));
    assert!(
        e.contains("no static interval") || e.contains("poses"),
        "{e}"
    );
    // A turntable run that is not at a constant rate (coning is anything but).
    let e = err(inclino()
        .args(["calibrate", "gyro", "--turntable"])
        .arg(format!("{}:z:90", p("cone.csv").display())));
    assert!(
        e.contains("not constant") || e.contains("no steady") || e.contains("constant rate"),
        "{e}"
    );
    let e = err(inclino().args(["calibrate", "gyro", "--turntable", "x.csv:w:90"]));
    assert!(e.contains("axis `w`"), "{e}");
}

mod instrument {
    use super::*;
    use inclino_io::firmata::fake::{run_fake_board, FakeBoard, FakeLog};
    use inclino_mpu6050::{to_si, Config, RawSample};
    use serialport::SerialPort;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::{Arc, Mutex};
    use std::time::{Duration, Instant};

    struct Fake {
        path: String,
        stop: Arc<AtomicBool>,
        log: Arc<Mutex<FakeLog>>,
        thread: Option<std::thread::JoinHandle<std::io::Result<()>>>,
        _slave: serialport::TTYPort,
    }

    impl Drop for Fake {
        fn drop(&mut self) {
            self.stop.store(true, Ordering::Relaxed);
            if let Some(t) = self.thread.take() {
                let _ = t.join();
            }
        }
    }

    /// A fake StandardFirmata board on a pty, playing a slow tilt: pitch 10° sin(0.5 t).
    fn fake(who_am_i: Option<u8>, not_firmata: bool) -> Fake {
        let (mut master, slave) = serialport::TTYPort::pair().expect("pty pair");
        master.set_timeout(Duration::from_millis(2)).unwrap();
        let path = slave.name().expect("pty name");
        let stop = Arc::new(AtomicBool::new(false));
        let log = Arc::new(Mutex::new(FakeLog::default()));
        let sample = Box::new(|n: u64| {
            let t = n as f64 * 0.01;
            let pitch = 10f64.to_radians() * (0.5 * t).sin();
            let g = 16384.0;
            let rate = 10f64.to_radians() * 0.5 * (0.5 * t).cos();
            RawSample {
                accel: [
                    (-pitch.sin() * g).round() as i16,
                    0,
                    (pitch.cos() * g).round() as i16,
                ],
                temperature: 0,
                gyro: [0, (rate.to_degrees() * 131.0).round() as i16, 0],
            }
            .to_bytes()
        });
        let (s, l) = (stop.clone(), log.clone());
        let thread = std::thread::spawn(move || {
            run_fake_board(
                master,
                FakeBoard {
                    who_am_i,
                    not_firmata,
                    sample,
                },
                s,
                l,
            )
        });
        Fake {
            path,
            stop,
            log,
            thread: Some(thread),
            _slave: slave,
        }
    }

    #[test]
    fn run_on_a_fake_standard_firmata_logs_every_sample_and_drives_the_servos() {
        let f = fake(Some(0x68), false);
        let dir = tempfile::tempdir().unwrap();
        let log_path = dir.path().join("run.csv");
        let out = inclino()
            .args([
                "run",
                "--port",
                &f.path,
                "--no-tui",
                "--duration",
                "5",
                "--log",
            ])
            .arg(&log_path)
            .timeout(Duration::from_secs(40))
            .assert()
            .success();
        let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
        let text = std::fs::read_to_string(&log_path).unwrap();
        let rows = csv_rows(&text);
        assert!(rows.len() >= 495, "{} rows; {err}", rows.len());
        // Device time: 100 samples per second at the 10 ms interval.
        let span = rows.last().unwrap()[0] - rows[0][0];
        let rate = (rows.len() - 1) as f64 / span;
        assert!(rate >= 95.0, "rate {rate}");
        // The logged sensor values are exactly the played-back bursts after conversion.
        let fl = f.log.lock().unwrap().clone();
        let cfg = Config::default();
        for (row, burst) in rows.iter().zip(&fl.bursts) {
            let s = to_si(&RawSample::from_bytes(burst), &cfg);
            assert_eq!(row[1], s.gyro_rad_s[0]);
            assert_eq!(row[5], s.accel_m_s2[1]);
            assert_eq!(row[6], s.accel_m_s2[2]);
        }
        // Servos: both attached, pitch pulses follow the logged pitch within 1° of dial angle.
        assert!(
            fl.servo_writes.iter().any(|w| w.0 == 9) && fl.servo_writes.iter().any(|w| w.0 == 10)
        );
        let last_pitch_us = fl.servo_writes.iter().rev().find(|w| w.0 == 9).unwrap().1 as f64;
        let last_pitch_deg = rows.last().unwrap()[13];
        let dial = inclino_core::servo_dial::DialParams {
            scale: 1.5,
            ..Default::default()
        };
        assert!(
            (dial.pointer_of_pulse(last_pitch_us) - dial.pointer_deg(last_pitch_deg)).abs()
                <= 1.0 + dial.dead_band_deg,
            "{last_pitch_us} µs vs pitch {last_pitch_deg}"
        );
        assert!(err.contains("latency"), "{err}");
    }

    #[test]
    fn no_mpu6050_and_not_firmata_are_reported_within_5_s() {
        let f = fake(None, false);
        let t = Instant::now();
        let a = inclino()
            .args(["run", "--port", &f.path, "--no-tui", "--duration", "1"])
            .timeout(Duration::from_secs(20))
            .assert()
            .failure();
        assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
        let e = String::from_utf8_lossy(&a.get_output().stderr).to_string();
        assert!(
            e.contains("no MPU6050 at 0x68 — check SDA→A4, SCL→A5, 3.3 V"),
            "{e}"
        );
        drop(f);
        let f = fake(Some(0x68), true);
        let t = Instant::now();
        let a = inclino()
            .args(["run", "--port", &f.path, "--no-tui", "--duration", "1"])
            .timeout(Duration::from_secs(20))
            .assert()
            .failure();
        assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
        let e = String::from_utf8_lossy(&a.get_output().stderr).to_string();
        assert!(e.contains("StandardFirmata"), "{e}");
    }

    #[test]
    fn run_on_the_simulated_drive_logs_a_replayable_file() {
        let dir = tempfile::tempdir().unwrap();
        let log_path = dir.path().join("sim.csv");
        inclino()
            .args([
                "run",
                "--speed",
                "0",
                "--duration",
                "60",
                "--no-tui",
                "--log",
            ])
            .arg(&log_path)
            .assert()
            .success();
        let v = json_of(
            &inclino()
                .arg("evaluate")
                .arg(&log_path)
                .arg("--json")
                .assert()
                .success(),
        );
        assert!(v["mean_inclination_rmse_deg"].as_f64().unwrap() < 0.5);
        let a = inclino()
            .args(["dial-face", "--axis", "roll", "-o"])
            .arg(dir.path().join("f.svg"))
            .assert()
            .success();
        drop(a);
        assert!(std::fs::read_to_string(dir.path().join("f.svg"))
            .unwrap()
            .contains("ROLL"));
    }
}

/// Ctrl-C, SIGTERM (a system shutting down) and SIGHUP (the terminal gone) all close the log
/// cleanly (SIGTERM and SIGHUP once killed the process with the last 0.3 s unwritten and the
/// gzip stream unfinished).
#[test]
fn ctrl_c_sigterm_and_sighup_flush_and_close_the_log() {
    for signal in ["-INT", "-TERM", "-HUP"] {
        closes_the_log_on(signal);
    }
}

fn closes_the_log_on(signal: &str) {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("run.csv.gz");
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("inclino"))
        .args(["run", "--no-tui", "--log"])
        .arg(&log)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(2500));
    let ok = std::process::Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
    let status = child.wait().unwrap();
    assert!(status.success(), "{signal}: exit status {status:?}");
    // A gzip stream that was finished properly reads back to the end, every row complete.
    let rows: Vec<_> = inclino_io::LogReader::open(&log)
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    assert!(rows.len() > 100, "{} rows", rows.len());
}

/// `--pwm-chip`: the dials' pulses go to Linux PWM sysfs channels (a fake chip folder here:
/// the files the kernel provides for an exported channel).
#[test]
fn run_drives_the_servos_through_pwm_sysfs() {
    let chip = tempfile::tempdir().unwrap();
    std::fs::write(chip.path().join("npwm"), "2\n").unwrap();
    std::fs::write(chip.path().join("export"), "").unwrap();
    for c in ["pwm0", "pwm1"] {
        let p = chip.path().join(c);
        std::fs::create_dir(&p).unwrap();
        for f in ["period", "duty_cycle", "enable"] {
            std::fs::write(p.join(f), "0").unwrap();
        }
    }
    // 20 s of the simulated drive, as fast as possible: it ends on the +60° climb.
    inclino()
        .args([
            "run",
            "--sim",
            "vehicle",
            "--duration",
            "20",
            "--speed",
            "0",
            "--no-tui",
        ])
        .arg("--pwm-chip")
        .arg(chip.path())
        .assert()
        .success();
    let read = |c: &str, f: &str| std::fs::read_to_string(chip.path().join(c).join(f)).unwrap();
    assert_eq!(read("pwm0", "period"), "20000000");
    let pitch_ns: u64 = read("pwm0", "duty_cycle").parse().unwrap();
    let roll_ns: u64 = read("pwm1", "duty_cycle").parse().unwrap();
    // Pitch +60° is the end of the dial (2400 µs); roll +26.7° is 130° of travel (1885 µs).
    assert!(
        (2_380_000..=2_400_000).contains(&pitch_ns),
        "pitch pulse {pitch_ns} ns"
    );
    assert!(
        (1_850_000..1_920_000).contains(&roll_ns),
        "roll pulse {roll_ns} ns"
    );
    // On exit the pulses stop.
    assert_eq!(read("pwm0", "enable"), "0");
    assert_eq!(read("pwm1", "enable"), "0");
}

/// A reader that stops early (`inclino replay … -o - | head`) ends the run quietly, the way a
/// Unix tool killed by SIGPIPE does: status 141, no panic, no error message.
#[test]
fn a_closed_pipe_ends_quietly() {
    use std::io::{BufRead, BufReader};
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_inclino"))
        .arg("replay")
        .arg(data("15_undisturbed_fast_translation_A.csv.gz"))
        .args(["-o", "-"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert!(first.starts_with("t_s,"), "{first}");
    // The reader is dropped here: the pipe closes.
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(141), "{err}");
    assert!(!err.contains("panicked") && !err.contains("error"), "{err}");
}

/// `run` on its built-in simulated drive for `duration_s` (as fast as possible, text lines),
/// successfully: its standard output and error.
fn run_simulated_drive(duration_s: u32, extra: &[&str]) -> (String, String) {
    let a = inclino()
        .args(["run", "--speed", "0", "--no-tui", "--duration"])
        .arg(duration_s.to_string())
        .args(extra)
        .assert()
        .success();
    let o = a.get_output();
    (
        String::from_utf8_lossy(&o.stdout).to_string(),
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

/// `run` honours the speed options and refuses `--offline`; the `vehicle` filter reports its
/// speed estimate, which follows the simulated drive's.
#[test]
fn run_honours_the_speed_options_and_shows_the_vehicle_speed() {
    let (out, _) = run_simulated_drive(40, &["--filter", "vehicle", "--no-speed"]);
    let line = out.lines().find(|l| l.starts_with("t=39.890")).unwrap();
    let v: f64 = line
        .split("speed≈")
        .nth(1)
        .and_then(|s| s.trim_end_matches("m/s").parse().ok())
        .unwrap();
    // The drive's speed at 39.88 s is 8.01 m/s; the estimate (from the turns only) is 7.5.
    assert!((v - 8.01).abs() < 1.0, "{line}");
    let roll = |extra: &[&str]| -> f64 {
        let (out, _) = run_simulated_drive(40, extra);
        let line = out
            .lines()
            .find(|l| l.starts_with("t=39.890"))
            .unwrap()
            .to_string();
        line.split("roll=")
            .nth(1)
            .unwrap()
            .split('°')
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    // 43.5° of side slope in a turn: with the drive's speed `default` reads it, without it not.
    let (with, without) = (roll(&[]), roll(&["--no-speed"]));
    assert!(
        (with - 43.5).abs() < 0.5 && (without - 43.5).abs() > 1.0,
        "{with} {without}"
    );
    let e = inclino()
        .args(["run", "--duration", "1", "--offline"])
        .assert()
        .failure();
    assert!(
        String::from_utf8_lossy(&e.get_output().stderr).contains("--offline needs the whole log")
    );
}

/// `level` measures the sensor's roll and pitch in the vehicle from two logs at rest on a slope,
/// the vehicle turned round between them; with that profile the vehicle's own pitch and roll
/// come out of a drive with the same mount.
#[test]
fn levelling_on_a_slope_finds_the_mount_and_the_drive_then_reads_the_vehicle() {
    let dir = tempfile::tempdir().unwrap();
    let p = |name: &str| dir.path().join(name);
    let sim = |args: &[&str], out: &str| {
        inclino()
            .arg("simulate")
            .args(args)
            .args([
                "--mount-deg",
                "3,-4,20",
                "--sensor",
                "mpu6050-calibrated",
                "-o",
            ])
            .arg(p(out))
            .assert()
            .success();
    };
    let level = |extra: &[&str], a: &str, b: &str| {
        let out = inclino()
            .arg("level")
            .arg(p(a))
            .arg(p(b))
            .args(["--json"])
            .args(extra)
            .assert()
            .success();
        serde_json::from_slice::<serde_json::Value>(&out.get_output().stdout).unwrap()
    };
    // The ground: 1.5° of roll and −2° of pitch under the vehicle, then turned round.
    for (name, roll, pitch, ideal) in [
        ("ideal1.csv", "1.5", "-2", true),
        ("ideal2.csv", "-1.5", "2", true),
        ("rest1.csv", "1.5", "-2", false),
        ("rest2.csv", "-1.5", "2", false),
    ] {
        let mut a = vec![
            "static",
            "--duration",
            "20",
            "--roll-deg",
            roll,
            "--pitch-deg",
            pitch,
        ];
        if ideal {
            a.push("--ideal");
        }
        sim(&a, name);
    }
    let get = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap();
    let exact = level(&[], "ideal1.csv", "ideal2.csv");
    assert!(
        (get(&exact, "mount_roll_deg") - 3.0).abs() < 1e-6,
        "{exact}"
    );
    assert!(
        (get(&exact, "mount_pitch_deg") + 4.0).abs() < 1e-6,
        "{exact}"
    );
    let slope = (1.5f64.to_radians().cos() * 2f64.to_radians().cos())
        .acos()
        .to_degrees();
    assert!(
        (get(&exact, "ground_slope_deg") - slope).abs() < 1e-6,
        "{exact}"
    );
    // A real sensor: its accelerometer bias (up to 2 mg = 0.11°) is part of what it measures.
    // The yaw comes from a drive with the same sensor and mount.
    sim(&["vehicle", "--duration", "120"], "drive.csv");
    let profile = p("car.toml");
    let drive = p("drive.csv");
    let real = level(
        &[
            "-o",
            profile.to_str().unwrap(),
            "--drive",
            drive.to_str().unwrap(),
        ],
        "rest1.csv",
        "rest2.csv",
    );
    assert!((get(&real, "mount_roll_deg") - 3.0).abs() < 0.15, "{real}");
    assert!((get(&real, "mount_pitch_deg") + 4.0).abs() < 0.15, "{real}");
    assert!((get(&real, "mount_yaw_deg") - 20.0).abs() < 0.5, "{real}");
    assert!(get(&real, "mount_yaw_sigma_deg") < 0.5, "{real}");
    let given = level(&["--yaw-deg", "20"], "rest1.csv", "rest2.csv");
    assert_eq!(get(&given, "mount_yaw_deg"), 20.0);
    // The drive read with the profile: the vehicle's own attitude.
    let rmse = |extra: &[&str]| {
        let out = inclino()
            .arg("evaluate")
            .arg(p("drive.csv"))
            .args(["--filter", "vehicle", "--json"])
            .args(extra)
            .assert()
            .success();
        let v: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
        v["mean_inclination_rmse_deg"].as_f64().unwrap()
    };
    let (without, with) = (
        rmse(&[]),
        rmse(&["--calibration", profile.to_str().unwrap()]),
    );
    assert!(without > 3.0, "without the mount {without}°");
    assert!(with < 0.4, "with the levelled mount {with}°");
    // Not at rest, or not one vehicle turned round: refused with the reason.
    let bad = inclino()
        .arg("level")
        .arg(p("drive.csv"))
        .assert()
        .failure();
    let e = String::from_utf8_lossy(&bad.get_output().stderr).to_string();
    assert!(e.contains("drive.csv") && e.contains("not at rest"), "{e}");
}

/// `calibrate gsens` finds the gyro's g-sensitivity of a simulated MPU6050 (0.1 °/s/g on each
/// axis, through the seed's K and R) from 12 static poses, and a drive read with it is closer to
/// the truth than with the seed's model alone.
#[test]
fn the_gyro_g_sensitivity_is_calibrated_from_static_poses() {
    let dir = tempfile::tempdir().unwrap();
    let p = |name: &str| dir.path().join(name);
    let seed = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../profiles/seed-kpi-2020.toml");
    let sim = |args: &[&str], out: &str| {
        inclino()
            .arg("simulate")
            .args(args)
            .arg("--calibration-truth")
            .arg(&seed)
            .args(["--g-sensitivity", "-o"])
            .arg(p(out))
            .assert()
            .success();
    };
    sim(&["positions", "--poses", "12"], "poses.csv");
    let out = inclino()
        .args(["calibrate", "gsens"])
        .arg(p("poses.csv"))
        .arg("--base")
        .arg(&seed)
        .arg("-o")
        .arg(p("gs.toml"))
        .arg("--json")
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    let s = &v["report"]["gyro_g_sensitivity"]["g_sensitivity_deg_s_per_g"];
    for i in 0..3 {
        for j in 0..3 {
            let want = if i == j { 0.1 } else { 0.0 };
            let got = s[i][j].as_f64().unwrap();
            assert!((got - want).abs() < 0.015, "S[{i}][{j}] = {got}: {v}");
        }
    }
    // The seed's K and R are kept; the profile loads.
    let text = std::fs::read_to_string(p("gs.toml")).unwrap();
    assert!(
        text.contains("g_sensitivity_deg_s_per_g") && text.contains("58.159"),
        "{text}"
    );
    sim(&["vehicle", "--duration", "120"], "drive.csv");
    let rmse = |cal: &std::path::Path| {
        let out = inclino()
            .arg("evaluate")
            .arg(p("drive.csv"))
            .args([
                "--filter",
                "vehicle",
                "--no-speed",
                "--json",
                "--calibration",
            ])
            .arg(cal)
            .assert()
            .success();
        let v: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
        v["mean_inclination_rmse_deg"].as_f64().unwrap()
    };
    let (plain, with) = (rmse(&seed), rmse(&p("gs.toml")));
    assert!(with < 0.9 * plain, "with S {with}°, without {plain}°");
    // Six poses are the least; fewer are refused with what to record.
    let bad = inclino()
        .args(["calibrate", "gsens"])
        .arg(p("drive.csv"))
        .arg("--base")
        .arg(&seed)
        .assert()
        .failure();
    let e = String::from_utf8_lossy(&bad.get_output().stderr).to_string();
    assert!(e.contains("poses") || e.contains("static"), "{e}");
}

/// With a source that has truth (the built-in simulation), `run` closes with the dials' accuracy
/// against it: the drive's own speed makes `default` accurate; without it, a free platform
/// cannot tell a turn from a tilt (docs/commands.md, `experiment vehicle`).
#[test]
fn run_scores_the_dials_against_the_simulations_truth() {
    let rmse = |extra: &[&str]| -> (f64, u64) {
        let (_, err) = run_simulated_drive(60, extra);
        let line = err
            .lines()
            .find(|l| l.starts_with("against the source's truth (t ≥ 10 s, "))
            .unwrap_or_else(|| panic!("no accuracy line in {err}"));
        let count = line
            .split(", ")
            .nth(1)
            .and_then(|s| s.split(' ').next())
            .and_then(|s| s.parse().ok())
            .unwrap();
        let incl = line
            .split("inclination RMSE ")
            .nth(1)
            .and_then(|s| s.trim_end_matches('°').parse().ok())
            .unwrap();
        (incl, count)
    };
    // Measured: 0.099° with the speed, 4.04° without (5001 samples from 10 s to 60 s at 100 Hz).
    let (with, count) = rmse(&[]);
    let (without, _) = rmse(&["--no-speed"]);
    assert_eq!(count, 5001);
    assert!(with < 0.2 && without > 2.0, "{with} {without}");
}

/// `--offline` uses the log's speed column like the causal filter does (it used to drop it
/// silently: the general profile then read every turn as tilt).
#[test]
fn offline_smoothing_uses_the_speed_column() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("drive.csv");
    inclino()
        .args([
            "simulate",
            "vehicle",
            "--sensor",
            "mpu6050-calibrated",
            "--duration",
            "120",
            "-o",
        ])
        .arg(&log)
        .assert()
        .success();
    let rmse = |extra: &[&str]| -> f64 {
        let v = json_of(
            &inclino()
                .arg("evaluate")
                .arg(&log)
                .args(["--json", "--offline"])
                .args(extra)
                .assert()
                .success(),
        );
        v["mean_inclination_rmse_deg"].as_f64().unwrap()
    };
    let (with, without) = (rmse(&[]), rmse(&["--no-speed"]));
    // Measured: 0.122° with the speed; 2.23° without it, and with it before the fix.
    assert!(with < 0.3 && without > 1.0, "{with} {without}");
}

/// `run --gnss PORT`: a receiver's NMEA speed fixes (here 10 knots, at 5 Hz on a pty) are the
/// speed input, and the log records each on the row where it arrived (NaN between), so that a
/// replay gives the same input.
#[test]
fn run_takes_the_speed_from_a_gnss_receiver() {
    use serialport::SerialPort;
    use std::io::Write;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    let (mut master, slave) = serialport::TTYPort::pair().expect("pty pair");
    let path = slave.name().expect("pty name");
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let writer = std::thread::spawn(move || {
        let body = "GPRMC,120000,A,4807.038,N,01131.000,E,010.0,084.4,230394,,";
        let sum = body.bytes().fold(0u8, |x, b| x ^ b);
        let line = format!("${body}*{sum:02X}\r\n");
        while !s.load(Ordering::Relaxed) {
            let _ = master.write_all(b"$GPGSV,noise\r\n");
            let _ = master.write_all(line.as_bytes());
            std::thread::sleep(std::time::Duration::from_millis(200));
        }
    });
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("run.csv");
    let a = inclino()
        .args([
            "run",
            "--speed",
            "1",
            "--duration",
            "2",
            "--no-tui",
            "--gnss",
            &path,
        ])
        .args([
            "--motion-profile",
            "vehicle",
            "--param",
            "speed_delay_s=0.2",
            "--log",
        ])
        .arg(&log)
        .assert()
        .success();
    stop.store(true, Ordering::Relaxed);
    let _ = writer.join();
    drop(slave);
    let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
    assert!(err.contains("speed fixes"), "{err}");
    let text = std::fs::read_to_string(&log).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header.iter().position(|c| *c == "speed_m_s").unwrap();
    let speeds: Vec<f64> = lines
        .filter_map(|l| l.split(',').nth(col).and_then(|v| v.parse::<f64>().ok()))
        .filter(|v| v.is_finite())
        .collect();
    // About 10 fixes in 2 s (fewer on a slow machine), every one 10 knots.
    assert!(speeds.len() >= 3 && speeds.len() <= 15, "{speeds:?}");
    assert!(speeds
        .iter()
        .all(|v| (v - 10.0 * 1852.0 / 3600.0).abs() < 1e-6));
}

/// `calibrate speed-delay` finds the age of a speed source's fixes from the drive alone: a
/// simulated drive whose speed column is rewritten as 5 Hz fixes, each 0.2 s old on arrival.
#[test]
fn calibrate_speed_delay_finds_the_age_of_gnss_fixes() {
    let dir = tempfile::tempdir().unwrap();
    let exact = dir.path().join("exact.csv");
    inclino()
        .args(["simulate", "vehicle", "--sensor", "mpu6050-calibrated"])
        .args(["--duration", "150", "-o"])
        .arg(&exact)
        .assert()
        .success();
    let text = std::fs::read_to_string(&exact).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().to_string();
    assert!(header.ends_with(",speed_m_s"), "{header}");
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    let t_v: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (r[0].parse().unwrap(), r[r.len() - 1].parse().unwrap()))
        .collect();
    let fixes = inclino_sim::speed_sensor::SpeedSensor::gnss().fixes(&t_v, 3);
    let mut out = header + "\n";
    for (r, f) in rows.iter().zip(&fixes) {
        let n = r.len();
        out += &format!("{},{f}\n", r[..n - 1].join(","));
    }
    let gnss = write_tmp(&dir, "gnss.csv", &out);
    let v = json_of(
        &inclino()
            .args(["calibrate", "speed-delay", "--json"])
            .arg(&gnss)
            .assert()
            .success(),
    );
    let age = v["speed_delay_s"].as_f64().unwrap();
    // Measured here: 0.18 s (the fixes are 0.20–0.21 s old; also 0.18 s on the 300 s drive).
    assert!((0.12..=0.28).contains(&age), "{v}");
    assert!(v["residual_rms_m_s"].as_f64() < v["residual_rms_at_zero_m_s"].as_f64());
    // A log without a speed column is refused, naming it and what to do.
    let e = inclino()
        .args(["calibrate", "speed-delay"])
        .arg(data("01_undisturbed_slow_rotation_A.csv.gz"))
        .assert()
        .failure();
    let e = String::from_utf8_lossy(&e.get_output().stderr).to_string();
    assert!(e.contains("01_undisturbed") && e.contains("--gnss"), "{e}");
}

/// An output that names an input is refused before anything is written, whatever the path
/// looks like (`./`, `..`, a link): every such command once destroyed the recording (`replay`,
/// `run --log`, `compare --plot` on a BROAD trial; `level` on a rest log; `calibrate accel` on
/// its pose log, exiting 0).
#[test]
fn an_output_that_is_an_input_is_refused_and_the_input_survives() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    std::fs::copy(
        data("01_undisturbed_slow_rotation_A.csv.gz"),
        p("in.csv.gz"),
    )
    .unwrap();
    for (scenario, extra, out) in [
        ("static", vec!["--duration", "20"], "rest.csv"),
        ("positions", vec!["--poses", "12"], "pos.csv"),
    ] {
        inclino()
            .args(["simulate", scenario])
            .args(extra)
            .arg("-o")
            .arg(p(out))
            .assert()
            .success();
    }
    #[cfg(unix)]
    std::os::unix::fs::symlink(p("in.csv.gz"), p("link.csv.gz")).unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![
                "replay".into(),
                "in.csv.gz".into(),
                "-o".into(),
                "in.csv.gz".into(),
            ],
            "in.csv.gz",
        ),
        (
            vec![
                "replay".into(),
                "in.csv.gz".into(),
                "-o".into(),
                "./x/../in.csv.gz".into(),
            ],
            "in.csv.gz",
        ),
        (
            vec![
                "run",
                "--replay",
                "in.csv.gz",
                "--log",
                "in.csv.gz",
                "--no-tui",
                "--speed",
                "0",
            ]
            .into_iter()
            .map(String::from)
            .collect(),
            "in.csv.gz",
        ),
        (
            vec![
                "compare".into(),
                "in.csv.gz".into(),
                "--plot".into(),
                "in.csv.gz".into(),
            ],
            "in.csv.gz",
        ),
        (
            vec![
                "level".into(),
                "rest.csv".into(),
                "-o".into(),
                "rest.csv".into(),
            ],
            "rest.csv",
        ),
        (
            vec![
                "calibrate".into(),
                "accel".into(),
                "pos.csv".into(),
                "-o".into(),
                "pos.csv".into(),
            ],
            "pos.csv",
        ),
        #[cfg(unix)]
        (
            vec![
                "replay".into(),
                "in.csv.gz".into(),
                "-o".into(),
                "link.csv.gz".into(),
            ],
            "in.csv.gz",
        ),
    ];
    std::fs::create_dir(p("x")).unwrap();
    for (args, input) in cases {
        let before = std::fs::read(p(input)).unwrap();
        let a = inclino()
            .current_dir(dir.path())
            .args(&args)
            .assert()
            .failure()
            .code(1);
        let e = String::from_utf8_lossy(&a.get_output().stderr).to_string();
        assert!(
            e.contains("also an input") && e.lines().count() == 1,
            "{args:?}: {e}"
        );
        assert_eq!(
            std::fs::read(p(input)).unwrap(),
            before,
            "{args:?} changed {input}"
        );
    }
}

/// Outputs appear only when complete: a run that fails part-way leaves an older output as it
/// was and keeps what it computed as OUT.partial (it once left half a file in its place).
#[test]
fn a_failed_replay_leaves_the_old_output_and_keeps_its_part_aside() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("out.csv");
    std::fs::write(&good, "an older output\n").unwrap();
    let mut text = String::from("t_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2\n");
    for i in 0..300 {
        text += &format!("{},0,0,0,0,0,9.81\n", i as f64 * 0.01);
    }
    text += "3.0,zz,0,0,0,0,9.81\n";
    let bad = write_tmp(&dir, "bad.csv", &text);
    let a = inclino()
        .arg("replay")
        .arg(&bad)
        .arg("-o")
        .arg(&good)
        .assert()
        .failure();
    let e = String::from_utf8_lossy(&a.get_output().stderr).to_string();
    assert!(e.contains("out.csv.partial") && e.contains(":302:"), "{e}");
    assert_eq!(std::fs::read_to_string(&good).unwrap(), "an older output\n");
    let part = std::fs::read_to_string(dir.path().join("out.csv.partial")).unwrap();
    assert_eq!(part.lines().count(), 301, "header and the 300 good rows");
    // No temporary file is left behind.
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    assert!(
        names
            .iter()
            .all(|n| !n.ends_with(".partial") || n == "out.csv.partial"),
        "{names:?}"
    );
}

/// One finite but impossible sample (gyro or accelerometer 1e200) is skipped like a NaN and
/// reported with its line; the score is the clean file's (it once turned the estimate NaN for
/// the rest of the file, and `evaluate` scored only the rows before it).
#[test]
fn an_impossible_sample_is_skipped_and_reported_not_spread() {
    let dir = tempfile::tempdir().unwrap();
    let clean = static_log(3000, |_, _| None);
    let clean_path = write_tmp(&dir, "clean.csv", &clean);
    let score = |path: &std::path::Path| {
        let a = inclino()
            .arg("evaluate")
            .arg(path)
            .args(["--filter", "default", "--json"])
            .assert()
            .success();
        let e = String::from_utf8_lossy(&a.get_output().stderr).to_string();
        (
            json_of(&a)["files"][0]["scored_samples"].as_u64().unwrap(),
            e,
        )
    };
    let (n_clean, _) = score(&clean_path);
    for col in [1usize, 4] {
        let text: String = clean
            .lines()
            .enumerate()
            .map(|(i, l)| {
                if i == 1500 {
                    let mut f: Vec<String> = l.split(',').map(String::from).collect();
                    f[col] = "1e200".into();
                    f.join(",") + "\n"
                } else {
                    format!("{l}\n")
                }
            })
            .collect();
        let p = write_tmp(&dir, "huge.csv", &text);
        let (n, e) = score(&p);
        assert_eq!(n, n_clean, "column {col}: every row scored");
        assert!(
            e.contains("beyond any MEMS IMU's range") && e.contains("line 1501"),
            "{e}"
        );
    }
}

/// `run --replay` on hostile time stamps: one before the first row, `NaN`, `inf`, a jump of
/// 990 s; and speeds that cannot be played. No panic (they once ended with status 101, "cannot
/// convert float seconds to Duration"), no wait on a jump (it once slept for it), a clear
/// refusal of the speed.
#[test]
fn run_replay_survives_hostile_time_stamps_and_refuses_impossible_speeds() {
    let dir = tempfile::tempdir().unwrap();
    for (name, stamp) in [
        ("back", "-5"),
        ("nan", "NaN"),
        ("inf", "inf"),
        ("jump", "990"),
    ] {
        let text = static_log(300, |i, t| {
            let t = if i == 100 {
                stamp.to_string()
            } else {
                t.to_string()
            };
            Some(format!("{t},0,0,0,0,0,9.81,1,0,0,0"))
        });
        let log = write_tmp(&dir, &format!("{name}.csv"), &text);
        let started = std::time::Instant::now();
        inclino()
            .args(["run", "--no-tui", "--speed", "1", "--replay"])
            .arg(&log)
            .timeout(std::time::Duration::from_secs(60))
            .assert()
            .success();
        // 3 s of samples at real time, not 990 s.
        assert!(
            started.elapsed().as_secs() < 30,
            "{name}: {:?}",
            started.elapsed()
        );
    }
    let log = write_tmp(&dir, "ok.csv", &static_log(50, |_, _| None));
    for speed in ["1e-22", "-1", "NaN", "inf"] {
        let a = inclino()
            .args(["run", "--no-tui", "--speed", speed, "--replay"])
            .arg(&log)
            .assert()
            .failure()
            .code(1);
        let e = String::from_utf8_lossy(&a.get_output().stderr).to_string();
        assert!(
            (e.contains("--speed must be") || e.contains("'--speed <X>': must be a finite number"))
                && e.lines().count() == 1,
            "{speed}: {e}"
        );
    }
}

/// Argument errors are on one line as `inclino: error: …`, status 1, like every other error
/// (clap printed several lines and exited 2); help still goes to stdout with status 0.
#[test]
fn argument_errors_are_one_line_with_status_1() {
    for args in [
        vec!["replay"],
        vec!["replay", "--bogus"],
        vec!["simulate", "vehicle", "-o", "x.csv", "--seed", "abc"],
        vec!["experiment", "vehicle", "--variant"],
        vec!["frobnicate"],
    ] {
        let a = inclino().args(&args).assert().failure().code(1);
        let e = String::from_utf8_lossy(&a.get_output().stderr).to_string();
        assert!(
            e.starts_with("inclino: error: ") && e.lines().count() == 1,
            "{args:?}: {e}"
        );
    }
    inclino().arg("--help").assert().success();
    inclino().args(["replay", "--help"]).assert().success();
}

/// Strict parsing, each a finding that once passed silently: a row with more fields than the
/// header (a decimal comma `0,001` shifts every column), a column named twice (the first was
/// taken), a truth quaternion with one NaN component or an infinite one ("no truth" without a
/// word); a UTF-8 byte-order mark (every CSV a spreadsheet saves) is no part of `t_s`; a binary
/// "header" is echoed at most 200 characters.
#[test]
fn strict_parsing_names_the_line_and_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let err = |name: &str, text: &str| {
        let p = write_tmp(&dir, name, text);
        let a = inclino().arg("evaluate").arg(&p).assert().failure().code(1);
        String::from_utf8_lossy(&a.get_output().stderr).to_string()
    };
    let extra = static_log(30, |i, t| {
        (i == 12).then(|| format!("{t},0,0,0,0,0,9,81,1,0,0,0"))
    });
    let e = err("comma.csv", &extra);
    assert!(
        e.contains("comma.csv:14") && e.contains("12 fields, the header has 11"),
        "{e}"
    );
    let twice = "t_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2,qw,qx,qy,qz,gx_rad_s\n0,0,0,0,0,0,9.81,1,0,0,0,5\n";
    let e = err("twice.csv", twice);
    assert!(e.contains("`gx_rad_s` appears twice"), "{e}");
    for q in ["NaN,0,0,0", "1e308,0,0,0", "1,NaN,0,0"] {
        let log = static_log(30, |i, t| {
            (i == 7).then(|| format!("{t},0,0,0,0,0,9.81,{q}"))
        });
        let e = err("partial.csv", &log);
        assert!(
            e.contains("partial.csv:9")
                && (e.contains("only partly a number") || e.contains("norm inf")),
            "{q}: {e}"
        );
    }
    // All four NaN: no truth on that row, as documented.
    let none = static_log(1500, |i, t| {
        (i == 7).then(|| format!("{t},0,0,0,0,0,9.81,NaN,NaN,NaN,NaN"))
    });
    inclino()
        .arg("evaluate")
        .arg(write_tmp(&dir, "none.csv", &none))
        .assert()
        .success();
    let bom = format!("\u{feff}{}", static_log(1500, |_, _| None));
    inclino()
        .arg("evaluate")
        .arg(write_tmp(&dir, "bom.csv", &bom))
        .assert()
        .success();
    let binary = "\u{1}\u{2}garbage".repeat(100_000);
    let e = err("binary.csv", &format!("{binary}\n1,2,3\n"));
    assert!(
        e.len() < 1500 && e.contains("missing column `t_s`"),
        "{} bytes",
        e.len()
    );
}

/// A gzip log cut off mid-stream (a power cut: the writer flushes every 0.5 s) is read up to
/// what decodes, with one warning line that says so and where it ended; every command that
/// reads logs takes it (they refused the whole file: "incomplete deflate stream").
#[test]
fn a_log_cut_by_a_power_cut_is_read_to_where_it_ends() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.csv.gz");
    inclino()
        .args([
            "simulate",
            "vehicle",
            "--duration",
            "60",
            "--sensor",
            "mpu6050-calibrated",
            "-o",
        ])
        .arg(&full)
        .assert()
        .success();
    let bytes = std::fs::read(&full).unwrap();
    let cut = dir.path().join("cut.csv.gz");
    std::fs::write(&cut, &bytes[..bytes.len() * 7 / 10]).unwrap();
    for args in [
        vec!["evaluate"],
        vec!["allan"],
        vec!["replay", "-o", "out.csv"],
        vec!["compare", "--filters", "default"],
    ] {
        let a = inclino()
            .current_dir(dir.path())
            .arg(args[0])
            .arg(&cut)
            .args(&args[1..])
            .assert()
            .success();
        let e = String::from_utf8_lossy(&a.get_output().stderr).to_string();
        let warnings: Vec<&str> = e.lines().filter(|l| l.contains("ends early")).collect();
        assert_eq!(warnings.len(), 1, "{args:?}: {e}");
        assert!(warnings[0].contains("up to t = "), "{e}");
    }
    let rows = std::fs::read_to_string(dir.path().join("out.csv"))
        .unwrap()
        .lines()
        .count();
    assert!(rows > 3000 && rows < 6001, "{rows} rows");
}

/// `run … | head -1`: the reader going away ends the run as Ctrl-C does, the log closed (it was
/// left empty).
#[test]
fn a_closed_pipe_ends_run_with_its_log_closed() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("run.csv.gz");
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("inclino"))
        .args(["run", "--no-tui", "--speed", "0", "--log"])
        .arg(&log)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    {
        use std::io::BufRead as _;
        let mut out = std::io::BufReader::new(child.stdout.take().unwrap());
        let mut first = String::new();
        out.read_line(&mut first).unwrap();
        assert!(first.starts_with("t="), "{first}");
    }
    let status = child.wait().unwrap();
    assert!(status.success(), "exit status {status:?}");
    let rows: Vec<_> = inclino_io::LogReader::open(&log)
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    assert!(!rows.is_empty());
}

/// Work bounded by what the machine can do: each of these once aborted on allocation (status
/// 134), ate memory until it did, ran for minutes, or filled the disk; now each is refused at
/// once, on one line, naming the limit.
#[test]
fn impossible_amounts_of_work_are_refused_naming_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("x.csv");
    for (args, says) in [
        (vec!["experiment", "static", "--duration", "1e9"], "at most"),
        (
            vec!["experiment", "static", "--rate", "1e9"],
            "between 1 and",
        ),
        (
            vec!["experiment", "static", "--rate", "1e-3"],
            "between 1 and",
        ),
        (vec!["experiment", "vehicle", "--duration", "1e9"], "36000"),
        (
            vec![
                "coning",
                "drift",
                "--alg",
                "rv1",
                "--amplitude-deg",
                "1",
                "--freq-hz",
                "1",
            ]
            .into_iter()
            .chain(["--rate-hz", "1e9", "--duration", "10"])
            .collect(),
            "at most",
        ),
        (
            vec![
                "simulate",
                "static",
                "--duration",
                "1e9",
                "-o",
                log.to_str().unwrap(),
            ],
            "at most",
        ),
    ] {
        let a = inclino()
            .args(&args)
            .timeout(std::time::Duration::from_secs(20))
            .assert()
            .failure()
            .code(1);
        let e = String::from_utf8_lossy(&a.get_output().stderr).to_string();
        assert!(e.contains(says) && e.lines().count() == 1, "{args:?}: {e}");
    }
    assert!(!log.exists(), "nothing written");
}

/// Flags override the filter config, the filter's name too (`--filter-config madgwick.toml
/// --filter kalman` ran madgwick).
#[test]
fn the_filter_flag_overrides_the_filter_config() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write_tmp(&dir, "m.toml", "filter = \"madgwick\"\n[params]\n");
    let log = data("01_undisturbed_slow_rotation_A.csv.gz");
    let name = |extra: &[&str]| {
        let a = inclino()
            .arg("evaluate")
            .arg(&log)
            .arg("--filter-config")
            .arg(&cfg)
            .args(extra)
            .arg("--json")
            .assert()
            .success();
        json_of(&a)["filter"]["filter"]
            .as_str()
            .unwrap()
            .to_string()
    };
    assert_eq!(name(&[]), "madgwick");
    assert_eq!(name(&["--filter", "kalman"]), "kalman");
}

/// Calibration profiles read strictly, each error on one line naming the key: a misspelt key
/// (a typo dropped the g-sensitivity without a word), a 4×4 matrix (cut to 3×3), a vector of
/// four, an entry of 1e200 (its SVD overflowed and skipped the condition check).
#[test]
fn a_profile_is_read_strictly_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let accel = "[accelerometer]\nscale = [[1,0,0],[0,1,0],[0,0,1]]\noffset = [0,0,0]\n";
    for (gyro, says) in [
        (
            "scale = [[1,0,0],[0,1,0],[0,0,1]]\noffset = [0,0,0]\ng_sensitvity_deg_s_per_g = [[0.1,0,0],[0,0.1,0],[0,0,0.1]]\n",
            "unknown field `g_sensitvity_deg_s_per_g`",
        ),
        ("scale = [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]\noffset = [0,0,0]\n", "[gyroscope] scale"),
        ("scale = [[1,0,0],[0,1,0],[0,0,1]]\noffset = [0,0,0,0]\n", "[gyroscope] offset"),
        ("scale = [[1e200,0,0],[0,1,0],[0,0,1]]\noffset = [0,0,0]\n", "[gyroscope] scale"),
    ] {
        let p = write_tmp(&dir, "p.toml", &format!("{accel}[gyroscope]\n{gyro}"));
        let a = inclino()
            .arg("evaluate")
            .arg(data("01_undisturbed_slow_rotation_A.csv.gz"))
            .arg("--calibration")
            .arg(&p)
            .assert()
            .failure()
            .code(1);
        let e = String::from_utf8_lossy(&a.get_output().stderr).to_string();
        assert!(e.contains(says) && e.lines().count() == 1, "{gyro}: {e}");
    }
}

/// The output's name says its format: `replay -o x.csv.gz` is gzipped (it was plain CSV under a
/// `.gz` name), a chart is `.svg` or `.png` and nothing else (`--plot x.pdf` wrote SVG).
#[test]
fn the_output_format_follows_the_name() {
    let dir = tempfile::tempdir().unwrap();
    let gz = dir.path().join("o.csv.gz");
    inclino()
        .arg("replay")
        .arg(data("01_undisturbed_slow_rotation_A.csv.gz"))
        .arg("-o")
        .arg(&gz)
        .assert()
        .success();
    let bytes = std::fs::read(&gz).unwrap();
    assert_eq!(&bytes[..2], &[0x1f, 0x8b], "gzip magic");
    let pdf = dir.path().join("x.pdf");
    let a = inclino()
        .arg("compare")
        .arg(data("01_undisturbed_slow_rotation_A.csv.gz"))
        .args(["--filters", "default", "--plot"])
        .arg(&pdf)
        .assert()
        .failure()
        .code(1);
    let e = String::from_utf8_lossy(&a.get_output().stderr).to_string();
    assert!(e.contains(".svg or .png"), "{e}");
    assert!(!pdf.exists());
}

fn stderr_of(a: &assert_cmd::assert::Assert) -> String {
    String::from_utf8_lossy(&a.get_output().stderr).to_string()
}

/// One corrupt, far-future time stamp froze the rest of a log ("time did not increase" for every
/// later row) with exit 0; a NaN stamp on the first row disabled `evaluate`'s 10 s settling.
#[test]
fn one_corrupt_stamp_costs_a_realignment_and_a_nan_first_stamp_keeps_the_settling() {
    let dir = tempfile::tempdir().unwrap();
    let row = |t: &str| Some(format!("{t},0,0,0,0,0,9.81,1,0,0,0"));
    let clean = write_tmp(&dir, "clean.csv", &static_log(2000, |_, _| None));
    let jump = write_tmp(
        &dir,
        "jump.csv",
        &static_log(2000, |i, t| {
            if i == 500 {
                row("1e9")
            } else {
                row(&t.to_string())
            }
        }),
    );
    let nan_first = write_tmp(
        &dir,
        "nan.csv",
        &static_log(2000, |i, t| {
            if i == 0 {
                row("NaN")
            } else {
                row(&t.to_string())
            }
        }),
    );
    let scored = |log: &PathBuf| {
        let a = inclino()
            .args(["evaluate", "--json"])
            .arg(log)
            .assert()
            .success();
        let j = json_of(&a);
        (
            j["files"][0]["scored_samples"].as_u64().unwrap(),
            stderr_of(&a),
        )
    };
    let (n_clean, _) = scored(&clean);
    let (n_jump, e) = scored(&jump);
    assert!(e.contains("jump.csv:503: the time resumes"), "{e}");
    assert!(
        n_jump + 1 >= n_clean,
        "the rows after the bad stamp are scored: {n_jump} of {n_clean}"
    );
    let (n_nan, e) = scored(&nan_first);
    assert!(e.contains("not a number"), "{e}");
    assert!(
        n_nan <= n_clean,
        "the first 10 s stay unscored: {n_nan} > {n_clean}"
    );
}

/// `run --replay` reported neither skipped rows nor time gaps ("0 gaps" over a 1 h gap), and a
/// header-only file exited 0.
#[test]
fn run_reports_skipped_rows_and_gaps_and_refuses_a_header_only_log() {
    let dir = tempfile::tempdir().unwrap();
    let text = static_log(400, |i, t| match i {
        100 => Some("NaN,0,0,0,0,0,9.81,1,0,0,0".into()),
        101 => Some(format!("{t},NaN,0,0,0,0,9.81,1,0,0,0")),
        200..=399 => Some(format!("{},0,0,0,0,0,9.81,1,0,0,0", t + 3600.0)),
        _ => None,
    });
    let log = write_tmp(&dir, "r.csv", &text);
    let a = inclino()
        .args(["run", "--no-tui", "--speed", "0", "--replay"])
        .arg(&log)
        .assert()
        .success();
    let e = stderr_of(&a);
    assert!(
        e.contains("1 rows whose time stamp") && e.contains("line 102"),
        "{e}"
    );
    assert!(
        e.contains("1 rows with NaN/infinite sensor values") && e.contains("line 103"),
        "{e}"
    );
    assert!(e.contains("r.csv:202: gap of 3600.010 s"), "{e}");
    let header = write_tmp(&dir, "h.csv", &format!("{HEADER}\n"));
    let a = inclino()
        .args(["run", "--no-tui", "--speed", "0", "--replay"])
        .arg(&header)
        .assert()
        .failure()
        .code(1);
    assert!(stderr_of(&a).contains("no data rows"), "{}", stderr_of(&a));
}

/// `allan` took a log with a 1 h gap as one record at 3.2 Hz (noise 5× off) and every row twice
/// as twice the samples.
#[test]
fn allan_uses_one_unbroken_run_and_skips_repeated_rows() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("st.csv");
    inclino()
        .args([
            "simulate",
            "static",
            "--duration",
            "120",
            "--sensor",
            "mpu6050-calibrated",
            "-o",
        ])
        .arg(&log)
        .assert()
        .success();
    let text = std::fs::read_to_string(&log).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().to_string();
    let rows: Vec<&str> = lines.collect();
    let shifted = |r: &str, by: f64| {
        let (t, rest) = r.split_once(',').unwrap();
        format!("{},{rest}", t.parse::<f64>().unwrap() + by)
    };
    let gap: Vec<String> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| {
            if i >= 4000 {
                shifted(r, 3600.0)
            } else {
                r.to_string()
            }
        })
        .collect();
    let gap = write_tmp(&dir, "gap.csv", &format!("{header}\n{}\n", gap.join("\n")));
    let twice: Vec<&str> = rows.iter().flat_map(|r| [*r, *r]).collect();
    let twice = write_tmp(
        &dir,
        "twice.csv",
        &format!("{header}\n{}\n", twice.join("\n")),
    );
    let density = |log: &PathBuf| {
        let a = inclino()
            .args(["allan", "--json"])
            .arg(log)
            .assert()
            .success();
        let j = json_of(&a);
        (
            j["rate_hz"].as_f64().unwrap(),
            j["axes"][0]["noise_density_deg_s_rt_hz"]
                .as_f64()
                .unwrap_or(f64::NAN),
            stderr_of(&a),
        )
    };
    let (rate, clean, _) = density(&log);
    let (rate_gap, with_gap, e) = density(&gap);
    assert!(e.contains("gap.csv:4002: the sampling breaks here"), "{e}");
    assert!(
        (rate_gap - rate).abs() < 0.01 * rate,
        "{rate_gap} vs {rate}"
    );
    assert!(
        (with_gap / clean - 1.0).abs() < 0.2,
        "{with_gap} vs {clean}"
    );
    let (rate_twice, doubled, e) = density(&twice);
    assert!(e.contains("12001 rows skipped"), "{e}");
    assert!((rate_twice - rate).abs() < 1e-6 * rate && (doubled / clean - 1.0).abs() < 1e-9);
}

/// NaN, infinities and numbers read as flags in numeric options (`simulate --roll-deg NaN` wrote
/// NaN cells, `--param kp=inf` ran, `--speed-m-s NaN` too, `--duration -1` was "an unexpected
/// argument"), and options that do nothing where they are given.
#[test]
fn numeric_options_are_finite_and_options_that_would_do_nothing_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.csv");
    let out = out.to_str().unwrap();
    let log = write_tmp(&dir, "s.csv", &static_log(1500, |_, _| None));
    let log = log.to_str().unwrap();
    for (args, says) in [
        (
            vec!["simulate", "static", "--roll-deg", "NaN", "-o", out],
            "finite",
        ),
        (
            vec!["simulate", "static", "--duration", "inf", "-o", out],
            "finite",
        ),
        (
            vec!["simulate", "static", "--g-sensitivity", "-o", out],
            "--calibration-truth",
        ),
        (
            vec!["evaluate", log, "--filter", "mahony", "--param", "kp=inf"],
            "finite",
        ),
        (
            vec!["evaluate", log, "--filter", "mahony", "--param", "kp=1e300"],
            "at most",
        ),
        (
            vec![
                "evaluate",
                log,
                "--motion-profile",
                "vehicle",
                "--speed-m-s",
                "NaN",
            ],
            "finite",
        ),
        (
            vec![
                "evaluate",
                log,
                "--motion-profile",
                "vehicle",
                "--speed-m-s",
                "1e9",
            ],
            "340",
        ),
        (
            vec!["evaluate", log, "--filter", "madgwick", "--speed-m-s", "3"],
            "`madgwick` has no speed input (drop it, or use one of: default, vehicle)",
        ),
        (
            vec![
                "run", "--replay", log, "--no-tui", "--filter", "mahony", "--gnss", log,
            ],
            "--gnss: `mahony` has no speed input (drop --gnss, or use one of: default, vehicle)",
        ),
        (
            vec![
                "evaluate",
                log,
                "--filter",
                "madgwick",
                "--integrator",
                "trapezoid",
            ],
            "has none",
        ),
        (
            vec!["evaluate", log, "--filter", "complementary", "--k", "-0.1"],
            "≥ 0",
        ),
        (
            vec!["run", "--replay", log, "--no-tui", "--duration", "-1"],
            "--duration must be",
        ),
        (vec!["replay", log, "-o", out, "--tau", "inf"], "finite"),
    ] {
        let a = inclino().args(&args).assert().failure().code(1);
        let e = stderr_of(&a);
        assert!(
            e.starts_with("inclino: error: ") && e.contains(says) && e.lines().count() == 1,
            "{args:?}: {e}"
        );
    }
    assert!(!std::path::Path::new(out).exists(), "nothing written");
    // What infinity means is documented for some parameters: there it is taken.
    inclino()
        .args([
            "evaluate",
            log,
            "--filter",
            "mahony",
            "--param",
            "accel_rejection=inf",
        ])
        .assert()
        .success();
}

/// `tune` with one parameter given twice printed it twice, and `--filter-config` then refused
/// its output.
#[test]
fn tune_refuses_a_parameter_given_twice_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let log = write_tmp(&dir, "s.csv", &static_log(1500, |_, _| None));
    let a = inclino()
        .arg("tune")
        .arg(&log)
        .args([
            "--filter",
            "complementary",
            "--param",
            "k=0.01:0.1",
            "--param",
            "k=0.02:0.03",
        ])
        .assert()
        .failure()
        .code(1);
    assert!(
        stderr_of(&a).contains("k is given twice"),
        "{}",
        stderr_of(&a)
    );
    // An interval the parameter cannot take is refused before any log is read (it failed after
    // the search had begun): the log here does not even exist.
    let a = inclino()
        .args([
            "tune",
            "no-such-log.csv",
            "--filter",
            "complementary",
            "--param",
            "k=0:1",
        ])
        .assert()
        .failure()
        .code(1);
    let e = stderr_of(&a);
    assert!(
        e.contains("--param k=0:1") && e.contains("must be below 1"),
        "{e}"
    );
}

/// `calibrate accel` with one 1e308 sample in a pose wrote K = −1.6e304 and exited 0: a sample
/// beyond any sensor's range is skipped and reported.
#[test]
fn calibration_skips_and_reports_a_sample_beyond_the_sensors_range() {
    let dir = tempfile::tempdir().unwrap();
    let pos = dir.path().join("pos.csv");
    inclino()
        .args(["simulate", "positions", "-o"])
        .arg(&pos)
        .assert()
        .success();
    let poses = dir.path().join("pos.json");
    let text = std::fs::read_to_string(&pos).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    // In the middle of a pose.
    let hold = lines.len() / 12;
    let mut f: Vec<String> = lines[hold].split(',').map(String::from).collect();
    f[4] = "1e308".into();
    lines[hold] = f.join(",");
    let huge = write_tmp(&dir, "huge.csv", &(lines.join("\n") + "\n"));
    let fit = |log: &PathBuf| {
        let a = inclino()
            .args(["calibrate", "accel"])
            .arg(log)
            .arg("--poses")
            .arg(&poses)
            .args(["--json"])
            .assert()
            .success();
        (json_of(&a), stderr_of(&a))
    };
    let (clean, _) = fit(&pos);
    let (with_huge, e) = fit(&huge);
    assert!(
        e.contains("1 rows not finite or beyond the sensor's range skipped"),
        "{e}"
    );
    let k = |j: &serde_json::Value| {
        j["profile"]["accelerometer"]["scale"][0][0]
            .as_f64()
            .unwrap()
    };
    assert!(
        (k(&clean) - k(&with_huge)).abs() < 1e-3,
        "{} vs {}",
        k(&clean),
        k(&with_huge)
    );
}

/// The parameter tables in docs/filters.md are the filters' own (`inclino filters --markdown`).
#[test]
fn the_docs_parameter_tables_are_the_filters_own() {
    let out = inclino()
        .args(["filters", "--markdown"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let tables = String::from_utf8(out).unwrap();
    let doc = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/filters.md"),
    )
    .unwrap();
    let start = "<!-- parameters: the output of `inclino filters --markdown` -->\n";
    let from = doc.find(start).expect("the parameters section") + start.len();
    let to = doc.find("<!-- end of parameters -->").expect("its end");
    assert_eq!(
        doc[from..to].trim_end(),
        tables.trim_end(),
        "docs/filters.md: run `inclino filters --markdown` and paste it between the markers"
    );
}

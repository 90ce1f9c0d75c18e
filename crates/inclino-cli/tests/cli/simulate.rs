//! `inclino simulate`: logs, sidecars and raw columns from the simulator.
use super::*;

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
fn the_road_model_takes_its_parameters_by_name_and_refuses_the_rest() {
    let dir = tempfile::tempdir().unwrap();
    let drive = |name: &str, road: &[&str]| {
        let out = dir.path().join(name);
        let mut c = inclino();
        c.args(["simulate", "town", "--duration", "60", "--seed", "3"]);
        for r in road {
            c.args(["--road", r]);
        }
        c.arg("-o").arg(&out).assert().success();
        std::fs::read_to_string(out).unwrap()
    };
    // An engine shaking three times harder: the same drive, another accelerometer at rest.
    let (model, shaking) = (drive("a.csv", &[]), drive("b.csv", &["engine_m_s2=0.36"]));
    let first_rows = |log: &str| log.lines().nth(10).unwrap().to_string();
    assert_ne!(first_rows(&model), first_rows(&shaking));
    assert_eq!(model.lines().count(), shaking.lines().count());
    let err = |args: &[&str]| {
        let a = inclino().args(args).assert().failure();
        String::from_utf8_lossy(&a.get_output().stderr).to_string()
    };
    let x = dir.path().join("x.csv");
    let x = x.to_str().unwrap();
    let e = err(&["simulate", "town", "--road", "engine=3", "-o", x]);
    assert!(
        e.contains("unknown road parameter `engine`") && e.contains("engine_m_s2"),
        "{e}"
    );
    let e = err(&["simulate", "town", "--road", "lever_arm_m=50", "-o", x]);
    assert!(e.contains("lever_arm_m") && e.contains("-5–10"), "{e}");
    let e = err(&["simulate", "town", "--road", "engine_m_s2", "-o", x]);
    assert!(e.contains("NAME=VALUE"), "{e}");
    let e = err(&["simulate", "static", "--road", "engine_m_s2=1", "-o", x]);
    assert!(e.contains("--road is an option of the road drives"), "{e}");
    let e = err(&[
        "experiment",
        "vehicle",
        "--variant",
        "vehicle",
        "--road",
        "engine_m_s2=1",
    ]);
    assert!(e.contains("--road are options of the road drives"), "{e}");
    // A wheel speed off by more than a factor of 2 is no scale error.
    let e = err(&[
        "experiment",
        "vehicle",
        "--variant",
        "town",
        "--speed-scale=0",
    ]);
    assert!(e.contains("--speed-scale") && e.contains("0.5–2"), "{e}");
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

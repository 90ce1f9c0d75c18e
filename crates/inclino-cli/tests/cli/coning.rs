//! `inclino coning`: the strapdown accuracy study.
use super::*;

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

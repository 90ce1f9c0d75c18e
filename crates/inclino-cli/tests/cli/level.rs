//! `inclino level`: the mount from rests and a drive.
use super::*;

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
            // ("": one position, level ground assumed.)
            .args((!b.is_empty()).then(|| p(b)))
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
    // Levelled in two positions, the mount is square to the direction of travel in pitch too.
    assert!(get(&real, "drive_pitch_left_deg").abs() < 0.5, "{real}");
    assert!(get(&real, "drive_pitch_left_sigma_deg") < 1.0, "{real}");
    // Levelled in one position on that 2° slope, the mount's pitch is 2° off: the drive says so.
    let one = level(&["--drive", drive.to_str().unwrap()], "rest1.csv", "");
    let off = get(&one, "mount_pitch_deg") + 4.0;
    assert!(off.abs() > 1.5, "{one}");
    assert!(
        (get(&one, "drive_pitch_left_deg") + off).abs() < 0.5,
        "levelling {off}° off: {one}"
    );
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

/// A sensor pitched 30° in the vehicle, not levelled: the vehicle profile, which takes it to be
/// about level, says so and names `inclino level`; with the profile `level` writes from the
/// drive's first seconds at rest it says nothing (and the general profile, which assumes no
/// mount, never does).
#[test]
fn a_sensor_far_from_level_in_the_vehicle_is_reported_until_it_is_levelled() {
    let dir = tempfile::tempdir().unwrap();
    let drive = dir.path().join("drive.csv");
    inclino()
        .args([
            "simulate",
            "town",
            "--duration",
            "60",
            "--mount-deg",
            "0,30,0",
        ])
        .args(["--sensor", "mpu6050-calibrated", "-o"])
        .arg(&drive)
        .assert()
        .success();
    let stderr = |args: &[&str]| evaluate_stderr(&drive, args);
    let e = stderr(&["--motion-profile", "vehicle", "--no-speed"]);
    assert!(
        e.contains("drive.csv: the sensor sits 3") && e.contains("inclino level"),
        "{e}"
    );
    assert!(!stderr(&[]).contains("from level"));
    let profile = dir.path().join("mount.toml");
    inclino()
        .arg("level")
        .arg(&drive)
        .args(["--to-s", "4", "-o"])
        .arg(&profile)
        .assert()
        .success();
    let calibration = profile.to_str().unwrap();
    let e = stderr(&["--motion-profile", "vehicle", "--calibration", calibration]);
    assert!(!e.contains("from level"), "{e}");
}

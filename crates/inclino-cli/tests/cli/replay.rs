//! `inclino replay`: the attitude CSV, its status columns, the offline smoother, and outputs that never leave a half-written file.
use super::*;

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

/// `--offline` uses the log's speed column like the causal filter does (without it the general
/// profile reads every turn as tilt).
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

/// `-o /dev/null` (or a named pipe) writes to the device: the output is never replaced by a
/// regular file, which, run as root, would break every later program that reads `/dev/null`.
#[cfg(unix)]
#[test]
fn a_device_or_a_pipe_as_output_stays_what_it_is() {
    use std::os::unix::fs::FileTypeExt;
    let null = std::path::Path::new("/dev/null");
    if std::fs::metadata(null).is_ok_and(|m| m.file_type().is_char_device()) {
        let replay: Vec<std::ffi::OsString> = vec![
            "replay".into(),
            data("01_undisturbed_slow_rotation_A.csv.gz").into(),
        ];
        let simulate: Vec<std::ffi::OsString> = ["simulate", "static", "--duration", "2"]
            .map(Into::into)
            .to_vec();
        for command in [replay, simulate] {
            inclino()
                .args(&command)
                .arg("-o")
                .arg(null)
                .assert()
                .success();
            assert!(
                std::fs::metadata(null)
                    .unwrap()
                    .file_type()
                    .is_char_device(),
                "{command:?}"
            );
        }
        assert!(!std::path::Path::new("/dev/null.json").exists());
    }
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("attitude");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    if made.is_ok_and(|s| s.success()) {
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
        };
        let input = write_tmp(&dir, "s.csv", &static_log(300, |_, _| None));
        inclino()
            .arg("replay")
            .arg(&input)
            .arg("-o")
            .arg(&fifo)
            .assert()
            .success();
        let text = reader.join().unwrap();
        assert_eq!(
            text.lines().count(),
            301,
            "header and 300 rows through the pipe"
        );
        assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    }
}

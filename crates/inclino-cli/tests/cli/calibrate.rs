//! `inclino calibrate`: round trips through the simulator, refusals, g-sensitivity, the speed source's age.
use super::*;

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
    // Measured here: 0.20 s (the fixes are 0.20–0.21 s old; also 0.20 s on the 300 s drive).
    assert!((0.16..=0.24).contains(&age), "{v}");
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

/// A simulated static recording of sensor 2 (`mpu6050-calibrated`) through `temperature`.
fn simulate_warming(
    dir: &tempfile::TempDir,
    name: &str,
    temperature: &str,
    duration: &str,
    rate: &str,
) -> PathBuf {
    let p = dir.path().join(name);
    inclino()
        .args([
            "simulate",
            "static",
            "--rate",
            rate,
            "--duration",
            duration,
            "--seed",
            "2",
        ])
        .args([
            "--sensor",
            "mpu6050-calibrated",
            "--temperature",
            temperature,
            "-o",
        ])
        .arg(&p)
        .assert()
        .success();
    p
}

/// `calibrate thermal`: a warm-up is fitted; a log without temperature, a swing too small and a
/// temperature that jumps are refused with what to do, and nothing is written.
#[test]
fn calibrate_thermal_fits_a_warm_up_and_refuses_what_cannot_be_fitted() {
    let dir = tempfile::tempdir().unwrap();
    let sim = |name: &str, temperature: &str, duration: &str| {
        simulate_warming(&dir, name, temperature, duration, "20")
    };
    let warm = sim("warm.csv", "warm-up", "1800");
    let a = inclino()
        .args(["calibrate", "thermal", "--json"])
        .arg(&warm)
        .assert()
        .success();
    let j = json_of(&a);
    assert!(
        j["min_c"].as_f64().unwrap() < 12.5 && j["max_c"].as_f64().unwrap() > 43.0,
        "{j}"
    );
    for axis in j["accel_mg"]
        .as_array()
        .unwrap()
        .iter()
        .chain(j["gyro_deg_s"].as_array().unwrap())
    {
        let order = axis["order"].as_u64().unwrap();
        assert!((1..=3).contains(&order), "{axis}");
    }
    let text = inclino()
        .args(["calibrate", "thermal"])
        .arg(&warm)
        .assert()
        .success();
    let out = String::from_utf8_lossy(&text.get_output().stdout).to_string();
    assert!(
        out.contains("| az |") && out.contains("valid over"),
        "{out}"
    );
    // Refusals.
    let constant = sim("constant.csv", "constant", "120");
    let e = stderr_of(
        &inclino()
            .args(["calibrate", "thermal"])
            .arg(&constant)
            .assert()
            .failure(),
    );
    assert!(e.contains("at least 10 °C are needed; record"), "{e}");
    let plain = dir.path().join("plain.csv");
    inclino()
        .args([
            "simulate",
            "static",
            "--rate",
            "20",
            "--duration",
            "60",
            "-o",
        ])
        .arg(&plain)
        .assert()
        .success();
    let e = stderr_of(
        &inclino()
            .args(["calibrate", "thermal"])
            .arg(&plain)
            .assert()
            .failure(),
    );
    assert!(e.contains("no `temp_c` column"), "{e}");
    let text = std::fs::read_to_string(&warm).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let row = lines[5000].clone();
    let (head, _) = row.rsplit_once(',').unwrap();
    lines[5000] = format!("{head},85.0");
    let jumpy = dir.path().join("jumpy.csv");
    std::fs::write(&jumpy, lines.join("\n") + "\n").unwrap();
    let e = stderr_of(
        &inclino()
            .args(["calibrate", "thermal"])
            .arg(&jumpy)
            .assert()
            .failure(),
    );
    assert!(
        e.contains("line 5001") && e.contains("jumps") && e.contains("bad read"),
        "{e}"
    );
    assert_eq!(e.lines().count(), 1, "{e}");
}

/// The thermal profile in use: a sensor calibrated on a warm-up holds its tilt through a cold
/// start (10 → 40 °C over 30 min) that moves it by tenths of a degree uncompensated.
#[test]
fn a_thermal_profile_holds_the_tilt_through_a_cold_start() {
    let dir = tempfile::tempdir().unwrap();
    let sim = |name: &str, temperature: &str, duration: &str| {
        simulate_warming(&dir, name, temperature, duration, "50")
    };
    let warm = sim("warm.csv", "warm-up", "2400");
    let cold = sim("cold.csv", "cold-start", "1800");
    let profile = dir.path().join("thermal.toml");
    inclino()
        .args(["calibrate", "thermal"])
        .arg(&warm)
        .arg("-o")
        .arg(&profile)
        .assert()
        .success();
    let toml = std::fs::read_to_string(&profile).unwrap();
    assert!(
        toml.contains("[accelerometer.thermal]") && toml.contains("coefficients_deg_s"),
        "{toml}"
    );
    // Tilt error over the last 50 s minus over the first 50 s after 10 s, the larger of roll and
    // pitch.
    let drift = |extra: &[&std::ffi::OsStr]| {
        let out = dir.path().join("att.csv");
        inclino()
            .arg("replay")
            .arg(&cold)
            .args(extra)
            .arg("-o")
            .arg(&out)
            .assert()
            .success();
        let rows = csv_rows(&std::fs::read_to_string(&out).unwrap());
        let truth = csv_rows(&std::fs::read_to_string(&cold).unwrap());
        let err = |k: usize| {
            let q = inclino_core::nalgebra::UnitQuaternion::from_quaternion(
                inclino_core::nalgebra::Quaternion::new(
                    truth[k][7],
                    truth[k][8],
                    truth[k][9],
                    truth[k][10],
                ),
            );
            let (r, p, _) = q.euler_angles();
            [rows[k][5] - r.to_degrees(), rows[k][6] - p.to_degrees()]
        };
        let mean = |ks: std::ops::Range<usize>| {
            let n = ks.len() as f64;
            ks.map(err)
                .fold([0.0, 0.0], |a, e| [a[0] + e[0] / n, a[1] + e[1] / n])
        };
        let n = rows.len();
        let (a, b) = (mean(500..3000), mean(n - 2500..n));
        (b[0] - a[0]).abs().max((b[1] - a[1]).abs())
    };
    let raw = drift(&[]);
    let compensated = drift(&["--calibration".as_ref(), profile.as_os_str()]);
    assert!(raw > 0.1, "uncompensated drift {raw:.3}°");
    assert!(
        compensated < 0.03,
        "compensated drift {compensated:.4}° (uncompensated {raw:.3}°)"
    );
}

//! `inclino evaluate`: the pinned figures of every filter on the vendored trials and the real drive, the motion profiles, and the settling.
use super::*;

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

/// The vendored real drive (comma2k19, a car on a highway, the log starting at speed): every
/// filter pinned, and the vehicle profile with and without the car's CAN speed.
#[test]
fn every_filter_is_pinned_on_the_vendored_real_drive() {
    let drive = real_drive();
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
        ("vehicle", 0.6256),
        ("default", 0.9211),
        ("default:offline", 0.6131),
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
        (got - 0.7590).abs() <= 0.01 * 0.7590,
        "vehicle without speed: {got}"
    );
}

/// Switched on (or restarted) at any of seven moments of the real drive, 0 to 30 s into it, the
/// vehicle profile with the car's CAN speed scores as from the log's start (measured 0.58° to
/// 0.67°; from the start 0.626°): with a speed input the moment of switch-on does not matter.
/// The rows before it are not read, and the 10 s of settling count from it.
#[test]
fn switched_on_at_any_moment_of_the_real_drive_with_its_speed_the_vehicle_profile_holds() {
    let score = |start_s: f64| {
        let v = json_of(
            &inclino()
                .arg("evaluate")
                .arg(real_drive())
                .args(["--motion-profile", "vehicle", "--json", "--start-s"])
                .arg(start_s.to_string())
                .assert()
                .success(),
        );
        assert_eq!(v["start_s"].as_f64(), Some(start_s));
        let file = &v["files"][0];
        (
            file["inclination_rmse_deg"].as_f64().unwrap(),
            file["scored_samples"].as_u64().unwrap(),
        )
    };
    let (_, from_start) = score(0.0);
    for start_s in [5.0, 10.0, 15.0, 20.0, 25.0, 30.0] {
        let (rmse, scored) = score(start_s);
        assert!(rmse < 0.70, "switched on {start_s} s in: {rmse}°");
        // About 104 rows a second fewer are scored.
        let fewer = (from_start - scored) as f64 / start_s;
        assert!(
            (100.0..110.0).contains(&fewer),
            "{start_s} s: {fewer} rows/s"
        );
    }
    // `compare` switches every filter on at the same moment, with the same figures.
    let v = json_of(
        &inclino()
            .arg("compare")
            .arg(real_drive())
            .args(["--filters", "vehicle", "--json", "--start-s", "25"])
            .assert()
            .success(),
    );
    assert_eq!(v["start_s"].as_f64(), Some(25.0));
    let compared = v["files"][0]["inclination_rmse_deg"]["vehicle"]
        .as_f64()
        .unwrap();
    assert!((compared - score(25.0).0).abs() < 1e-12, "{compared}");
    // A moment before the log or after its end is refused, naming what is wrong.
    let refused = |start_s: &str| {
        stderr_of(
            &inclino()
                .arg("evaluate")
                .arg(real_drive())
                .args(["--motion-profile", "vehicle", "--start-s", start_s])
                .assert()
                .failure(),
        )
    };
    let before = refused("-1");
    assert!(
        before.contains("--start-s -1: a time into the log, at least 0 s"),
        "{before}"
    );
    let after = refused("60");
    assert!(
        after.contains(
            "comma2k19_rav4_highway_60s.csv.gz: the log ends 59.92 s after its first time stamp, before --start-s 60"
        ),
        "{after}"
    );
    let compared_after = stderr_of(
        &inclino()
            .arg("compare")
            .arg(real_drive())
            .args(["--filters", "vehicle", "--start-s", "60"])
            .assert()
            .failure(),
    );
    assert!(
        compared_after
            .contains("the log ends 59.92 s after its first time stamp, before --start-s 60"),
        "{compared_after}"
    );
}

/// The vendored real drive.
fn real_drive() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/vehicle/comma2k19_rav4_highway_60s.csv.gz")
}

/// The real drive as CSV text.
fn real_drive_text() -> String {
    let file = std::io::BufReader::new(std::fs::File::open(real_drive()).unwrap());
    let mut text = String::new();
    std::io::Read::read_to_string(
        &mut inclino_io::log_csv::decompress_if_gz(file, Default::default()).unwrap(),
        &mut text,
    )
    .unwrap();
    text
}

/// The real drive as CSV text with each row's speed cell (row index, text) rewritten by `cell`.
fn real_drive_with_speed(cell: impl Fn(usize, &str) -> String) -> String {
    real_drive_rewritten(&["speed_m_s"], cell)
}

/// The real drive as CSV text with each row's cells of the named `columns` (row index, text)
/// rewritten by `cell`.
fn real_drive_rewritten(columns: &[&str], cell: impl Fn(usize, &str) -> String) -> String {
    let text = real_drive_text();
    let mut lines = text.lines().map(str::to_string);
    let header = lines.next().unwrap();
    let rewritten: Vec<usize> = columns
        .iter()
        .map(|c| header.split(',').position(|h| h == *c).unwrap())
        .collect();
    let mut out = header + "\n";
    for (i, line) in lines.enumerate() {
        let fields: Vec<String> = line
            .split(',')
            .enumerate()
            .map(|(j, f)| {
                if rewritten.contains(&j) {
                    cell(i, f)
                } else {
                    f.to_string()
                }
            })
            .collect();
        out += &fields.join(",");
        out.push('\n');
    }
    out
}

/// An accelerometer in g given as m/s² (a tenth of gravity on average) is reported by
/// `evaluate` and `compare`, naming the file and what to do; the real drive as it is draws no
/// such line.
#[test]
fn an_accelerometer_in_the_wrong_unit_is_reported() {
    let out = real_drive_rewritten(&["ax_m_s2", "ay_m_s2", "az_m_s2"], |_, f| {
        format!("{}", f.parse::<f64>().unwrap() / 9.80665)
    });
    let dir = tempfile::tempdir().unwrap();
    let in_g = dir.path().join("in_g.csv");
    std::fs::write(&in_g, out).unwrap();
    for args in [&[][..], &["--offline"][..]] {
        let e = evaluate_stderr(&in_g, args);
        // (Measured: 0.992 m/s².)
        assert!(
            e.contains("in_g.csv: the accelerometer reads 0.99") && e.contains("a log in g"),
            "{e}"
        );
        let e = evaluate_stderr(&real_drive(), args);
        assert!(!e.contains("the accelerometer reads"), "{e}");
    }
    // `compare` reports what its first filter's run found in each log.
    let a = inclino().arg("compare").arg(&in_g).assert().success();
    let e = String::from_utf8_lossy(&a.get_output().stderr).to_string();
    assert!(e.contains("in_g.csv: the accelerometer reads 0.99"), "{e}");
}

/// A speed in km/h given as m/s (3.6 times the speed) makes the vehicle profile's estimate of the
/// input's scale run far from 1, and `evaluate` says so, naming the file and what to check; so
/// does a speed whose forward is negative (taken as reversing), and it names the sign; the real
/// CAN speed as it is draws no such line.
#[test]
fn a_speed_in_the_wrong_unit_is_reported() {
    let out = real_drive_with_speed(|_, f| match f.parse::<f64>() {
        Ok(v) => format!("{}", v * 3.6),
        Err(_) => f.to_string(),
    });
    let dir = tempfile::tempdir().unwrap();
    let kmh = dir.path().join("kmh.csv");
    std::fs::write(&kmh, out).unwrap();
    let warned = |log: &std::path::Path| evaluate_stderr(log, &["--motion-profile", "vehicle"]);
    let e = warned(&kmh);
    assert!(
        e.contains("kmh.csv: the speed input reads") && e.contains("km/h"),
        "{e}"
    );
    assert!(!e.contains("negative"), "{e}");
    // A signed source whose forward is negative: the same line, and the sign named.
    let negated = dir.path().join("negated.csv");
    let out = real_drive_with_speed(|_, f| match f.parse::<f64>() {
        Ok(v) => format!("{}", -v),
        Err(_) => f.to_string(),
    });
    std::fs::write(&negated, out).unwrap();
    let e = warned(&negated);
    assert!(
        e.contains("negated.csv: the speed input reads")
            && e.contains("negated.csv: 100 % of the speed input's values are negative"),
        "{e}"
    );
    let e = warned(&real_drive());
    assert!(!e.contains("the speed input reads"), "{e}");
}

/// A speed source that stops (it reads 0 from 30 s into the real drive, which never stops) is
/// reported from the line where it began to read 0 while the IMU showed no rest; the drive as it
/// is draws no such line.
#[test]
fn a_speed_source_that_reads_zero_while_driving_is_reported() {
    let out = real_drive_with_speed(|i, f| {
        if i < 3100 {
            f.to_string()
        } else {
            "0".to_string()
        }
    });
    let dir = tempfile::tempdir().unwrap();
    let stopped = dir.path().join("stopped.csv");
    std::fs::write(&stopped, out).unwrap();
    let stderr = |log: &std::path::Path| evaluate_stderr(log, &["--motion-profile", "vehicle"]);
    // (Row 3100 is line 3102; measured: 30 s.)
    let e = stderr(&stopped);
    assert!(
        e.contains("stopped.csv:3102: the speed input reads 0 for 30 s")
            && e.contains("--no-speed"),
        "{e}"
    );
    let e = stderr(&real_drive());
    assert!(!e.contains("reads 0"), "{e}");
}

/// The vehicle profile's inclination RMSE on a log given as CSV text (a rewritten real drive), °.
fn vehicle_rmse_of(text: &str) -> f64 {
    let dir = tempfile::tempdir().unwrap();
    let log = write_tmp(&dir, "drive.csv", text);
    let v = json_of(
        &inclino()
            .arg("evaluate")
            .arg(&log)
            .args(["--motion-profile", "vehicle", "--json"])
            .assert()
            .success(),
    );
    v["files"][0]["inclination_rmse_deg"].as_f64().unwrap()
}

/// A speed slower than the IMU, merged into its log with empty cells between its values (a
/// 10 Hz CAN or GNSS speed in a 104 Hz log): the real drive with its speed kept on every tenth
/// row only is read, and scores as with the speed on every row.
#[test]
fn a_speed_on_every_tenth_row_with_empty_cells_between_scores_as_the_full_one() {
    let out = real_drive_with_speed(|i, f| {
        if i % 10 == 0 {
            f.to_string()
        } else {
            String::new()
        }
    });
    let got = vehicle_rmse_of(&out);
    // (Measured 0.626°; every row 0.626°, without a speed 0.759°.)
    assert!(
        (got - 0.6256).abs() < 0.02,
        "speed on every tenth row: {got}"
    );
}

/// A speed slower than the IMU whose last value is written on every row until the next (a
/// logger that holds a 1 Hz GNSS speed): the real drive with its CAN speed kept once a second
/// and twice, held between. The repeats within the source's interval are the same reading and
/// are skipped, so the drive scores no worse than with empty cells between (measured 0.586° and
/// 0.587°; with empty cells 0.722° and 0.603°; each repeat taken as a new reading, 0.834° and
/// 0.695°; with the speed on every row, 0.626°). A logger that holds the last fix through an
/// outage (rows 2080–3120, 20–30 s in, at 1 Hz): after the interval the IMU shows the value
/// stale, and it is skipped too (measured 0.602°; each repeat after the interval taken as a new
/// reading, 0.708°).
#[test]
fn a_speed_held_on_the_rows_between_its_readings_costs_no_more_than_empty_cells() {
    for (every, outage, most_deg) in [(104, 0..0, 0.68), (52, 0..0, 0.65), (104, 2080..3120, 0.66)]
    {
        let kept = std::cell::RefCell::new(String::new());
        let out = real_drive_with_speed(|i, f| {
            if i % every == 0 && !outage.contains(&i) {
                *kept.borrow_mut() = f.to_string();
            }
            kept.borrow().clone()
        });
        let got = vehicle_rmse_of(&out);
        assert!(got < most_deg, "kept every {every} rows, held: {got}°");
    }
}

/// The real drive's CAN speed declared late (`speed_delay_s`; it is near current): each input is
/// compared with the estimate of that long ago, so the filter is wrong by what the car's speed
/// changed in the difference, and no more. (Measured 0.622°, 0.697° and 0.985° for 0.2, 0.5 and
/// 1 s, against 0.626° undeclared; 172°, 103° and 160° where a correction did not move the
/// estimates of the past it was compared with.)
#[test]
fn a_speed_declared_later_than_it_is_costs_the_real_drive_little() {
    let drive = real_drive();
    for (delay_s, most_deg) in [(0.2, 0.7), (0.5, 0.8), (1.0, 1.2)] {
        let v = json_of(
            &inclino()
                .arg("evaluate")
                .arg(&drive)
                .args(["--motion-profile", "vehicle", "--json", "--param"])
                .arg(format!("speed_delay_s={delay_s}"))
                .assert()
                .success(),
        );
        let got = v["files"][0]["inclination_rmse_deg"].as_f64().unwrap();
        assert!(got < most_deg, "declared {delay_s} s late: {got}°");
    }
}

/// The vehicle profile's 1σ is honest on the real drive: roll and pitch errors within the reported
/// 2σ for at least 90 % of the scored samples (from 10 s after the switch-on), with and without
/// the CAN speed, switched on at the log's start and 25 s into it (the hardest of its starts: the
/// first second's measurements send the speed the wrong way; measured 100 % for each, where the
/// slip error of the estimated speed alone gave 46 % there); and without a speed, on a highway
/// with hardly a turn, it says it is still initialising; with the CAN speed, only until the
/// unsigned speed's sign is known.
#[test]
fn the_vehicle_profiles_sigma_is_honest_on_the_real_drive() {
    use inclino_core::angles::EulerZyx;
    let drive = real_drive();
    let all: Vec<_> = inclino_io::LogReader::open(&drive)
        .unwrap()
        .map(|r| r.unwrap())
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let late = dir.path().join("from25s.csv");
    let full_text = real_drive_text();
    let mut lines = full_text.lines();
    let mut text_from_25s = lines.next().unwrap().to_string() + "\n";
    for line in lines {
        let t: f64 = line.split(',').next().unwrap().parse().unwrap();
        if t >= 25.0 {
            text_from_25s += line;
            text_from_25s.push('\n');
        }
    }
    std::fs::write(&late, text_from_25s).unwrap();
    for (log, start_s) in [(drive.clone(), 0.0), (late, 25.0)] {
        let truth: Vec<_> = all.iter().filter(|r| r.t_s >= start_s).collect();
        for speed in [true, false] {
            let out = dir.path().join("out.csv");
            let mut cmd = inclino();
            cmd.arg("replay")
                .arg(&log)
                .args(["--motion-profile", "vehicle", "--with-status", "-o"])
                .arg(&out);
            if !speed {
                cmd.arg("--no-speed");
            }
            cmd.assert().success();
            let text = std::fs::read_to_string(&out).unwrap();
            let [roll, pitch, sr, sp, init] = csv_columns(
                &text,
                [
                    "roll_deg",
                    "pitch_deg",
                    "roll_sigma_deg",
                    "pitch_sigma_deg",
                    "initialising",
                ],
            );
            let rows = csv_rows(&text);
            assert_eq!(rows.len(), truth.len());
            let (mut within, mut scored, mut initialising, mut last_initialising_s) =
                (0, 0, 0, 0.0);
            for (row, rec) in rows.iter().zip(&truth) {
                if rec.t_s < start_s + 10.0 {
                    continue;
                }
                let t = EulerZyx::from_quaternion(&rec.truth.unwrap());
                let dr = (row[roll] - t.roll_rad.to_degrees()).abs();
                let dp = (row[pitch] - t.pitch_rad.to_degrees()).abs();
                scored += 1;
                within += usize::from(dr <= 2.0 * row[sr] && dp <= 2.0 * row[sp]);
                if row[init] > 0.5 {
                    initialising += 1;
                    last_initialising_s = rec.t_s - start_s;
                }
            }
            let share = within as f64 / scored as f64;
            assert!(
                share >= 0.9,
                "from {start_s} s, speed {speed}: {share} within 2σ"
            );
            if speed {
                // With the CAN speed, initialising only while the unsigned speed's sign is
                // tested (switched on at speed: the first change of speed decides it; measured
                // 11.1 s after the switch-on at 0 and at 25 s).
                assert!(
                    last_initialising_s < 12.0,
                    "from {start_s} s: initialising with the CAN speed until {last_initialising_s} s"
                );
            } else {
                assert_eq!(
                    initialising, scored,
                    "from {start_s} s: the speed is never known without a speed here"
                );
            }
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
        ("vehicle", [0.7468, 27.9952, 0.9274]),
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

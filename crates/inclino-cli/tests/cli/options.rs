//! Options and settings files of every command: names, numbers, profiles, filter configs, outputs that are inputs, and the docs' parameter tables.
use super::*;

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

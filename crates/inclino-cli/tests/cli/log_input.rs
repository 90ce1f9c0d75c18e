//! Logs as they come: missing columns, non-numbers, NaN rows, time going backwards, gaps, empty files, a power cut, impossible samples (every command that reads a log).
use super::*;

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

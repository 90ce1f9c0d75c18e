//! `inclino allan`: Allan deviation of a static log.
use super::*;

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

//! `inclino tune`: the parameter search.
use super::*;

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

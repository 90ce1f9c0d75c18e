//! `inclino demo`: the built-in trial.
use super::*;

#[test]
fn demo_runs_on_the_built_in_trial() {
    let out = inclino()
        .arg("demo")
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8(out).unwrap();
    assert!(
        text.contains("k = 0.05") && text.contains("tau = 3 s"),
        "{text}"
    );
}

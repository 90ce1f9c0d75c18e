//! The `inclino` command as a user runs it, one module per command (and one each for the logs and
//! the options that every command reads): outputs, exit codes, and messages on bad input.
#[path = "../common/mod.rs"]
mod common;

use assert_cmd::Command;
use common::{csv_columns, csv_rows};
use std::path::PathBuf;
fn inclino() -> Command {
    Command::cargo_bin("inclino").expect("binary built")
}

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/broad")
        .join(name)
}

const HEADER: &str = "t_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2,qw,qx,qy,qz";

/// A small static log: level, truth identity, `n` rows at 100 Hz, with optional edits.
fn static_log(n: usize, edit: impl Fn(usize, f64) -> Option<String>) -> String {
    let mut s = format!("{HEADER}\n");
    for i in 0..n {
        let t = i as f64 * 0.01;
        match edit(i, t) {
            Some(row) => s += &row,
            None => s += &format!("{t},0,0,0,0,0,9.81,1,0,0,0"),
        }
        s.push('\n');
    }
    s
}

/// What `evaluate LOG ARGS…` says on stderr (it must succeed).
fn evaluate_stderr(log: &std::path::Path, args: &[&str]) -> String {
    let a = inclino()
        .arg("evaluate")
        .arg(log)
        .args(args)
        .assert()
        .success();
    String::from_utf8_lossy(&a.get_output().stderr).to_string()
}

fn write_tmp(dir: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
    let p = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn json_of(a: &assert_cmd::assert::Assert) -> serde_json::Value {
    serde_json::from_slice(&a.get_output().stdout).expect("JSON on stdout")
}

fn stderr_of(a: &assert_cmd::assert::Assert) -> String {
    String::from_utf8_lossy(&a.get_output().stderr).to_string()
}

mod allan;
mod cab;
mod calibrate;
mod coning;
mod demo;
mod docs;
mod evaluate;
mod experiment;
mod level;
mod log_input;
mod options;
mod replay;
mod run;
mod simulate;
mod tune;

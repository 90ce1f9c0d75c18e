//! `inclino run`: the instrument on a fake Firmata board, PWM sysfs, simulated drives, GNSS, replays, signals and closed pipes.
use super::*;

mod instrument {
    use super::*;
    use inclino_io::firmata::fake::{run_fake_board, FakeBoard, FakeLog};
    use inclino_mpu6050::{to_si, Config, RawSample};
    use serialport::SerialPort;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::{Arc, Mutex};
    use std::time::{Duration, Instant};

    struct Fake {
        path: String,
        stop: Arc<AtomicBool>,
        log: Arc<Mutex<FakeLog>>,
        thread: Option<std::thread::JoinHandle<std::io::Result<()>>>,
        _slave: serialport::TTYPort,
    }

    impl Drop for Fake {
        fn drop(&mut self) {
            self.stop.store(true, Ordering::Relaxed);
            if let Some(t) = self.thread.take() {
                let _ = t.join();
            }
        }
    }

    /// A fake StandardFirmata board on a pty, playing a slow tilt: pitch 10° sin(0.5 t).
    fn fake(who_am_i: Option<u8>, not_firmata: bool) -> Fake {
        let (mut master, slave) = serialport::TTYPort::pair().expect("pty pair");
        master.set_timeout(Duration::from_millis(2)).unwrap();
        let path = slave.name().expect("pty name");
        let stop = Arc::new(AtomicBool::new(false));
        let log = Arc::new(Mutex::new(FakeLog::default()));
        let sample = Box::new(|n: u64| {
            let t = n as f64 * 0.01;
            let pitch = 10f64.to_radians() * (0.5 * t).sin();
            let g = 16384.0;
            let rate = 10f64.to_radians() * 0.5 * (0.5 * t).cos();
            RawSample {
                accel: [
                    (-pitch.sin() * g).round() as i16,
                    0,
                    (pitch.cos() * g).round() as i16,
                ],
                temperature: 0,
                gyro: [0, (rate.to_degrees() * 131.0).round() as i16, 0],
            }
            .to_bytes()
        });
        let (s, l) = (stop.clone(), log.clone());
        let thread = std::thread::spawn(move || {
            run_fake_board(
                master,
                FakeBoard {
                    who_am_i,
                    not_firmata,
                    sample,
                },
                s,
                l,
            )
        });
        Fake {
            path,
            stop,
            log,
            thread: Some(thread),
            _slave: slave,
        }
    }

    #[test]
    fn run_on_a_fake_standard_firmata_logs_every_sample_and_drives_the_servos() {
        let f = fake(Some(0x68), false);
        let dir = tempfile::tempdir().unwrap();
        let log_path = dir.path().join("run.csv");
        let out = inclino()
            .args([
                "run",
                "--port",
                &f.path,
                "--no-tui",
                "--duration",
                "5",
                "--log",
            ])
            .arg(&log_path)
            .timeout(Duration::from_secs(40))
            .assert()
            .success();
        let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
        let text = std::fs::read_to_string(&log_path).unwrap();
        let rows = csv_rows(&text);
        assert!(rows.len() >= 495, "{} rows; {err}", rows.len());
        // Device time: 100 samples per second at the 10 ms interval.
        let span = rows.last().unwrap()[0] - rows[0][0];
        let rate = (rows.len() - 1) as f64 / span;
        assert!(rate >= 95.0, "rate {rate}");
        // The logged sensor values are exactly the played-back bursts after conversion.
        let fl = f.log.lock().unwrap().clone();
        let cfg = Config::default();
        for (row, burst) in rows.iter().zip(&fl.bursts) {
            let s = to_si(&RawSample::from_bytes(burst), &cfg);
            assert_eq!(row[1], s.gyro_rad_s[0]);
            assert_eq!(row[5], s.accel_m_s2[1]);
            assert_eq!(row[6], s.accel_m_s2[2]);
        }
        // Servos: both attached, pitch pulses follow the logged pitch within 1° of dial angle.
        assert!(
            fl.servo_writes.iter().any(|w| w.0 == 9) && fl.servo_writes.iter().any(|w| w.0 == 10)
        );
        let last_pitch_us = fl.servo_writes.iter().rev().find(|w| w.0 == 9).unwrap().1 as f64;
        let last_pitch_deg = rows.last().unwrap()[13];
        let dial = inclino_core::servo_dial::DialParams {
            scale: 1.5,
            ..Default::default()
        };
        assert!(
            (dial.pointer_of_pulse(last_pitch_us) - dial.pointer_deg(last_pitch_deg)).abs()
                <= 1.0 + dial.dead_band_deg,
            "{last_pitch_us} µs vs pitch {last_pitch_deg}"
        );
        assert!(err.contains("latency"), "{err}");
    }

    #[test]
    fn no_mpu6050_and_not_firmata_are_reported_within_5_s() {
        let f = fake(None, false);
        let t = Instant::now();
        let a = inclino()
            .args(["run", "--port", &f.path, "--no-tui", "--duration", "1"])
            .timeout(Duration::from_secs(20))
            .assert()
            .failure();
        assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
        let e = String::from_utf8_lossy(&a.get_output().stderr).to_string();
        assert!(
            e.contains("no MPU6050 at 0x68 — check SDA→A4, SCL→A5, 3.3 V"),
            "{e}"
        );
        drop(f);
        let f = fake(Some(0x68), true);
        let t = Instant::now();
        let a = inclino()
            .args(["run", "--port", &f.path, "--no-tui", "--duration", "1"])
            .timeout(Duration::from_secs(20))
            .assert()
            .failure();
        assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
        let e = String::from_utf8_lossy(&a.get_output().stderr).to_string();
        assert!(e.contains("StandardFirmata"), "{e}");
    }

    #[test]
    fn run_on_the_simulated_drive_logs_a_replayable_file() {
        let dir = tempfile::tempdir().unwrap();
        let log_path = dir.path().join("sim.csv");
        inclino()
            .args([
                "run",
                "--speed",
                "0",
                "--duration",
                "60",
                "--no-tui",
                "--log",
            ])
            .arg(&log_path)
            .assert()
            .success();
        let v = json_of(
            &inclino()
                .arg("evaluate")
                .arg(&log_path)
                .arg("--json")
                .assert()
                .success(),
        );
        assert!(v["mean_inclination_rmse_deg"].as_f64().unwrap() < 0.5);
        let a = inclino()
            .args(["dial-face", "--axis", "roll", "-o"])
            .arg(dir.path().join("f.svg"))
            .assert()
            .success();
        drop(a);
        assert!(std::fs::read_to_string(dir.path().join("f.svg"))
            .unwrap()
            .contains("ROLL"));
    }
}

/// Ctrl-C, SIGTERM (a system shutting down) and SIGHUP (the terminal gone) all close the log
/// cleanly (SIGTERM and SIGHUP once killed the process with the last 0.3 s unwritten and the
/// gzip stream unfinished).
#[test]
fn ctrl_c_sigterm_and_sighup_flush_and_close_the_log() {
    for signal in ["-INT", "-TERM", "-HUP"] {
        closes_the_log_on(signal);
    }
}

fn closes_the_log_on(signal: &str) {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("run.csv.gz");
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("inclino"))
        .args(["run", "--no-tui", "--log"])
        .arg(&log)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(2500));
    let ok = std::process::Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
    let status = child.wait().unwrap();
    assert!(status.success(), "{signal}: exit status {status:?}");
    // A gzip stream that was finished properly reads back to the end, every row complete.
    let rows: Vec<_> = inclino_io::LogReader::open(&log)
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    assert!(rows.len() > 100, "{} rows", rows.len());
}

/// `--pwm-chip`: the dials' pulses go to Linux PWM sysfs channels (a fake chip folder here:
/// the files the kernel provides for an exported channel).
#[test]
fn run_drives_the_servos_through_pwm_sysfs() {
    let chip = tempfile::tempdir().unwrap();
    std::fs::write(chip.path().join("npwm"), "2\n").unwrap();
    std::fs::write(chip.path().join("export"), "").unwrap();
    for c in ["pwm0", "pwm1"] {
        let p = chip.path().join(c);
        std::fs::create_dir(&p).unwrap();
        for f in ["period", "duty_cycle", "enable"] {
            std::fs::write(p.join(f), "0").unwrap();
        }
    }
    // 20 s of the simulated drive, as fast as possible: it ends on the +60° climb.
    inclino()
        .args([
            "run",
            "--sim",
            "vehicle",
            "--duration",
            "20",
            "--speed",
            "0",
            "--no-tui",
        ])
        .arg("--pwm-chip")
        .arg(chip.path())
        .assert()
        .success();
    let read = |c: &str, f: &str| std::fs::read_to_string(chip.path().join(c).join(f)).unwrap();
    assert_eq!(read("pwm0", "period"), "20000000");
    let pitch_ns: u64 = read("pwm0", "duty_cycle").parse().unwrap();
    let roll_ns: u64 = read("pwm1", "duty_cycle").parse().unwrap();
    // Pitch +60° is the end of the dial (2400 µs); roll +26.7° is 130° of travel (1885 µs).
    assert!(
        (2_380_000..=2_400_000).contains(&pitch_ns),
        "pitch pulse {pitch_ns} ns"
    );
    assert!(
        (1_850_000..1_920_000).contains(&roll_ns),
        "roll pulse {roll_ns} ns"
    );
    // On exit the pulses stop.
    assert_eq!(read("pwm0", "enable"), "0");
    assert_eq!(read("pwm1", "enable"), "0");
}

/// A reader that stops early (`inclino replay … -o - | head`) ends the run quietly, the way a
/// Unix tool killed by SIGPIPE does: status 141, no panic, no error message.
#[test]
fn a_closed_pipe_ends_quietly() {
    use std::io::{BufRead, BufReader};
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_inclino"))
        .arg("replay")
        .arg(data("15_undisturbed_fast_translation_A.csv.gz"))
        .args(["-o", "-"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert!(first.starts_with("t_s,"), "{first}");
    // The reader is dropped here: the pipe closes.
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(141), "{err}");
    assert!(!err.contains("panicked") && !err.contains("error"), "{err}");
}

/// `run` on its built-in simulated drive for `duration_s` (as fast as possible, text lines),
/// successfully: its standard output and error.
fn run_simulated_drive(duration_s: u32, extra: &[&str]) -> (String, String) {
    let a = inclino()
        .args(["run", "--speed", "0", "--no-tui", "--duration"])
        .arg(duration_s.to_string())
        .args(extra)
        .assert()
        .success();
    let o = a.get_output();
    (
        String::from_utf8_lossy(&o.stdout).to_string(),
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

/// `run` honours the speed options and refuses `--offline`; the `vehicle` filter reports its
/// speed estimate, which follows the simulated drive's.
#[test]
fn run_honours_the_speed_options_and_shows_the_vehicle_speed() {
    let (out, _) = run_simulated_drive(40, &["--filter", "vehicle", "--no-speed"]);
    let line = out.lines().find(|l| l.starts_with("t=39.890")).unwrap();
    let v: f64 = line
        .split("speed≈")
        .nth(1)
        .and_then(|s| s.trim_end_matches("m/s").parse().ok())
        .unwrap();
    // The drive's speed at 39.88 s is 8.01 m/s; the estimate (from the turns only) is 7.5.
    assert!((v - 8.01).abs() < 1.0, "{line}");
    let roll = |extra: &[&str]| -> f64 {
        let (out, _) = run_simulated_drive(40, extra);
        let line = out
            .lines()
            .find(|l| l.starts_with("t=39.890"))
            .unwrap()
            .to_string();
        line.split("roll=")
            .nth(1)
            .unwrap()
            .split('°')
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    // 43.5° of side slope in a turn: with the drive's speed `default` reads it, without it not.
    let (with, without) = (roll(&[]), roll(&["--no-speed"]));
    assert!(
        (with - 43.5).abs() < 0.5 && (without - 43.5).abs() > 1.0,
        "{with} {without}"
    );
    let e = inclino()
        .args(["run", "--duration", "1", "--offline"])
        .assert()
        .failure();
    assert!(
        String::from_utf8_lossy(&e.get_output().stderr).contains("--offline needs the whole log")
    );
}

/// With a source that has truth (the built-in simulation), `run` closes with the dials' accuracy
/// against it: the drive's own speed makes `default` accurate; without it, a free platform
/// cannot tell a turn from a tilt (docs/commands.md, `experiment vehicle`).
#[test]
fn run_scores_the_dials_against_the_simulations_truth() {
    let rmse = |extra: &[&str]| -> (f64, u64) {
        let (_, err) = run_simulated_drive(60, extra);
        let line = err
            .lines()
            .find(|l| l.starts_with("against the source's truth (t ≥ 10 s, "))
            .unwrap_or_else(|| panic!("no accuracy line in {err}"));
        let count = line
            .split(", ")
            .nth(1)
            .and_then(|s| s.split(' ').next())
            .and_then(|s| s.parse().ok())
            .unwrap();
        let incl = line
            .split("inclination RMSE ")
            .nth(1)
            .and_then(|s| s.trim_end_matches('°').parse().ok())
            .unwrap();
        (incl, count)
    };
    // Measured: 0.099° with the speed, 4.04° without (5001 samples from 10 s to 60 s at 100 Hz).
    let (with, count) = rmse(&[]);
    let (without, _) = rmse(&["--no-speed"]);
    assert_eq!(count, 5001);
    assert!(with < 0.2 && without > 2.0, "{with} {without}");
}

/// `run --gnss PORT`: a receiver's NMEA speed fixes (here 10 knots, at 5 Hz on a pty) are the
/// speed input, and the log records each on the row where it arrived (NaN between), so that a
/// replay gives the same input.
#[test]
fn run_takes_the_speed_from_a_gnss_receiver() {
    use serialport::SerialPort;
    use std::io::Write;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    let (mut master, slave) = serialport::TTYPort::pair().expect("pty pair");
    let path = slave.name().expect("pty name");
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let writer = std::thread::spawn(move || {
        let body = "GPRMC,120000,A,4807.038,N,01131.000,E,010.0,084.4,230394,,";
        let sum = body.bytes().fold(0u8, |x, b| x ^ b);
        let line = format!("${body}*{sum:02X}\r\n");
        while !s.load(Ordering::Relaxed) {
            let _ = master.write_all(b"$GPGSV,noise\r\n");
            let _ = master.write_all(line.as_bytes());
            std::thread::sleep(std::time::Duration::from_millis(200));
        }
    });
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("run.csv");
    let a = inclino()
        .args([
            "run",
            "--speed",
            "1",
            "--duration",
            "2",
            "--no-tui",
            "--gnss",
            &path,
        ])
        .args([
            "--motion-profile",
            "vehicle",
            "--param",
            "speed_delay_s=0.2",
            "--log",
        ])
        .arg(&log)
        .assert()
        .success();
    stop.store(true, Ordering::Relaxed);
    let _ = writer.join();
    drop(slave);
    let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
    assert!(err.contains("speed fixes"), "{err}");
    let text = std::fs::read_to_string(&log).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header.iter().position(|c| *c == "speed_m_s").unwrap();
    let speeds: Vec<f64> = lines
        .filter_map(|l| l.split(',').nth(col).and_then(|v| v.parse::<f64>().ok()))
        .filter(|v| v.is_finite())
        .collect();
    // About 10 fixes in 2 s (fewer on a slow machine), every one 10 knots.
    assert!(speeds.len() >= 3 && speeds.len() <= 15, "{speeds:?}");
    assert!(speeds
        .iter()
        .all(|v| (v - 10.0 * 1852.0 / 3600.0).abs() < 1e-6));
}

/// `run --replay` on hostile time stamps: one before the first row, `NaN`, `inf`, a jump of
/// 990 s; and speeds that cannot be played. No panic (they once ended with status 101, "cannot
/// convert float seconds to Duration"), no wait on a jump (it once slept for it), a clear
/// refusal of the speed.
#[test]
fn run_replay_survives_hostile_time_stamps_and_refuses_impossible_speeds() {
    let dir = tempfile::tempdir().unwrap();
    for (name, stamp) in [
        ("back", "-5"),
        ("nan", "NaN"),
        ("inf", "inf"),
        ("jump", "990"),
    ] {
        let text = static_log(300, |i, t| {
            let t = if i == 100 {
                stamp.to_string()
            } else {
                t.to_string()
            };
            Some(format!("{t},0,0,0,0,0,9.81,1,0,0,0"))
        });
        let log = write_tmp(&dir, &format!("{name}.csv"), &text);
        let started = std::time::Instant::now();
        inclino()
            .args(["run", "--no-tui", "--speed", "1", "--replay"])
            .arg(&log)
            .timeout(std::time::Duration::from_secs(60))
            .assert()
            .success();
        // 3 s of samples at real time, not 990 s.
        assert!(
            started.elapsed().as_secs() < 30,
            "{name}: {:?}",
            started.elapsed()
        );
    }
    let log = write_tmp(&dir, "ok.csv", &static_log(50, |_, _| None));
    for speed in ["1e-22", "-1", "NaN", "inf"] {
        let a = inclino()
            .args(["run", "--no-tui", "--speed", speed, "--replay"])
            .arg(&log)
            .assert()
            .failure()
            .code(1);
        let e = String::from_utf8_lossy(&a.get_output().stderr).to_string();
        assert!(
            (e.contains("--speed must be") || e.contains("'--speed <X>': must be a finite number"))
                && e.lines().count() == 1,
            "{speed}: {e}"
        );
    }
}

/// `run … | head -1`: the reader going away ends the run as Ctrl-C does, the log closed (it was
/// left empty).
#[test]
fn a_closed_pipe_ends_run_with_its_log_closed() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("run.csv.gz");
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("inclino"))
        .args(["run", "--no-tui", "--speed", "0", "--log"])
        .arg(&log)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    {
        use std::io::BufRead as _;
        let mut out = std::io::BufReader::new(child.stdout.take().unwrap());
        let mut first = String::new();
        out.read_line(&mut first).unwrap();
        assert!(first.starts_with("t="), "{first}");
    }
    let status = child.wait().unwrap();
    assert!(status.success(), "exit status {status:?}");
    let rows: Vec<_> = inclino_io::LogReader::open(&log)
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    assert!(!rows.is_empty());
}

/// `run --replay` reported neither skipped rows nor time gaps ("0 gaps" over a 1 h gap), and a
/// header-only file exited 0.
#[test]
fn run_reports_skipped_rows_and_gaps_and_refuses_a_header_only_log() {
    let dir = tempfile::tempdir().unwrap();
    let text = static_log(400, |i, t| match i {
        100 => Some("NaN,0,0,0,0,0,9.81,1,0,0,0".into()),
        101 => Some(format!("{t},NaN,0,0,0,0,9.81,1,0,0,0")),
        200..=399 => Some(format!("{},0,0,0,0,0,9.81,1,0,0,0", t + 3600.0)),
        _ => None,
    });
    let log = write_tmp(&dir, "r.csv", &text);
    let a = inclino()
        .args(["run", "--no-tui", "--speed", "0", "--replay"])
        .arg(&log)
        .assert()
        .success();
    let e = stderr_of(&a);
    assert!(
        e.contains("1 rows whose time stamp") && e.contains("line 102"),
        "{e}"
    );
    assert!(
        e.contains("1 rows with NaN/infinite sensor values") && e.contains("line 103"),
        "{e}"
    );
    assert!(e.contains("r.csv:202: gap of 3600.010 s"), "{e}");
    let header = write_tmp(&dir, "h.csv", &format!("{HEADER}\n"));
    let a = inclino()
        .args(["run", "--no-tui", "--speed", "0", "--replay"])
        .arg(&header)
        .assert()
        .failure()
        .code(1);
    assert!(stderr_of(&a).contains("no data rows"), "{}", stderr_of(&a));
}

/// `--keep-bias`: the gyro bias a run learned at its rests is written to the file and starts
/// the next run; a broken file is an error that names it, and is left as it was.
#[test]
fn run_keeps_the_gyro_bias_for_the_next_run() {
    let dir = tempfile::tempdir().unwrap();
    let kept = dir.path().join("bias.toml");
    let k = kept.to_str().unwrap();
    let (_, err) = run_simulated_drive(30, &["--sim", "static", "--keep-bias", k]);
    assert!(err.contains("no kept gyro bias yet"), "{err}");
    let v: toml::Value = toml::from_str(&std::fs::read_to_string(&kept).unwrap()).unwrap();
    let bias: Vec<f64> = v["gyro_bias_rad_s"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_float().unwrap())
        .collect();
    assert_eq!(bias.len(), 3);
    // The calibrated simulated sensor's bias is a few hundredths of a degree a second.
    assert!(bias.iter().all(|b| b.to_degrees().abs() < 0.5), "{bias:?}");
    let (_, err) = run_simulated_drive(2, &["--sim", "static", "--keep-bias", k]);
    assert!(err.contains("starting from the kept gyro bias"), "{err}");
    // The second run kept what it started from, refined by its two seconds of rest.
    let again: toml::Value = toml::from_str(&std::fs::read_to_string(&kept).unwrap()).unwrap();
    for (b, a) in bias
        .iter()
        .zip(again["gyro_bias_rad_s"].as_array().unwrap())
    {
        assert!(
            (b - a.as_float().unwrap()).to_degrees().abs() < 0.01,
            "{b} then {a}"
        );
    }
    std::fs::write(&kept, "gyro_bias_rad_s = [0.1, 0.2, 0.3\n").unwrap();
    let a = inclino()
        .args([
            "run",
            "--speed",
            "0",
            "--no-tui",
            "--duration",
            "2",
            "--sim",
            "static",
        ])
        .args(["--keep-bias", k])
        .assert()
        .failure()
        .code(1);
    let e = String::from_utf8_lossy(&a.get_output().stderr).to_string();
    assert!(e.contains("bias.toml") && e.contains("line 2"), "{e}");
    assert_eq!(
        std::fs::read_to_string(&kept).unwrap(),
        "gyro_bias_rad_s = [0.1, 0.2, 0.3\n"
    );
}

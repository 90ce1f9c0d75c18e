//! `inclino run` in the cab, as a driver and other software use it: the web display's stream and
//! page against the log, the tilt alarm, the UDP and NMEA outputs parsed back, and the page in a
//! real browser (headless Chromium; `.ci/run` installs it and sets `INCLINO_REQUIRE_CHROMIUM`).
use super::*;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpStream, UdpSocket};
use std::process::{Child, Command as Process, Stdio};
use std::time::Duration;

/// Start `run` with `args` and the web display on a free port: the child and the address.
fn start_run(args: &[&str]) -> (Child, String) {
    let (child, addr, _) = start_run_with_token(args);
    (child, addr)
}

/// [`start_run`], and the token `run` printed.
fn start_run_with_token(args: &[&str]) -> (Child, String, String) {
    let mut child = Process::new(assert_cmd::cargo::cargo_bin("inclino"))
        .arg("run")
        .args(args)
        .args(["--no-tui", "--web", "127.0.0.1:0"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    while !line.starts_with("cab display: http://") {
        line.clear();
        assert!(
            err.read_line(&mut line).unwrap() > 0,
            "run ended without a web display"
        );
    }
    let addr = line["cab display: http://".len()..]
        .split('/')
        .next()
        .unwrap()
        .to_string();
    let token = line
        .split("?token=")
        .nth(1)
        .unwrap()
        .trim_end()
        .trim_end_matches(')')
        .to_string();
    // Keep draining stderr so the child never blocks on it.
    std::thread::spawn(move || {
        let _ = std::io::copy(&mut err, &mut std::io::sink());
    });
    (child, addr, token)
}

/// The log's roll and pitch by time stamp.
fn log_angles(path: &std::path::Path) -> Vec<(f64, f64, f64, f64, f64)> {
    let text = std::fs::read_to_string(path).unwrap();
    let [t, r, p, rs, ps] = csv_columns(
        &text,
        [
            "t_s",
            "roll_deg",
            "pitch_deg",
            "roll_sigma_deg",
            "pitch_sigma_deg",
        ],
    );
    text.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<f64> = l
                .split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect();
            (f[t], f[r], f[p], f[rs], f[ps])
        })
        .collect()
}

fn at(log: &[(f64, f64, f64, f64, f64)], t: f64) -> (f64, f64, f64, f64, f64) {
    *log.iter()
        .find(|row| (row.0 - t).abs() < 1e-6)
        .unwrap_or_else(|| panic!("no log row at t = {t}"))
}

#[test]
fn the_stream_and_the_outputs_say_what_the_log_says_and_the_alarm_follows_the_rule() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("drive.csv");
    let json_rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    let nmea_rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    for s in [&json_rx, &nmea_rx] {
        s.set_read_timeout(Some(Duration::from_millis(200)))
            .unwrap();
    }
    let json_to = format!("udp://{}", json_rx.local_addr().unwrap());
    let nmea_to = format!("udp://{}", nmea_rx.local_addr().unwrap());
    let (mut child, addr) = start_run(&[
        "--sim",
        "vehicle",
        "--speed",
        "4",
        "--duration",
        "24",
        "--alarm-roll-deg",
        "10",
        "--log",
        log.to_str().unwrap(),
        "--out",
        &json_to,
        "--nmea-out",
        &nmea_to,
    ]);
    let stream = TcpStream::connect(&addr).unwrap();
    stream
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    (&stream)
        .write_all(b"GET /events HTTP/1.1\r\n\r\n")
        .unwrap();
    let udp = std::thread::spawn(move || {
        let (mut jsons, mut sentences) = (Vec::new(), Vec::new());
        let mut buf = [0u8; 4096];
        let mut idle = 0;
        while idle < 25 {
            let mut got = false;
            if let Ok(n) = json_rx.recv(&mut buf) {
                jsons.push(String::from_utf8_lossy(&buf[..n]).to_string());
                got = true;
            }
            if let Ok(n) = nmea_rx.recv(&mut buf) {
                sentences.push(String::from_utf8_lossy(&buf[..n]).to_string());
                got = true;
            }
            idle = if got { 0 } else { idle + 1 };
        }
        (jsons, sentences)
    });
    let mut events = Vec::new();
    for line in BufReader::new(&stream).lines() {
        let Ok(line) = line else { break };
        if let Some(j) = line.strip_prefix("data: {") {
            events.push(serde_json::from_str::<serde_json::Value>(&format!("{{{j}")).unwrap());
        }
    }
    assert!(child.wait().unwrap().success());
    let (jsons, sentences) = udp.join().unwrap();
    let log = log_angles(&log);
    // The page's stream: 20 updates a second (of the wall clock: the drive plays at 4×), each
    // what the log says then.
    assert!(events.len() > 80, "{} updates", events.len());
    let f = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap_or(f64::NAN);
    let mut alarms = 0;
    for e in &events {
        let row = at(&log, f(e, "t_s"));
        assert!(
            (f(e, "roll_deg") - row.1).abs() <= 0.1 && (f(e, "pitch_deg") - row.2).abs() <= 0.1,
            "{e} vs {row:?}"
        );
        // The alarm's rule: it sounds only where the roll with its 1σ reached the threshold
        // less the hysteresis.
        if e["alarm_roll"] == true {
            alarms += 1;
            assert!(row.1.abs() + row.3 >= 8.0, "alarm at {row:?}");
        }
        assert_eq!(e["alarm_pitch"], false, "no pitch threshold was given");
    }
    assert!(
        alarms > 0,
        "the off-road drive rolls past 10°: the alarm must sound"
    );
    // JSON lines at 10 Hz and NMEA XDR, parsed back.
    assert!(jsons.len() > 150, "{} JSON lines", jsons.len());
    for j in &jsons {
        let v: serde_json::Value = serde_json::from_str(j.trim_end()).unwrap();
        let row = at(&log, f(&v, "t_s"));
        assert!((f(&v, "roll_deg") - row.1).abs() <= 0.1);
    }
    assert!(sentences.len() > 150, "{} sentences", sentences.len());
    for s in &sentences {
        let line = s.trim_end();
        let (body, sum) = line[1..].rsplit_once('*').unwrap();
        assert_eq!(
            u8::from_str_radix(sum, 16).unwrap(),
            body.bytes().fold(0, |x, b| x ^ b),
            "{line}"
        );
        let fields: Vec<&str> = body.split(',').collect();
        assert_eq!(fields[0], "IIXDR");
        assert_eq!((fields[4], fields[8]), ("PTCH", "ROLL"));
        let (pitch, roll): (f64, f64) = (fields[2].parse().unwrap(), fields[6].parse().unwrap());
        assert!(pitch.abs() <= 90.0 && roll.abs() <= 180.0);
    }
}

#[test]
fn the_buttons_need_the_token_and_level_here_is_saved_into_the_profile() {
    let dir = tempfile::tempdir().unwrap();
    let saved = dir.path().join("car.toml");
    // A sensor standing still, tilted by 5° of roll and −3° of pitch, for 30 s.
    let (roll, pitch) = (5f64.to_radians(), -3f64.to_radians());
    let g = [
        -9.81 * pitch.sin(),
        9.81 * roll.sin() * pitch.cos(),
        9.81 * roll.cos() * pitch.cos(),
    ];
    let log = static_log(3000, |_, t| {
        Some(format!("{t},0,0,0,{},{},{},1,0,0,0", g[0], g[1], g[2]))
    });
    let still = write_tmp(&dir, "still.csv", &log);
    let (mut child, addr, token) = start_run_with_token(&[
        "--replay",
        still.to_str().unwrap(),
        "--speed",
        "1",
        "--save-level",
        saved.to_str().unwrap(),
    ]);
    let request = |req: &str| {
        let mut s = TcpStream::connect(&addr).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        s.write_all(req.as_bytes()).unwrap();
        let mut out = String::new();
        let _ = s.read_to_string(&mut out);
        out
    };
    std::thread::sleep(Duration::from_secs(3));
    assert!(request("POST /api/level HTTP/1.1\r\n\r\n").starts_with("HTTP/1.1 403"));
    let page = request("GET /?token=x HTTP/1.1\r\n\r\n");
    assert!(page.contains("level here"));
    let state = |r: String| -> serde_json::Value {
        serde_json::from_str(r.split("\r\n\r\n").nth(1).unwrap()).unwrap()
    };
    let before = state(request("GET /api/state HTTP/1.1\r\n\r\n"));
    let ok = request(&format!("POST /api/level?token={token} HTTP/1.1\r\n\r\n"));
    assert!(ok.starts_with("HTTP/1.1 200"), "{ok}");
    std::thread::sleep(Duration::from_millis(500));
    let after = state(request("GET /api/state HTTP/1.1\r\n\r\n"));
    let _ = child.kill();
    let _ = child.wait();
    let f = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap();
    // The display reads level from there…
    assert!(
        (f(&before, "roll_deg") - 5.0).abs() < 0.2 && (f(&before, "pitch_deg") + 3.0).abs() < 0.2,
        "{before}"
    );
    assert!(
        f(&after, "roll_deg").abs() < 0.1 && f(&after, "pitch_deg").abs() < 0.1,
        "{after}"
    );
    // …and the profile's [mount] holds that tilt, so the next run starts level.
    let text = std::fs::read_to_string(&saved).expect("the profile is saved");
    let mount: toml::Value = toml::from_str(&text).unwrap();
    let m = &mount["mount"];
    let deg = |k: &str| m[k].as_float().unwrap();
    assert!(
        (deg("roll_deg") - f(&before, "roll_deg")).abs() < 0.2,
        "{text} vs {before}"
    );
    assert!(
        (deg("pitch_deg") - f(&before, "pitch_deg")).abs() < 0.2,
        "{text} vs {before}"
    );
    // Replayed through the saved profile, the same sensor reads level.
    let out = dir.path().join("levelled.csv");
    inclino()
        .args([
            "replay",
            still.to_str().unwrap(),
            "--calibration",
            saved.to_str().unwrap(),
            "-o",
        ])
        .arg(&out)
        .assert()
        .success();
    let text = std::fs::read_to_string(&out).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let last: Vec<f64> = text
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    assert!(
        last[col("roll_deg")].abs() < 0.2 && last[col("pitch_deg")].abs() < 0.2,
        "{:?}",
        last
    );
}

/// The browser, or `None` (the test then says how to run it) unless `.ci/run` requires it.
fn chromium() -> Option<PathBuf> {
    let found = ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .find_map(|n| {
            std::env::split_paths(&std::env::var_os("PATH")?)
                .map(|d| d.join(n))
                .find(|p| p.is_file())
        });
    if found.is_none() {
        assert!(
            std::env::var_os("INCLINO_REQUIRE_CHROMIUM").is_none(),
            "INCLINO_REQUIRE_CHROMIUM is set but no chromium is on the PATH"
        );
        eprintln!("page test skipped: no chromium on the PATH (apt-get install chromium)");
    }
    found
}

fn headless(browser: &std::path::Path, args: &[&str], url: &str) -> std::process::Output {
    let profile = tempfile::tempdir().unwrap();
    Process::new(browser)
        .args([
            "--headless=new",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            "--no-first-run",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(args)
        .arg(url)
        .stdin(Stdio::null())
        .output()
        .unwrap()
}

#[test]
fn the_page_in_a_browser_shows_the_logs_numbers_the_gauges_turn_and_the_alarm_shows() {
    let Some(browser) = chromium() else { return };
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("drive.csv");
    let (mut child, addr) = start_run(&[
        "--sim",
        "vehicle",
        "--speed",
        "2",
        "--duration",
        "40",
        "--alarm-roll-deg",
        "10",
        "--log",
        log.to_str().unwrap(),
    ]);
    // The off-road drive is rolled by 27° from 15 s to 24 s of its time (played at 2×).
    std::thread::sleep(Duration::from_secs(9));
    let url = format!("http://{addr}/");
    // The page as the browser built it, once the first update has arrived.
    let mut dom = String::new();
    for _ in 0..5 {
        let out = headless(&browser, &["--timeout=3000", "--dump-dom"], &url);
        dom = String::from_utf8_lossy(&out.stdout).to_string();
        if dom.contains("data-t=") {
            break;
        }
    }
    let shot = dir.path().join("page.png");
    let out = headless(
        &browser,
        &[
            "--window-size=412,915",
            "--timeout=3000",
            &format!("--screenshot={}", shot.display()),
        ],
        &format!("{url}?token=x"),
    );
    // The night theme (the phone's dark mode), in landscape.
    let night = dir.path().join("night.png");
    headless(
        &browser,
        &[
            "--window-size=915,412",
            "--force-dark-mode",
            "--blink-settings=preferredColorScheme=0",
            "--timeout=3000",
            &format!("--screenshot={}", night.display()),
        ],
        &url,
    );
    let _ = child.kill();
    let _ = child.wait();
    assert!(
        shot.is_file(),
        "no screenshot: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let attr = |id: &str, name: &str| -> String {
        let at = dom
            .find(&format!("id=\"{id}\""))
            .unwrap_or_else(|| panic!("no #{id} in {dom}"));
        let tag = &dom[dom[..at].rfind('<').unwrap()..at + dom[at..].find('>').unwrap()];
        let v = tag
            .find(&format!("{name}=\""))
            .unwrap_or_else(|| panic!("no {name} in {tag}"));
        tag[v + name.len() + 2..]
            .split('"')
            .next()
            .unwrap()
            .to_string()
    };
    let text = |id: &str| -> String {
        let at = dom.find(&format!("id=\"{id}\"")).unwrap();
        let from = at + dom[at..].find('>').unwrap() + 1;
        dom[from..from + dom[from..].find('<').unwrap()].to_string()
    };
    let t: f64 = attr("source", "data-t").parse().unwrap();
    let row = at(&log_angles(&log), t);
    let shown = |s: String| s.trim_end_matches('°').parse::<f64>().unwrap();
    // The numbers are the log's at the same time stamp (shown to 0.1°).
    let (roll, pitch) = (shown(text("roll-value")), shown(text("pitch-value")));
    assert!(
        (roll - row.1).abs() <= 0.1 && (pitch - row.2).abs() <= 0.1,
        "page {roll}/{pitch} log {row:?}"
    );
    // The gauges turn by the angles.
    let turn = |id: &str| -> f64 {
        let tr = attr(id, "transform");
        tr["rotate(".len()..]
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    assert!((turn("roll-gauge") - row.1.clamp(-89.0, 89.0)).abs() <= 0.01);
    assert!((turn("pitch-gauge") + row.2.clamp(-89.0, 89.0)).abs() <= 0.01);
    assert!(
        roll.abs() > 1.0,
        "the drive is tilted: the gauge is not at rest ({roll})"
    );
    // The alarm: shown when the drive is past the threshold, as the rule says.
    let alarm_shown = attr("alarm", "class") == "on";
    if row.1.abs() + row.3 >= 10.0 + 0.5 {
        assert!(alarm_shown, "roll {row:?}: the alarm must show");
    }
    if alarm_shown {
        assert!(row.1.abs() + row.3 >= 8.0, "alarm shown at {row:?}");
    }
    // The screenshots draw the page: many colours, not a blank one; the day theme light, the
    // night theme dark.
    let look = |path: &std::path::Path| -> (u32, u32, usize, f64) {
        let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        let px = &buf[..info.buffer_size()];
        let step = info.color_type.samples();
        let mean = px
            .chunks(step)
            .map(|p| (f64::from(p[0]) + f64::from(p[1]) + f64::from(p[2])) / 3.0)
            .sum::<f64>()
            / (px.len() / step) as f64;
        let mut colours: Vec<&[u8]> = px.chunks(step).collect();
        colours.sort_unstable();
        colours.dedup();
        (info.width, info.height, colours.len(), mean)
    };
    let (w, h, colours, day_mean) = look(&shot);
    assert!(
        w >= 400 && h > w && colours > 50,
        "day: {w}×{h}, {colours} colours"
    );
    assert!(day_mean > 150.0, "the day theme is light: mean {day_mean}");
    assert!(night.is_file(), "no night screenshot");
    let (w, h, colours, night_mean) = look(&night);
    assert!(w > h && colours > 50, "night: {w}×{h}, {colours} colours");
    assert!(
        night_mean < 80.0,
        "the night theme is dark: mean {night_mean}"
    );
}

#[test]
fn bad_cab_options_are_refused_before_the_run_with_what_to_do() {
    let refused = |args: &[&str], says: &[&str]| {
        let a = inclino()
            .args(["run", "--sim", "vehicle", "--no-tui", "--duration", "1"])
            .args(args)
            .assert()
            .failure();
        let e = stderr_of(&a);
        for s in says {
            assert!(e.contains(s), "{args:?}: `{e}` does not say `{s}`");
        }
    };
    refused(
        &["--alarm-roll-deg", "95"],
        &["--alarm-roll-deg", "0 and 90"],
    );
    refused(&["--alarm-pitch-deg", "nan"], &["--alarm-pitch-deg"]);
    refused(&["--alarm-roll-deg", "20", "--alarm-pin", "8"], &["--port"]);
    refused(&["--alarm-gpio", "17"], &["threshold"]);
    refused(
        &[
            "--alarm-roll-deg",
            "20",
            "--alarm-gpio",
            "/dev/no-gpiochip:17",
        ],
        &["/dev/no-gpiochip", "gpiochip"],
    );
    refused(&["--out", "tcp://x:1"], &["udp://HOST:PORT"]);
    refused(&["--nmea-out", "/dev/no-such-tty"], &["/dev/no-such-tty"]);
    refused(&["--web", "256.1.1.1:80"], &["web display", "256.1.1.1:80"]);
}

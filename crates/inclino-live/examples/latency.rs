//! How late the cab's live outputs are, and what the web display's clients cost the instrument
//! loop: `cargo run --release -p inclino-live --example latency` (figures in docs/commands.md).
//!
//! 1. The web display: an instrument publishing 100 samples a second of real time (the display
//!    sends 20 updates a second), with 1 and with 20 clients on loopback reading the stream; each
//!    client times every update from the moment the instrument published it to its arrival.
//! 2. The UDP JSON lines: the same for one receiver.
//! 3. The loop: the project's `default` filter and the cab's update (the zero, peaks, alarm and
//!    the display's publish: what `run` does for every sample), as fast as they go, with no
//!    display, a display and no client, and 20 clients reading: the time per sample.
use std::collections::HashMap;
use std::io::{BufRead, BufReader, Write};
use std::net::{TcpStream, UdpSocket};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use inclino_core::angles::EulerZyx;
use inclino_core::filters::default_tilt::DefaultTilt;
use inclino_core::nalgebra::Vector3;
use inclino_core::{Filter, ImuSample};
use inclino_live::cab::{Cab, CabOptions};
use inclino_live::live_output::{LiveOutput, OutputFormat};
use inclino_live::snapshot::LiveSnapshot;
use inclino_live::web_display::WebDisplay;

/// When each stamp (ms of source time) was published.
type Published = Arc<Mutex<HashMap<u64, Instant>>>;

fn stamp_ms(line: &str) -> Option<u64> {
    let v: serde_json::Value = serde_json::from_str(line).ok()?;
    Some((v["t_s"].as_f64()? * 1000.0).round() as u64)
}

fn percentile(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(((v.len() - 1) as f64 * p).round() as usize)
        .copied()
        .unwrap_or(f64::NAN)
}

fn snapshot(i: u64) -> LiveSnapshot {
    LiveSnapshot {
        t_s: i as f64 * 0.01,
        roll_deg: (i as f64 * 0.01).sin() * 20.0,
        pitch_deg: 3.0,
        source: "latency".into(),
        ..Default::default()
    }
}

/// 100 samples a second of real time for `seconds` (sample i at start + i × 10 ms), each given
/// to `publish` and its moment noted.
fn in_real_time(seconds: u64, published: &Published, mut publish: impl FnMut(&LiveSnapshot)) {
    let start = Instant::now();
    for i in 0..seconds * 100 {
        let due = start + Duration::from_millis(i * 10);
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            thread::sleep(wait);
        }
        if let Ok(mut m) = published.lock() {
            m.insert(i * 10, Instant::now());
        }
        publish(&snapshot(i));
    }
}

/// A stream reader that records each update's latency until the stream ends.
fn reader(addr: std::net::SocketAddr, published: Published) -> thread::JoinHandle<Vec<f64>> {
    thread::spawn(move || {
        let mut lat = Vec::new();
        let Ok(mut s) = TcpStream::connect(addr) else {
            return lat;
        };
        let _ = s.set_read_timeout(Some(Duration::from_secs(3)));
        let _ = s.write_all(b"GET /events HTTP/1.1\r\n\r\n");
        let mut r = BufReader::new(s);
        let mut line = String::new();
        while r.read_line(&mut line).is_ok_and(|n| n > 0) {
            let now = Instant::now();
            if let Some(json) = line.strip_prefix("data: {") {
                if let Some(ms) = stamp_ms(&format!("{{{}", json.trim_end())) {
                    if let Some(t) = published.lock().ok().and_then(|m| m.get(&ms).copied()) {
                        lat.push(now.duration_since(t).as_secs_f64() * 1e3);
                    }
                }
            }
            line.clear();
        }
        lat
    })
}

fn web_latency(clients: usize, seconds: u64) {
    let Ok(mut w) = WebDisplay::start("127.0.0.1:0", 20.0) else {
        eprintln!("cannot start the web display");
        return;
    };
    let published: Published = Arc::default();
    let readers: Vec<_> = (0..clients)
        .map(|_| reader(w.local_addr(), published.clone()))
        .collect();
    thread::sleep(Duration::from_millis(300));
    in_real_time(seconds, &published, |s| w.publish(s));
    drop(w);
    let mut all: Vec<f64> = readers
        .into_iter()
        .flat_map(|r| r.join().unwrap_or_default())
        .collect();
    let n = all.len();
    println!(
        "web display, {clients:2} client(s): {n:5} updates, latency median {:.2} ms, p99 {:.2} ms",
        percentile(&mut all, 0.5),
        percentile(&mut all, 0.99)
    );
}

fn udp_latency(seconds: u64) {
    let (Ok(rx), published) = (UdpSocket::bind("127.0.0.1:0"), Published::default()) else {
        return;
    };
    let Ok(port) = rx.local_addr().map(|a| a.port()) else {
        return;
    };
    let _ = rx.set_read_timeout(Some(Duration::from_secs(1)));
    let p = published.clone();
    let receiver = thread::spawn(move || {
        let mut lat = Vec::new();
        let mut buf = [0u8; 2048];
        while let Ok(n) = rx.recv(&mut buf) {
            let now = Instant::now();
            let text = String::from_utf8_lossy(&buf[..n]);
            if let Some(ms) = stamp_ms(text.trim_end()) {
                if let Some(t) = p.lock().ok().and_then(|m| m.get(&ms).copied()) {
                    lat.push(now.duration_since(t).as_secs_f64() * 1e3);
                }
            }
        }
        lat
    });
    let Ok(mut out) = LiveOutput::open(
        &format!("udp://127.0.0.1:{port}"),
        OutputFormat::JsonLines,
        10.0,
    ) else {
        return;
    };
    in_real_time(seconds, &published, |s| out.send(s));
    let mut lat = receiver.join().unwrap_or_default();
    println!(
        "UDP JSON lines, 1 receiver: {:5} messages, latency median {:.3} ms, p99 {:.3} ms",
        lat.len(),
        percentile(&mut lat, 0.5),
        percentile(&mut lat, 0.99)
    );
}

/// ns per sample of the filter and the cab's update (what `run` does between a sample and the
/// dials) over `n` samples, with a display (and `clients` reading it) or without one.
fn loop_cost(display: bool, clients: usize, n: u64) -> f64 {
    let Ok(mut cab) = Cab::open(&CabOptions {
        web: display.then(|| "127.0.0.1:0".to_string()),
        ..CabOptions::default()
    }) else {
        return f64::NAN;
    };
    let published: Published = Arc::default();
    let readers: Vec<_> = match cab.web() {
        Some(w) => (0..clients)
            .map(|_| reader(w.local_addr(), published.clone()))
            .collect(),
        None => Vec::new(),
    };
    thread::sleep(Duration::from_millis(300));
    let mut f = DefaultTilt::default();
    let start = Instant::now();
    let mut alarm = 0u64;
    for i in 0..n {
        let t = i as f64 * 0.01;
        let s = ImuSample::new(
            Vector3::new(0.2 * (0.7 * t).cos(), 0.0, 0.0),
            Vector3::new(0.0, 9.81 * (0.3 * (0.7 * t).sin()).sin(), 9.81),
        );
        f.update(&s, 0.01);
        let e = EulerZyx::from_quaternion(&f.attitude());
        let frame = cab.update(
            t,
            0.01,
            e.roll_rad.to_degrees(),
            e.pitch_rad.to_degrees(),
            &f.status(),
            100.0,
            0,
            "latency",
        );
        alarm += u64::from(frame.alarm);
    }
    let ns = start.elapsed().as_secs_f64() * 1e9 / n as f64;
    drop(cab);
    for r in readers {
        let _ = r.join();
    }
    std::hint::black_box(alarm);
    ns
}

fn main() {
    let seconds = 10;
    udp_latency(seconds);
    for clients in [1, 20] {
        web_latency(clients, seconds);
    }
    let n = 2_000_000;
    let (none, idle, busy) = (
        loop_cost(false, 0, n),
        loop_cost(true, 0, n),
        loop_cost(true, 20, n),
    );
    println!(
        "the loop (default filter + the cab's update), {n} samples: no display {none:.0} ns/sample, \
         display without clients {idle:.0} ns ({:.2}×), with 20 clients {busy:.0} ns ({:.2}×)",
        idle / none,
        busy / none
    );
}

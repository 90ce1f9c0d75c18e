//! The cab's web display: one self-contained page (no script, font or style fetched from
//! anywhere: it works in a vehicle without internet), live over Server-Sent Events, for a phone
//! on the dashboard fed over Wi-Fi.
//!
//! Routes: `GET /` the page; `GET /events` the stream (first a `history` event with the last
//! 60 s at 10 Hz, then one `data:` JSON [`LiveSnapshot`] per update, at most `update_hz`);
//! `GET /api/state` the latest snapshot; `POST /api/level?token=T` ("level here") and
//! `POST /api/reset-peaks?token=T`, which need the token [`WebDisplay::token`] that `run` prints
//! at start (403 without it).
//!
//! Every client has its own thread, woken when the instrument publishes, and reads the latest
//! snapshot when it is ready for one (at most one per 0.8 update interval of wall time); the
//! instrument only replaces that snapshot (a lock held for a copy) and wakes them, so a slow or
//! vanished client never delays the filter or the servos: it misses updates, and a client that
//! takes no bytes for 2 s is dropped.
use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Condvar, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};

use crate::snapshot::LiveSnapshot;
use crate::stamp_interval::StampInterval;

/// The page.
pub const PAGE_HTML: &str = include_str!("cab_page.html");

/// Connections served at once; one more is closed at once (a phone or two, a logger, a few
/// stale tabs fit; a flood of connections cannot take the host's threads).
pub const MOST_CONNECTIONS: usize = 32;

/// How much history a new client gets, s, and at what rate, Hz.
pub const HISTORY_S: f64 = 60.0;
const HISTORY_HZ: f64 = 10.0;

/// What the page asks the instrument to do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WebCommand {
    /// Take the current roll and pitch as zero.
    LevelHere,
    /// Forget the peaks.
    ResetPeaks,
}

struct Shared {
    /// The newest update and its number (serialised by each reader, not by the instrument).
    latest: Mutex<(u64, Option<LiveSnapshot>)>,
    /// Wakes the stream clients when `latest` changes.
    published: Condvar,
    history: Mutex<VecDeque<[f64; 3]>>,
    stop: AtomicBool,
    clients: AtomicUsize,
    connections: AtomicUsize,
    token: String,
    commands: Mutex<Sender<WebCommand>>,
    interval: Duration,
}

/// The running display.
pub struct WebDisplay {
    shared: Arc<Shared>,
    addr: SocketAddr,
    commands: Receiver<WebCommand>,
    seq: u64,
    updates: StampInterval,
    history: StampInterval,
    accept: Option<thread::JoinHandle<()>>,
}

/// A token for the page's buttons: 64 bits from the process's random hasher seed and the clock.
fn new_token() -> String {
    use std::hash::{BuildHasher, Hasher};
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u128(
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos()),
    );
    h.write_u32(std::process::id());
    format!("{:016x}", h.finish())
}

impl WebDisplay {
    /// Serve the page on `addr` (`HOST:PORT`; port 0 picks a free one), sending at most
    /// `update_hz` updates a second to each client.
    pub fn start(addr: &str, update_hz: f64) -> Result<Self> {
        if !(1.0..=50.0).contains(&update_hz) {
            bail!("the web display's update rate must be 1–50 Hz, got {update_hz}");
        }
        let listener = TcpListener::bind(addr)
            .with_context(|| format!("cannot serve the web display on {addr}"))?;
        let addr = listener.local_addr()?;
        listener.set_nonblocking(true)?;
        let (tx, rx) = channel();
        let shared = Arc::new(Shared {
            latest: Mutex::new((0, None)),
            published: Condvar::new(),
            history: Mutex::new(VecDeque::new()),
            stop: AtomicBool::new(false),
            clients: AtomicUsize::new(0),
            connections: AtomicUsize::new(0),
            token: new_token(),
            commands: Mutex::new(tx),
            interval: Duration::from_secs_f64(1.0 / update_hz),
        });
        let s = shared.clone();
        let accept = thread::Builder::new()
            .name("web-display".into())
            .spawn(move || accept_loop(listener, s))?;
        Ok(Self {
            shared,
            addr,
            commands: rx,
            seq: 0,
            updates: StampInterval::new(1.0 / update_hz),
            history: StampInterval::new(1.0 / HISTORY_HZ),
            accept: Some(accept),
        })
    }

    /// Where it is served.
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// The token the page's buttons need.
    pub fn token(&self) -> &str {
        &self.shared.token
    }

    /// Clients connected to the stream now.
    pub fn clients(&self) -> usize {
        self.shared.clients.load(Ordering::Relaxed)
    }

    /// Whether [`WebDisplay::publish`] would keep a state stamped `t_s` (for the update or the
    /// history): a front end builds the state only then.
    pub fn wants(&self, t_s: f64) -> bool {
        self.updates.due(t_s) || self.history.due(t_s)
    }

    /// Offer the instrument's state: kept for the clients if the update interval has passed (by
    /// the snapshot's time stamp), and every 0.1 s into the history.
    pub fn publish(&mut self, snap: &LiveSnapshot) {
        if self.history.take(snap.t_s) {
            if let Ok(mut h) = self.shared.history.lock() {
                h.push_back([snap.t_s, snap.roll_deg, snap.pitch_deg]);
                while h.len() > (HISTORY_S * HISTORY_HZ) as usize {
                    h.pop_front();
                }
            }
        }
        if !self.updates.take(snap.t_s) {
            return;
        }
        self.seq += 1;
        if let Ok(mut l) = self.shared.latest.lock() {
            *l = (self.seq, Some(snap.clone()));
        }
        self.shared.published.notify_all();
    }

    /// What the page asked for since the last call.
    pub fn take_commands(&self) -> Vec<WebCommand> {
        self.commands.try_iter().collect()
    }
}

impl Drop for WebDisplay {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        self.shared.published.notify_all();
        if let Some(a) = self.accept.take() {
            let _ = a.join();
        }
    }
}

fn accept_loop(listener: TcpListener, shared: Arc<Shared>) {
    while !shared.stop.load(Ordering::Relaxed) {
        match listener.accept() {
            Ok((stream, _)) => {
                if shared.connections.load(Ordering::Relaxed) >= MOST_CONNECTIONS {
                    drop(stream);
                    continue;
                }
                shared.connections.fetch_add(1, Ordering::Relaxed);
                let s = shared.clone();
                let spawned = thread::Builder::new()
                    .name("web-client".into())
                    .spawn(move || {
                        let _count = Counted(&s.connections);
                        let _ = serve(stream, &s);
                    });
                if spawned.is_err() {
                    shared.connections.fetch_sub(1, Ordering::Relaxed);
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                thread::sleep(Duration::from_millis(20));
            }
            Err(_) => thread::sleep(Duration::from_millis(100)),
        }
    }
}

/// The request line's method and target, the headers read and dropped (at most 8 KiB in all: a
/// line that never ends is not read into memory).
fn read_request(stream: &TcpStream) -> Option<(String, String)> {
    use std::io::Read as _;
    let mut reader = BufReader::new(stream.try_clone().ok()?.take(8192));
    let mut line = String::new();
    reader.read_line(&mut line).ok()?;
    let mut parts = line.split_whitespace();
    let (method, target) = (parts.next()?.to_string(), parts.next()?.to_string());
    let mut total = line.len();
    loop {
        let mut h = String::new();
        let n = reader.read_line(&mut h).ok()?;
        total += n;
        if n == 0 || h == "\r\n" || h == "\n" || total > 8192 {
            break;
        }
    }
    Some((method, target))
}

fn respond(stream: &mut TcpStream, status: &str, kind: &str, body: &[u8]) -> std::io::Result<()> {
    write!(
        stream,
        "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n",
        body.len()
    )?;
    stream.write_all(body)?;
    stream.flush()
}

fn query_token(target: &str) -> Option<&str> {
    let (_, q) = target.split_once('?')?;
    q.split('&').find_map(|kv| kv.strip_prefix("token="))
}

fn serve(mut stream: TcpStream, shared: &Shared) -> std::io::Result<()> {
    stream.set_read_timeout(Some(Duration::from_secs(5)))?;
    stream.set_write_timeout(Some(Duration::from_secs(2)))?;
    let Some((method, target)) = read_request(&stream) else {
        return Ok(());
    };
    let path = target.split('?').next().unwrap_or("");
    match (method.as_str(), path) {
        ("GET", "/") | ("GET", "/index.html") => respond(
            &mut stream,
            "200 OK",
            "text/html; charset=utf-8",
            PAGE_HTML.as_bytes(),
        ),
        ("GET", "/api/state") => {
            let latest = shared.latest.lock().map(|l| l.1.clone()).unwrap_or(None);
            respond(
                &mut stream,
                "200 OK",
                "application/json",
                json_of(latest.as_ref()).as_bytes(),
            )
        }
        ("GET", "/events") => stream_events(stream, shared),
        ("POST", "/api/level") | ("POST", "/api/reset-peaks") => {
            if query_token(&target) != Some(shared.token.as_str()) {
                return respond(
                    &mut stream,
                    "403 Forbidden",
                    "text/plain",
                    b"wrong or missing token\n",
                );
            }
            let cmd = if path == "/api/level" {
                WebCommand::LevelHere
            } else {
                WebCommand::ResetPeaks
            };
            if let Ok(tx) = shared.commands.lock() {
                let _ = tx.send(cmd);
            }
            respond(&mut stream, "200 OK", "text/plain", b"ok\n")
        }
        _ => respond(&mut stream, "404 Not Found", "text/plain", b"not found\n"),
    }
}

/// An update as JSON (`{}` before the first).
fn json_of(snap: Option<&LiveSnapshot>) -> String {
    snap.map_or_else(|| "{}".into(), LiveSnapshot::json)
}

/// Takes one off a count when it goes (a connection or a stream client ending, however it ends).
struct Counted<'a>(&'a AtomicUsize);
impl Drop for Counted<'_> {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::Relaxed);
    }
}

fn stream_events(mut stream: TcpStream, shared: &Shared) -> std::io::Result<()> {
    shared.clients.fetch_add(1, Ordering::Relaxed);
    let _count = Counted(&shared.clients);
    stream.write_all(
        b"HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nCache-Control: no-store\r\nConnection: keep-alive\r\n\r\n",
    )?;
    let history = shared
        .history
        .lock()
        .map(|h| serde_json::to_string(&h.iter().collect::<Vec<_>>()).unwrap_or_default())
        .unwrap_or_default();
    write!(stream, "event: history\ndata: {history}\n\n")?;
    stream.flush()?;
    let mut seen = 0;
    // At most one update per 0.8 interval of wall time: a log replayed faster than real time
    // publishes faster, while in real time every update goes out as it is published.
    let spacing = shared.interval.mul_f64(0.8);
    let mut next_allowed = Instant::now();
    while !shared.stop.load(Ordering::Relaxed) {
        // Woken by the next update, or after 5 s of none, when a comment keeps proxies and the
        // phone's browser from closing an idle stream.
        let woken = match shared.latest.lock() {
            Ok(l) => shared
                .published
                .wait_timeout_while(l, Duration::from_secs(5), |l| {
                    l.0 == seen && !shared.stop.load(Ordering::Relaxed)
                })
                .map(|(l, _)| l.0 != seen)
                .unwrap_or(false),
            Err(_) => return Ok(()),
        };
        if !woken {
            stream.write_all(b": idle\n\n")?;
            stream.flush()?;
            continue;
        }
        if let Some(early) = next_allowed.checked_duration_since(Instant::now()) {
            thread::sleep(early);
        }
        // The newest update by now.
        let Ok((seq, snap)) = shared.latest.lock().map(|l| (l.0, l.1.clone())) else {
            return Ok(());
        };
        seen = seq;
        write!(stream, "data: {}\n\n", json_of(snap.as_ref()))?;
        stream.flush()?;
        next_allowed = Instant::now() + spacing;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    fn get(addr: SocketAddr, req: &str) -> String {
        let mut s = TcpStream::connect(addr).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        s.write_all(req.as_bytes()).unwrap();
        let mut out = String::new();
        let _ = s.read_to_string(&mut out);
        out
    }

    #[test]
    fn the_page_the_state_the_stream_and_the_token() {
        let mut w = WebDisplay::start("127.0.0.1:0", 25.0).unwrap();
        let addr = w.local_addr();
        let page = get(addr, "GET / HTTP/1.1\r\nHost: x\r\n\r\n");
        assert!(
            page.starts_with("HTTP/1.1 200 OK") && page.contains("<svg"),
            "{}",
            &page[..200.min(page.len())]
        );
        // Self-contained: nothing fetched from elsewhere.
        for link in [" src=", " href=", "url(", "@import", "https://"] {
            assert!(!page.contains(link), "the page fetches something: `{link}`");
        }
        w.publish(&LiveSnapshot {
            t_s: 1.0,
            roll_deg: 4.5,
            ..Default::default()
        });
        let state = get(addr, "GET /api/state HTTP/1.1\r\n\r\n");
        assert!(state.contains("\"roll_deg\":4.5"), "{state}");
        // The stream: the history first, then updates.
        let mut s = TcpStream::connect(addr).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        s.write_all(b"GET /events HTTP/1.1\r\n\r\n").unwrap();
        let mut r = BufReader::new(s);
        let mut lines = Vec::new();
        while !lines.iter().any(|l: &String| l.starts_with("data: {")) {
            let mut l = String::new();
            r.read_line(&mut l).unwrap();
            lines.push(l);
        }
        assert!(lines.iter().any(|l| l.starts_with("event: history")));
        assert_eq!(w.clients(), 1);
        w.publish(&LiveSnapshot {
            t_s: 2.0,
            roll_deg: -7.25,
            ..Default::default()
        });
        let mut l = String::new();
        while !l.starts_with("data: {") {
            l.clear();
            r.read_line(&mut l).unwrap();
        }
        assert!(l.contains("\"roll_deg\":-7.25"), "{l}");
        drop(r);
        // The buttons need the token.
        let refused = get(addr, "POST /api/level HTTP/1.1\r\n\r\n");
        assert!(refused.starts_with("HTTP/1.1 403"), "{refused}");
        let wrong = get(addr, "POST /api/level?token=nope HTTP/1.1\r\n\r\n");
        assert!(wrong.starts_with("HTTP/1.1 403"));
        let ok = get(
            addr,
            &format!("POST /api/reset-peaks?token={} HTTP/1.1\r\n\r\n", w.token()),
        );
        assert!(ok.starts_with("HTTP/1.1 200"), "{ok}");
        let ok = get(
            addr,
            &format!("POST /api/level?token={} HTTP/1.1\r\n\r\n", w.token()),
        );
        assert!(ok.starts_with("HTTP/1.1 200"));
        assert_eq!(
            w.take_commands(),
            vec![WebCommand::ResetPeaks, WebCommand::LevelHere]
        );
        assert!(get(addr, "GET /nothing HTTP/1.1\r\n\r\n").starts_with("HTTP/1.1 404"));
        // Garbage instead of a request, or a line that never ends: the connection is closed,
        // the display goes on.
        let _ = get(addr, "\u{1}\u{2}garbage\r\n\r\n");
        let mut endless = TcpStream::connect(addr).unwrap();
        // The display stops reading after 8 KiB and closes: the rest may be refused.
        let _ = endless.write_all("GET /".repeat(100_000).as_bytes());
        drop(endless);
        assert!(get(addr, "GET /api/state HTTP/1.1\r\n\r\n").contains("-7.25"));
    }

    #[test]
    fn a_client_that_never_reads_does_not_stop_the_others() {
        let mut w = WebDisplay::start("127.0.0.1:0", 50.0).unwrap();
        let addr = w.local_addr();
        let mut stuck = TcpStream::connect(addr).unwrap();
        stuck.write_all(b"GET /events HTTP/1.1\r\n\r\n").unwrap();
        // It never reads: its own thread fills the socket and gives up; publishing is a copy into
        // the latest snapshot, and every other client still gets it.
        for i in 0..20_000 {
            w.publish(&LiveSnapshot {
                t_s: f64::from(i) * 0.01,
                roll_deg: f64::from(i),
                source: "x".repeat(200),
                ..Default::default()
            });
        }
        let state = get(addr, "GET /api/state HTTP/1.1\r\n\r\n");
        let body = state.split("\r\n\r\n").nth(1).unwrap();
        let v: serde_json::Value = serde_json::from_str(body).unwrap();
        // At 50 Hz of the stamps, every second sample of 100 Hz: the last one kept is 19 998.
        assert_eq!(v["roll_deg"], 19998.0);
        drop(stuck);
    }

    #[test]
    fn a_flood_of_connections_is_capped_and_the_display_goes_on() {
        let mut w = WebDisplay::start("127.0.0.1:0", 25.0).unwrap();
        let addr = w.local_addr();
        w.publish(&LiveSnapshot {
            t_s: 1.0,
            roll_deg: 2.0,
            ..Default::default()
        });
        // Connections that never send a request hold their threads until the read timeout.
        let idle: Vec<TcpStream> = (0..MOST_CONNECTIONS + 10)
            .map(|_| TcpStream::connect(addr).unwrap())
            .collect();
        std::thread::sleep(Duration::from_millis(300));
        assert!(w.shared.connections.load(Ordering::Relaxed) <= MOST_CONNECTIONS);
        drop(idle);
        // Once they are gone (closed by the peer, the threads end), the display answers again.
        let mut state = String::new();
        for _ in 0..50 {
            state = get(addr, "GET /api/state HTTP/1.1\r\n\r\n");
            if state.contains("\"roll_deg\":2.0") {
                break;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        assert!(state.contains("\"roll_deg\":2.0"), "{state}");
    }

    #[test]
    fn a_thousand_connections_opened_and_dropped_leave_it_answering() {
        let mut w = WebDisplay::start("127.0.0.1:0", 25.0).unwrap();
        let addr = w.local_addr();
        w.publish(&LiveSnapshot {
            t_s: 1.0,
            roll_deg: 3.0,
            ..Default::default()
        });
        for i in 0..1000 {
            let mut s = TcpStream::connect(addr).unwrap();
            // Some say half a request, some a whole stream request, some nothing, then go.
            match i % 3 {
                0 => drop(s.write_all(b"GET /eve")),
                1 => drop(s.write_all(b"GET /events HTTP/1.1\r\n\r\n")),
                _ => {}
            }
        }
        let mut state = String::new();
        for _ in 0..100 {
            state = get(addr, "GET /api/state HTTP/1.1\r\n\r\n");
            if state.contains("\"roll_deg\":3.0") {
                break;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        assert!(state.contains("\"roll_deg\":3.0"), "{state}");
        // And the stream goes on to whoever reads it.
        let mut s = TcpStream::connect(addr).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        s.write_all(b"GET /events HTTP/1.1\r\n\r\n").unwrap();
        let mut r = BufReader::new(s);
        w.publish(&LiveSnapshot {
            t_s: 2.0,
            roll_deg: -1.5,
            ..Default::default()
        });
        let mut l = String::new();
        while !l.starts_with("data: {") {
            l.clear();
            if r.read_line(&mut l).unwrap() == 0 {
                break;
            }
        }
        assert!(l.contains("\"roll_deg\":-1.5"), "{l}");
    }
}

//! Each filter's update cost as a ratio to the `ahrs` crate's Madgwick `update_imu`, measured
//! interleaved: every round times the peer and then the filter, each 10 passes over the same 2 000
//! samples (small enough to stay in the cache for both), so a machine that speeds up or slows
//! down during the run (a shared host) moves both alike. Prints the median ratio over the rounds
//! and its interquartile range.
//!
//! `cargo bench -p inclino-core --bench ratios`
use std::hint::black_box;
use std::time::Instant;

mod common;

const ROUNDS: usize = 101;
const PASSES: usize = 10;

fn main() {
    let data = common::samples(2_000);
    let mut peer = common::Peer::new(&data);
    let time = |f: &mut dyn FnMut() -> f64| {
        let t0 = Instant::now();
        for _ in 0..PASSES {
            black_box(f());
        }
        t0.elapsed().as_secs_f64()
    };
    // Warm up caches and clocks.
    for _ in 0..20 {
        black_box(peer.run());
    }
    println!("| filter | median ratio | interquartile range | peer ns/update (median) |");
    println!("|---|---:|---:|---:|");
    for (name, mut pass) in common::filters() {
        // Past the initial alignment.
        for _ in 0..2 {
            black_box(pass(&data));
        }
        let mut ratios = Vec::with_capacity(ROUNDS);
        let mut peer_ns = Vec::with_capacity(ROUNDS);
        for _ in 0..ROUNDS {
            let p = time(&mut || peer.run());
            let f = time(&mut || pass(&data));
            ratios.push(f / p);
            peer_ns.push(p / (PASSES * data.len()) as f64 * 1e9);
        }
        ratios.sort_by(f64::total_cmp);
        peer_ns.sort_by(f64::total_cmp);
        let q = |v: &[f64], x: f64| v[((v.len() - 1) as f64 * x).round() as usize];
        println!(
            "| {name} | {:.2}× | {:.2}–{:.2} | {:.1} |",
            q(&ratios, 0.5),
            q(&ratios, 0.25),
            q(&ratios, 0.75),
            q(&peer_ns, 0.5)
        );
    }
}

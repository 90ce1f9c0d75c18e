//! Each filter's update cost as a ratio to the `ahrs` crate's Madgwick `update_imu`, measured
//! interleaved: every round times, for each filter in turn, the peer and then the filter, each 10
//! passes over the same 2 000 samples (small enough to stay in the cache for both). A shared host
//! that slows down for a while (on this machine class it does, by 5–40 %, and not alike for every
//! kind of instruction) thus spoils a few rounds of every filter rather than all the rounds of one;
//! the median over the rounds is the quiet machine's ratio. The bench pins itself to the CPU it
//! starts on (`common::pin_to_current_cpu` says why). Prints the median ratio and
//! its interquartile range.
//!
//! `cargo bench -p inclino-core --bench ratios`
use std::hint::black_box;
use std::time::Instant;

mod common;

const ROUNDS: usize = 201;
const PASSES: usize = 10;

fn main() {
    common::pin_to_current_cpu();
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
    let mut filters = common::filters();
    // Past the initial alignment.
    for (_, pass) in filters.iter_mut() {
        for _ in 0..2 {
            black_box(pass(&data));
        }
    }
    let mut ratios = vec![Vec::with_capacity(ROUNDS); filters.len()];
    let mut peer_ns = Vec::with_capacity(ROUNDS * filters.len());
    for _ in 0..ROUNDS {
        for ((_, pass), r) in filters.iter_mut().zip(ratios.iter_mut()) {
            let p = time(&mut || peer.run());
            let f = time(&mut || pass(&data));
            r.push(f / p);
            peer_ns.push(p / (PASSES * data.len()) as f64 * 1e9);
        }
    }
    let (median, lo, hi) = quartiles(&mut peer_ns);
    println!(
        "peer (ahrs Madgwick update_imu): median {median:.1} ns/update, interquartile range \
         {lo:.1}–{hi:.1}"
    );
    println!("| filter | median ratio | interquartile range |");
    println!("|---|---:|---:|");
    for ((name, _), mut r) in filters.into_iter().zip(ratios) {
        let (median, lo, hi) = quartiles(&mut r);
        println!("| {name} | {median:.2}× | {lo:.2}–{hi:.2} |");
    }
}

/// Median, first and third quartile (the values are sorted in place).
fn quartiles(v: &mut [f64]) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    let q = |x: f64| v[((v.len() - 1) as f64 * x).round() as usize];
    (q(0.5), q(0.25), q(0.75))
}

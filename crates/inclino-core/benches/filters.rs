//! Cost of one filter update, against the `ahrs` crate's Madgwick `update_imu` (the Rust peer)
//! on the same samples in the same run: report the ratio, not the absolute time.
//!
//! ns/update = time per iteration / 100 000 samples (criterion reports it as the inverse of the
//! element throughput). `cargo bench --bench ratios` measures the ratios interleaved.
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

mod common;

fn bench(c: &mut Criterion) {
    common::pin_to_current_cpu();
    let data = common::samples(100_000);
    let mut peer = common::Peer::new(&data);
    let mut group = c.benchmark_group("update");
    group.throughput(Throughput::Elements(data.len() as u64));
    group.bench_function("ahrs_madgwick_f64", |b| b.iter(|| peer.run()));
    for (name, mut pass) in common::filters() {
        group.bench_function(name, |b| b.iter(|| pass(&data)));
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

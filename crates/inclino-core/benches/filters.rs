//! Cost of one filter update (ns/update = time per iteration / samples).
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use inclino_core::nalgebra::Vector3;
use inclino_core::{Complementary, ComplementaryParams, Filter, Gain, ImuSample};

fn samples(n: usize) -> Vec<ImuSample> {
    (0..n)
        .map(|i| {
            let t = i as f64 * 0.0035;
            let roll = 0.35 * (0.8 * t).sin();
            let pitch = 0.25 * (0.6 * t + 1.0).sin();
            ImuSample::new(
                Vector3::new(0.28 * (0.8 * t).cos(), 0.15 * (0.6 * t + 1.0).cos(), 0.01),
                Vector3::new(
                    -9.81 * pitch.sin() + 0.3 * (75.0 * t).sin(),
                    9.81 * roll.sin() * pitch.cos(),
                    9.81 * roll.cos() * pitch.cos(),
                ),
            )
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let data = samples(100_000);
    let mut group = c.benchmark_group("update");
    group.throughput(Throughput::Elements(data.len() as u64));
    group.bench_function("complementary", |b| {
        b.iter(|| {
            let mut f = Complementary::new(ComplementaryParams {
                gain: Gain::TimeConstant { tau_s: 3.0 },
                ..Default::default()
            });
            for s in &data {
                f.update(s, 0.0035);
            }
            f.attitude()
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

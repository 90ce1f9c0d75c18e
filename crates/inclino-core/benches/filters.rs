//! Cost of one filter update, against the `ahrs` crate's Madgwick `update_imu` (the Rust peer)
//! on the same samples in the same run: report the ratio, not the absolute time.
//!
//! ns/update = time per iteration / 100 000 samples (criterion reports it as the inverse of the
//! element throughput).
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use inclino_core::inertial_tilt::InertialTilt;
use inclino_core::kalman::Kalman;
use inclino_core::madgwick::Madgwick;
use inclino_core::mahony::Mahony;
use inclino_core::nalgebra::Vector3;
use inclino_core::vehicle_tilt::VehicleTilt;
use inclino_core::{Complementary, ComplementaryParams, Filter, Gain, ImuSample};

const DT_S: f64 = 0.0035;

fn samples(n: usize) -> Vec<ImuSample> {
    (0..n)
        .map(|i| {
            let t = i as f64 * DT_S;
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
    group.bench_function("ahrs_madgwick_f64", |b| {
        use ahrs::Ahrs;
        let gyro: Vec<Vector3<f64>> = data
            .iter()
            .map(|s| Vector3::new(s.gyro_rad_s.x, s.gyro_rad_s.y, s.gyro_rad_s.z))
            .collect();
        let accel: Vec<Vector3<f64>> = data
            .iter()
            .map(|s| Vector3::new(s.accel_m_s2.x, s.accel_m_s2.y, s.accel_m_s2.z))
            .collect();
        b.iter(|| {
            let mut m = ahrs::Madgwick::new(DT_S, 0.033);
            for (g, a) in gyro.iter().zip(&accel) {
                let _ = m.update_imu(g, a);
            }
            m.quat
        })
    });
    // Static dispatch, as the peer's call: the cost of the update, not of a virtual call.
    fn run<F: Filter>(
        f: &mut F,
        data: &[ImuSample],
    ) -> inclino_core::nalgebra::UnitQuaternion<f64> {
        for s in data {
            f.update(s, DT_S);
        }
        f.attitude()
    }
    group.bench_function("complementary", |b| {
        b.iter(|| {
            let mut f = Complementary::new(ComplementaryParams {
                gain: Gain::TimeConstant { tau_s: 3.0 },
                ..Default::default()
            });
            run(&mut f, &data)
        })
    });
    group.bench_function("default", |b| {
        b.iter(|| run(&mut InertialTilt::default(), &data))
    });
    group.bench_function("madgwick", |b| {
        b.iter(|| run(&mut Madgwick::new(Default::default()), &data))
    });
    group.bench_function("mahony", |b| {
        b.iter(|| run(&mut Mahony::new(Default::default()), &data))
    });
    group.bench_function("vehicle", |b| {
        b.iter(|| run(&mut VehicleTilt::default(), &data))
    });
    group.bench_function("kalman", |b| {
        b.iter(|| run(&mut Kalman::new(Default::default()), &data))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

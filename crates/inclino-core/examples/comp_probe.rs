use inclino_core::inertial_tilt::InertialTilt;
use inclino_core::nalgebra::Vector3;
use inclino_core::{Complementary, ComplementaryParams, Filter, Gain, ImuSample};
fn main() {
    let n = 2_000_000;
    let data: Vec<ImuSample> = (0..n)
        .map(|i| {
            let t = i as f64 * 0.0035;
            ImuSample::new(
                Vector3::new(0.28 * (0.8 * t).cos(), 0.15 * (0.6 * t).cos(), 0.01),
                Vector3::new(
                    -9.81 * (0.25 * (0.6 * t).sin()).sin(),
                    9.81 * (0.35 * (0.8 * t).sin()).sin(),
                    9.7,
                ),
            )
        })
        .collect();
    let mut f: Box<dyn Filter> = if std::env::args().nth(1).as_deref() == Some("default") {
        Box::new(InertialTilt::default())
    } else {
        Box::new(Complementary::new(ComplementaryParams {
            gain: Gain::TimeConstant { tau_s: 3.0 },
            ..Default::default()
        }))
    };
    let t = std::time::Instant::now();
    for s in &data {
        f.update(s, 0.0035);
    }
    println!(
        "{:.1} ns/update {:?}",
        t.elapsed().as_nanos() as f64 / n as f64,
        f.attitude()
    );
}

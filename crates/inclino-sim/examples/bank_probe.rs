//! Measures the Allan floor of the bias-instability bank (for BANK_SIGMA_PER_B).
use inclino_core::nalgebra::Vector3;
use inclino_sim::allan::{allan_deviation, noise_terms};
use inclino_sim::sensor::{Sensor, SensorProfile};
fn main() {
    let mut p = SensorProfile::ideal();
    p.gyroscope.bias_instability_deg_s = 1.0;
    let rate = 10.0;
    let mut s = Sensor::new(p, rate, 5, None, false);
    let y: Vec<f64> = (0..2_000_000)
        .map(|_| {
            s.sample(&Vector3::zeros(), &Vector3::zeros())
                .gyro
                .x
                .to_degrees()
        })
        .collect();
    let c = allan_deviation(&y, 1.0 / rate, 5);
    for (t, a) in c.tau_s.iter().zip(&c.adev) {
        println!("{t:10.1} {a:.4}");
    }
    println!("{:?}", noise_terms(&c));
}

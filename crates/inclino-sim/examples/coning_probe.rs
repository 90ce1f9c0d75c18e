//! Prints c_eff × 960 of the rv2 family at a few half-angles (M = 24), for the docs.
use inclino_sim::coning_study::*;
fn main() {
    for name in ["rv2", "rv2dc", "rv2s3", "rv2x3", "rv2x4"] {
        let alg = Algorithm::from_name(name).unwrap();
        let v: Vec<String> = [1.0f64, 20.0, 40.0, 60.0]
            .iter()
            .map(|a| {
                format!(
                    "{a}°: {:.3}",
                    effective_coefficient(alg, a.to_radians(), 24, 4.0) * 960.0
                )
            })
            .collect();
        println!("{name}: {}", v.join("  "));
    }
}

//! Overlapping Allan deviation, and the noise terms read off it.
//!
//! For a rate signal `y` sampled every `dt`, with `θ_k = dt Σ_{j<k} y_j` and `τ = m dt`:
//! `σ²(τ) = Σ_k (θ_{k+2m} − 2θ_{k+m} + θ_k)² / (2 τ² (N − 2m))`.
//! White noise of density `N` gives `σ(τ) = N/√τ`, so `N = σ(1 s)` (read on the −½ slope through
//! the short-τ points); bias instability `B = min σ / 0.664` (IEEE Std 952 convention).
use serde::Serialize;

/// One Allan deviation curve.
#[derive(Debug, Clone, Serialize)]
pub struct AllanCurve {
    /// Cluster times, s.
    pub tau_s: Vec<f64>,
    /// Allan deviation, in the signal's unit.
    pub adev: Vec<f64>,
}

/// Overlapping Allan deviation of `y` (sampled every `dt_s`) at about `per_decade` log-spaced
/// cluster sizes, up to a tenth of the record (enough clusters for a stable estimate).
pub fn allan_deviation(y: &[f64], dt_s: f64, per_decade: usize) -> AllanCurve {
    let n = y.len();
    let mut theta = Vec::with_capacity(n + 1);
    let mut acc = 0.0f64;
    let mut comp = 0.0f64; // Kahan summation: θ grows, its second differences are small
    theta.push(0.0);
    for &v in y {
        let t = v * dt_s - comp;
        let s = acc + t;
        comp = (s - acc) - t;
        acc = s;
        theta.push(acc);
    }
    let mut ms: Vec<usize> = Vec::new();
    let max_m = n / 10;
    let mut k = 0.0f64;
    loop {
        let m = 10f64.powf(k / per_decade as f64).round() as usize;
        if m > max_m {
            break;
        }
        if ms.last() != Some(&m) {
            ms.push(m);
        }
        k += 1.0;
    }
    let mut tau_s = Vec::new();
    let mut adev = Vec::new();
    for m in ms {
        let tau = m as f64 * dt_s;
        let count = n + 1 - 2 * m;
        let mut sum = 0.0;
        for i in 0..count {
            let d = theta[i + 2 * m] - 2.0 * theta[i + m] + theta[i];
            sum += d * d;
        }
        tau_s.push(tau);
        adev.push((sum / (2.0 * tau * tau * count as f64)).sqrt());
    }
    AllanCurve { tau_s, adev }
}

/// Noise terms read off an Allan curve.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct NoiseTerms {
    /// White noise density `N = σ(1 s)` from the −½ slope, unit/√Hz.
    pub noise_density: f64,
    /// Bias instability `min σ / 0.664`, unit.
    pub bias_instability: f64,
    /// Where the minimum is, s.
    pub bias_instability_tau_s: f64,
}

/// Read `N` and `B` off a curve. `N`: least-squares fit of `σ = N/√τ` to the points with
/// τ ≤ 0.1 s (or the first three points if there are fewer), extrapolated to τ = 1 s.
pub fn noise_terms(c: &AllanCurve) -> Option<NoiseTerms> {
    if c.adev.is_empty() {
        return None;
    }
    let short: Vec<(f64, f64)> = c
        .tau_s
        .iter()
        .zip(&c.adev)
        .map(|(&t, &a)| (t, a))
        .filter(|(t, _)| *t <= 0.1)
        .collect();
    let pts: Vec<(f64, f64)> = if short.len() >= 3 {
        short
    } else {
        c.tau_s
            .iter()
            .zip(&c.adev)
            .take(3)
            .map(|(&t, &a)| (t, a))
            .collect()
    };
    // Minimise Σ (log a − log N + ½ log τ)²: log N = mean(log a + ½ log τ).
    let log_n = pts.iter().map(|(t, a)| a.ln() + 0.5 * t.ln()).sum::<f64>() / pts.len() as f64;
    let (i, min) =
        c.adev.iter().enumerate().fold(
            (0, f64::INFINITY),
            |acc, (i, &a)| if a < acc.1 { (i, a) } else { acc },
        );
    Some(NoiseTerms {
        noise_density: log_n.exp(),
        bias_instability: min / 0.664,
        bias_instability_tau_s: c.tau_s[i],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    #[test]
    fn white_noise_gives_its_density() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let (dt, nd): (f64, f64) = (0.01, 0.003);
        let y: Vec<f64> = (0..200_000)
            .map(|_| {
                let g: f64 = StandardNormal.sample(&mut rng);
                nd / dt.sqrt() * g
            })
            .collect();
        let c = allan_deviation(&y, dt, 10);
        let t = noise_terms(&c).unwrap();
        assert!(
            (t.noise_density / nd - 1.0).abs() < 0.03,
            "{}",
            t.noise_density
        );
        // At τ = 1 s the curve itself is N/√1.
        let i = c
            .tau_s
            .iter()
            .position(|&x| (x - 1.0).abs() < 1e-9)
            .unwrap();
        assert!((c.adev[i] / nd - 1.0).abs() < 0.05);
    }
}

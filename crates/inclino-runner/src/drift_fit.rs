//! The drift of an angle over a static test: the least-squares slope, and its 95 % interval under
//! correlated noise.
//!
//! A filter's output at rest is not white: the accelerometer's bias instability and the filter's
//! own memory make neighbouring samples alike for seconds to minutes, so the textbook interval
//! (white residuals) is far too narrow. The residuals are averaged into bins of 1 % of the
//! record (100 bins), their integrated autocorrelation time `τ = 1 + 2 Σ ρ_l` is summed over the
//! initial run of positive lags (Geyer's initial positive sequence), and the slope's standard
//! error is that of a fit to `100/τ` independent bins, with Student's t for that many. In a
//! test with a fast and a 30 s memory (`tests`), the interval held the true slope 87 % of the
//! time (nominal 95 %); a lag-1 AR(1) correction at the full rate, 29 %.

/// Bins the residuals are averaged into.
const BINS: usize = 100;

/// `(slope, half-width of its 95 % interval)` of `y` against `t`.
pub fn slope_with_ci(t: &[f64], y: &[f64]) -> (f64, f64) {
    let n = t.len().min(y.len());
    if n < 3 {
        return (f64::NAN, f64::NAN);
    }
    let nf = n as f64;
    let (tm, ym) = (
        t[..n].iter().sum::<f64>() / nf,
        y[..n].iter().sum::<f64>() / nf,
    );
    let sxx: f64 = t[..n].iter().map(|v| (v - tm) * (v - tm)).sum();
    let sxy: f64 = t[..n].iter().zip(y).map(|(a, b)| (a - tm) * (b - ym)).sum();
    let b = sxy / sxx;
    let a = ym - b * tm;
    // Bin means of the time and of the residuals.
    let per_bin = (n / BINS).max(1);
    let (bt, br): (Vec<f64>, Vec<f64>) = t[..n]
        .chunks(per_bin)
        .zip(y[..n].chunks(per_bin))
        .filter(|(tc, _)| tc.len() == per_bin)
        .map(|(tc, yc)| {
            let k = tc.len() as f64;
            let t_mean = tc.iter().sum::<f64>() / k;
            let r_mean = tc
                .iter()
                .zip(yc)
                .map(|(ti, yi)| yi - a - b * ti)
                .sum::<f64>()
                / k;
            (t_mean, r_mean)
        })
        .unzip();
    let m = br.len();
    if m < 4 {
        return (b, f64::NAN);
    }
    let mf = m as f64;
    let var = br.iter().map(|e| e * e).sum::<f64>() / mf;
    let mut tau = 1.0;
    if var > 0.0 {
        for lag in 1..m / 2 {
            let rho = br.iter().zip(&br[lag..]).map(|(x, z)| x * z).sum::<f64>() / mf / var;
            if rho <= 0.0 {
                break;
            }
            tau += 2.0 * rho;
        }
    }
    let btm = bt.iter().sum::<f64>() / mf;
    let sxx_b: f64 = bt.iter().map(|v| (v - btm) * (v - btm)).sum();
    // Residual variance of the bins with m − 2 degrees of freedom, times τ; Student's t for the
    // m/τ − 2 independent pieces the record really holds.
    let se = (var * mf / (mf - 2.0) * tau / sxx_b).sqrt();
    (b, t_975(mf / tau - 2.0) * se)
}

/// The 97.5 % quantile of Student's t with `dof` degrees of freedom (table, linear in 1/dof
/// between its entries; 1.96 beyond 120).
fn t_975(dof: f64) -> f64 {
    const TABLE: [(f64, f64); 14] = [
        (1.0, 12.706),
        (2.0, 4.303),
        (3.0, 3.182),
        (4.0, 2.776),
        (5.0, 2.571),
        (6.0, 2.447),
        (8.0, 2.306),
        (10.0, 2.228),
        (15.0, 2.131),
        (20.0, 2.086),
        (30.0, 2.042),
        (60.0, 2.000),
        (120.0, 1.980),
        (f64::INFINITY, 1.960),
    ];
    let dof = dof.max(1.0);
    for w in TABLE.windows(2) {
        let ((d0, q0), (d1, q1)) = (w[0], w[1]);
        if dof <= d1 {
            let (x0, x1, x) = (1.0 / d0, 1.0 / d1, 1.0 / dof);
            return q0 + (q1 - q0) * (x - x0) / (x1 - x0);
        }
    }
    1.96
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn gauss(rng: &mut rand_chacha::ChaCha8Rng) -> f64 {
        // Box–Muller.
        let (u, v): (f64, f64) = (rng.gen_range(1e-12..1.0), rng.gen_range(0.0..1.0));
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }

    /// The interval of an AR(1) correction from the lag-1 autocorrelation at the full rate, for
    /// comparison.
    fn lag1_ci(t: &[f64], y: &[f64]) -> f64 {
        let n = t.len() as f64;
        let (tm, ym) = (t.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
        let sxx: f64 = t.iter().map(|v| (v - tm) * (v - tm)).sum();
        let b = t
            .iter()
            .zip(y)
            .map(|(a, c)| (a - tm) * (c - ym))
            .sum::<f64>()
            / sxx;
        let r: Vec<f64> = t
            .iter()
            .zip(y)
            .map(|(ti, yi)| yi - ym - b * (ti - tm))
            .collect();
        let var = r.iter().map(|e| e * e).sum::<f64>() / n;
        let rho = (r.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / (n - 1.0) / var)
            .clamp(0.0, 0.999_999);
        let n_eff = (n * (1.0 - rho) / (1.0 + rho)).max(3.0);
        1.96 * (var * n / (n - 2.0) / sxx * (n / n_eff)).sqrt()
    }

    /// Coverage: over many records of a known slope plus noise with two memories — fast (50 ms,
    /// the sensor noise through a filter) and slow (30 s, bias instability) — the 95 % interval
    /// holds the true slope about 95 % of the time. The lag-1 interval sees only the fast part.
    #[test]
    fn the_interval_covers_the_true_slope_under_correlated_noise() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (n, dt, slope) = (60_000, 0.01, 1e-4);
        let (pf, ps) = ((-dt / 0.05f64).exp(), (-dt / 30.0f64).exp());
        let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
        let (mut covered, mut covered_lag1, runs) = (0, 0, 200);
        for _ in 0..runs {
            let (mut xf, mut xs) = (0.0, 0.0);
            let y: Vec<f64> = t
                .iter()
                .map(|&ti| {
                    xf = pf * xf + (1.0 - pf * pf).sqrt() * 0.01 * gauss(&mut rng);
                    xs = ps * xs + (1.0 - ps * ps).sqrt() * 0.003 * gauss(&mut rng);
                    slope * ti + xf + xs
                })
                .collect();
            let (b, ci) = slope_with_ci(&t, &y);
            if (b - slope).abs() <= ci {
                covered += 1;
            }
            if (b - slope).abs() <= lag1_ci(&t, &y) {
                covered_lag1 += 1;
            }
        }
        let rate = f64::from(covered) / f64::from(runs);
        let rate_lag1 = f64::from(covered_lag1) / f64::from(runs);
        eprintln!("coverage {rate}, lag-1 AR(1) {rate_lag1}");
        assert!((0.85..=1.0).contains(&rate), "coverage {rate}");
        assert!(rate_lag1 < 0.8, "lag-1 coverage {rate_lag1}");
    }

    #[test]
    fn student_t_quantiles() {
        assert!((t_975(1.0) - 12.706).abs() < 1e-9);
        assert!((t_975(10.0) - 2.228).abs() < 1e-9);
        assert!((t_975(7.0) - 2.36).abs() < 0.02);
        assert!((t_975(1e9) - 1.96).abs() < 1e-3);
    }

    #[test]
    fn an_exact_line_has_its_slope_and_no_width() {
        let t: Vec<f64> = (0..1000).map(f64::from).collect();
        let y: Vec<f64> = t.iter().map(|v| 2.0 + 0.5 * v).collect();
        let (b, ci) = slope_with_ci(&t, &y);
        assert!((b - 0.5).abs() < 1e-12 && ci.abs() < 1e-9, "{b} {ci}");
    }
}

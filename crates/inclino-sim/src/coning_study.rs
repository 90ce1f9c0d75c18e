//! The accuracy study of strapdown attitude algorithms under coning (seed document 2;
//! STRAPDOWN-NOTES §4): each algorithm's drift along the cone axis is modelled as
//!
//! `ε_x / Ω = c2 · sin²a · (ΩT)^n2 + c4 · sin⁴a · (ΩT)^n4 + …`
//!
//! with `T` the attitude update interval. `n2` is the **order**, `c2` the **proportionality
//! coefficient**; the `sin⁴a` term is where truncating the Bortz equation shows.
//!
//! Measurement: with `T = P/M` the sampled problem is exactly `P`-periodic, so from the exact
//! start `E(KP) = q(0) ⊗ Q^K ⊗ q(0)*` with `Q` the product of the algorithm's updates over one
//! period, and the drift per period is exactly `R(q(0)) · log Q` (reference frame, `E = q_est ⊗
//! q_true*`). No fitting of a time series, no contamination by the periodic error.
//!
//! For each `M` the amplitude series is separated by extrapolation in `s = sin²a`:
//! `A(M) = lim_{s→0} ε_x/(Ω s)` from three small amplitudes, `B(M) = lim_{s→0} (ε_x/(Ω s) − A)/s`
//! from three moderate ones. Over `M = M0, 2M0, 4M0, …` the local orders
//! `log2(A(M)/A(2M))` and the scaled coefficients `A(M)/(ΩT)^n` are Richardson-extrapolated in
//! `(ΩT)²` (two levels); the difference between the last two levels is reported as the
//! uncertainty.
use std::f64::consts::PI;

use inclino_core::nalgebra::{UnitQuaternion, Vector3};
use inclino_core::rotation::rotation_vector_from_quaternion;
use inclino_core::strapdown::{
    AttitudeState, IncrementAlgorithm, RateIntegrator, INCREMENT_NAMES, RATE_NAMES,
};
use serde::Serialize;

use crate::coning::Coning;

/// An algorithm of the study: an increment algorithm or a rate-sample integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Algorithm {
    /// Increment (rotation-vector) algorithm.
    Increment(IncrementAlgorithm),
    /// Rate-sample integrator.
    Rate(RateIntegrator),
}

impl Algorithm {
    /// Parse any name of [`Algorithm::names`].
    pub fn from_name(name: &str) -> Option<Self> {
        IncrementAlgorithm::from_name(name)
            .map(Algorithm::Increment)
            .or_else(|| RateIntegrator::from_name(name).map(Algorithm::Rate))
    }

    /// Every algorithm name, increment algorithms first.
    pub fn names() -> Vec<&'static str> {
        INCREMENT_NAMES
            .iter()
            .chain(RATE_NAMES.iter())
            .copied()
            .collect()
    }

    /// Every algorithm.
    pub fn all() -> Vec<Self> {
        Self::names()
            .into_iter()
            .filter_map(Self::from_name)
            .collect()
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Increment(a) => a.name(),
            Algorithm::Rate(r) => r.name(),
        }
    }

    /// Gyro samples per update.
    pub fn samples_per_update(self) -> usize {
        match self {
            Algorithm::Increment(a) => a.samples_per_update(),
            Algorithm::Rate(r) => r.samples_per_update(),
        }
    }

    /// The order the literature (or the method's construction) leads one to expect.
    pub fn expected_order(self) -> Option<f64> {
        Some(match self.name() {
            "rv1" | "eul" | "expr" | "qeul" => 2.0,
            "rv1p" | "rv2" | "rv2dc" | "rv2s3" | "rv2x3" | "rv2x4" => 4.0,
            "rv3" | "rv3y" => 6.0,
            "rv4" => 8.0,
            _ => return None,
        })
    }

    /// The published leading coefficient `c2` (Miller, Ignagni, Savage; body-frame definitions,
    /// which agree with the reference frame for increment algorithms to leading order).
    pub fn published_coefficient(self) -> Option<f64> {
        Some(match self.name() {
            "rv1" => -1.0 / 12.0,
            "rv1p" => -1.0 / 60.0,
            "rv2" => -1.0 / 960.0,
            "rv3" => -1.0 / 204_120.0,
            "rv4" => -1.0 / 82_575_360.0,
            _ => return None,
        })
    }

    fn initial_state(self, q0: &UnitQuaternion<f64>) -> AttitudeState {
        match self {
            Algorithm::Increment(_) => AttitudeState::Quaternion(*q0.quaternion()),
            Algorithm::Rate(r) => r.initial_state(q0),
        }
    }

    /// Run `updates` updates of length `t_update_s` from time `t0_s`, the gyro fed by `coning`.
    fn run(
        self,
        coning: &Coning,
        state: &mut AttitudeState,
        t0_s: f64,
        t_update_s: f64,
        updates: usize,
        normalise: bool,
    ) {
        match self {
            Algorithm::Increment(alg) => {
                let n = alg.samples_per_update();
                let h = t_update_s / n as f64;
                let incs = |tk: f64| -> [Vector3<f64>; 4] {
                    let mut d = [Vector3::zeros(); 4];
                    for (j, slot) in d.iter_mut().enumerate().take(n) {
                        *slot = coning.increment(tk + j as f64 * h, tk + (j + 1) as f64 * h);
                    }
                    d
                };
                // The previous update's increments come from the exact motion before t0.
                let mut prev = incs(t0_s - t_update_s);
                for k in 0..updates {
                    let d = incs(t0_s + k as f64 * t_update_s);
                    alg.update(state, &d[..n], &prev[..n], normalise);
                    prev = d;
                }
            }
            Algorithm::Rate(r) => {
                for k in 0..updates {
                    let tk = t0_s + k as f64 * t_update_s;
                    let (w0, wm, w1) = (
                        coning.rate(tk),
                        coning.rate(tk + 0.5 * t_update_s),
                        coning.rate(tk + t_update_s),
                    );
                    r.update(state, &w0, &wm, &w1, t_update_s, normalise);
                }
            }
        }
    }
}

/// The end of one run from the exact start.
#[derive(Debug, Clone, Serialize)]
pub struct DriftRun {
    /// Reference-frame attitude error vector `log(q_est ⊗ q_true*)` at the end, rad.
    pub error_rad: [f64; 3],
    /// Its norm, rad.
    pub error_norm_rad: f64,
    /// How far the state is from a rotation at the end (`||q| − 1|` or `max|CᵀC − I|`).
    pub orthogonality_error: f64,
    /// Attitude updates run.
    pub updates: usize,
    /// Time of the last update, s.
    pub end_time_s: f64,
}

/// One run of `alg` on `coning` sampled at `rate_hz` for `duration_s` (whole updates only),
/// from the exact attitude at t = 0.
pub fn drift_run(
    alg: Algorithm,
    coning: &Coning,
    rate_hz: f64,
    duration_s: f64,
    normalise: bool,
) -> DriftRun {
    let t_update_s = alg.samples_per_update() as f64 / rate_hz;
    let updates = (duration_s / t_update_s + 1e-9).floor().max(0.0) as usize;
    let mut state = alg.initial_state(&coning.attitude(0.0));
    alg.run(coning, &mut state, 0.0, t_update_s, updates, normalise);
    let end_time_s = updates as f64 * t_update_s;
    let err = state.rotation() * coning.attitude(end_time_s).inverse();
    let e = rotation_vector_from_quaternion(&err);
    DriftRun {
        error_rad: [e.x, e.y, e.z],
        error_norm_rad: e.norm(),
        orthogonality_error: state.orthogonality_error(),
        updates,
        end_time_s,
    }
}

/// The exact reference-frame drift over one period with `m` updates per period (normalised
/// algorithm), rad: `R(q(0)) · log Q`.
pub fn drift_per_period(alg: Algorithm, coning: &Coning, m: usize) -> Vector3<f64> {
    let t_update_s = coning.period_s() / m as f64;
    let mut state = alg.initial_state(&UnitQuaternion::identity());
    alg.run(coning, &mut state, 0.0, t_update_s, m, true);
    let q = state.rotation();
    coning.attitude(0.0) * rotation_vector_from_quaternion(&q)
}

/// `ε_x / (Ω sin²a)` for half-angle `a` and `m` updates per period.
pub fn scaled_drift(alg: Algorithm, half_angle_rad: f64, m: usize) -> f64 {
    let coning = Coning::new(half_angle_rad, 1.0);
    let s = half_angle_rad.sin().powi(2);
    // ε_x = drift_x / P and Ω P = 2π.
    drift_per_period(alg, &coning, m).x / (2.0 * PI * s)
}

/// The grid of the study.
#[derive(Debug, Clone, Serialize)]
pub struct StudyGrid {
    /// Small half-angles for `A(M)` (the sin²a term), degrees.
    pub small_amplitudes_deg: Vec<f64>,
    /// Moderate half-angles for `B(M)` (the sin⁴a term), degrees.
    pub large_amplitudes_deg: Vec<f64>,
    /// Candidate updates per period; each algorithm uses the doubling run `M0, 2M0, …` that
    /// keeps its drift above the roundoff floor.
    pub m_values: Vec<usize>,
    /// Frequencies for the Ω-exponent check, Hz.
    pub check_freqs_hz: [f64; 2],
}

impl Default for StudyGrid {
    fn default() -> Self {
        Self {
            small_amplitudes_deg: vec![0.5, 1.0, 2.0],
            large_amplitudes_deg: vec![5.0, 10.0, 20.0],
            m_values: vec![6, 12, 24, 48, 96, 192],
            check_freqs_hz: [1.0, 10.0],
        }
    }
}

/// Neville extrapolation to x = 0 of the values `y` at points `x`.
fn extrapolate_to_zero(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len();
    let mut p = y.to_vec();
    for level in 1..n {
        for i in 0..n - level {
            let (xi, xj) = (x[i], x[i + level]);
            p[i] = (xj * p[i] - xi * p[i + 1]) / (xj - xi);
        }
    }
    p[0]
}

/// Richardson in (ΩT)² over a doubling sequence: `(4^k f(2M) − f(M)) / (4^k − 1)`, two levels.
/// Returns the most extrapolated value and its difference from the previous level.
fn richardson(values: &[f64]) -> (f64, f64) {
    let mut level: Vec<f64> = values.to_vec();
    let mut prev_best = *level.last().unwrap_or(&f64::NAN);
    let mut k = 1;
    while level.len() > 1 && k <= 2 {
        let f = 4f64.powi(k);
        prev_best = *level.last().unwrap_or(&f64::NAN);
        level = level
            .windows(2)
            .map(|w| (f * w[1] - w[0]) / (f - 1.0))
            .collect();
        k += 1;
    }
    let best = *level.last().unwrap_or(&f64::NAN);
    (best, (best - prev_best).abs())
}

/// A power law `f(M) = c (ΩT)^n (1 + O((ΩT)²))` read off a doubling run of `M`.
#[derive(Debug, Clone, Serialize)]
pub struct PowerLaw {
    /// Fitted exponent.
    pub exponent: f64,
    /// Uncertainty of the exponent (last two Richardson levels).
    pub exponent_uncertainty: f64,
    /// Coefficient `c` for the nearest whole exponent.
    pub coefficient: f64,
    /// Relative uncertainty of the coefficient.
    pub coefficient_rel_uncertainty: f64,
    /// The M values used.
    pub m_used: Vec<usize>,
}

fn omega_t(m: usize) -> f64 {
    2.0 * PI / m as f64
}

fn power_law(m: &[usize], f: &[f64]) -> Option<PowerLaw> {
    if m.len() < 3 || f.iter().any(|v| *v == 0.0 || !v.is_finite()) {
        return None;
    }
    let local: Vec<f64> = f.windows(2).map(|w| (w[0] / w[1]).abs().log2()).collect();
    let (exponent, exponent_uncertainty) = richardson(&local);
    let n = exponent.round();
    let scaled: Vec<f64> = m
        .iter()
        .zip(f)
        .map(|(&mi, &fi)| fi / omega_t(mi).powf(n))
        .collect();
    let (coefficient, dc) = richardson(&scaled);
    Some(PowerLaw {
        exponent,
        exponent_uncertainty,
        coefficient,
        coefficient_rel_uncertainty: (dc / coefficient).abs(),
        m_used: m.to_vec(),
    })
}

/// The study's result for one algorithm.
#[derive(Debug, Clone, Serialize)]
pub struct AlgorithmResult {
    /// Algorithm name.
    pub name: &'static str,
    /// Gyro samples per update `N` (`T = N h`).
    pub samples_per_update: usize,
    /// `n2`, the order.
    pub order: f64,
    /// `c2`, the proportionality coefficient (for the whole order nearest `n2`).
    pub coefficient: f64,
    /// `c4`, the coefficient of the sin⁴a term.
    pub c4: f64,
    /// `n4`, its exponent of ΩT.
    pub n4: f64,
    /// The sin²a fit (uncertainties, M used).
    pub sin2_fit: Option<PowerLaw>,
    /// The sin⁴a fit.
    pub sin4_fit: Option<PowerLaw>,
    /// The exponent of Ω in ε at fixed ΩT and amplitude (1 by dimensional analysis).
    pub omega_exponent: f64,
    /// The expected order, where known.
    pub expected_order: Option<f64>,
    /// The published `c2`, where known.
    pub published_coefficient: Option<f64>,
    /// `A(M)` for every candidate M (the data behind the fit), as `(ΩT, A)`.
    pub sin2_series: Vec<(f64, f64)>,
}

/// Roundoff puts a floor of about 1e-15 under `A(M)` (f64 products of `M` rotations of size
/// `sin a`). A fit uses the doubling run whose values stay above 1e4 × that where it has at least
/// three of them, else above 200 × (the eighth-order `rv4` reaches the floor by M = 48).
pub const ROUNDOFF_FLOORS: [f64; 2] = [1e-11, 2e-13];

/// Run the study for one algorithm.
pub fn study(alg: Algorithm, grid: &StudyGrid) -> AlgorithmResult {
    let rad = |d: &f64| d.to_radians();
    let small: Vec<f64> = grid.small_amplitudes_deg.iter().map(rad).collect();
    let large: Vec<f64> = grid.large_amplitudes_deg.iter().map(rad).collect();
    let s2 = |a: &f64| a.sin().powi(2);
    let mut a_series = Vec::new();
    let mut b_series = Vec::new();
    for &m in &grid.m_values {
        let ys: Vec<f64> = small.iter().map(|&a| scaled_drift(alg, a, m)).collect();
        let xs: Vec<f64> = small.iter().map(s2).collect();
        let a_m = extrapolate_to_zero(&xs, &ys);
        let yl: Vec<f64> = large
            .iter()
            .map(|&a| (scaled_drift(alg, a, m) - a_m) / s2(&a))
            .collect();
        let xl: Vec<f64> = large.iter().map(s2).collect();
        a_series.push((m, a_m));
        b_series.push((m, extrapolate_to_zero(&xl, &yl)));
    }
    let fit = |series: &[(usize, f64)]| {
        // The longest doubling run from the smallest M that stays above the roundoff floor; its
        // last four values (smallest ΩT) go into the fit.
        let run_above = |floor: f64| -> Vec<(usize, f64)> {
            series
                .iter()
                .copied()
                .take_while(|(_, v)| v.abs() > floor)
                .collect()
        };
        let mut usable = run_above(ROUNDOFF_FLOORS[0]);
        if usable.len() < 3 {
            usable = run_above(ROUNDOFF_FLOORS[1]);
        }
        let take = usable.len().min(4);
        let start = usable.len().saturating_sub(take);
        let chosen = &usable[start..];
        let m: Vec<usize> = chosen.iter().map(|p| p.0).collect();
        let f: Vec<f64> = chosen.iter().map(|p| p.1).collect();
        power_law(&m, &f)
    };
    let sin2_fit = fit(&a_series);
    let sin4_fit = fit(&b_series);
    // Ω exponent: same M and amplitude at two frequencies.
    let m_check = 24;
    let a_check = 5f64.to_radians();
    let e = |f: f64| {
        let c = Coning::new(a_check, f);
        (drift_per_period(alg, &c, m_check).x / c.period_s()).abs()
    };
    let [f1, f2] = grid.check_freqs_hz;
    let omega_exponent = (e(f2) / e(f1)).ln() / (f2 / f1).ln();
    AlgorithmResult {
        name: alg.name(),
        samples_per_update: alg.samples_per_update(),
        order: sin2_fit.as_ref().map_or(f64::NAN, |p| p.exponent),
        coefficient: sin2_fit.as_ref().map_or(f64::NAN, |p| p.coefficient),
        c4: sin4_fit.as_ref().map_or(f64::NAN, |p| p.coefficient),
        n4: sin4_fit.as_ref().map_or(f64::NAN, |p| p.exponent),
        sin2_fit,
        sin4_fit,
        omega_exponent,
        expected_order: alg.expected_order(),
        published_coefficient: alg.published_coefficient(),
        sin2_series: a_series.iter().map(|&(m, v)| (omega_t(m), v)).collect(),
    }
}

/// `c_eff(a) = ε_x / (Ω sin²a (ΩT)^n)` at `m` updates per period: how the effective coefficient
/// moves with amplitude (what "extending" an algorithm changes).
pub fn effective_coefficient(alg: Algorithm, half_angle_rad: f64, m: usize, order: f64) -> f64 {
    scaled_drift(alg, half_angle_rad, m) / omega_t(m).powf(order)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn per_period_drift_equals_direct_propagation() {
        for name in ["rv2", "rv1p", "eul", "qrk4", "rv2p"] {
            let alg = Algorithm::from_name(name).unwrap();
            let coning = Coning::new(10f64.to_radians(), 2.0);
            let m = 12;
            let per_period = drift_per_period(alg, &coning, m);
            // Direct time-domain propagation over 5 periods from the exact start.
            let rate_hz = (m * alg.samples_per_update()) as f64 / coning.period_s();
            let run = drift_run(alg, &coning, rate_hz, 5.0 * coning.period_s(), true);
            assert_eq!(run.updates, 5 * m);
            let direct = Vector3::from(run.error_rad);
            let want = per_period * 5.0;
            assert!(
                (direct - want).norm() <= 1e-9 * want.norm() + 1e-15,
                "{name}: direct {direct:?} vs 5 × per period {want:?}"
            );
        }
    }

    #[test]
    fn constant_rate_is_reproduced_to_roundoff_by_increment_algorithms() {
        // a → 0 limit is degenerate; use a pure spin: coning with the transverse part removed is a
        // constant rate, so test the algorithms directly on parallel increments instead.
        let w = Vector3::new(0.4, -0.1, 0.7);
        let h = 0.01;
        for name in INCREMENT_NAMES {
            let alg = IncrementAlgorithm::from_name(name).unwrap();
            let n = alg.samples_per_update();
            let d = vec![w * h; n];
            let mut s = AttitudeState::Quaternion(*UnitQuaternion::identity().quaternion());
            for _ in 0..1000 / n {
                alg.update(&mut s, &d, &d, true);
            }
            let exact = inclino_core::rotation::quaternion_from_rotation_vector(
                &(w * (h * (1000 / n * n) as f64)),
            );
            assert!(s.rotation().angle_to(&exact) < 1e-13, "{name}");
        }
    }
}

#[cfg(test)]
mod acceptance {
    use super::*;

    /// The study's acceptance figures: orders to ±0.05, published coefficients to 0.2 %, the Ω
    /// exponent to 0.01.
    #[test]
    fn orders_and_published_coefficients_are_recovered() {
        let grid = StudyGrid::default();
        for alg in Algorithm::all() {
            let r = study(alg, &grid);
            assert!(
                (r.omega_exponent - 1.0).abs() < 0.01,
                "{}: Ω exponent {}",
                r.name,
                r.omega_exponent
            );
            if let Some(n) = r.expected_order {
                assert!(
                    (r.order - n).abs() <= 0.05,
                    "{}: order {} (expected {n})",
                    r.name,
                    r.order
                );
            }
            if let Some(c) = r.published_coefficient {
                let rel = (r.coefficient - c) / c;
                assert!(
                    rel.abs() <= 0.002,
                    "{}: c2 {} vs {c} ({:+.3} %)",
                    r.name,
                    r.coefficient,
                    rel * 100.0
                );
            }
            assert!(
                r.order.is_finite() && r.coefficient.is_finite(),
                "{}: fit failed",
                r.name
            );
        }
    }

    /// What extension does: rv2x4 removes the (ΩT)⁴ sin⁴a term that rv2 leaves.
    #[test]
    fn the_full_bortz_extension_moves_the_amplitude_term_up_an_order() {
        let grid = StudyGrid::default();
        let rv2 = study(Algorithm::from_name("rv2").unwrap(), &grid);
        let rv2x4 = study(Algorithm::from_name("rv2x4").unwrap(), &grid);
        assert!(
            (rv2.n4 - 4.0).abs() < 0.05 && (rv2x4.n4 - 6.0).abs() < 0.05,
            "{} {}",
            rv2.n4,
            rv2x4.n4
        );
        // rv2's c4 is 1/1440 (measured 6.9457e-4).
        assert!((rv2.c4 * 1440.0 - 1.0).abs() < 1e-3, "{}", rv2.c4);
    }
}

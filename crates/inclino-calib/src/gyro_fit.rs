//! Gyroscope calibration `U_ω = R W + U_ω0` from turntable runs or from hand rotations.
use inclino_core::rotation::dcm_from_rotation_vector;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use serde::Serialize;

use crate::matrix_report::{condition, rows};
use crate::series::RawSeries;
use crate::static_detect::{detect, summarise, DetectorSettings, Interval};
use crate::CalibError;
use inclino_core::calibration::Sensor;
use inclino_core::SensorModel;

/// The fitted gyro model and its quality.
#[derive(Debug, Clone, Serialize)]
pub struct GyroFit {
    /// R, rows.
    pub scale: [[f64; 3]; 3],
    /// U_ω0.
    pub offset: [f64; 3],
    /// 1σ of each R entry, rows.
    pub scale_sigma: [[f64; 3]; 3],
    /// 1σ of each U_ω0 entry (includes the scatter between files).
    pub offset_sigma: [f64; 3],
    /// Residual per run or rotation, raw units (turntable) or rad (rotations).
    pub residuals: Vec<RunResidual>,
    /// Condition number of R.
    pub condition_number: f64,
    /// What to be careful about.
    pub warnings: Vec<String>,
}

/// One run's (or rotation's) fit residual.
#[derive(Debug, Clone, Serialize)]
pub struct RunResidual {
    /// Where it came from.
    pub source: String,
    /// Residual norm.
    pub residual: f64,
}

impl GyroFit {
    /// The gyroscope's model of eq. (2) with this R and U_ω0.
    pub fn model(&self) -> Result<SensorModel, CalibError> {
        crate::matrix_report::model_of(Sensor::Gyroscope, &self.scale, &self.offset, "R")
    }
}

/// One turntable run: a file, the body axis on the table (0, 1, 2) and the table rate, °/s.
#[derive(Debug, Clone)]
pub struct TurntableRun {
    /// The log.
    pub series: RawSeries,
    /// Body axis on the table axis.
    pub axis: usize,
    /// Table rate, °/s (signed).
    pub rate_deg_s: f64,
}

/// Rest and constant-rate intervals of one turntable file.
fn split_run(run: &TurntableRun) -> Result<(Vec<Interval>, Interval), CalibError> {
    let d = detect(&run.series, DetectorSettings::default());
    if d.intervals.is_empty() {
        return Err(CalibError::Data(format!(
            "{}: no steady interval (rest or constant rate) found; start and end each run with 5 s at rest and keep the table at a constant rate",
            run.series.name
        )));
    }
    let base = d
        .intervals
        .iter()
        .map(|i| i.gyro())
        .min_by(|a, b| a.norm().total_cmp(&b.norm()))
        .unwrap_or_default();
    let noise = d.gyro_variance_threshold.sqrt();
    let (rest, moving): (Vec<Interval>, Vec<Interval>) = d
        .intervals
        .iter()
        .partition(|i| (i.gyro() - base).norm() < 20.0 * noise.max(1e-12));
    let Some(spin) = moving.iter().copied().max_by_key(|i| i.len()) else {
        return Err(CalibError::Data(format!(
            "{}: no interval at a constant rate found (the rate is not constant, or the table did not turn); hold the table at one rate for at least 10 s",
            run.series.name
        )));
    };
    // The longest spin interval must cover most of the time away from rest: otherwise the rate
    // was changing.
    let rest_len: usize = rest.iter().map(|i| i.len()).sum();
    let moving_time = run.series.len().saturating_sub(rest_len);
    if (spin.len() as f64) < 0.5 * moving_time as f64 || spin.len() * 10 < run.series.len() {
        return Err(CalibError::Data(format!(
            "{}: the table rate is not constant (the steady part is {:.1} s of {:.1} s of rotation); use a constant-rate turntable run",
            run.series.name,
            spin.len() as f64 * run.series.dt_s(),
            moving_time as f64 * run.series.dt_s()
        )));
    }
    if rest.is_empty() {
        return Err(CalibError::Data(format!(
            "{}: no rest before or after the rotation; keep the device still for 5 s at each end",
            run.series.name
        )));
    }
    // Within the spin, the first and last thirds must agree: a drifting rate is not a
    // turntable run (1 % of the rate at most).
    let third = spin.len() / 3;
    let first = summarise(&run.series, spin.start, spin.start + third).gyro();
    let last = summarise(&run.series, spin.end - third, spin.end).gyro();
    let level = (spin.gyro() - base).norm();
    if third == 0 || (last - first).norm() > 0.01 * level {
        return Err(CalibError::Data(format!(
            "{}: the table rate is not constant (it changes by {:.1} % during the run); use a constant-rate turntable run",
            run.series.name,
            100.0 * (last - first).norm() / level.max(1e-300)
        )));
    }
    Ok((rest, spin))
}

/// The mean of interval means `(mean, samples)`, each weighted by its samples (the mean of all
/// their samples).
fn length_weighted_mean(parts: impl Iterator<Item = (Vector3<f64>, usize)>) -> Vector3<f64> {
    let (sum, n) = parts.fold((Vector3::zeros(), 0usize), |(s, n), (m, k)| {
        (s + m * k as f64, n + k)
    });
    sum / n.max(1) as f64
}

/// Least squares from turntable runs: `U_ω0` is the mean of every rest interval; each run's
/// constant-rate mean less that run's own rest mean gives `R w` with `w = rate · e_axis` (rad/s).
pub fn fit_turntable(runs: &[TurntableRun]) -> Result<GyroFit, CalibError> {
    if runs.is_empty() {
        return Err(CalibError::Data(
            "no turntable run given; record runs about each of x, y and z".into(),
        ));
    }
    let mut rest_means = Vec::new();
    let mut spins = Vec::new();
    for run in runs {
        let (rest, spin) = split_run(run)?;
        let own_rest = length_weighted_mean(rest.iter().map(|r| (r.gyro(), r.len())));
        for r in &rest {
            rest_means.push((r.gyro(), r.len()));
        }
        spins.push((spin, run, own_rest));
    }
    let mut axes = [false; 3];
    for (_, run, _) in &spins {
        axes[run.axis.min(2)] = true;
    }
    if axes.iter().any(|a| !a) {
        let missing: Vec<&str> = ["x", "y", "z"]
            .iter()
            .zip(axes)
            .filter(|(_, a)| !a)
            .map(|(n, _)| *n)
            .collect();
        return Err(CalibError::Data(format!(
            "no turntable run about body {}; R needs runs about all three axes",
            missing.join(", ")
        )));
    }
    let u0 = length_weighted_mean(rest_means.iter().copied());
    // Scatter of the rest means between intervals (bias instability, turn-on changes).
    let scatter = if rest_means.len() > 1 {
        rest_means
            .iter()
            .map(|(g, _)| (g - u0).component_mul(&(g - u0)))
            .sum::<Vector3<f64>>()
            / (rest_means.len() - 1) as f64
            / rest_means.len() as f64
    } else {
        Vector3::zeros()
    };
    let n = spins.len();
    let mut a = DMatrix::zeros(n, 3);
    for (i, (_, run, _)) in spins.iter().enumerate() {
        a[(i, run.axis.min(2))] = run.rate_deg_s.to_radians();
    }
    let ata_inv = (a.transpose() * &a).try_inverse().ok_or_else(|| {
        CalibError::Data("the runs do not determine R; record runs about x, y and z".into())
    })?;
    let mut r = Matrix3::zeros();
    let mut r_sig = Matrix3::zeros();
    let mut res = vec![Vector3::zeros(); n];
    for j in 0..3 {
        // Each spin against its own run's rest: the same pose on the table, so an offset that
        // depends on the attitude (the g-sensitivity under gravity) cancels.
        let y = DVector::from_iterator(n, spins.iter().map(|(s, _, rest)| s.gyro()[j] - rest[j]));
        let x = &ata_inv * (a.transpose() * &y);
        let e = &y - &a * &x;
        let s2 = if n > 3 {
            e.norm_squared() / (n - 3) as f64
        } else {
            f64::NAN
        };
        for c in 0..3 {
            r[(j, c)] = x[c];
            r_sig[(j, c)] = (s2 * ata_inv[(c, c)]).sqrt();
        }
        for i in 0..n {
            res[i][j] = e[i];
        }
    }
    let mut warnings = Vec::new();
    let mut per_axis = [0usize; 3];
    for (_, run, _) in &spins {
        per_axis[run.axis.min(2)] += 1;
    }
    if per_axis.iter().any(|&c| c < 2) {
        warnings.push("fewer than two runs about some axis: the residuals cannot show a nonlinearity or a misread rate; record several rates, both directions".into());
    }
    Ok(GyroFit {
        scale: rows(&r),
        offset: u0.into(),
        scale_sigma: rows(&r_sig),
        offset_sigma: scatter.map(f64::sqrt).into(),
        residuals: spins
            .iter()
            .zip(&res)
            .map(|((_, run, _), e)| RunResidual {
                source: format!(
                    "{} ({} axis, {} °/s)",
                    run.series.name,
                    ["x", "y", "z"][run.axis.min(2)],
                    run.rate_deg_s
                ),
                residual: e.norm(),
            })
            .collect(),
        condition_number: condition(&r),
        warnings,
    })
}

/// From hand rotations between static poses (no turntable). `U_ω0` is the mean gyro over the
/// static intervals; `M = R⁻¹` minimises, over every motion between consecutive poses, the
/// misfit between the next pose's measured gravity direction and the previous one's carried by
/// the integrated rotation `Φ = ∏ exp(M (U − U_ω0) h)`: `up_{i+1} = Φᵀ up_i`.
/// `accel_dir` turns a raw accelerometer mean into a unit up direction in the gyro's body frame
/// (apply the accelerometer calibration there).
pub fn fit_rotations(
    series: &[RawSeries],
    accel_dir: &dyn Fn(&Vector3<f64>) -> Vector3<f64>,
) -> Result<GyroFit, CalibError> {
    struct Motion {
        source: String,
        up0: Vector3<f64>,
        up1: Vector3<f64>,
        samples: Vec<Vector3<f64>>,
        dt: f64,
    }
    let mut motions = Vec::new();
    let mut rests: Vec<(Vector3<f64>, usize)> = Vec::new();
    for s in series {
        let d = detect(s, DetectorSettings::default());
        if d.intervals.len() < 2 {
            return Err(CalibError::Data(format!("{}: fewer than two static poses found; hold the device still for 2 s before and after each rotation", s.name)));
        }
        for w in d.intervals.windows(2) {
            let (a, b) = (w[0], w[1]);
            motions.push(Motion {
                source: format!("{} samples {}–{}", s.name, a.end, b.start),
                up0: accel_dir(&a.accel()),
                up1: accel_dir(&b.accel()),
                samples: s.gyro[a.end..b.start].to_vec(),
                dt: s.dt_s(),
            });
        }
        for i in &d.intervals {
            rests.push((i.gyro(), i.len()));
        }
    }
    let total: usize = rests.iter().map(|r| r.1).sum();
    let u0: Vector3<f64> = rests
        .iter()
        .map(|(g, n)| g * *n as f64)
        .sum::<Vector3<f64>>()
        / total as f64;
    if motions.len() < 3 {
        return Err(CalibError::Data("fewer than three rotations between static poses; turn the device about each of its axes, holding still between turns".into()));
    }
    // Every axis must have turned: the summed |raw rate| per axis over the motions.
    let turned: Vector3<f64> = motions
        .iter()
        .flat_map(|m| m.samples.iter().map(|g| (g - u0).abs()))
        .sum();
    let tmax = turned.max();
    if turned.iter().any(|&x| x < 0.05 * tmax) {
        return Err(CalibError::Data("the rotations do not turn the device about all three axes; add rotations about the missing axis".into()));
    }
    let residual = |m: &Matrix3<f64>| -> DVector<f64> {
        let mut r = DVector::zeros(3 * motions.len());
        for (k, mo) in motions.iter().enumerate() {
            let mut phi = Matrix3::identity();
            for g in &mo.samples {
                phi *= dcm_from_rotation_vector(&(m * (g - u0) * mo.dt));
            }
            let pred = phi.transpose() * mo.up0;
            let e = pred - mo.up1;
            r[3 * k] = e.x;
            r[3 * k + 1] = e.y;
            r[3 * k + 2] = e.z;
        }
        r
    };
    // Scale first (raw units may be °/s or rad/s), then the full matrix by Levenberg–Marquardt
    // with a numerical Jacobian.
    let mut best = (f64::INFINITY, 1.0);
    for e in -60..=20 {
        let s = 10f64.powf(e as f64 / 10.0);
        let c = residual(&(Matrix3::identity() * s)).norm_squared();
        if c < best.0 {
            best = (c, s);
        }
    }
    let mut m = Matrix3::identity() * best.1;
    let mut r = residual(&m);
    let mut cost = r.norm_squared();
    let mut lambda = 1e-3;
    let mut jac = DMatrix::zeros(r.len(), 9);
    for _ in 0..60 {
        for p in 0..9 {
            let h = 1e-7 * m.amax().max(1e-12);
            let mut mp = m;
            mp[(p / 3, p % 3)] += h;
            let rp = residual(&mp);
            for i in 0..r.len() {
                jac[(i, p)] = (rp[i] - r[i]) / h;
            }
        }
        let jtj = jac.transpose() * &jac;
        let jtr = jac.transpose() * &r;
        let mut improved = false;
        while lambda < 1e12 {
            let mut a = jtj.clone();
            for d in 0..9 {
                a[(d, d)] += lambda * jtj[(d, d)].max(1e-20);
            }
            let Some(step) = a.lu().solve(&(-&jtr)) else {
                break;
            };
            let mut mt = m;
            for p in 0..9 {
                mt[(p / 3, p % 3)] += step[p];
            }
            let rt = residual(&mt);
            let ct = rt.norm_squared();
            if ct < cost {
                let done = cost - ct < 1e-14 * cost;
                m = mt;
                r = rt;
                cost = ct;
                lambda = (lambda * 0.3).max(1e-15);
                improved = !done;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    let rmat = m.try_inverse().ok_or_else(|| {
        CalibError::Data("the rotation fit diverged; record more rotations about every axis".into())
    })?;
    let dof = (r.len() as f64 - 9.0).max(1.0);
    let s2 = cost / dof;
    let cov = (jac.transpose() * &jac).try_inverse().map(|c| c * s2);
    let mut r_sig = Matrix3::from_element(f64::NAN);
    if let Some(cov) = cov {
        // δR = −R δM R, diagonal approximation.
        let mut acc = Matrix3::zeros();
        for p in 0..9 {
            let mut e = Matrix3::zeros();
            e[(p / 3, p % 3)] = 1.0;
            acc += (-(rmat * e * rmat)).map(|x| x * x) * cov[(p, p)];
        }
        r_sig = acc.map(f64::sqrt);
    }
    let scatter = if rests.len() > 1 {
        rests
            .iter()
            .map(|(g, _)| (g - u0).component_mul(&(g - u0)))
            .sum::<Vector3<f64>>()
            / ((rests.len() - 1) * rests.len()) as f64
    } else {
        Vector3::zeros()
    };
    Ok(GyroFit {
        scale: rows(&rmat),
        offset: u0.into(),
        scale_sigma: rows(&r_sig),
        offset_sigma: scatter.map(f64::sqrt).into(),
        residuals: motions
            .iter()
            .enumerate()
            .map(|(k, mo)| RunResidual { source: mo.source.clone(), residual: (r[3 * k].powi(2) + r[3 * k + 1].powi(2) + r[3 * k + 2].powi(2)).sqrt() })
            .collect(),
        condition_number: condition(&rmat),
        warnings: vec!["without a turntable the scale comes from the rotation angles between poses: accuracy depends on how far and how often you turned".into()],
    })
}

//! Accelerometer calibration `U_a = K A + U_a0` from static poses.
use inclino_core::STANDARD_GRAVITY_M_S2 as G;
use nalgebra::{DMatrix, DVector, Matrix3, SMatrix, SVector, Vector3};
use serde::Serialize;

use crate::matrix_report::{condition, rows};
use crate::series::RawSeries;
use crate::static_detect::{static_poses, Detection};
use crate::CalibError;
use inclino_core::calibration::Sensor;
use inclino_core::SensorModel;

/// The fitted accelerometer model and its quality.
#[derive(Debug, Clone, Serialize)]
pub struct AccelFit {
    /// K, rows.
    pub scale: [[f64; 3]; 3],
    /// U_a0.
    pub offset: [f64; 3],
    /// 1σ of each K entry, rows.
    pub scale_sigma: [[f64; 3]; 3],
    /// 1σ of each U_a0 entry.
    pub offset_sigma: [f64; 3],
    /// RMS of the fit residual, m/s² (known poses: per component; unknown: of |A| − g).
    pub residual_rms_m_s2: f64,
    /// Condition number of K.
    pub condition_number: f64,
    /// Poses used.
    pub poses: usize,
    /// How K is fixed.
    pub convention: String,
    /// What to be careful about.
    pub warnings: Vec<String>,
}

/// K and U_a0 from recordings of static poses: each recording's static intervals
/// ([`static_poses`]) are the poses, known (`poses`, the up direction in body axes of each, in
/// order) or unknown. Returns the fit and each recording's detection.
pub fn fit_recordings(
    recordings: &[RawSeries],
    poses: Option<&[Vector3<f64>]>,
) -> Result<(AccelFit, Vec<Detection>), CalibError> {
    if recordings.is_empty() {
        return Err(CalibError::Data(
            "no accelerometer log given; record static poses (each axis up, then down) and pass the files".into(),
        ));
    }
    let mut means = Vec::new();
    let mut detections = Vec::new();
    for r in recordings {
        let d = static_poses(r)?;
        means.extend(d.intervals.iter().map(|i| i.accel()));
        detections.push(d);
    }
    let fit = match poses {
        Some(p) => fit_known(&means, p)?,
        None => fit_unknown(&means)?,
    };
    Ok((fit, detections))
}

impl AccelFit {
    /// The accelerometer's model of eq. (1) with this K and U_a0.
    pub fn model(&self) -> Result<SensorModel, CalibError> {
        crate::matrix_report::model_of(Sensor::Accelerometer, &self.scale, &self.offset, "K")
    }
}

/// Refuse pose sets that cannot determine K and the offsets: each body axis must have been
/// seen pointing (at least half-way) up and down.
pub fn check_coverage(ups: &[Vector3<f64>]) -> Result<(), CalibError> {
    let names = ["X", "Y", "Z"];
    let mut missing = Vec::new();
    for (i, name) in names.iter().enumerate() {
        if !ups.iter().any(|u| u[i] > 0.5) {
            missing.push(format!("{name} up"));
        }
        if !ups.iter().any(|u| u[i] < -0.5) {
            missing.push(format!("{name} down"));
        }
    }
    if !missing.is_empty() {
        return Err(CalibError::Data(format!(
            "the poses do not cover both hemispheres: no pose with {}; record those poses too (six-position: each axis up, then down)",
            missing.join(", ")
        )));
    }
    Ok(())
}

/// Known poses: `up_body[i]` is the up direction in true body axes during static interval `i`,
/// `raw_mean[i]` the mean raw accelerometer there. Least squares row by row:
/// `U_ij = K_j · (g up_i) + U0_j`.
pub fn fit_known(
    raw_mean: &[Vector3<f64>],
    up_body: &[Vector3<f64>],
) -> Result<AccelFit, CalibError> {
    let n = raw_mean.len();
    if n != up_body.len() {
        return Err(CalibError::Data(format!(
            "{n} static intervals were found but the poses file lists {} poses; hold each pose still for at least 2 s and record the poses in the order of the file",
            up_body.len()
        )));
    }
    if n < 6 {
        return Err(CalibError::Data(format!(
            "{n} static poses found; record at least 6 (each axis up, then down)"
        )));
    }
    let ups: Vec<Vector3<f64>> = up_body.iter().map(|u| u.normalize()).collect();
    check_coverage(&ups)?;
    let mut a = DMatrix::zeros(n, 4);
    for (i, u) in ups.iter().enumerate() {
        let f = u * G;
        a[(i, 0)] = f.x;
        a[(i, 1)] = f.y;
        a[(i, 2)] = f.z;
        a[(i, 3)] = 1.0;
    }
    let ata = a.transpose() * &a;
    let ata_inv = ata.clone().try_inverse().ok_or_else(|| {
        CalibError::Data(
            "the poses are degenerate (all in one plane); record well-spread poses".into(),
        )
    })?;
    let mut k = Matrix3::zeros();
    let mut off = Vector3::zeros();
    let mut k_sig = Matrix3::zeros();
    let mut off_sig = Vector3::zeros();
    let mut ss = 0.0;
    for j in 0..3 {
        let y = DVector::from_iterator(n, raw_mean.iter().map(|r| r[j]));
        let x = &ata_inv * (a.transpose() * &y);
        let r = &y - &a * &x;
        let dof = (n as f64 - 4.0).max(1.0);
        let s2 = r.norm_squared() / dof;
        ss += r.norm_squared();
        for c in 0..3 {
            k[(j, c)] = x[c];
            k_sig[(j, c)] = (s2 * ata_inv[(c, c)]).sqrt();
        }
        off[j] = x[3];
        off_sig[j] = (s2 * ata_inv[(3, 3)]).sqrt();
    }
    let mut warnings = Vec::new();
    if n == 6 {
        warnings.push("six poses fit 4 parameters per axis with 2 degrees of freedom: the uncertainties are rough; add poses for a better estimate".into());
    }
    Ok(AccelFit {
        scale: rows(&k),
        offset: off.into(),
        scale_sigma: rows(&k_sig),
        offset_sigma: off_sig.into(),
        residual_rms_m_s2: (ss / (3 * n) as f64).sqrt(),
        condition_number: condition(&k),
        poses: n,
        convention: "known poses: K complete (scale, misalignment, axis permutation and signs) in the poses' body frame".into(),
        warnings,
    })
}

/// Unknown poses (any ≥ 9 well-spread static poses): Levenberg–Marquardt on
/// `|T (U_i − U0)| = g` with `T = K⁻¹` upper-triangular (6 + 3 parameters). K is only defined up
/// to a rotation of the body frame; the convention fixes it: `K⁻¹` upper-triangular with a
/// positive diagonal, so the calibrated x axis is the sensor's raw x axis and y lies in the raw
/// x–y plane.
pub fn fit_unknown(raw_mean: &[Vector3<f64>]) -> Result<AccelFit, CalibError> {
    let n = raw_mean.len();
    if n < 9 {
        return Err(CalibError::Data(format!(
            "{n} static poses found; without known poses at least 9 well-spread poses are needed (turn the device by hand between them, holding each still for 2 s)"
        )));
    }
    // Start: offset at the centroid, T = I × g / mean radius.
    let c: Vector3<f64> = raw_mean.iter().sum::<Vector3<f64>>() / n as f64;
    let rad = raw_mean.iter().map(|u| (u - c).norm()).sum::<f64>() / n as f64;
    // The raw directions must cover both hemispheres of every raw axis.
    let dirs: Vec<Vector3<f64>> = raw_mean.iter().map(|u| (u - c) / rad.max(1e-12)).collect();
    check_coverage(&dirs)?;
    let s = G / rad;
    let mut p = SVector::<f64, 9>::from_column_slice(&[s, 0.0, 0.0, s, 0.0, s, c.x, c.y, c.z]);
    let t_of =
        |p: &SVector<f64, 9>| Matrix3::new(p[0], p[1], p[2], 0.0, p[3], p[4], 0.0, 0.0, p[5]);
    let residuals = |p: &SVector<f64, 9>| -> (DVector<f64>, DMatrix<f64>) {
        let t = t_of(p);
        let o = Vector3::new(p[6], p[7], p[8]);
        let mut r = DVector::zeros(n);
        let mut j = DMatrix::zeros(n, 9);
        for (i, u) in raw_mean.iter().enumerate() {
            let d = u - o;
            let v = t * d;
            let nv = v.norm();
            r[i] = nv - G;
            let g = v / nv; // ∂|v|/∂v
                            // v = T d: ∂v_a/∂T_ab = d_b for the upper-triangular entries.
            j[(i, 0)] = g.x * d.x;
            j[(i, 1)] = g.x * d.y;
            j[(i, 2)] = g.x * d.z;
            j[(i, 3)] = g.y * d.y;
            j[(i, 4)] = g.y * d.z;
            j[(i, 5)] = g.z * d.z;
            let dodo = -(t.transpose() * g);
            j[(i, 6)] = dodo.x;
            j[(i, 7)] = dodo.y;
            j[(i, 8)] = dodo.z;
        }
        (r, j)
    };
    let mut lambda = 1e-3;
    let (mut r, mut jac) = residuals(&p);
    let mut cost = r.norm_squared();
    for _ in 0..200 {
        let jtj: SMatrix<f64, 9, 9> =
            SMatrix::from_iterator((jac.transpose() * &jac).iter().copied());
        let jtr: SVector<f64, 9> = SVector::from_iterator((jac.transpose() * &r).iter().copied());
        let mut a = jtj;
        for d in 0..9 {
            a[(d, d)] += lambda * jtj[(d, d)].max(1e-12);
        }
        let Some(step) = a.lu().solve(&(-jtr)) else {
            break;
        };
        let trial = p + step;
        let (r2, j2) = residuals(&trial);
        let c2 = r2.norm_squared();
        if c2 < cost {
            let converged =
                (cost - c2) < 1e-15 * cost.max(1e-300) || step.norm() < 1e-14 * p.norm();
            p = trial;
            r = r2;
            jac = j2;
            cost = c2;
            lambda = (lambda * 0.3).max(1e-12);
            if converged {
                break;
            }
        } else {
            lambda *= 10.0;
            if lambda > 1e12 {
                break;
            }
        }
    }
    let t = t_of(&p);
    let k = t.try_inverse().ok_or_else(|| {
        CalibError::Data("the fit diverged (singular K⁻¹); record more, well-spread poses".into())
    })?;
    // Uncertainty of the parameters, then of K = T⁻¹ to first order.
    let dof = (n as f64 - 9.0).max(1.0);
    let s2 = cost / dof;
    let jtj = jac.transpose() * &jac;
    let cov = jtj
        .try_inverse()
        .map(|c| c * s2)
        .unwrap_or_else(|| DMatrix::from_element(9, 9, f64::NAN));
    let mut k_sig = Matrix3::zeros();
    // δK = −K δT K: propagate each T parameter independently (diagonal approximation).
    let basis = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];
    for (pi, &(a, b)) in basis.iter().enumerate() {
        let mut e = Matrix3::zeros();
        e[(a, b)] = 1.0;
        let dk = -(k * e * k);
        k_sig += dk.map(|x| x * x) * cov[(pi, pi)];
    }
    let k_sig = k_sig.map(f64::sqrt);
    let off_sig = Vector3::new(cov[(6, 6)].sqrt(), cov[(7, 7)].sqrt(), cov[(8, 8)].sqrt());
    Ok(AccelFit {
        scale: rows(&k),
        offset: [p[6], p[7], p[8]],
        scale_sigma: rows(&k_sig),
        offset_sigma: off_sig.into(),
        residual_rms_m_s2: (cost / n as f64).sqrt(),
        condition_number: condition(&k),
        poses: n,
        convention: "unknown poses: K is defined up to a rotation of the body frame; K⁻¹ is upper-triangular with a positive diagonal, so the calibrated x axis is the raw x axis and the calibrated y axis lies in the raw x–y plane. Use known poses to fix the axes to the case.".into(),
        warnings: Vec::new(),
    })
}

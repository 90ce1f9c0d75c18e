//! The gyro's sensitivity to specific force (MEMS gyros read a rate under acceleration: an
//! MPU6050 about 0.1 °/s per g), from static poses: at rest the true rate is zero, so the
//! calibrated gyro mean of pose `i` is `ω̄_i = b + S f̄_i` with `f̄_i` its calibrated specific force —
//! least squares for the residual offset `b` and the full 3×3 `S`, one body axis (row) at a time.
use inclino_core::calibration::DEG_S_PER_G;
use nalgebra::{Matrix3, Matrix4, Vector3, Vector4};
use serde::Serialize;

use crate::accel_fit::check_coverage;
use crate::matrix_report::rows;
use crate::CalibError;

/// The fitted g-sensitivity and its quality.
#[derive(Debug, Clone, Serialize)]
pub struct GSensitivityFit {
    /// `S`, rad/s per m/s², rows (sensor axes).
    #[serde(skip)]
    pub s_rad_s_per_m_s2: Matrix3<f64>,
    /// `S` in °/s per g, rows.
    pub g_sensitivity_deg_s_per_g: [[f64; 3]; 3],
    /// 1σ of each entry, °/s per g, rows.
    pub sigma_deg_s_per_g: [[f64; 3]; 3],
    /// The residual gyro offset `b` at zero specific force, rad/s (to fold into `U_ω0`).
    #[serde(skip)]
    pub offset_rad_s: Vector3<f64>,
    /// `b` in °/s.
    pub offset_deg_s: [f64; 3],
    /// RMS of the fit residual, °/s.
    pub residual_rms_deg_s: f64,
    /// Static poses used.
    pub poses: usize,
}

/// Fit `S` and `b` from the calibrated `(gyro rad/s, specific force m/s²)` means of static poses.
/// Needs at least 6 poses with each axis once up and once down (the six-position set).
pub fn fit_g_sensitivity(
    means: &[(Vector3<f64>, Vector3<f64>)],
) -> Result<GSensitivityFit, CalibError> {
    if means.len() < 6 {
        return Err(CalibError::Data(format!(
            "{} static poses; the gyro's g-sensitivity needs at least 6 (each axis up, then down)",
            means.len()
        )));
    }
    let ups: Vec<Vector3<f64>> = means.iter().map(|(_, f)| f.normalize()).collect();
    check_coverage(&ups)?;
    // Normal equations of the design rows [1, f_x, f_y, f_z] (the same for the three axes).
    let mut ata = Matrix4::zeros();
    for (_, f) in means {
        let x = Vector4::new(1.0, f.x, f.y, f.z);
        ata += x * x.transpose();
    }
    let inv = ata.try_inverse().ok_or_else(|| {
        CalibError::Data(
            "the poses' gravity directions are degenerate; hold each axis up and down".into(),
        )
    })?;
    let (mut s, mut b) = (Matrix3::zeros(), Vector3::zeros());
    let mut sigma = [[0.0; 3]; 3];
    let mut sq_sum = 0.0;
    for k in 0..3 {
        let mut aty = Vector4::zeros();
        for (w, f) in means {
            aty += Vector4::new(1.0, f.x, f.y, f.z) * w[k];
        }
        let p = inv * aty;
        b[k] = p[0];
        let row_sq: f64 = means
            .iter()
            .map(|(w, f)| {
                let e = w[k] - (p[0] + p[1] * f.x + p[2] * f.y + p[3] * f.z);
                e * e
            })
            .sum();
        sq_sum += row_sq;
        let var = row_sq / (means.len() as f64 - 4.0).max(1.0);
        for j in 0..3 {
            s[(k, j)] = p[j + 1];
            sigma[k][j] = (var * inv[(j + 1, j + 1)]).max(0.0).sqrt() / DEG_S_PER_G;
        }
    }
    Ok(GSensitivityFit {
        s_rad_s_per_m_s2: s,
        g_sensitivity_deg_s_per_g: rows(&(s / DEG_S_PER_G)),
        sigma_deg_s_per_g: sigma,
        offset_rad_s: b,
        offset_deg_s: [b.x.to_degrees(), b.y.to_degrees(), b.z.to_degrees()],
        residual_rms_deg_s: (sq_sum / (3 * means.len()) as f64).sqrt().to_degrees(),
        poses: means.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use inclino_core::STANDARD_GRAVITY_M_S2 as G;

    #[test]
    fn a_known_sensitivity_and_offset_come_back_from_six_poses() {
        let s = Matrix3::new(0.1, 0.02, -0.01, 0.0, 0.12, 0.03, -0.02, 0.01, 0.08) * DEG_S_PER_G;
        let b = Vector3::new(0.002, -0.001, 0.0005);
        let poses: Vec<(Vector3<f64>, Vector3<f64>)> = [
            Vector3::x(),
            -Vector3::x(),
            Vector3::y(),
            -Vector3::y(),
            Vector3::z(),
            -Vector3::z(),
            Vector3::new(1.0, 1.0, 1.0).normalize(),
        ]
        .iter()
        .map(|u| {
            let f = u * G;
            (b + s * f, f)
        })
        .collect();
        let fit = fit_g_sensitivity(&poses).unwrap();
        assert!((fit.s_rad_s_per_m_s2 - s).amax() < 1e-15);
        assert!((fit.offset_rad_s - b).amax() < 1e-15);
        assert!(fit.residual_rms_deg_s < 1e-10);
        let e = fit_g_sensitivity(&poses[..5]).unwrap_err().to_string();
        assert!(e.contains("at least 6"), "{e}");
        let flat: Vec<_> = poses.iter().map(|&(w, _)| (w, Vector3::z() * G)).collect();
        let e = fit_g_sensitivity(&flat).unwrap_err().to_string();
        assert!(e.contains("X up"), "{e}");
    }
}

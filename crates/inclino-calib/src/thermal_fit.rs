//! The sensor's offsets as functions of its die temperature, from recordings at rest across a
//! temperature range (a warm-up after power-on, a car's stops through a day, a freezer-to-room
//! soak): `inclino calibrate thermal`.
//!
//! The recording is cut into windows of [`WINDOW_S`]; a window where the sensor moved is left
//! out. Per axis, the window means of the accelerometer and of the gyro are fitted against the
//! read temperature by least squares, `y = a + Σ c_k (T − T_ref)^k`, `k ≤ p`: the constant `a`
//! takes the tilt of the pose and the offset the main calibration already holds, so the table
//! is the *change* from the reference temperature, zero there. The order `p` (1 to 3) is the
//! one with the least error on held-out windows (five interleaved folds in temperature order;
//! a higher order must beat a lower one by 5 %), and never one whose curve leaves the data's
//! range by more than their scatter between the coldest and the warmest window — the wild
//! polynomials that a small swing gives. The 1σ of a curve counts the windows' correlation (the
//! sensor's slow wander is shared by neighbours: a moving-block bootstrap), and is at least √2
//! times the windows' scatter about it (a change is measured at two times, each with the
//! sensor's own wander). At one pose the accelerometer's sensitivity change is
//! part of the offset change it shows (a vehicle instrument stays near one pose).
use inclino_core::nalgebra::Vector3;
use inclino_core::{Calibration, ThermalModel};
use nalgebra::{DMatrix, DVector};

use crate::CalibError;

/// Length of a window, s.
pub const WINDOW_S: f64 = 10.0;
/// The smallest temperature swing a fit takes, °C.
pub const MIN_SWING_C: f64 = 10.0;
/// A step of the temperature between two samples beyond this is a bad read, °C.
pub const MAX_STEP_C: f64 = 2.0;
/// The highest polynomial order.
pub const MAX_ORDER: usize = 3;
/// A window with more accelerometer scatter than this (norm of the per-axis standard
/// deviations) is motion, not rest, m/s².
pub const REST_ACCEL_STD_M_S2: f64 = 0.5;
/// The same for the gyro, rad/s (2 °/s).
pub const REST_GYRO_STD_RAD_S: f64 = 2.0 * core::f64::consts::PI / 180.0;

/// A window's means.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    /// Mean read temperature, °C.
    pub temp_c: f64,
    /// Mean specific force (calibrated, or the profile's units), per axis.
    pub accel: Vector3<f64>,
    /// Mean rate, per axis.
    pub gyro: Vector3<f64>,
}

#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    n: u32,
    t0_s: f64,
    t1_s: f64,
    temp: f64,
    a: Vector3<f64>,
    aa: Vector3<f64>,
    w: Vector3<f64>,
    ww: Vector3<f64>,
}

/// A recording cut into windows, one sample at a time.
#[derive(Debug, Clone, Default)]
pub struct ThermalSeries {
    windows: Vec<Window>,
    moving: usize,
    sums: Sums,
    last_temp_c: Option<f64>,
}

impl ThermalSeries {
    /// Add a sample at `t_s` with the read temperature; a temperature that jumps by more than
    /// [`MAX_STEP_C`] from the last sample's is refused (a bad read), and a non-finite sample is
    /// left out.
    pub fn push(
        &mut self,
        t_s: f64,
        temp_c: f64,
        gyro: &Vector3<f64>,
        accel: &Vector3<f64>,
    ) -> Result<(), CalibError> {
        if !(t_s.is_finite()
            && temp_c.is_finite()
            && gyro.iter().chain(accel.iter()).all(|v| v.is_finite()))
        {
            return Ok(());
        }
        if let Some(last) = self.last_temp_c {
            if (temp_c - last).abs() > MAX_STEP_C {
                return Err(CalibError::Data(format!(
                    "at t = {t_s:.3} s the temperature jumps from {last:.2} to {temp_c:.2} °C: a bad \
                     read of the sensor (a die warms by far less than {MAX_STEP_C} °C a sample); \
                     cut that part out of the log"
                )));
            }
        }
        self.last_temp_c = Some(temp_c);
        let s = &mut self.sums;
        if s.n == 0 {
            s.t0_s = t_s;
        }
        s.n += 1;
        s.t1_s = t_s;
        s.temp += temp_c;
        s.a += accel;
        s.aa += accel.component_mul(accel);
        s.w += gyro;
        s.ww += gyro.component_mul(gyro);
        if t_s - s.t0_s >= WINDOW_S {
            self.close();
        }
        Ok(())
    }

    fn close(&mut self) {
        let s = std::mem::take(&mut self.sums);
        if s.n < 2 {
            return;
        }
        let n = f64::from(s.n);
        let std = |sum: Vector3<f64>, sq: Vector3<f64>| {
            let m = sum / n;
            (sq / n - m.component_mul(&m))
                .map(|v| v.max(0.0))
                .sum()
                .sqrt()
        };
        if std(s.a, s.aa) > REST_ACCEL_STD_M_S2 || std(s.w, s.ww) > REST_GYRO_STD_RAD_S {
            self.moving += 1;
            return;
        }
        self.windows.push(Window {
            temp_c: s.temp / n,
            accel: s.a / n,
            gyro: s.w / n,
        });
    }

    /// The windows at rest (the last, partial one included if it covers half a window), and how
    /// many were left out as motion.
    pub fn finish(mut self) -> (Vec<Window>, usize) {
        if self.sums.n > 1 && self.sums.t1_s - self.sums.t0_s >= WINDOW_S / 2.0 {
            self.close();
        }
        (self.windows, self.moving)
    }
}

/// One axis: the change of its output from the reference temperature.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisFit {
    /// `[c1, c2, c3]` per °C, °C², °C³ (zero above the order).
    pub coefficients: [f64; 3],
    /// The order chosen.
    pub order: usize,
    /// The largest 1σ of the curve over the valid range.
    pub sigma: f64,
    /// RMS of the window means about the curve.
    pub residual_rms: f64,
    /// RMS error on held-out windows at the chosen order.
    pub held_out_rms: f64,
}

/// The fit of every axis.
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalFit {
    /// Where every curve is zero, °C.
    pub reference_c: f64,
    /// The valid range (the data's), °C.
    pub min_c: f64,
    /// The valid range's upper end, °C.
    pub max_c: f64,
    /// Accelerometer X, Y, Z.
    pub accel: [AxisFit; 3],
    /// Gyro X, Y, Z.
    pub gyro: [AxisFit; 3],
    /// Windows used.
    pub windows: usize,
}

impl ThermalFit {
    fn model(&self, axes: &[AxisFit; 3]) -> ThermalModel {
        ThermalModel {
            reference_c: self.reference_c,
            min_c: self.min_c,
            max_c: self.max_c,
            coefficients: axes.map(|a| a.coefficients),
        }
    }

    /// The accelerometer's curves as the calibration model applies them (m/s², clamped to the
    /// valid range).
    pub fn accel_model(&self) -> ThermalModel {
        self.model(&self.accel)
    }

    /// The gyro's curves as the calibration model applies them (rad/s).
    pub fn gyro_model(&self) -> ThermalModel {
        self.model(&self.gyro)
    }

    /// A calibration with both curves over `base` (its tables and mount kept).
    pub fn calibration(&self, base: &Calibration) -> Calibration {
        Calibration {
            accel_thermal: Some(self.accel_model()),
            gyro_thermal: Some(self.gyro_model()),
            ..*base
        }
    }
}

/// Term `k` of the polynomial's design row at `x` (scaled by 1/10 °C for conditioning).
fn design(x: f64, k: usize) -> f64 {
    (x / 10.0).powi(k as i32)
}

/// The fitted polynomial (scaled coefficients) at `x`, from term `first` on: 0 for the curve,
/// 1 for its change from the reference.
fn poly(coef: &DVector<f64>, x: f64, first: usize) -> f64 {
    (first..coef.len()).map(|k| design(x, k) * coef[k]).sum()
}

/// Least squares of `y` on `x` to `order`: coefficients (scaled) and their covariance.
fn least_squares(x: &[f64], y: &[f64], order: usize) -> Option<(DVector<f64>, DMatrix<f64>, f64)> {
    let n = x.len();
    let m = order + 1;
    if n <= m {
        return None;
    }
    let a = DMatrix::from_fn(n, m, |i, j| design(x[i], j));
    let b = DVector::from_column_slice(y);
    let ata = a.transpose() * &a;
    let inv = ata.clone().try_inverse()?;
    let coef = &inv * a.transpose() * &b;
    let resid = &b - &a * &coef;
    let dof = (n - m) as f64;
    // Neighbouring windows share the sensor's slow wander (its bias instability): with the
    // residuals' lag-1 correlation ρ, the windows count as (1 − ρ)/(1 + ρ) as many.
    let (mut c0, mut c1) = (0.0, 0.0);
    for i in 0..n {
        c0 += resid[i] * resid[i];
        if i + 1 < n {
            c1 += resid[i] * resid[i + 1];
        }
    }
    let rho = if c0 > 0.0 {
        (c1 / c0).clamp(0.0, 0.95)
    } else {
        0.0
    };
    let s2 = resid.norm_squared() / dof * (1.0 + rho) / (1.0 - rho);
    Some((coef, inv * s2, (resid.norm_squared() / n as f64).sqrt()))
}

fn held_out_rms(x: &[f64], y: &[f64], order: usize) -> Option<f64> {
    const FOLDS: usize = 5;
    let (mut se, mut n) = (0.0, 0usize);
    for f in 0..FOLDS {
        let (tx, ty): (Vec<f64>, Vec<f64>) = x
            .iter()
            .zip(y)
            .enumerate()
            .filter(|(i, _)| i % FOLDS != f)
            .map(|(_, (a, b))| (*a, *b))
            .unzip();
        let (coef, _, _) = least_squares(&tx, &ty, order)?;
        for (i, (&xi, &yi)) in x.iter().zip(y).enumerate() {
            if i % FOLDS == f {
                let p = poly(&coef, xi, 0);
                se += (yi - p) * (yi - p);
                n += 1;
            }
        }
    }
    (n > 0).then(|| (se / n as f64).sqrt())
}

/// Fit one axis (`y` against `temp_c`, windows in temperature order).
fn fit_axis(temp_c: &[f64], y: &[f64], reference_c: f64) -> Result<AxisFit, CalibError> {
    let x: Vec<f64> = temp_c.iter().map(|t| t - reference_c).collect();
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    let (y_lo, y_hi) = y
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    let mut candidates = Vec::new();
    for order in 1..=MAX_ORDER {
        let (Some((coef, cov, rms)), Some(held)) =
            (least_squares(&x, y, order), held_out_rms(&x, y, order))
        else {
            continue;
        };
        // The curve between the coldest and the warmest window must stay within the data's
        // range and their scatter.
        let scatter = rms.max(1e-12);
        let inside = (0..=100).all(|k| {
            let xi = lo + (hi - lo) * f64::from(k) / 100.0;
            let p = poly(&coef, xi, 0);
            p >= y_lo - scatter && p <= y_hi + scatter
        });
        if inside {
            candidates.push((order, coef, cov, rms, held));
        }
    }
    let best = candidates.iter().map(|c| c.4).fold(f64::INFINITY, f64::min);
    let Some((order, coef, cov, rms, held)) = candidates.into_iter().find(|c| c.4 <= 1.01 * best)
    else {
        return Err(CalibError::Data(
            "too few windows at rest for a fit: record at least a few minutes still".into(),
        ));
    };
    let mut coefficients = [0.0; 3];
    for k in 1..=order {
        coefficients[k - 1] = coef[k] / 10f64.powi(k as i32);
    }
    // The curve's change from the reference, its 1σ: the spread of refits to the curve plus
    // the residuals resampled in blocks of neighbouring windows (a moving-block bootstrap: the
    // sensor's slow wander, shared by neighbours, stays in each block), or the covariance's
    // where that is larger. The constant's own uncertainty is not part of a change.
    let grid: Vec<f64> = (0..=20)
        .map(|k| lo + (hi - lo) * f64::from(k) / 20.0)
        .collect();
    let fitted: Vec<f64> = x.iter().map(|&xi| poly(&coef, xi, 0)).collect();
    let resid: Vec<f64> = y.iter().zip(&fitted).map(|(a, b)| a - b).collect();
    let n = x.len();
    let block = (n / 5).clamp(2, n);
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let mut spread = vec![0.0; grid.len()];
    const RESAMPLES: usize = 200;
    for _ in 0..RESAMPLES {
        let mut yb = Vec::with_capacity(n);
        while yb.len() < n {
            let start = (next() % (n - block + 1) as u64) as usize;
            for r in &resid[start..start + block] {
                if yb.len() < n {
                    yb.push(fitted[yb.len()] + r);
                }
            }
        }
        if let Some((cb, _, _)) = least_squares(&x, &yb, order) {
            for (g, s) in grid.iter().zip(spread.iter_mut()) {
                *s += (poly(&cb, *g, 1) - poly(&coef, *g, 1)).powi(2);
            }
        }
    }
    let sigma = grid
        .iter()
        .zip(&spread)
        .map(|(&xi, s)| {
            let d = DVector::from_fn(order + 1, |k, _| if k == 0 { 0.0 } else { design(xi, k) });
            let analytic = (d.transpose() * &cov * &d)[(0, 0)].max(0.0).sqrt();
            (s / RESAMPLES as f64).sqrt().max(analytic)
        })
        .fold(0.0, f64::max)
        // The windows' scatter about the curve is the sensor's own wander, which one recording
        // cannot tell from temperature: a change between two temperatures, measured at two
        // times, carries it twice.
        .max(core::f64::consts::SQRT_2 * rms);
    Ok(AxisFit {
        coefficients,
        order,
        sigma,
        residual_rms: rms,
        held_out_rms: held,
    })
}

/// The thermal fit of windows at rest, curves zero at `reference_c`.
pub fn fit_thermal(windows: &[Window], reference_c: f64) -> Result<ThermalFit, CalibError> {
    if windows.is_empty() {
        return Err(CalibError::Data(format!(
            "no {WINDOW_S} s window at rest: record the sensor standing still while its \
             temperature changes"
        )));
    }
    let mut w = windows.to_vec();
    w.sort_by(|a, b| a.temp_c.total_cmp(&b.temp_c));
    let (min_c, max_c) = (w[0].temp_c, w[w.len() - 1].temp_c);
    let swing = max_c - min_c;
    if swing < MIN_SWING_C {
        return Err(CalibError::Data(format!(
            "the temperature changed by {swing:.1} °C ({min_c:.1}–{max_c:.1} °C): at least \
             {MIN_SWING_C} °C are needed; record {:.1} °C more (a cold start, or the stops of a \
             day's driving)",
            MIN_SWING_C - swing
        )));
    }
    if !(reference_c.is_finite()) {
        return Err(CalibError::Data(
            "the reference temperature must be a number".into(),
        ));
    }
    let t: Vec<f64> = w.iter().map(|w| w.temp_c).collect();
    let axis = |f: &dyn Fn(&Window) -> f64| -> Result<AxisFit, CalibError> {
        let y: Vec<f64> = w.iter().map(f).collect();
        fit_axis(&t, &y, reference_c)
    };
    Ok(ThermalFit {
        reference_c,
        min_c,
        max_c,
        accel: [
            axis(&|w| w.accel.x)?,
            axis(&|w| w.accel.y)?,
            axis(&|w| w.accel.z)?,
        ],
        gyro: [
            axis(&|w| w.gyro.x)?,
            axis(&|w| w.gyro.y)?,
            axis(&|w| w.gyro.z)?,
        ],
        windows: w.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn still(series: &mut ThermalSeries, t_s: f64, temp_c: f64) -> Result<(), CalibError> {
        series.push(
            t_s,
            temp_c,
            &Vector3::zeros(),
            &Vector3::new(0.0, 0.0, 9.81 + 0.001 * (temp_c - 25.0)),
        )
    }

    #[test]
    fn a_small_swing_says_how_much_more_to_record_and_a_jump_is_a_bad_read() {
        let mut s = ThermalSeries::default();
        for k in 0..6000 {
            let t = f64::from(k) * 0.1;
            still(&mut s, t, 20.0 + t / 100.0).unwrap();
        }
        let (w, moving) = s.finish();
        assert_eq!(moving, 0);
        let e = fit_thermal(&w, 25.0).unwrap_err().to_string();
        assert!(
            e.contains("at least 10 °C are needed; record 4.1 °C more"),
            "{e}"
        );
        let mut s = ThermalSeries::default();
        still(&mut s, 0.0, 20.0).unwrap();
        let e = still(&mut s, 0.1, 85.0).unwrap_err().to_string();
        assert!(
            e.contains("t = 0.100 s the temperature jumps from 20.00 to 85.00 °C"),
            "{e}"
        );
        assert!(fit_thermal(&[], 25.0)
            .unwrap_err()
            .to_string()
            .contains("no 10 s window"));
    }

    #[test]
    fn a_linear_drift_is_found_and_motion_is_left_out() {
        let mut s = ThermalSeries::default();
        for k in 0..30_000 {
            let t = f64::from(k) * 0.1;
            let temp = 10.0 + t / 100.0;
            if (1000.0..1100.0).contains(&t) {
                // Picked up and turned: not rest.
                let a = if k % 2 == 0 { 3.0 } else { -3.0 };
                s.push(t, temp, &Vector3::zeros(), &Vector3::new(a, 0.0, 9.81))
                    .unwrap();
            } else {
                still(&mut s, t, temp).unwrap();
            }
        }
        let (w, moving) = s.finish();
        assert_eq!(moving, 10);
        let f = fit_thermal(&w, 25.0).unwrap();
        assert_eq!(f.accel[2].order, 1);
        assert!(
            (f.accel[2].coefficients[0] - 0.001).abs() < 1e-9,
            "{:?}",
            f.accel[2]
        );
        let m = f.accel_model();
        assert!((m.change_at(35.0).z - 0.01).abs() < 1e-9);
        // Clamped outside the data: 10–40 °C.
        let (lo, hi) = (f.min_c, f.max_c);
        assert!(lo < 10.1 && hi > 39.9);
        assert_eq!(m.change_at(80.0), m.change_at(hi));
    }
}

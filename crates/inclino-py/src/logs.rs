//! Logs and their scores: `read_log`, `evaluate`, BROAD's metric.
use std::path::PathBuf;

use inclino_core::metrics::inclination_error_rad;
use inclino_core::nalgebra::{Quaternion, UnitQuaternion};
use inclino_core::Calibration;
use inclino_io::LogReader;
use inclino_runner::loaded::LoadedLog;
use inclino_runner::FilterChoice;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::value_error;
use crate::filter::choice;

/// The inclination error (the angle between the true and the estimated up direction, BROAD's
/// metric), degrees: `q_true`, `q_est` (N, 4) `[w, x, y, z]`, body → level.
#[pyfunction]
pub(crate) fn inclination_error_deg<'py>(
    py: Python<'py>,
    q_true: PyReadonlyArray2<'py, f64>,
    q_est: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (a, b) = (q_true.as_array(), q_est.as_array());
    if a.ncols() != 4 || b.shape() != a.shape() {
        return Err(value_error(format!(
            "q_true and q_est must both have shape (N, 4), got {:?} and {:?}",
            a.shape(),
            b.shape()
        )));
    }
    let unit = |r: numpy::ndarray::ArrayView1<'_, f64>| {
        UnitQuaternion::from_quaternion(Quaternion::new(r[0], r[1], r[2], r[3]))
    };
    let e: Vec<f64> = a
        .rows()
        .into_iter()
        .zip(b.rows())
        .map(|(x, y)| inclination_error_rad(&unit(x), &unit(y)).to_degrees())
        .collect();
    Ok(e.into_pyarray(py))
}

/// A log in the project's format (canonical CSV, optionally gzipped): a dict of `t` (N,),
/// `gyr`, `acc` (N, 3) as stored, `quat` (N, 4) truth (NaN where none), `speed` (N,) and
/// `temp_c` (N,, the die temperature, °C) where the log has them, and `movement` (N,) where its
/// sidecar marks the movement phases.
#[pyfunction]
pub(crate) fn read_log(py: Python<'_>, path: PathBuf) -> PyResult<Bound<'_, PyDict>> {
    let reader = LogReader::open(&path).map_err(value_error)?;
    let has_temp = reader.has_temperature();
    let units = match reader.units() {
        inclino_io::LogUnits::Si => "si",
        inclino_io::LogUnits::Raw => "raw",
    };
    let mut temp = Vec::new();
    let (mut t, mut g, mut a, mut q, mut v) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut has_truth, mut has_speed) = (false, false);
    for row in reader {
        let r = row.map_err(value_error)?;
        t.push(r.t_s);
        g.extend(r.gyro.iter());
        a.extend(r.accel.iter());
        match r.truth {
            Some(u) => {
                has_truth = true;
                q.extend([u.w, u.i, u.j, u.k]);
            }
            None => q.extend([f64::NAN; 4]),
        }
        has_speed |= r.speed_m_s.is_some();
        v.push(r.speed_m_s.unwrap_or(f64::NAN));
        if has_temp {
            temp.push(r.temp_c.unwrap_or(f64::NAN));
        }
    }
    let n = t.len();
    let d = PyDict::new(py);
    let arr = |data: Vec<f64>, cols: usize| numpy::ndarray::Array2::from_shape_vec((n, cols), data);
    d.set_item("t", t.into_pyarray(py))?;
    d.set_item("units", units)?;
    d.set_item("gyr", arr(g, 3).map_err(value_error)?.into_pyarray(py))?;
    d.set_item("acc", arr(a, 3).map_err(value_error)?.into_pyarray(py))?;
    if has_truth {
        d.set_item("quat", arr(q, 4).map_err(value_error)?.into_pyarray(py))?;
    }
    if has_speed {
        d.set_item("speed", v.into_pyarray(py))?;
    }
    if has_temp {
        d.set_item("temp_c", temp.into_pyarray(py))?;
    }
    // The rows BROAD's metric scores, where the sidecar (`name.json`) has movement phases.
    if let Some(sidecar) = inclino_io::Sidecar::load_for(&path).map_err(value_error)? {
        if sidecar.movement_index_ranges.is_some() {
            let movement: Vec<bool> = (0..n as u64).map(|i| sidecar.in_movement(i)).collect();
            d.set_item("movement", movement.into_pyarray(py))?;
        }
    }
    Ok(d)
}

/// `inclino evaluate` on one log with truth: the same scorer (movement phases from the sidecar,
/// 10 s of settling), the same figures; `start_s` as `--start-s` (the filter switched on that
/// many seconds into the log). Returns a dict: `inclination_rmse_deg`, `inclination_p95_deg`,
/// `inclination_max_deg`, `roll_rmse_deg`, `pitch_rmse_deg`, `scored_samples`.
#[pyfunction]
#[pyo3(signature = (path, filter = "default", motion_profile = None, offline = false, start_s = 0.0, **params))]
pub(crate) fn evaluate<'py>(
    py: Python<'py>,
    path: PathBuf,
    filter: &str,
    motion_profile: Option<&str>,
    offline: bool,
    start_s: f64,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let c = FilterChoice {
        offline,
        ..choice(filter, motion_profile, None, params)?
    };
    c.spec().map_err(value_error)?;
    inclino_runner::log_run::switch_on_moment(start_s)
        .map_err(|e| value_error(format!("{e:#}")))?;
    let score = py
        .allow_threads(|| {
            LoadedLog::load(&path)
                .and_then(|l| l.switched_on_after(start_s))
                .and_then(|l| l.score(&c, &Calibration::default()))
        })
        .map_err(|e| value_error(format!("{e:#}")))?;
    let d = PyDict::new(py);
    d.set_item("inclination_rmse_deg", score.inclination_rmse_deg)?;
    d.set_item("inclination_p95_deg", score.inclination_p95_deg)?;
    d.set_item("inclination_max_deg", score.inclination_max_deg)?;
    d.set_item("roll_rmse_deg", score.roll_rmse_deg)?;
    d.set_item("pitch_rmse_deg", score.pitch_rmse_deg)?;
    d.set_item("scored_samples", score.scored_samples)?;
    Ok(d)
}

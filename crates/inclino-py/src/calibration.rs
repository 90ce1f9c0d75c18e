//! `inclino.Calibration` and the calibration estimators on arrays.
use std::path::PathBuf;

use inclino_calib::accel_fit::fit_recordings;
use inclino_calib::gyro_fit::{fit_rotations, fit_turntable, TurntableRun};
use inclino_calib::series::SeriesUnits;
use inclino_calib::RawSeries;
use inclino_core::Calibration;
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{triads, value_error};

/// A calibration profile (the seed's model, eqs. 1–2: scale/misalignment matrices and offsets,
/// with the gyro's g-sensitivity and the mount where the profile has them), as `--calibration`
/// takes it.
#[pyclass(name = "Calibration", module = "inclino", frozen)]
pub(crate) struct PyCalibration {
    calibration: Calibration,
}

#[pymethods]
impl PyCalibration {
    /// The profile in a TOML file (what `inclino calibrate` writes).
    #[staticmethod]
    fn from_toml(path: PathBuf) -> PyResult<Self> {
        let calibration = inclino_io::load_profile(&path).map_err(value_error)?;
        Ok(Self { calibration })
    }

    /// The identity: the samples are already in rad/s and m/s².
    #[staticmethod]
    fn identity() -> Self {
        Self {
            calibration: Calibration::default(),
        }
    }

    /// The profile as TOML, the file `inclino calibrate -o` writes (without its comments).
    fn to_toml(&self) -> String {
        inclino_io::profile::ProfileFile::from_calibration(&self.calibration).to_toml()
    }

    /// Raw sensor triads (N, 3) → calibrated `(gyr_rad_s, acc_m_s2)`, each (N, 3).
    fn apply<'py>(
        &self,
        py: Python<'py>,
        gyr_raw: &Bound<'py, PyAny>,
        acc_raw: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let g = triads(gyr_raw, "gyr_raw")?;
        let a = triads(acc_raw, "acc_raw")?;
        if g.len() != a.len() {
            return Err(value_error(
                "gyr_raw and acc_raw must have the same number of rows",
            ));
        }
        let (mut go, mut ao) = (
            Vec::with_capacity(3 * g.len()),
            Vec::with_capacity(3 * g.len()),
        );
        for (g, a) in g.iter().zip(&a) {
            let s = self.calibration.apply(g, a);
            go.extend(s.gyro_rad_s.iter());
            ao.extend(s.accel_m_s2.iter());
        }
        let n = g.len();
        let arr = |v: Vec<f64>| numpy::ndarray::Array2::from_shape_vec((n, 3), v);
        Ok((
            arr(go).map_err(value_error)?.into_pyarray(py).into_any(),
            arr(ao).map_err(value_error)?.into_pyarray(py).into_any(),
        ))
    }
}

/// A recording for the calibration estimators: a dict with `t` (N,), `gyr`, `acc` (N, 3) and
/// optionally `units` (`"si"`, the default, or `"raw"`), as `read_log` returns it; rows with a
/// time that is not finite or a triad no sensor can give are left out, as `inclino calibrate`
/// leaves them out.
pub(crate) fn recording(obj: &Bound<'_, PyAny>, name: String) -> PyResult<RawSeries> {
    let item = |key: &str| {
        obj.get_item(key).map_err(|_| {
            value_error(format!(
                "{name}: a recording is a dict with `t`, `gyr` and `acc` (what inclino.read_log returns); `{key}` is missing"
            ))
        })
    };
    let g = triads(&item("gyr")?, "gyr")?;
    let a = triads(&item("acc")?, "acc")?;
    let t: PyReadonlyArray1<'_, f64> = item("t")?.extract().map_err(|_| {
        PyTypeError::new_err(format!("{name}: t must be a float64 array of shape (N,)"))
    })?;
    let t = t.as_array();
    if g.len() != a.len() || g.len() != t.len() {
        return Err(value_error(format!(
            "{name}: t, gyr and acc must have the same number of rows, got {}, {} and {}",
            t.len(),
            g.len(),
            a.len()
        )));
    }
    let units = match obj.get_item("units") {
        Ok(u) => u.extract::<String>()?,
        Err(_) => "si".into(),
    };
    let units = match units.as_str() {
        "si" => SeriesUnits::Si,
        "raw" => SeriesUnits::Raw,
        u => {
            return Err(value_error(format!(
                "{name}: units must be \"si\" or \"raw\", got {u:?}"
            )))
        }
    };
    let rows = t
        .iter()
        .zip(g.iter().zip(&a))
        .enumerate()
        .map(|(i, (t, (g, a)))| (i as u64, *t, *g, *a));
    let (series, _) = RawSeries::from_rows(name.clone(), rows, units);
    if series.len() < 10 {
        return Err(value_error(format!(
            "{name}: {} usable rows; record a longer log",
            series.len()
        )));
    }
    Ok(series)
}

pub(crate) fn recordings(list: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<RawSeries>> {
    let mut out = Vec::new();
    for (i, r) in list.try_iter()?.enumerate() {
        out.push(recording(&r?, format!("{what}[{i}]"))?);
    }
    Ok(out)
}

/// A fit's dict: the profile with it, the matrix and offset and their 1σ.
fn fit_dict<'py>(
    py: Python<'py>,
    calibration: Calibration,
    (scale, offset): (&[[f64; 3]; 3], &[f64; 3]),
    (scale_sigma, offset_sigma): (&[[f64; 3]; 3], &[f64; 3]),
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("calibration", PyCalibration { calibration })?;
    d.set_item("scale", matrix_array(py, scale)?)?;
    d.set_item("offset", offset.to_vec().into_pyarray(py))?;
    d.set_item("scale_sigma", matrix_array(py, scale_sigma)?)?;
    d.set_item("offset_sigma", offset_sigma.to_vec().into_pyarray(py))?;
    Ok(d)
}

pub(crate) fn matrix_array<'py>(py: Python<'py>, m: &[[f64; 3]; 3]) -> PyResult<Bound<'py, PyAny>> {
    let v: Vec<f64> = m.iter().flatten().copied().collect();
    Ok(numpy::ndarray::Array2::from_shape_vec((3, 3), v)
        .map_err(value_error)?
        .into_pyarray(py)
        .into_any())
}

/// The accelerometer's K and U_a0 (eq. 1) from recordings of static poses, as `inclino calibrate
/// accel`: `recordings` a list of dicts as `read_log` returns them (each recording's static
/// intervals are its poses), `poses` (M, 3) the up direction in body axes of each pose in order
/// (known poses), or `None` (unknown poses). Returns a dict: `calibration` (a `Calibration` with
/// that accelerometer and the identity gyro), `scale` (K, 3×3), `offset`, their 1σ
/// `scale_sigma`, `offset_sigma`, `residual_rms_m_s2`, `condition_number`, `poses`,
/// `static_intervals` (per recording), `convention`, `warnings`.
#[pyfunction]
#[pyo3(signature = (recordings, poses = None))]
pub(crate) fn calibrate_accel<'py>(
    py: Python<'py>,
    recordings: &Bound<'py, PyAny>,
    poses: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let series = self::recordings(recordings, "recordings")?;
    let poses = match poses {
        Some(p) if !p.is_none() => Some(
            triads(p, "poses")?
                .into_iter()
                .map(|u| {
                    if u.norm() < 1e-9 {
                        Err(value_error("poses: an up direction of zero length"))
                    } else {
                        Ok(u.normalize())
                    }
                })
                .collect::<PyResult<Vec<_>>>()?,
        ),
        _ => None,
    };
    let (fit, detections) = py
        .allow_threads(|| fit_recordings(&series, poses.as_deref()))
        .map_err(value_error)?;
    let calibration = Calibration {
        accelerometer: fit.model().map_err(value_error)?,
        ..Calibration::default()
    };
    let d = fit_dict(
        py,
        calibration,
        (&fit.scale, &fit.offset),
        (&fit.scale_sigma, &fit.offset_sigma),
    )?;
    d.set_item("residual_rms_m_s2", fit.residual_rms_m_s2)?;
    d.set_item("condition_number", fit.condition_number)?;
    d.set_item("poses", fit.poses)?;
    let counts: Vec<usize> = detections.iter().map(|d| d.intervals.len()).collect();
    d.set_item("static_intervals", counts)?;
    d.set_item("convention", fit.convention.clone())?;
    d.set_item("warnings", fit.warnings.clone())?;
    Ok(d)
}

/// The gyroscope's R and U_ω0 (eq. 2), as `inclino calibrate gyro`: from `turntable` runs, a list
/// of `(recording, axis, rate_deg_s)` (axis `"x"`, `"y"` or `"z"`: the body axis on the table's;
/// each run starts and ends at rest), or from hand `rotations` between static poses, a list of
/// recordings, with the accelerometer of `accel` (a `Calibration`; default the identity) to tell
/// the poses' gravity. Returns a dict: `calibration` (`accel`'s with this gyroscope), `scale` (R),
/// `offset`, `scale_sigma`, `offset_sigma`, `condition_number`, `residuals`, `warnings`.
#[pyfunction]
#[pyo3(signature = (turntable = None, rotations = None, accel = None))]
pub(crate) fn calibrate_gyro<'py>(
    py: Python<'py>,
    turntable: Option<&Bound<'py, PyAny>>,
    rotations: Option<&Bound<'py, PyAny>>,
    accel: Option<PyRef<'py, PyCalibration>>,
) -> PyResult<Bound<'py, PyDict>> {
    let base = accel.map_or_else(Calibration::default, |c| c.calibration);
    let (turntable, rotations) = (
        turntable.filter(|o| !o.is_none()),
        rotations.filter(|o| !o.is_none()),
    );
    let fit = match (turntable, rotations) {
        (Some(runs), None) => {
            let mut list = Vec::new();
            for (i, run) in runs.try_iter()?.enumerate() {
                let run = run?;
                let what = format!("turntable[{i}]");
                let (rec, axis, rate): (Bound<'py, PyAny>, String, f64) =
                    run.extract().map_err(|_| {
                        PyTypeError::new_err(format!(
                            "{what}: a run is (recording, axis, rate_deg_s), e.g. (log, \"z\", 90.0)"
                        ))
                    })?;
                let axis = match axis.as_str() {
                    "x" | "X" => 0,
                    "y" | "Y" => 1,
                    "z" | "Z" => 2,
                    a => return Err(value_error(format!("{what}: axis `{a}` must be x, y or z"))),
                };
                if !rate.is_finite() || rate == 0.0 {
                    return Err(value_error(format!(
                        "{what}: the rate must be a non-zero number of °/s"
                    )));
                }
                list.push(TurntableRun {
                    series: recording(&rec, what)?,
                    axis,
                    rate_deg_s: rate,
                });
            }
            py.allow_threads(|| fit_turntable(&list))
        }
        (None, Some(rots)) => {
            let series = recordings(rots, "rotations")?;
            let a = base.accelerometer;
            py.allow_threads(|| fit_rotations(&series, &move |u| a.apply(u).normalize()))
        }
        (None, None) => {
            return Err(value_error(
                "give turntable runs [(recording, axis, rate_deg_s), …] about x, y and z, or rotations [recording, …]",
            ))
        }
        (Some(_), Some(_)) => {
            return Err(value_error(
                "give either turntable runs or rotations, not both",
            ))
        }
    }
    .map_err(value_error)?;
    let calibration = Calibration {
        gyroscope: fit.model().map_err(value_error)?,
        ..base
    };
    let d = fit_dict(
        py,
        calibration,
        (&fit.scale, &fit.offset),
        (&fit.scale_sigma, &fit.offset_sigma),
    )?;
    d.set_item("condition_number", fit.condition_number)?;
    let residuals: Vec<(String, f64)> = fit
        .residuals
        .iter()
        .map(|r| (r.source.clone(), r.residual))
        .collect();
    d.set_item("residuals", residuals)?;
    d.set_item("warnings", fit.warnings.clone())?;
    Ok(d)
}

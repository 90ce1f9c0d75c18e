//! numpy arrays in and out: the checks of an argument's dtype and shape, its rows read in place,
//! and the output arrays of a run.
use std::borrow::Cow;

use inclino_core::nalgebra::{UnitQuaternion, Vector3};
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

pub(crate) fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The `TypeError` of an argument that is not a float64 array of `shape`.
pub(crate) fn not_floats(obj: &Bound<'_, PyAny>, what: &str, shape: &str) -> PyErr {
    let dtype = obj
        .getattr("dtype")
        .map(|d| d.to_string())
        .unwrap_or_else(|_| obj.get_type().to_string());
    PyTypeError::new_err(format!(
        "{what} must be a float64 array of shape {shape}, got {dtype}; convert it with numpy.asarray({what}, dtype=numpy.float64)"
    ))
}

/// An optional `(N,)` float64 array argument (`None` for none).
pub(crate) fn floats_1d<'py>(
    obj: Option<&Bound<'py, PyAny>>,
    what: &str,
) -> PyResult<Option<PyReadonlyArray1<'py, f64>>> {
    match obj {
        Some(o) if !o.is_none() => o
            .extract()
            .map(Some)
            .map_err(|_| not_floats(o, what, "(N,)")),
        _ => Ok(None),
    }
}

/// An `(N, 3)` float64 array argument, checked, still in numpy's memory.
pub(crate) fn triad_array<'py>(
    obj: &Bound<'py, PyAny>,
    what: &str,
) -> PyResult<PyReadonlyArray2<'py, f64>> {
    let a: PyReadonlyArray2<'py, f64> =
        obj.extract().map_err(|_| not_floats(obj, what, "(N, 3)"))?;
    if a.as_array().ncols() != 3 {
        return Err(value_error(format!(
            "{what} must have shape (N, 3), got {:?}",
            a.as_array().shape()
        )));
    }
    Ok(a)
}

/// An `(N, 3)` float64 array argument as rows.
pub(crate) fn triads(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<Vector3<f64>>> {
    Ok(triad_array(obj, what)?
        .as_array()
        .rows()
        .into_iter()
        .map(|r| Vector3::new(r[0], r[1], r[2]))
        .collect())
}

/// An array's elements in row-major order: read in place where it is C-contiguous, copied
/// otherwise (a transposed or strided view).
pub(crate) fn row_major<'a, D: numpy::ndarray::Dimension>(
    a: &'a numpy::PyReadonlyArray<'_, f64, D>,
) -> Cow<'a, [f64]> {
    // (ndarray's `to_slice` is of the standard layout only; numpy's `as_slice` would also take a
    // Fortran-ordered array, whose memory is column by column.)
    let view = a.as_array();
    match view.to_slice() {
        Some(s) => Cow::Borrowed(s),
        None => Cow::Owned(view.iter().copied().collect()),
    }
}

/// An optional `(N,)` column in row-major order, checked against the number of samples.
pub(crate) fn column_of<'a>(
    a: &'a Option<PyReadonlyArray1<'_, f64>>,
    n: usize,
    what: &str,
) -> PyResult<Option<Cow<'a, [f64]>>> {
    match a {
        None => Ok(None),
        Some(a) => {
            let v = row_major(a);
            if v.len() != n {
                return Err(value_error(format!(
                    "{what} must have {n} entries (one per sample), got {}",
                    v.len()
                )));
            }
            Ok(Some(v))
        }
    }
}

/// An optional `(N,)` column, copied, checked against the number of samples.
pub(crate) fn column(
    a: Option<PyReadonlyArray1<'_, f64>>,
    n: usize,
    what: &str,
) -> PyResult<Option<Vec<f64>>> {
    Ok(column_of(&a, n, what)?.map(Cow::into_owned))
}

/// The time stamps of a batch: given, or `start_s + i / rate_hz`.
#[derive(Clone, Copy)]
pub(crate) enum Stamps<'a> {
    /// One per sample.
    Given(&'a [f64]),
    /// Regular, from `start_s`.
    Regular { start_s: f64, rate_hz: f64 },
}

impl<'a> Stamps<'a> {
    /// `t` where given, else regular at `rate_hz` from `start_s` (refused without either).
    pub(crate) fn new(t: Option<&'a [f64]>, rate_hz: Option<f64>, start_s: f64) -> PyResult<Self> {
        match (t, rate_hz) {
            (Some(t), _) => Ok(Self::Given(t)),
            (None, Some(r)) if r.is_finite() && r > 0.0 => Ok(Self::Regular {
                start_s,
                rate_hz: r,
            }),
            (None, Some(r)) => Err(value_error(format!(
                "rate_hz must be a positive number, got {r}"
            ))),
            (None, None) => Err(value_error(
                "give the time stamps t (s) or the filter's rate_hz",
            )),
        }
    }

    /// The stamp of sample `i`.
    pub(crate) fn at(&self, i: usize) -> f64 {
        match *self {
            Self::Given(t) => t[i],
            Self::Regular { start_s, rate_hz } => i as f64 / rate_hz + start_s,
        }
    }
}

/// Per-sample outputs, gathered for numpy.
#[derive(Default)]
pub(crate) struct Outputs {
    quat: Vec<f64>,
    roll_deg: Vec<f64>,
    pitch_deg: Vec<f64>,
    sigma_roll_deg: Vec<f64>,
    sigma_pitch_deg: Vec<f64>,
    initialising: Vec<bool>,
    at_rest: Vec<bool>,
    accel_rejected: Vec<bool>,
}

impl Outputs {
    pub(crate) fn with_capacity(n: usize) -> Self {
        Self {
            quat: Vec::with_capacity(4 * n),
            roll_deg: Vec::with_capacity(n),
            pitch_deg: Vec::with_capacity(n),
            sigma_roll_deg: Vec::with_capacity(n),
            sigma_pitch_deg: Vec::with_capacity(n),
            initialising: Vec::with_capacity(n),
            at_rest: Vec::with_capacity(n),
            accel_rejected: Vec::with_capacity(n),
        }
    }

    pub(crate) fn push(&mut self, q: &UnitQuaternion<f64>, st: &inclino_core::FilterStatus) {
        let q = [q.w, q.i, q.j, q.k];
        self.quat.extend(q);
        // As `inclino replay` writes them (the same function).
        let (roll, pitch) = inclino_io::attitude_csv::roll_pitch_rad(&q);
        self.roll_deg.push(roll.to_degrees());
        self.pitch_deg.push(pitch.to_degrees());
        self.sigma_roll_deg.push(st.roll_sigma_rad.to_degrees());
        self.sigma_pitch_deg.push(st.pitch_sigma_rad.to_degrees());
        self.initialising.push(st.initialising);
        self.at_rest.push(st.at_rest);
        self.accel_rejected.push(st.accel_rejected);
    }

    pub(crate) fn into_dict(self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let n = self.roll_deg.len();
        let d = PyDict::new(py);
        let quat =
            numpy::ndarray::Array2::from_shape_vec((n, 4), self.quat).map_err(value_error)?;
        d.set_item("quat", quat.into_pyarray(py))?;
        d.set_item("roll_deg", self.roll_deg.into_pyarray(py))?;
        d.set_item("pitch_deg", self.pitch_deg.into_pyarray(py))?;
        d.set_item("sigma_roll_deg", self.sigma_roll_deg.into_pyarray(py))?;
        d.set_item("sigma_pitch_deg", self.sigma_pitch_deg.into_pyarray(py))?;
        d.set_item("initialising", self.initialising.into_pyarray(py))?;
        d.set_item("at_rest", self.at_rest.into_pyarray(py))?;
        d.set_item("accel_rejected", self.accel_rejected.into_pyarray(py))?;
        Ok(d)
    }
}

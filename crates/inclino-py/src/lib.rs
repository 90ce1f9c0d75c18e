//! `inclino` for Python: a thin layer over the library code the `inclino` command runs
//! (`inclino-runner`'s filter registry, time policy and scorer; `inclino-core`'s metric). Arrays
//! are numpy, `float64`, C-contiguous; units SI (rad/s, m/s², s); the attitude is the body →
//! level quaternion `[w, x, y, z]`, level frame Z up.
use std::borrow::Cow;
use std::path::PathBuf;

use inclino_calib::accel_fit::fit_recordings;
use inclino_calib::gyro_fit::{fit_rotations, fit_turntable, TurntableRun};
use inclino_calib::series::SeriesUnits;
use inclino_calib::RawSeries;
use inclino_core::metrics::inclination_error_rad;
use inclino_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};
use inclino_core::Calibration;
use inclino_io::{LogReader, LogRecord};
use inclino_runner::filter_choice::{filter_names, filters_text};
use inclino_runner::loaded::LoadedLog;
use inclino_runner::log_run::{run_log, RunMode, SampleFeed};
use inclino_runner::{FilterChoice, FilterSpec, MotionProfile};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The filter a name, a motion profile and keyword parameters ask for, checked as the CLI
/// checks `--filter NAME --param NAME=VALUE`.
fn choice(
    name: &str,
    motion_profile: Option<&str>,
    integrator: Option<String>,
    params: Option<&Bound<'_, PyDict>>,
) -> PyResult<FilterChoice> {
    let motion_profile = match motion_profile {
        None => None,
        Some(p) => Some(MotionProfile::from_name(p).ok_or_else(|| {
            value_error(format!(
                "unknown motion profile `{p}`; valid profiles: general, vehicle"
            ))
        })?),
    };
    let mut given = Vec::new();
    if let Some(d) = params {
        for (k, v) in d.iter() {
            let k: String = k.extract()?;
            let v: f64 = v.extract().map_err(|_| {
                PyTypeError::new_err(format!("parameter `{k}`: a number is needed"))
            })?;
            // Display of an f64 is its shortest round-trip form: the CLI reads the same value.
            given.push(format!("{k}={v}"));
        }
    }
    Ok(FilterChoice {
        params: given,
        motion_profile,
        integrator,
        ..FilterChoice::named(name)
    })
}

/// The `TypeError` of an argument that is not a float64 array of `shape`.
fn not_floats(obj: &Bound<'_, PyAny>, what: &str, shape: &str) -> PyErr {
    let dtype = obj
        .getattr("dtype")
        .map(|d| d.to_string())
        .unwrap_or_else(|_| obj.get_type().to_string());
    PyTypeError::new_err(format!(
        "{what} must be a float64 array of shape {shape}, got {dtype}; convert it with numpy.asarray({what}, dtype=numpy.float64)"
    ))
}

/// An optional `(N,)` float64 array argument (`None` for none).
fn floats_1d<'py>(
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

/// An `(N, 3)` float64 array argument as rows.
fn triads(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<Vector3<f64>>> {
    let a: PyReadonlyArray2<'_, f64> =
        obj.extract().map_err(|_| not_floats(obj, what, "(N, 3)"))?;
    let view = a.as_array();
    if view.ncols() != 3 {
        return Err(value_error(format!(
            "{what} must have shape (N, 3), got {:?}",
            view.shape()
        )));
    }
    Ok(view
        .rows()
        .into_iter()
        .map(|r| Vector3::new(r[0], r[1], r[2]))
        .collect())
}

/// An `(N, 3)` float64 array argument, checked, still in numpy's memory.
fn triad_array<'py>(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<PyReadonlyArray2<'py, f64>> {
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

/// An array's elements in row-major order: read in place where it is C-contiguous, copied
/// otherwise (a transposed or strided view).
fn row_major<'a, D: numpy::ndarray::Dimension>(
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
fn column_of<'a>(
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

fn column(
    a: Option<PyReadonlyArray1<'_, f64>>,
    n: usize,
    what: &str,
) -> PyResult<Option<Vec<f64>>> {
    match a {
        None => Ok(None),
        Some(a) => {
            let v = a.as_array().to_vec();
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

/// The time stamps: `t`, or `i / rate_hz`.
fn stamps(t: Option<Vec<f64>>, rate_hz: Option<f64>, n: usize) -> PyResult<Vec<f64>> {
    match (t, rate_hz) {
        (Some(t), _) => Ok(t),
        (None, Some(r)) if r.is_finite() && r > 0.0 => Ok((0..n).map(|i| i as f64 / r).collect()),
        (None, Some(r)) => Err(value_error(format!(
            "rate_hz must be a positive number, got {r}"
        ))),
        (None, None) => Err(value_error(
            "give the time stamps t (s) or the filter's rate_hz",
        )),
    }
}

/// Per-sample outputs, gathered for numpy.
#[derive(Default)]
struct Outputs {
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
    fn with_capacity(n: usize) -> Self {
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

    fn push(&mut self, q: &UnitQuaternion<f64>, st: &inclino_core::FilterStatus) {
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

    fn into_dict(self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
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

/// An attitude filter by name, with its parameters as keyword arguments (the names, units and
/// defaults of `inclino filters`), fed sample by sample or in batches; the state carries over
/// from call to call. Time stamps follow the CLI's policy: a stamp that does not increase is
/// skipped, a gap over 1 s re-aligns the filter, a corrupt far-future stamp is resumed from; a
/// NaN or impossible sample is skipped with the state held.
///
/// `Filter("default", rate_hz=285.7)`, `Filter("vehicle", rate_hz=100, speed_delay_s=0.2)`,
/// `Filter("default", motion_profile="vehicle")`, `Filter("complementary", k=0.05,
/// integrator="trapezoid")`.
#[pyclass(name = "Filter", module = "inclino", unsendable)]
struct PyFilter {
    spec: FilterSpec,
    feed: SampleFeed,
    rate_hz: Option<f64>,
    t_s: f64,
    rows: u64,
}

#[pymethods]
impl PyFilter {
    #[new]
    #[pyo3(signature = (name = "default", rate_hz = None, motion_profile = None, integrator = None, **params))]
    fn new(
        name: &str,
        rate_hz: Option<f64>,
        motion_profile: Option<&str>,
        integrator: Option<String>,
        params: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        if let Some(r) = rate_hz {
            if !(r.is_finite() && r > 0.0) {
                return Err(value_error(format!(
                    "rate_hz must be a positive number, got {r}"
                )));
            }
        }
        let spec = choice(name, motion_profile, integrator, params)?
            .spec()
            .map_err(value_error)?;
        let feed = SampleFeed::new(spec.build(), &Calibration::default());
        Ok(Self {
            spec,
            feed,
            rate_hz,
            t_s: 0.0,
            rows: 0,
        })
    }

    /// The filter's name (`default` with the vehicle profile is `vehicle`).
    #[getter]
    fn name(&self) -> String {
        self.spec.name.clone()
    }

    /// Every parameter with its value.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in &self.spec.params {
            d.set_item(k, v)?;
        }
        Ok(d)
    }

    /// One sample: `gyr` (rad/s) and `acc` (m/s²) of 3 each; `dt` (s) since the last sample,
    /// default `1/rate_hz`, or its time stamp `t` (s) as a log has it; `speed` along body X, m/s,
    /// for the filters that take one (`default`, `vehicle`); `temp_c` the sensor's die
    /// temperature, °C, for the bias-estimating filters (and a calibration's thermal tables).
    #[pyo3(signature = (gyr, acc, dt = None, speed = None, t = None, temp_c = None))]
    fn update(
        &mut self,
        gyr: PyReadonlyArray1<'_, f64>,
        acc: PyReadonlyArray1<'_, f64>,
        dt: Option<f64>,
        speed: Option<f64>,
        t: Option<f64>,
        temp_c: Option<f64>,
    ) -> PyResult<()> {
        no_speed_input(
            &self.spec.name,
            self.feed.filter().speed_aided().is_some(),
            speed.is_some(),
        )?;
        let (g, a) = (gyr.as_array(), acc.as_array());
        if g.len() != 3 || a.len() != 3 {
            return Err(value_error(format!(
                "gyr and acc must have 3 entries each, got {} and {}",
                g.len(),
                a.len()
            )));
        }
        // A time stamp as a log has it (the policy of every log applies), or the step since the
        // last sample.
        let t = match t {
            Some(t) => t,
            None => {
                let d = dt
                    .or(self.rate_hz.map(|r| 1.0 / r))
                    .ok_or_else(|| value_error("give dt (s), t (s) or the filter's rate_hz"))?;
                if !(d.is_finite() && d > 0.0) {
                    return Err(value_error(format!("dt must be > 0 s, got {d}")));
                }
                if self.rows == 0 {
                    0.0
                } else {
                    self.t_s + d
                }
            }
        };
        self.rows += 1;
        self.t_s = t;
        let g = Vector3::new(g[0], g[1], g[2]);
        let a = Vector3::new(a[0], a[1], a[2]);
        let temp_c = temp_c.filter(|c| !c.is_nan());
        self.feed.feed_at(t, &g, &a, temp_c, speed, self.rows);
        Ok(())
    }

    /// Many samples in one call (the GIL released): `gyr`, `acc` of shape (N, 3); `t` (N,) time
    /// stamps, s, default `i / rate_hz`; `speed` (N,) m/s, NaN where none; `temp_c` (N,) the die
    /// temperature, °C, NaN where not read. Returns a dict of arrays: `quat` (N, 4), `roll_deg`,
    /// `pitch_deg`, `sigma_roll_deg`, `sigma_pitch_deg`, `initialising`, `at_rest`,
    /// `accel_rejected`.
    #[pyo3(signature = (gyr, acc, t = None, speed = None, temp_c = None))]
    fn update_batch<'py>(
        &mut self,
        py: Python<'py>,
        gyr: &Bound<'py, PyAny>,
        acc: &Bound<'py, PyAny>,
        t: Option<&Bound<'py, PyAny>>,
        speed: Option<&Bound<'py, PyAny>>,
        temp_c: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (g, a) = (triad_array(gyr, "gyr")?, triad_array(acc, "acc")?);
        let (t, speed) = (floats_1d(t, "t")?, floats_1d(speed, "speed")?);
        let temp_c = floats_1d(temp_c, "temp_c")?;
        let (g, a) = (row_major(&g), row_major(&a));
        if g.len() != a.len() {
            return Err(value_error(format!(
                "gyr and acc must have the same number of rows, got {} and {}",
                g.len() / 3,
                a.len() / 3
            )));
        }
        let n = g.len() / 3;
        let t = column_of(&t, n, "t")?;
        // Without stamps, a stream continues one step after the last sample.
        let (start_s, step_hz) = match (&t, self.rate_hz) {
            (Some(_), _) => (0.0, 1.0),
            (None, Some(r)) if r.is_finite() && r > 0.0 => match self.rows {
                0 => (0.0, r),
                _ => (self.t_s + 1.0 / r, r),
            },
            (None, Some(r)) => {
                return Err(value_error(format!(
                    "rate_hz must be a positive number, got {r}"
                )))
            }
            (None, None) => {
                return Err(value_error(
                    "give the time stamps t (s) or the filter's rate_hz",
                ))
            }
        };
        let speed = column_of(&speed, n, "speed")?;
        let temp_c = column_of(&temp_c, n, "temp_c")?;
        no_speed_input(
            &self.spec.name,
            self.feed.filter().speed_aided().is_some(),
            speed.is_some(),
        )?;
        let feed = &mut self.feed;
        let first_row = self.rows;
        let (g, a, t, speed, temp_c) =
            (&*g, &*a, t.as_deref(), speed.as_deref(), temp_c.as_deref());
        let stamp = |i: usize| match t {
            Some(t) => t[i],
            None => i as f64 / step_hz + start_s,
        };
        let out = py.allow_threads(|| {
            let mut out = Outputs::with_capacity(n);
            for i in 0..n {
                let v = speed.map(|s| s[i]).filter(|v| !v.is_nan());
                let c = temp_c.map(|c| c[i]).filter(|c| !c.is_nan());
                let gyro = Vector3::new(g[3 * i], g[3 * i + 1], g[3 * i + 2]);
                let accel = Vector3::new(a[3 * i], a[3 * i + 1], a[3 * i + 2]);
                feed.feed_at(stamp(i), &gyro, &accel, c, v, first_row + i as u64 + 1);
                let f = feed.filter();
                out.push(&f.attitude(), &f.status());
            }
            out
        });
        let last_t = n.checked_sub(1).map(stamp);
        self.rows += n as u64;
        if let Some(last) = last_t {
            self.t_s = last;
        }
        out.into_dict(py)
    }

    /// The attitude, body → level, `[w, x, y, z]`.
    fn quat<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let q = self.feed.filter().attitude();
        vec![q.w, q.i, q.j, q.k].into_pyarray(py)
    }

    /// The filter's health: `initialising`, `at_rest`, `accel_rejected`, `accel_weight`,
    /// `sigma_roll_deg`, `sigma_pitch_deg`, and the speed estimate (m/s) where it has one.
    fn status<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let f = self.feed.filter();
        let st = f.status();
        let d = PyDict::new(py);
        d.set_item("initialising", st.initialising)?;
        d.set_item("at_rest", st.at_rest)?;
        d.set_item("accel_rejected", st.accel_rejected)?;
        d.set_item("accel_weight", st.accel_weight)?;
        d.set_item("sigma_roll_deg", st.roll_sigma_rad.to_degrees())?;
        d.set_item("sigma_pitch_deg", st.pitch_sigma_rad.to_degrees())?;
        d.set_item(
            "speed_m_s",
            f.speed_aided().and_then(|s| s.speed_estimate_m_s()),
        )?;
        Ok(d)
    }

    /// Rows fed and skipped so far (the CLI's report, one line a kind; empty when none).
    fn report(&self) -> String {
        self.feed.summary().report("samples")
    }

    /// Forget the attitude and start again (the filter re-aligns).
    fn reset(&mut self) {
        self.feed = SampleFeed::new(self.spec.build(), &Calibration::default());
        self.rows = 0;
        self.t_s = 0.0;
    }

    fn __repr__(&self) -> String {
        format!("inclino.Filter({:?})", self.spec.name)
    }
}

/// A speed given to a filter that has no speed input: the CLI's error (it would be ignored).
fn no_speed_input(name: &str, takes_speed: bool, given: bool) -> PyResult<()> {
    if given && !takes_speed {
        return Err(value_error(format!(
            "`{name}` has no speed input (drop speed, or use one of: {})",
            inclino_runner::filter_choice::speed_aided_filters().join(", ")
        )));
    }
    Ok(())
}

/// Rows of a log as the runner takes them.
fn records(
    g: &[Vector3<f64>],
    a: &[Vector3<f64>],
    t: &[f64],
    speed: Option<&[f64]>,
    temp_c: Option<&[f64]>,
) -> Vec<LogRecord> {
    (0..g.len())
        .map(|i| LogRecord {
            index: i as u64,
            line: i as u64 + 2,
            t_s: t[i],
            gyro: g[i],
            accel: a[i],
            truth: None,
            speed_m_s: speed.map(|s| s[i]).filter(|v| !v.is_nan()),
            temp_c: temp_c.map(|c| c[i]).filter(|c| !c.is_nan()),
        })
        .collect()
}

/// The acausal forward–backward smoother of the whole record (`inclino replay --offline`):
/// `gyr`, `acc` (N, 3), `t` (N,) or `rate_hz`, `speed` (N,), `temp_c` (N,) the die
/// temperature, °C (NaN where not read); returns the dict of `Filter.update_batch`.
#[pyfunction]
#[pyo3(signature = (gyr, acc, t = None, rate_hz = None, speed = None, filter = "default", motion_profile = None, temp_c = None, **params))]
#[allow(clippy::too_many_arguments)]
fn offline<'py>(
    py: Python<'py>,
    gyr: &Bound<'py, PyAny>,
    acc: &Bound<'py, PyAny>,
    t: Option<&Bound<'py, PyAny>>,
    rate_hz: Option<f64>,
    speed: Option<&Bound<'py, PyAny>>,
    filter: &str,
    motion_profile: Option<&str>,
    temp_c: Option<&Bound<'py, PyAny>>,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let g = triads(gyr, "gyr")?;
    let a = triads(acc, "acc")?;
    let (t, speed) = (floats_1d(t, "t")?, floats_1d(speed, "speed")?);
    let temp_c = floats_1d(temp_c, "temp_c")?;
    if g.len() != a.len() {
        return Err(value_error("gyr and acc must have the same number of rows"));
    }
    let n = g.len();
    let t = stamps(column(t, n, "t")?, rate_hz, n)?;
    let speed = column(speed, n, "speed")?;
    let temp_c = column(temp_c, n, "temp_c")?;
    let c = FilterChoice {
        offline: true,
        ..choice(filter, motion_profile, None, params)?
    };
    let spec = c.spec().map_err(value_error)?;
    no_speed_input(&spec.name, spec.takes_speed(), speed.is_some())?;
    let rows = records(&g, &a, &t, speed.as_deref(), temp_c.as_deref());
    let out = py.allow_threads(|| {
        let mut out = Outputs::default();
        run_log(
            rows.into_iter().map(Ok),
            &spec,
            &Calibration::default(),
            RunMode::for_choice(&c),
            |step| {
                out.push(&step.attitude, &step.status);
                Ok(())
            },
        )
        .map(|_| out)
    });
    out.map_err(value_error)?.into_dict(py)
}

/// The inclination error (the angle between the true and the estimated up direction, BROAD's
/// metric), degrees: `q_true`, `q_est` (N, 4) `[w, x, y, z]`, body → level.
#[pyfunction]
fn inclination_error_deg<'py>(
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
fn read_log(py: Python<'_>, path: PathBuf) -> PyResult<Bound<'_, PyDict>> {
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
/// 10 s of settling), the same figures. Returns a dict: `inclination_rmse_deg`,
/// `inclination_p95_deg`, `inclination_max_deg`, `roll_rmse_deg`, `pitch_rmse_deg`,
/// `scored_samples`.
#[pyfunction]
#[pyo3(signature = (path, filter = "default", motion_profile = None, offline = false, **params))]
fn evaluate<'py>(
    py: Python<'py>,
    path: PathBuf,
    filter: &str,
    motion_profile: Option<&str>,
    offline: bool,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let c = FilterChoice {
        offline,
        ..choice(filter, motion_profile, None, params)?
    };
    c.spec().map_err(value_error)?;
    let score = py
        .allow_threads(|| LoadedLog::load(&path).and_then(|l| l.score(&c, &Calibration::default())))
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

/// A calibration profile (the seed's model, eqs. 1–2: scale/misalignment matrices and offsets,
/// with the gyro's g-sensitivity and the mount where the profile has them), as `--calibration`
/// takes it.
#[pyclass(name = "Calibration", module = "inclino", frozen)]
struct PyCalibration {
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
fn recording(obj: &Bound<'_, PyAny>, name: String) -> PyResult<RawSeries> {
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
        .map(|(t, (g, a))| (*t, *g, *a));
    let (series, _) = RawSeries::from_rows(name.clone(), rows, units);
    if series.len() < 10 {
        return Err(value_error(format!(
            "{name}: {} usable rows; record a longer log",
            series.len()
        )));
    }
    Ok(series)
}

fn recordings(list: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<RawSeries>> {
    let mut out = Vec::new();
    for (i, r) in list.try_iter()?.enumerate() {
        out.push(recording(&r?, format!("{what}[{i}]"))?);
    }
    Ok(out)
}

fn matrix_array<'py>(py: Python<'py>, m: &[[f64; 3]; 3]) -> PyResult<Bound<'py, PyAny>> {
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
fn calibrate_accel<'py>(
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
    let d = PyDict::new(py);
    d.set_item("calibration", PyCalibration { calibration })?;
    d.set_item("scale", matrix_array(py, &fit.scale)?)?;
    d.set_item("offset", fit.offset.to_vec().into_pyarray(py))?;
    d.set_item("scale_sigma", matrix_array(py, &fit.scale_sigma)?)?;
    d.set_item("offset_sigma", fit.offset_sigma.to_vec().into_pyarray(py))?;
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
fn calibrate_gyro<'py>(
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
    let d = PyDict::new(py);
    d.set_item("calibration", PyCalibration { calibration })?;
    d.set_item("scale", matrix_array(py, &fit.scale)?)?;
    d.set_item("offset", fit.offset.to_vec().into_pyarray(py))?;
    d.set_item("scale_sigma", matrix_array(py, &fit.scale_sigma)?)?;
    d.set_item("offset_sigma", fit.offset_sigma.to_vec().into_pyarray(py))?;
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

/// The most samples `simulate` returns (about 0.6 GB of arrays).
const SIMULATE_MOST: f64 = 1e7;

/// A scenario of `inclino simulate` through the sensor model: a dict of `t` (N,), `gyr`, `acc`
/// (N, 3) as the sensor outputs them, `quat` (N, 4) the true attitude, and `speed` (N,) for the
/// vehicle drives. `sensor`: `mpu6050`, `mpu6050-calibrated`, `ideal`, or a TOML profile.
#[pyfunction]
#[pyo3(signature = (scenario, duration_s = None, rate_hz = 100.0, seed = 1, sensor = "mpu6050-calibrated"))]
fn simulate<'py>(
    py: Python<'py>,
    scenario: &str,
    duration_s: Option<f64>,
    rate_hz: f64,
    seed: u64,
    sensor: &str,
) -> PyResult<Bound<'py, PyDict>> {
    use inclino_sim::scenario::{build, refuse_more_samples_than, ScenarioOptions};
    use inclino_sim::sensor::{Sensor, SensorProfile};
    if !(rate_hz.is_finite() && (1.0..=100_000.0).contains(&rate_hz)) {
        return Err(value_error(format!(
            "rate_hz must be between 1 and 100000 Hz, got {rate_hz}"
        )));
    }
    let options = ScenarioOptions {
        duration_s,
        seed,
        ..ScenarioOptions::default()
    };
    let tr = build(scenario, &options).map_err(value_error)?;
    refuse_more_samples_than(tr.as_ref(), rate_hz, SIMULATE_MOST, "memory for the arrays")
        .map_err(value_error)?;
    let profile = if sensor == "ideal" {
        SensorProfile::ideal()
    } else {
        SensorProfile::load(sensor).map_err(value_error)?
    };
    let mut model = Sensor::new(profile, rate_hz, seed, None, false);
    let (mut t, mut g, mut a, mut q, mut v) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut has_speed = false;
    let _ =
        inclino_sim::scenario::simulate(tr.as_ref(), &mut model, rate_hz, |s| -> Result<(), ()> {
            t.push(s.t_s);
            g.extend(s.output.gyro.iter());
            a.extend(s.output.accel.iter());
            q.extend([s.truth.w, s.truth.i, s.truth.j, s.truth.k]);
            has_speed |= s.speed_m_s.is_some();
            v.push(s.speed_m_s.unwrap_or(f64::NAN));
            Ok(())
        });
    let n = t.len();
    let arr = |data: Vec<f64>, cols: usize| numpy::ndarray::Array2::from_shape_vec((n, cols), data);
    let d = PyDict::new(py);
    d.set_item("t", t.into_pyarray(py))?;
    d.set_item("gyr", arr(g, 3).map_err(value_error)?.into_pyarray(py))?;
    d.set_item("acc", arr(a, 3).map_err(value_error)?.into_pyarray(py))?;
    d.set_item("quat", arr(q, 4).map_err(value_error)?.into_pyarray(py))?;
    if has_speed {
        d.set_item("speed", v.into_pyarray(py))?;
    }
    Ok(d)
}

/// The filters' names.
#[pyfunction]
fn filters() -> Vec<&'static str> {
    filter_names()
}

/// Every filter with its parameters, defaults and meanings (as `inclino filters` prints them).
#[pyfunction]
fn describe_filters() -> String {
    filters_text()
}

#[pymodule]
fn _inclino(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyFilter>()?;
    m.add_class::<PyCalibration>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate_accel, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate_gyro, m)?)?;
    m.add_function(wrap_pyfunction!(offline, m)?)?;
    m.add_function(wrap_pyfunction!(inclination_error_deg, m)?)?;
    m.add_function(wrap_pyfunction!(read_log, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(filters, m)?)?;
    m.add_function(wrap_pyfunction!(describe_filters, m)?)?;
    Ok(())
}

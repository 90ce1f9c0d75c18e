//! `inclino.offline`: the forward–backward smoother of a whole record.

use inclino_core::nalgebra::Vector3;
use inclino_core::Calibration;
use inclino_io::LogRecord;
use inclino_runner::log_run::{run_log, RunMode};
use inclino_runner::FilterChoice;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{column, column_of, floats_1d, triads, value_error, Outputs, Stamps};
use crate::filter::{choice, no_speed_input};

/// Rows of a log as the runner takes them.
pub(crate) fn records(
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
pub(crate) fn offline<'py>(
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
    let t = column_of(&t, n, "t")?;
    let stamps = Stamps::new(t.as_deref(), rate_hz, 0.0)?;
    let t: Vec<f64> = (0..n).map(|i| stamps.at(i)).collect();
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

//! `inclino` for Python: a thin layer over the library code the `inclino` command runs
//! (`inclino-runner`'s filter registry, time policy and scorer; `inclino-core`'s metric). Arrays
//! are numpy, `float64`, C-contiguous; units SI (rad/s, m/s², s); the attitude is the body →
//! level quaternion `[w, x, y, z]`, level frame Z up.
mod arrays;
mod calibration;
mod filter;
mod logs;
mod simulation;
mod smoother;

use calibration::PyCalibration;
use filter::PyFilter;
use inclino_runner::filter_choice::{filter_names, filters_text};
use pyo3::prelude::*;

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
    m.add_function(wrap_pyfunction!(simulation::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(calibration::calibrate_accel, m)?)?;
    m.add_function(wrap_pyfunction!(calibration::calibrate_gyro, m)?)?;
    m.add_function(wrap_pyfunction!(smoother::offline, m)?)?;
    m.add_function(wrap_pyfunction!(logs::inclination_error_deg, m)?)?;
    m.add_function(wrap_pyfunction!(logs::read_log, m)?)?;
    m.add_function(wrap_pyfunction!(logs::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(filters, m)?)?;
    m.add_function(wrap_pyfunction!(describe_filters, m)?)?;
    Ok(())
}

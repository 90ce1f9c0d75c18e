//! `inclino.simulate`: a scenario through the sensor model.

use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::value_error;

/// The most samples `simulate` returns (about 0.6 GB of arrays).
pub(crate) const SIMULATE_MOST: f64 = 1e7;

/// A scenario of `inclino simulate` through the sensor model: a dict of `t` (N,), `gyr`, `acc`
/// (N, 3) as the sensor outputs them, `quat` (N, 4) the true attitude, and `speed` (N,) for the
/// vehicle drives. `sensor`: `mpu6050`, `mpu6050-calibrated`, `mpu6050-drifted`, `ideal`, or a
/// TOML profile.
#[pyfunction]
#[pyo3(signature = (scenario, duration_s = None, rate_hz = 100.0, seed = 1, sensor = "mpu6050-calibrated"))]
pub(crate) fn simulate<'py>(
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

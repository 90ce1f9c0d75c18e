//! `inclino.Filter`: a filter by name with its parameters, fed one sample or a batch.

use inclino_core::nalgebra::Vector3;
use inclino_core::Calibration;
use inclino_runner::log_run::SampleFeed;
use inclino_runner::{FilterChoice, FilterSpec, MotionProfile};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{column_of, floats_1d, row_major, triad_array, value_error, Outputs, Stamps};

/// The filter a name, a motion profile and keyword parameters ask for, checked as the CLI
/// checks `--filter NAME --param NAME=VALUE`.
pub(crate) fn choice(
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
pub(crate) struct PyFilter {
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
        let start_s = match (self.rows, self.rate_hz) {
            (0, _) | (_, None) => 0.0,
            (_, Some(r)) => self.t_s + 1.0 / r,
        };
        let stamps = Stamps::new(t.as_deref(), self.rate_hz, start_s)?;
        let speed = column_of(&speed, n, "speed")?;
        let temp_c = column_of(&temp_c, n, "temp_c")?;
        no_speed_input(
            &self.spec.name,
            self.feed.filter().speed_aided().is_some(),
            speed.is_some(),
        )?;
        let feed = &mut self.feed;
        let first_row = self.rows;
        let (g, a, speed, temp_c) = (&*g, &*a, speed.as_deref(), temp_c.as_deref());
        let stamp = |i: usize| stamps.at(i);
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

    /// The gyro bias estimate and its 1σ per axis, rad/s (body axes), as VQF's
    /// `getBiasEstimate`; `None` for a filter that does not estimate one.
    #[allow(clippy::type_complexity)]
    fn bias_estimate<'py>(
        &self,
        py: Python<'py>,
    ) -> Option<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)> {
        let b = self.feed.filter().bias_estimating()?;
        let (bias, sigma) = (b.gyro_bias(), b.gyro_bias_sigma_rad_s());
        Some((
            vec![bias.x, bias.y, bias.z].into_pyarray(py),
            vec![sigma.x, sigma.y, sigma.z].into_pyarray(py),
        ))
    }

    /// Start from a known gyro bias (rad/s, body axes) with its 1σ (rad/s), as VQF's
    /// `setBiasEstimate` (the bias of an earlier recording of the same sensor, say).
    fn set_bias_estimate(&mut self, bias: Vec<f64>, sigma: f64) -> PyResult<()> {
        let name = self.spec.name.clone();
        let Some(f) = self.feed.filter_mut().bias_estimating_mut() else {
            return Err(value_error(format!(
                "`{name}` does not estimate a gyro bias (use one of: {})",
                inclino_runner::filter_choice::bias_estimating_filters().join(", ")
            )));
        };
        let bias: [f64; 3] = bias.try_into().map_err(|b: Vec<f64>| {
            value_error(format!(
                "bias must have 3 elements (x, y, z), got {}",
                b.len()
            ))
        })?;
        if !(bias.iter().all(|v| v.is_finite()) && sigma.is_finite() && sigma >= 0.0) {
            return Err(value_error(
                "bias must be finite and sigma finite and ≥ 0 (rad/s)",
            ));
        }
        f.set_gyro_bias(Vector3::from(bias), sigma);
        Ok(())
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
pub(crate) fn no_speed_input(name: &str, takes_speed: bool, given: bool) -> PyResult<()> {
    if given && !takes_speed {
        return Err(value_error(format!(
            "`{name}` has no speed input (drop speed, or use one of: {})",
            inclino_runner::filter_choice::speed_aided_filters().join(", ")
        )));
    }
    Ok(())
}

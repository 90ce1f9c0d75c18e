//! How fitted matrices are reported, and made into the sensor model they fit.
use inclino_core::calibration::Sensor;
use inclino_core::SensorModel;
use nalgebra::{Matrix3, Vector3};

use crate::CalibError;

/// A matrix as rows, for reports and profiles.
pub use inclino_core::calibration::matrix_rows as rows;

/// σ_max / σ_min.
pub fn condition(m: &Matrix3<f64>) -> f64 {
    let sv = m.singular_values();
    sv.max() / sv.min()
}

/// The model of eq. (1) or (2) with a fitted matrix (rows) and offset; `matrix` names it in the
/// refusal (`K`, `R`).
pub fn model_of(
    sensor: Sensor,
    scale: &[[f64; 3]; 3],
    offset: &[f64; 3],
    matrix: &str,
) -> Result<SensorModel, CalibError> {
    SensorModel::new(
        sensor,
        Matrix3::from_fn(|i, j| scale[i][j]),
        Vector3::from(*offset),
    )
    .map_err(|e| CalibError::Data(format!("the fitted {matrix} was refused: {e}")))
}

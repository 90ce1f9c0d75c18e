//! How fitted matrices are reported.
use nalgebra::Matrix3;

/// A matrix as rows, for reports and profiles.
pub use inclino_core::calibration::matrix_rows as rows;

/// σ_max / σ_min.
pub fn condition(m: &Matrix3<f64>) -> f64 {
    let sv = m.singular_values();
    sv.max() / sv.min()
}

//! How fitted matrices are reported.
use nalgebra::Matrix3;

/// A matrix as rows, for reports and profiles.
pub fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

/// σ_max / σ_min.
pub fn condition(m: &Matrix3<f64>) -> f64 {
    let sv = m.singular_values();
    sv.max() / sv.min()
}

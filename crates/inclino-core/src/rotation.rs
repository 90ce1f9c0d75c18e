//! Rotation primitives on direction cosine matrices and quaternions.
//!
//! All matrices are `C_level_from_body` (see the crate docs); nothing here allocates.
use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};

/// The skew-symmetric matrix `[ω×]` of the seed's eq. (3):
/// `[0 −ω3 ω2; ω3 0 −ω1; −ω2 ω1 0]`, so that `[ω×] v = ω × v`.
#[inline]
pub fn skew(w: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

/// The two Rodrigues coefficients `(sin θ / θ, (1 − cos θ) / θ²)` for a rotation angle θ given
/// as θ². Below θ = 0.1 rad (every step of a filter at ≥ 100 Hz below 570 °/s) they come from
/// their Taylor series (through θ⁶ below θ = 0.01 rad, the next terms below 3e-22; through θ¹⁰
/// above), exact to roundoff and free of trigonometry; above, from `sin` and `cos`.
#[inline(always)]
pub fn rodrigues_coefficients(theta_sq: f64) -> (f64, f64) {
    if theta_sq < 1e-4 {
        let t = theta_sq;
        let t2 = t * t;
        let a = (1.0 - t * (1.0 / 6.0)) + t2 * (1.0 / 120.0 - t * (1.0 / 5040.0));
        let b = (0.5 - t * (1.0 / 24.0)) + t2 * (1.0 / 720.0 - t * (1.0 / 40320.0));
        (a, b)
    } else if theta_sq < 0.01 {
        // Estrin's scheme: short dependency chains (this is on every filter's hot path).
        let (t, t2) = (theta_sq, theta_sq * theta_sq);
        let t4 = t2 * t2;
        let a = (1.0 - t * (1.0 / 6.0))
            + t2 * (1.0 / 120.0 - t * (1.0 / 5040.0))
            + t4 * (1.0 / 362_880.0 - t * (1.0 / 39_916_800.0));
        let b = (0.5 - t * (1.0 / 24.0))
            + t2 * (1.0 / 720.0 - t * (1.0 / 40320.0))
            + t4 * (1.0 / 3_628_800.0 - t * (1.0 / 479_001_600.0));
        (a, b)
    } else {
        let theta = libm::sqrt(theta_sq);
        let (s, c) = (libm::sin(theta), libm::cos(theta));
        (s / theta, (1.0 - c) / theta_sq)
    }
}

/// The rotation matrix `exp([φ×])` of a rotation vector φ (rad), by Rodrigues' formula written
/// out: `R = (1 − bθ²) I + a [φ×] + b φφᵀ` (using `[φ×]² = φφᵀ − θ² I`).
#[inline(always)]
pub fn dcm_from_rotation_vector(phi: &Vector3<f64>) -> Matrix3<f64> {
    let t = phi.norm_squared();
    let (a, b) = rodrigues_coefficients(t);
    let (x, y, z) = (phi.x, phi.y, phi.z);
    let d = 1.0 - b * t;
    let (bxy, bxz, byz) = (b * x * y, b * x * z, b * y * z);
    Matrix3::new(
        d + b * x * x,
        bxy - a * z,
        bxz + a * y,
        bxy + a * z,
        d + b * y * y,
        byz - a * x,
        bxz - a * y,
        byz + a * x,
        d + b * z * z,
    )
}

/// One re-orthonormalisation step for a matrix already close to a rotation (the filters' case):
/// a single Björck–Bowie iteration `X ← X (I + ½(I − XᵀX))`, which squares the error (an error
/// of 1e-4 becomes 7.5e-9, and the next step's correction takes it to roundoff). Falls back to
/// [`orthonormalise`] when the error exceeds 1 %. Returns `false` when that fails.
#[inline]
pub fn orthonormalise_step(c: &mut Matrix3<f64>) -> bool {
    let e = Matrix3::identity() - c.transpose() * *c;
    if e.amax() < 0.01 {
        *c += *c * e * 0.5;
        true
    } else {
        orthonormalise(c)
    }
}

/// The unit quaternion `exp(φ/2)` of a rotation vector φ (rad). Below 0.1 rad (θ² < 0.01) the
/// half-angle cosine and `sin(θ/2)/θ` come from their Taylor series through θ⁸ (exact to
/// roundoff, no trigonometry); above, from `sin` and `cos`.
#[inline]
pub fn quaternion_from_rotation_vector(phi: &Vector3<f64>) -> UnitQuaternion<f64> {
    let t = phi.norm_squared();
    let (c, s) = if t < 0.01 {
        // x = θ²/4: cos(θ/2) = Σ (−x)ⁿ/(2n)!, sin(θ/2)/θ = ½ Σ (−x)ⁿ/(2n+1)! (Estrin's scheme).
        let x = 0.25 * t;
        let (x2, x4) = (x * x, x * x * x * x);
        let c = (1.0 - x * 0.5)
            + x2 * (1.0 / 24.0 - x * (1.0 / 720.0))
            + x4 * (1.0 / 40320.0 - x * (1.0 / 3_628_800.0));
        let s = 0.5
            * ((1.0 - x * (1.0 / 6.0))
                + x2 * (1.0 / 120.0 - x * (1.0 / 5040.0))
                + x4 * (1.0 / 362_880.0 - x * (1.0 / 39_916_800.0)));
        (c, s)
    } else {
        let theta = libm::sqrt(t);
        let half = 0.5 * theta;
        (libm::cos(half), libm::sin(half) / theta)
    };
    UnitQuaternion::new_unchecked(Quaternion::new(c, s * phi.x, s * phi.y, s * phi.z))
}

/// `R(q) v` for a unit quaternion, written out (`t = 2 q⃗ × v`, `v + w t + q⃗ × t`) so it inlines
/// on the hot path.
#[inline(always)]
pub fn rotate(q: &UnitQuaternion<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    let u = Vector3::new(q.i, q.j, q.k);
    let t = u.cross(v) * 2.0;
    v + t * q.w + u.cross(&t)
}

/// The product of two unit quaternions, renormalised by one Newton step for `1/|q|`
/// (`q (3 − |q|²)/2`): the product of unit quaternions is unit to roundoff, so this keeps it
/// there without a square root or a division.
#[inline(always)]
pub fn product_unit(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    // The Hamilton product written out (nalgebra's does not always inline).
    let (aw, ax, ay, az) = (a.w, a.i, a.j, a.k);
    let (bw, bx, by, bz) = (b.w, b.i, b.j, b.k);
    let w = aw * bw - ax * bx - ay * by - az * bz;
    let x = aw * bx + ax * bw + ay * bz - az * by;
    let y = aw * by - ax * bz + ay * bw + az * bx;
    let z = aw * bz + ax * by - ay * bx + az * bw;
    let s = 1.5 - 0.5 * (w * w + x * x + y * y + z * z);
    UnitQuaternion::new_unchecked(Quaternion::new(w * s, x * s, y * s, z * s))
}

/// `R(q)ᵀ v`.
#[inline(always)]
pub fn rotate_back(q: &UnitQuaternion<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    let u = Vector3::new(-q.i, -q.j, -q.k);
    let t = u.cross(v) * 2.0;
    v + t * q.w + u.cross(&t)
}

/// The rotation vector `log(q)` of a unit quaternion (rad), the shorter way round.
pub fn rotation_vector_from_quaternion(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (w, v) = if q.w < 0.0 {
        (-q.w, -q.imag())
    } else {
        (q.w, q.imag())
    };
    let s = v.norm();
    if s < 1e-12 {
        // 2 atan2(s, w)/s → 2/w for small s.
        return v * (2.0 / w);
    }
    v * (2.0 * libm::atan2(s, w) / s)
}

/// Largest absolute entry of `CᵀC − I`: how far `C` is from a rotation.
#[inline]
pub fn orthogonality_error(c: &Matrix3<f64>) -> f64 {
    (c.transpose() * c - Matrix3::identity()).amax()
}

/// Re-orthonormalise `c` in place to the nearest rotation matrix (the orthogonal polar factor,
/// the same matrix an SVD gives), by Björck–Bowie iterations `X ← X (I + ½(I − XᵀX))`, or by
/// Newton's `X ← ½(X + X⁻ᵀ)` while `X` is far from orthogonal. Converges to roundoff in one or two
/// iterations for the small departures one filter step makes.
///
/// Returns `false` (leaving `c` as it was) when `c` is singular or not finite.
pub fn orthonormalise(c: &mut Matrix3<f64>) -> bool {
    if !c.iter().all(|v| v.is_finite()) {
        return false;
    }
    let mut x = *c;
    for _ in 0..12 {
        let e = Matrix3::identity() - x.transpose() * x;
        let err = e.amax();
        if err < 1e-15 {
            break;
        }
        if err < 1e-8 {
            // One step leaves an error of about ¾ err², below roundoff: no need to check again.
            x += x * e * 0.5;
            break;
        }
        if err < 0.1 {
            x += x * e * 0.5;
        } else {
            match x.try_inverse() {
                Some(inv) => x = (x + inv.transpose()) * 0.5,
                None => return false,
            }
        }
    }
    if x.determinant() <= 0.0 {
        return false;
    }
    *c = x;
    true
}

/// The unit quaternion of a rotation matrix (Shepperd's method, via nalgebra).
#[inline]
pub fn quaternion_from_dcm(c: &Matrix3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*c))
}

/// The rotation matrix of a unit quaternion.
#[inline]
pub fn dcm_from_quaternion(q: &UnitQuaternion<f64>) -> Matrix3<f64> {
    q.to_rotation_matrix().into_inner()
}

/// The up direction (level z) in body coordinates for the attitude `c`: its third row.
#[inline]
pub fn up_in_body(c: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(c[(2, 0)], c[(2, 1)], c[(2, 2)])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn skew_is_cross_product() {
        let w = Vector3::new(0.3, -1.2, 2.5);
        let v = Vector3::new(-0.7, 0.4, 0.9);
        assert!((skew(&w) * v - w.cross(&v)).amax() < 1e-15);
    }

    #[test]
    fn rodrigues_matches_quaternion_for_large_and_tiny_angles() {
        for phi in [
            Vector3::new(0.3, -1.2, 2.5),
            Vector3::new(1e-9, 2e-9, -1e-9),
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(3.1, 0.0, 0.0),
            Vector3::new(0.05, -0.07, 0.02),
            Vector3::new(0.0999, 0.0, 0.0),
        ] {
            let c = dcm_from_rotation_vector(&phi);
            let q = quaternion_from_rotation_vector(&phi);
            assert!((c - dcm_from_quaternion(&q)).amax() < 1e-14, "{phi:?}");
            assert!(orthogonality_error(&c) < 1e-15);
            let back = rotation_vector_from_quaternion(&q);
            assert!((back - phi).amax() < 1e-12, "{phi:?} -> {back:?}");
        }
    }

    #[test]
    fn rodrigues_series_matches_trigonometry_at_the_switch() {
        for theta in [0.0999999f64, 0.05, 1e-3, 1e-9] {
            let (a, b) = rodrigues_coefficients(theta * theta);
            assert!((a - theta.sin() / theta).abs() < 2e-16, "{theta}");
            if theta > 1e-2 {
                assert!(
                    (b - (1.0 - theta.cos()) / (theta * theta)).abs() < 1e-12,
                    "{theta}"
                );
            }
            // (1 − cos θ)/θ² = 2 sin²(θ/2)/θ², without cancellation.
            let half = (theta / 2.0).sin() / theta;
            assert!((b - 2.0 * half * half).abs() < 2e-16, "{theta}");
        }
    }

    #[test]
    fn orthonormalise_gives_the_polar_factor() {
        let r = dcm_from_rotation_vector(&Vector3::new(0.2, 0.5, -0.4));
        // A symmetric positive stretch: the polar factor of R·S is R.
        let s = Matrix3::new(1.01, 0.002, 0.0, 0.002, 0.995, 0.001, 0.0, 0.001, 1.003);
        let mut c = r * s;
        assert!(orthonormalise(&mut c));
        assert!((c - r).amax() < 1e-14);
        // Far from orthogonal: Newton branch.
        let mut c = r * (s * 3.0);
        assert!(orthonormalise(&mut c));
        assert!((c - r).amax() < 1e-14);
    }

    #[test]
    fn orthonormalise_refuses_singular_and_nan() {
        let mut z = Matrix3::zeros();
        assert!(!orthonormalise(&mut z));
        let mut n = Matrix3::identity();
        n[(1, 1)] = f64::NAN;
        assert!(!orthonormalise(&mut n));
    }
}

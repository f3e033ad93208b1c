//! Exact zero-order-hold discretisation of small linear systems (matrix exponential), on
//! nalgebra's static matrices.
//!
//! The exponential is this crate's own scaling-and-squaring Taylor series, not nalgebra's
//! `Matrix::exp`: that one (nalgebra 0.33–0.35, `src/linalg/exp.rs`) exists only with nalgebra's
//! `std` feature, calls the platform's `f64::log2` and `f64::powf` directly (not through a
//! replaceable math library), takes its squaring count as `log2(…).ceil() as u64` without a
//! bound (∞ → 2⁶⁴ squarings) and unwraps an LU solve. Here the only transcendental function is
//! one [`maths::log2`] for the squaring count, the input is bounded ([`MAX_EXPM_NORM`]) and
//! nalgebra does the products (column-wise sums in index order: the bits of the hand-written
//! loops this replaced).

use crate::limits::MAX_EXPM_NORM;
use amsim_plant::maths;
use nalgebra::{Matrix2, Matrix2x4, SMatrix};

/// A square matrix of size `N`.
pub type Mat<const N: usize> = SMatrix<f64, N, N>;

/// ‖A‖₁, the largest column sum of |aᵢⱼ| (NaN-free: a NaN entry gives NaN).
fn norm1<const N: usize>(a: &Mat<N>) -> f64 {
    a.column_iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, |m, s| if s > m || s.is_nan() { s } else { m })
}

/// `exp(A)` by scaling and squaring with a 24-term Taylor series (‖A/2^s‖₁ ≤ 0.5, so the
/// truncation error is far below one ulp).
///
/// Bounded whatever its input: `None` (no work done) when ‖A‖₁ is not finite or above
/// [`MAX_EXPM_NORM`], so at most 31 squarings.
pub fn expm<const N: usize>(a: &Mat<N>) -> Option<Mat<N>> {
    let n = norm1(a);
    if n.is_nan() || n > MAX_EXPM_NORM {
        return None;
    }
    let s = if n > 0.5 {
        maths::log2(n / 0.5).ceil() as i32
    } else {
        0
    };
    let a_s = a * maths::powi(0.5f64, s);
    let mut result = Mat::<N>::identity();
    let mut term = Mat::<N>::identity();
    for k in 1..=24 {
        term = (term * a_s) / f64::from(k);
        result += term;
    }
    for _ in 0..s {
        result = result * result;
    }
    Some(result)
}

/// The matrix `[[A h, B h], [0, 0]]` whose exponential holds the ZOH solution.
fn zoh_generator(a: &Matrix2<f64>, b: &Matrix2<f64>, h: f64) -> Mat<4> {
    let mut m = Mat::<4>::zeros();
    m.fixed_view_mut::<2, 2>(0, 0).copy_from(&(a * h));
    m.fixed_view_mut::<2, 2>(0, 2).copy_from(&(b * h));
    m
}

/// ‖[[A h, B h], [0, 0]]‖₁: what [`zoh2`] hands [`expm`] (checked against [`MAX_EXPM_NORM`] by
/// the scenario validation).
pub fn zoh2_norm(a: &Matrix2<f64>, b: &Matrix2<f64>, h: f64) -> f64 {
    norm1(&zoh_generator(a, b, h))
}

/// The ZOH discretisation of `dz/dt = A z + B w` over `h` with `w` held: `z⁺ = Φ z + Γ w`,
/// returned as the 2×4 matrix `[Φ Γ]` (so `z⁺ = [Φ Γ] (z, w)`) for a 2-state, 2-input system;
/// `None` when [`expm`] refuses `[[A h, B h], [0, 0]]` (see [`zoh2_norm`]).
pub fn zoh2(a: &Matrix2<f64>, b: &Matrix2<f64>, h: f64) -> Option<Matrix2x4<f64>> {
    let e = expm(&zoh_generator(a, b, h))?;
    Some(e.fixed_view::<2, 4>(0, 0).into_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expm_of_a_rotation_generator_is_a_rotation() {
        let w = 2.5;
        let e = expm(&Matrix2::new(0.0, -w, w, 0.0)).unwrap();
        let r = Matrix2::new(maths::cos(w), -maths::sin(w), maths::sin(w), maths::cos(w));
        assert!((e - r).abs().max() < 1e-14, "{e}");
    }

    #[test]
    fn zoh_of_a_scalar_lag_is_analytic() {
        // dz = a z + b w: Φ = e^{ah}, Γ = b (e^{ah} − 1)/a.
        let (a, b, h) = (-30.0, 4.0, 0.02);
        let zoh = zoh2(
            &Matrix2::new(a, 0.0, 0.0, 0.0),
            &Matrix2::new(b, 0.0, 0.0, 0.0),
            h,
        )
        .unwrap();
        assert!((zoh[(0, 0)] - maths::exp(a * h)).abs() < 1e-15);
        assert!((zoh[(0, 2)] - b * (maths::exp(a * h) - 1.0) / a).abs() < 1e-15);
    }

    fn eso() -> (Matrix2<f64>, Matrix2<f64>) {
        (
            Matrix2::new(-20.0, 1.0, -400.0, 0.0),
            Matrix2::new(1.0, 20.0, 0.0, 400.0),
        )
    }

    #[test]
    fn expm_refuses_huge_or_non_finite_input_without_work() {
        // Before the bound, ‖A‖₁ = ∞ asked for 2³¹ squarings (a hang) and 1e305 for ~1000.
        for v in [1e305, f64::INFINITY, f64::NAN, 2.0 * MAX_EXPM_NORM] {
            assert_eq!(expm(&Matrix2::new(v, 0.0, 0.0, 0.0)), None, "{v}");
        }
        let (a, b) = eso();
        assert!(zoh2(&a, &b, 1e305).is_none());
        // At the limit it still computes: exp(diag(−L, 0)) = diag(0, 1).
        let e = expm(&Matrix2::new(-MAX_EXPM_NORM, 0.0, 0.0, 0.0)).unwrap();
        assert_eq!(e, Matrix2::new(0.0, 0.0, 0.0, 1.0));
    }

    #[test]
    fn zoh_norm_is_the_generator_norm() {
        // Columns of [[A h, B h], [0, 0]]: (|η_a| + |η_b|) h, h, h, (|η_a| + |η_b|) h.
        let (a, b) = eso();
        assert_eq!(zoh2_norm(&a, &b, 0.001), 20.0 * 0.001 + 400.0 * 0.001);
    }
}

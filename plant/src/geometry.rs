//! 3-vectors and the attitude rotation on nalgebra's static types.
//!
//! The rotation is built from [`crate::maths::sin_cos`] (never nalgebra's `from_euler_angles`,
//! which calls the platform's `sin_cos`), and only IEEE arithmetic of nalgebra is used: its
//! 3-element dot product is `(a₀b₀ + a₁b₁) + a₂b₂`, its cross product and `Rᵀ v` the textbook
//! component formulas, so results are the bits of the hand-written formulas they replaced
//! (docs/determinism.md).

use crate::maths;
use nalgebra::{Matrix3, Rotation3, Vector3};

/// A 3-vector, m, m/s, N or N·m.
pub type Vec3 = Vector3<f64>;

/// The attitude `R = Rz(ψ) Ry(θ) Rx(φ)` (body to world) of the Euler angles `[φ, θ, ψ]`: its
/// columns are the body axes b₁, b₂, b₃ in the world frame.
#[inline]
pub fn rotation(angles: [f64; 3]) -> Rotation3<f64> {
    let (sphi, cphi) = maths::sin_cos(angles[0]);
    let (sth, cth) = maths::sin_cos(angles[1]);
    let (spsi, cpsi) = maths::sin_cos(angles[2]);
    let b1 = Vec3::new(cpsi * cth, spsi * cth, -sth);
    let b2 = Vec3::new(
        cpsi * sth * sphi - spsi * cphi,
        spsi * sth * sphi + cpsi * cphi,
        cth * sphi,
    );
    let b3 = Vec3::new(
        cpsi * sth * cphi + spsi * sphi,
        spsi * sth * cphi - cpsi * sphi,
        cth * cphi,
    );
    Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[b1, b2, b3]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// R is the product of the three elementary rotations, orthonormal with det 1.
    #[test]
    fn rotation_is_rz_ry_rx_and_orthonormal() {
        let (phi, theta, psi) = (0.3, -0.7, 2.1);
        let rx = Rotation3::from_matrix_unchecked(Matrix3::new(
            1.0,
            0.0,
            0.0,
            0.0,
            maths::cos(phi),
            -maths::sin(phi),
            0.0,
            maths::sin(phi),
            maths::cos(phi),
        ));
        let ry = Rotation3::from_matrix_unchecked(Matrix3::new(
            maths::cos(theta),
            0.0,
            maths::sin(theta),
            0.0,
            1.0,
            0.0,
            -maths::sin(theta),
            0.0,
            maths::cos(theta),
        ));
        let rz = Rotation3::from_matrix_unchecked(Matrix3::new(
            maths::cos(psi),
            -maths::sin(psi),
            0.0,
            maths::sin(psi),
            maths::cos(psi),
            0.0,
            0.0,
            0.0,
            1.0,
        ));
        let r = rotation([phi, theta, psi]);
        let want = rz * ry * rx;
        assert!((r.matrix() - want.matrix()).abs().max() < 1e-15);
        let rtr = r.matrix().transpose() * r.matrix();
        assert!((rtr - Matrix3::identity()).abs().max() < 1e-15);
        assert!((r.matrix().determinant() - 1.0).abs() < 1e-15);
    }

    /// The nalgebra operations give the bits of the component formulas they replaced.
    #[test]
    fn dot_cross_and_transpose_product_are_the_component_formulas() {
        let a = [0.1, -2.3, 4.7e-3];
        let b = [3.3, 1e-9, -0.77];
        let (va, vb) = (Vec3::from(a), Vec3::from(b));
        let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        assert_eq!(va.dot(&vb).to_bits(), dot.to_bits());
        let cross = [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ];
        assert_eq!(<[f64; 3]>::from(va.cross(&vb)), cross);
        let r = rotation([0.4, 0.2, -1.3]);
        let rt_v = r.inverse_transform_vector(&vb);
        for i in 0..3 {
            let c = r.matrix().column(i);
            assert_eq!(
                rt_v[i].to_bits(),
                (c[0] * b[0] + c[1] * b[1] + c[2] * b[2]).to_bits()
            );
        }
    }
}

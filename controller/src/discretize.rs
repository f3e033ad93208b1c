//! Exact zero-order-hold discretisation of small linear systems (matrix exponential).

use amsim_plant::maths;
/// A square matrix of size `N`, row-major.
pub type Mat<const N: usize> = [[f64; N]; N];

fn mul<const N: usize>(a: &Mat<N>, b: &Mat<N>) -> Mat<N> {
    let mut c = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..N {
            c[i][j] = (0..N).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

fn norm1<const N: usize>(a: &Mat<N>) -> f64 {
    (0..N)
        .map(|j| (0..N).map(|i| a[i][j].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// `exp(A)` by scaling and squaring with a 24-term Taylor series (‖A/2^s‖₁ ≤ 0.5, so the
/// truncation error is far below one ulp).
pub fn expm<const N: usize>(a: &Mat<N>) -> Mat<N> {
    let n = norm1(a);
    let s = if n > 0.5 {
        maths::log2(n / 0.5).ceil() as i32
    } else {
        0
    };
    let scale = maths::powi(0.5f64, s);
    let a_s: Mat<N> = a.map(|row| row.map(|v| v * scale));
    let mut result = [[0.0; N]; N];
    let mut term = [[0.0; N]; N];
    for i in 0..N {
        result[i][i] = 1.0;
        term[i][i] = 1.0;
    }
    for k in 1..=24 {
        term = mul(&term, &a_s).map(|row| row.map(|v| v / f64::from(k)));
        for i in 0..N {
            for j in 0..N {
                result[i][j] += term[i][j];
            }
        }
    }
    for _ in 0..s {
        result = mul(&result, &result);
    }
    result
}

/// The ZOH discretisation of `dz/dt = A z + B w` over `h` with `w` held:
/// `z⁺ = Φ z + Γ w`, returned as `(Φ, Γ)` for a 2-state, 2-input system.
pub fn zoh2(a: [[f64; 2]; 2], b: [[f64; 2]; 2], h: f64) -> ([[f64; 2]; 2], [[f64; 2]; 2]) {
    let mut m = [[0.0; 4]; 4];
    for i in 0..2 {
        for j in 0..2 {
            m[i][j] = a[i][j] * h;
            m[i][2 + j] = b[i][j] * h;
        }
    }
    let e = expm(&m);
    (
        [[e[0][0], e[0][1]], [e[1][0], e[1][1]]],
        [[e[0][2], e[0][3]], [e[1][2], e[1][3]]],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expm_of_a_rotation_generator_is_a_rotation() {
        let w = 2.5;
        let e = expm(&[[0.0, -w], [w, 0.0]]);
        let r = [
            [maths::cos(w), -maths::sin(w)],
            [maths::sin(w), maths::cos(w)],
        ];
        for i in 0..2 {
            for j in 0..2 {
                assert!((e[i][j] - r[i][j]).abs() < 1e-14, "{e:?}");
            }
        }
    }

    #[test]
    fn zoh_of_a_scalar_lag_is_analytic() {
        // dz = a z + b w: Φ = e^{ah}, Γ = b (e^{ah} − 1)/a.
        let (a, b, h) = (-30.0, 4.0, 0.02);
        let (phi, gam) = zoh2([[a, 0.0], [0.0, 0.0]], [[b, 0.0], [0.0, 0.0]], h);
        assert!((phi[0][0] - maths::exp(a * h)).abs() < 1e-15);
        assert!((gam[0][0] - b * (maths::exp(a * h) - 1.0) / a).abs() < 1e-15);
    }
}

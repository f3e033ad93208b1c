//! Fixed-step explicit integrators.

/// One classical fourth-order Runge–Kutta step of `dx/dt = f(t, x)` from `t` over `h`.
#[inline]
pub fn rk4_step<const N: usize, F>(f: &mut F, t: f64, x: &[f64; N], h: f64) -> [f64; N]
where
    F: FnMut(f64, &[f64; N]) -> [f64; N],
{
    let half = 0.5 * h;
    let k1 = f(t, x);
    let k2 = f(t + half, &axpy(x, half, &k1));
    let k3 = f(t + half, &axpy(x, half, &k2));
    let k4 = f(t + h, &axpy(x, h, &k3));
    let sixth = h / 6.0;
    std::array::from_fn(|i| x[i] + sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]))
}

/// `n` RK4 substeps of size `h / n` from `t`; substep `i` starts at `t + i·h/n`.
#[inline]
pub fn rk4_substeps<const N: usize, F>(f: &mut F, t: f64, x: &[f64; N], h: f64, n: u32) -> [f64; N]
where
    F: FnMut(f64, &[f64; N]) -> [f64; N],
{
    if n <= 1 {
        return rk4_step(f, t, x, h);
    }
    let hs = h / f64::from(n);
    let mut y = *x;
    for i in 0..n {
        y = rk4_step(f, t + f64::from(i) * hs, &y, hs);
    }
    y
}

#[inline]
fn axpy<const N: usize>(x: &[f64; N], a: f64, k: &[f64; N]) -> [f64; N] {
    std::array::from_fn(|i| x[i] + a * k[i])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::maths;

    /// Harmonic oscillator with a time-dependent forcing: x'' = -x + cos(2t), x(0)=1, x'(0)=0.
    /// Exact solution: x = (4/3) cos t - (1/3) cos 2t.
    fn error_at_t1(steps: u32) -> f64 {
        let mut f = |t: f64, y: &[f64; 2]| [y[1], -y[0] + maths::cos(2.0 * t)];
        let h = 1.0 / f64::from(steps);
        let mut y = [1.0, 0.0];
        for k in 0..steps {
            y = rk4_step(&mut f, f64::from(k) * h, &y, h);
        }
        let exact = 4.0 / 3.0 * maths::cos(1f64) - 1.0 / 3.0 * maths::cos(2f64);
        (y[0] - exact).abs()
    }

    #[test]
    fn rk4_converges_with_fourth_order() {
        let e1 = error_at_t1(10);
        let e2 = error_at_t1(20);
        let e3 = error_at_t1(40);
        let order1 = maths::log2(e1 / e2);
        let order2 = maths::log2(e2 / e3);
        assert!((3.8..4.2).contains(&order1), "observed order {order1}");
        assert!((3.8..4.2).contains(&order2), "observed order {order2}");
    }

    #[test]
    fn substeps_equal_repeated_steps() {
        let mut f = |t: f64, y: &[f64; 1]| [t - y[0]];
        let a = rk4_substeps(&mut f, 0.0, &[1.0], 0.1, 4);
        let mut y = [1.0];
        for i in 0..4 {
            y = rk4_step(&mut f, f64::from(i) * 0.025, &y, 0.025);
        }
        assert_eq!(a, y);
    }
}

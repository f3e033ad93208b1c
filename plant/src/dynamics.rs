//! The equations of motion, eqs. (1) and (2) of the paper (MODEL.md §1).

use crate::disturbance::DisturbanceSample;
use crate::maths;
use crate::params::PlantParams;
use crate::state::*;

/// Control inputs `[U1, U2, U3, U4]`: total thrust in N and the three torques in N·m (with the
/// lever arm `l` applied by the plant, as eq. (2) writes `l U_j / I_j`).
pub type Input = [f64; 4];

/// Time derivative of the state for inputs `u` and disturbance values `d`.
#[inline]
pub fn derivative(par: &PlantParams, x: &[f64; 12], u: &Input, d: &DisturbanceSample) -> [f64; 12] {
    let (sphi, cphi) = maths::sin_cos(x[PHI]);
    let (sth, cth) = maths::sin_cos(x[THETA]);
    let (spsi, cpsi) = maths::sin_cos(x[PSI]);
    let thrust_m = u[0] / par.m;
    let drag_m = par.kt / par.m;
    let gyro = par.gyroscopic([x[P], x[Q], x[R]]);
    [
        x[VX],
        x[VY],
        x[VZ],
        x[P],
        x[Q],
        x[R],
        thrust_m * (cphi * sth * cpsi + sphi * spsi) - drag_m * x[VX] + d[0],
        thrust_m * (cphi * sth * spsi - sphi * cpsi) - drag_m * x[VY] + d[1],
        thrust_m * cphi * cth - par.g - drag_m * x[VZ] + d[2],
        gyro[0] + par.l * u[1] / par.ix + d[3],
        gyro[1] + par.l * u[2] / par.iy + d[4],
        gyro[2] + par.l * u[3] / par.iz + d[5],
    ]
}

/// The horizontal (x) component of the thrust, `U1 (cφ sθ cψ + sφ sψ)` in N.
#[inline]
pub fn thrust_x(u1: f64, angles: [f64; 3]) -> f64 {
    let [phi, theta, psi] = angles;
    u1 * (maths::cos(phi) * maths::sin(theta) * maths::cos(psi) + maths::sin(phi) * maths::sin(psi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hover_is_an_equilibrium() {
        let par = PlantParams::default();
        let x = [0.0; 12];
        let d = [0.0; 6];
        let f = derivative(&par, &x, &[par.m * par.g, 0.0, 0.0, 0.0], &d);
        assert_eq!(f, [0.0; 12]);
    }

    #[test]
    fn torque_and_disturbance_enter_as_eq_2_writes() {
        let par = PlantParams::default();
        let mut x = [0.0; 12];
        x[P] = 0.3;
        x[Q] = -0.2;
        x[R] = 0.5;
        let d = [0.0, 0.0, 0.0, 0.1, 0.2, 0.3];
        let u = [par.m * par.g, 1.0, 2.0, 3.0];
        let f = derivative(&par, &x, &u, &d);
        let expect_p = (par.iy - par.iz) / par.ix * (-0.2 * 0.5) + par.l * 1.0 / par.ix + 0.1;
        assert!((f[P] - expect_p).abs() < 1e-15);
        let expect_r = (par.ix - par.iy) / par.iz * (0.3 * -0.2) + par.l * 3.0 / par.iz + 0.3;
        assert!((f[R] - expect_r).abs() < 1e-15);
    }
}

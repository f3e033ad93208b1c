//! Desired roll and pitch from the virtual inputs (eqs. 5, 20, 21, 23; MODEL.md §5).

use crate::options::AngleInversion;
use amsim_plant::maths;

/// Desired `(φ_d, θ_d)`, ψ_d = 0, φ_d first using the current thrust `u1`.
///
/// In force mode (`force_theta = Some(θ_d)`) the pitch comes from the force law (eq. 5) and
/// only φ_d is inverted.
#[inline]
pub fn desired_angles(
    kind: AngleInversion,
    m: f64,
    u1: f64,
    virt: [f64; 3],
    force_theta: Option<f64>,
) -> (f64, f64) {
    let [ux, uy, uz] = virt;
    match kind {
        AngleInversion::ThrustVector => {
            let theta = force_theta.unwrap_or_else(|| maths::atan2(ux, uz));
            let phi = maths::atan2(-uy * maths::cos(theta), uz);
            (phi, theta)
        }
        _ => {
            let f = |v: f64| match kind {
                AngleInversion::Asin => maths::asin(v.clamp(-1.0, 1.0)),
                AngleInversion::Atan => maths::atan(v),
                _ => {
                    if v < -1.0 {
                        -std::f64::consts::FRAC_PI_2
                    } else if v > 1.0 {
                        std::f64::consts::FRAC_PI_2
                    } else {
                        maths::atan(v)
                    }
                }
            };
            let y = -m * uy / u1;
            let phi = f(y);
            let theta = force_theta.unwrap_or_else(|| f(m * ux / (u1 * maths::cos(phi))));
            (phi, theta)
        }
    }
}

/// Desired pitch of the force law, eq. (5): θ_d = atan(F_d / (m g)).
#[inline]
pub fn force_pitch(force: f64, m: f64, g: f64) -> f64 {
    maths::atan(force / (m * g))
}

/// Its time derivative for dF_d/dt = `force_rate`.
#[inline]
pub fn force_pitch_rate(force: f64, force_rate: f64, m: f64, g: f64) -> f64 {
    let mg = m * g;
    let r = force / mg;
    force_rate / mg / (1.0 + r * r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use amsim_plant::dynamics::derivative;
    use amsim_plant::PlantParams;

    /// With the clamp inactive, asin inversion satisfies (21) sin φ_d = −m u_y / U1 and
    /// (20) sin θ_d = m u_x / (U1 cos φ_d) exactly, and the plant, flown at exactly those
    /// angles with ψ = 0, realises the virtual inputs as accelerations.
    #[test]
    fn asin_inversion_reproduces_eqs_20_and_21() {
        let par = PlantParams::default();
        for &(ux, uy, uz) in &[
            (1.2, -0.7, 9.9),
            (-3.0, 2.5, 12.0),
            (0.0, 0.0, 9.8),
            (4.0, 4.0, 6.0),
        ] {
            let u1 = par.m * uz; // any positive thrust
            let (phi, theta) = desired_angles(AngleInversion::Asin, par.m, u1, [ux, uy, uz], None);
            assert!((maths::sin(phi) - (-par.m * uy / u1)).abs() < 1e-15);
            assert!((maths::sin(theta) - par.m * ux / (u1 * maths::cos(phi))).abs() < 1e-15);
            let mut x = [0.0; 12];
            x[3] = phi;
            x[4] = theta;
            let a = derivative(&par, &x, &[u1, 0.0, 0.0, 0.0], &[0.0; 6]);
            assert!((a[6] - ux).abs() < 1e-13, "x accel {} vs {ux}", a[6]);
            assert!((a[7] - uy).abs() < 1e-13, "y accel {} vs {uy}", a[7]);
        }
    }

    #[test]
    fn clamp_and_piecewise_forms_saturate_as_printed() {
        let (phi, _) = desired_angles(AngleInversion::Asin, 1.0, 1.0, [0.0, -5.0, 1.0], None);
        assert_eq!(phi, std::f64::consts::FRAC_PI_2);
        let (phi, _) = desired_angles(
            AngleInversion::AtanPiecewise,
            1.0,
            1.0,
            [0.0, -5.0, 1.0],
            None,
        );
        assert_eq!(phi, std::f64::consts::FRAC_PI_2);
        let (phi, _) = desired_angles(
            AngleInversion::AtanPiecewise,
            1.0,
            1.0,
            [0.0, -0.5, 1.0],
            None,
        );
        assert_eq!(phi, maths::atan(0.5f64));
        let (phi, _) = desired_angles(AngleInversion::Atan, 1.0, 1.0, [0.0, -5.0, 1.0], None);
        assert_eq!(phi, maths::atan(5f64));
    }

    #[test]
    fn thrust_vector_inversion_points_the_thrust_along_u() {
        let (ux, uy, uz) = (2.0, -1.0, 9.0);
        let (phi, theta) =
            desired_angles(AngleInversion::ThrustVector, 1.0, 1.0, [ux, uy, uz], None);
        // Thrust direction for ψ = 0: (cφ sθ, −sφ, cφ cθ) must be parallel to (ux, uy, uz).
        let d = [
            maths::cos(phi) * maths::sin(theta),
            -maths::sin(phi),
            maths::cos(phi) * maths::cos(theta),
        ];
        let n = (ux * ux + uy * uy + uz * uz).sqrt();
        for (a, b) in d.iter().zip([ux / n, uy / n, uz / n]) {
            assert!((a - b).abs() < 1e-15, "{d:?}");
        }
    }

    #[test]
    fn force_pitch_rate_is_the_derivative_of_force_pitch() {
        let (m, g, f, df) = (1.8, 9.8, 2.0, 0.5);
        let dt = 1e-6;
        let numeric =
            (force_pitch(f + df * dt, m, g) - force_pitch(f - df * dt, m, g)) / (2.0 * dt);
        assert!((numeric - force_pitch_rate(f, df, m, g)).abs() < 1e-9);
    }
}

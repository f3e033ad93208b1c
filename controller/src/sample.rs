//! One logged sample of the closed loop: the time-series columns of MODEL.md §9.

macro_rules! sample_columns {
    ($($(#[doc = $doc:expr])* $field:ident),* $(,)?) => {
        /// Every logged quantity at one sample t_k (SI units, angles in rad).
        #[derive(Debug, Clone, Copy, PartialEq, Default)]
        #[allow(non_snake_case)]
        pub struct Sample {
            $($(#[doc = $doc])* pub $field: f64,)*
        }

        /// Column names, in CSV order (equal to the field names).
        pub const COLUMNS: &[&str] = &[$(stringify!($field)),*];

        /// Number of columns.
        pub const NUM_COLUMNS: usize = COLUMNS.len();

        impl Sample {
            /// The values in [`COLUMNS`] order.
            pub fn values(&self) -> [f64; NUM_COLUMNS] {
                [$(self.$field),*]
            }

            /// Build from values in [`COLUMNS`] order.
            pub fn from_values(v: &[f64; NUM_COLUMNS]) -> Self {
                let mut it = v.iter().copied();
                Self { $($field: it.next().unwrap_or(f64::NAN),)* }
            }
        }
    };
}

sample_columns! {
    /// Time t_k = k·h, s.
    t,
    /// Position x, m.
    x,
    /// Position y, m.
    y,
    /// Position z (up), m.
    z,
    /// Roll φ, rad.
    phi,
    /// Pitch θ, rad.
    theta,
    /// Yaw ψ, rad.
    psi,
    /// Velocity ẋ, m/s.
    vx,
    /// Velocity ẏ, m/s.
    vy,
    /// Velocity ż, m/s.
    vz,
    /// Roll rate φ̇, rad/s.
    p,
    /// Pitch rate θ̇, rad/s.
    q,
    /// Yaw rate ψ̇, rad/s.
    r,
    /// Total thrust U1, N.
    U1,
    /// Roll torque U2, N·m.
    U2,
    /// Pitch torque U3, N·m.
    U3,
    /// Yaw torque U4, N·m.
    U4,
    /// Commanded virtual input u_x, m/s².
    ux_cmd,
    /// Commanded virtual input u_y, m/s².
    uy_cmd,
    /// Commanded virtual input u_z, m/s².
    uz_cmd,
    /// Desired roll φ_d, rad.
    phi_d,
    /// Desired pitch θ_d, rad.
    theta_d,
    /// Contact force as the paper reports it, F = m g tan θ, N.
    F,
    /// Desired contact force F_d, N.
    F_d,
    /// Horizontal thrust U1 (cφ sθ cψ + sφ sψ), N.
    Fx_thrust,
    /// True disturbance D_x/m, m/s².
    Dx_m,
    /// True disturbance D_y/m, m/s².
    Dy_m,
    /// True disturbance D_z/m, m/s².
    Dz_m,
    /// Estimate D̂_x/m, m/s².
    Dhat_x_m,
    /// Estimate D̂_y/m, m/s².
    Dhat_y_m,
    /// Estimate D̂_z/m, m/s².
    Dhat_z_m,
    /// True lumped roll disturbance (gyroscopic + external), rad/s².
    L_phi,
    /// True lumped pitch disturbance, rad/s².
    L_theta,
    /// True lumped yaw disturbance, rad/s².
    L_psi,
    /// Estimate L̂_φ, rad/s².
    Lhat_phi,
    /// Estimate L̂_θ, rad/s².
    Lhat_theta,
    /// Estimate L̂_ψ, rad/s².
    Lhat_psi,
    /// Sliding variable of x (0 in force mode).
    s_x,
    /// Sliding variable of y.
    s_y,
    /// Sliding variable of z.
    s_z,
    /// Sliding variable of φ.
    s_phi,
    /// Sliding variable of θ.
    s_theta,
    /// Sliding variable of ψ.
    s_psi,
    /// The board sensor's reading of the contact force (sample-and-hold, with noise), N;
    /// 0 without a contact surface.
    F_meas,
    /// The true normal contact force at the tool tip, N; 0 without a surface or contact.
    F_contact,
}

/// Index of a column by name.
pub fn column_index(name: &str) -> Option<usize> {
    COLUMNS.iter().position(|c| *c == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_are_those_of_model_md_section_9() {
        let spec = "t,x,y,z,phi,theta,psi,vx,vy,vz,p,q,r,U1,U2,U3,U4,ux_cmd,uy_cmd,uz_cmd,phi_d,theta_d,F,F_d,\
Fx_thrust,Dx_m,Dy_m,Dz_m,Dhat_x_m,Dhat_y_m,Dhat_z_m,L_phi,L_theta,L_psi,Lhat_phi,Lhat_theta,\
Lhat_psi,s_x,s_y,s_z,s_phi,s_theta,s_psi,F_meas,F_contact";
        assert_eq!(COLUMNS.join(","), spec);
    }

    #[test]
    fn values_round_trip() {
        let v: [f64; NUM_COLUMNS] = std::array::from_fn(|i| i as f64 * 0.5);
        assert_eq!(Sample::from_values(&v).values(), v);
    }
}

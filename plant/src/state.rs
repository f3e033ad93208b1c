//! The plant state vector and its named components.

/// Names of the twelve state components, in storage order (also the CSV column names).
pub const STATE_NAMES: [&str; 12] = [
    "x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "p", "q", "r",
];

/// Index of `x` in [`State::0`].
pub const X: usize = 0;
/// Index of `y`.
pub const Y: usize = 1;
/// Index of `z`.
pub const Z: usize = 2;
/// Index of the roll angle `phi`.
pub const PHI: usize = 3;
/// Index of the pitch angle `theta`.
pub const THETA: usize = 4;
/// Index of the yaw angle `psi`.
pub const PSI: usize = 5;
/// Index of `vx`.
pub const VX: usize = 6;
/// Index of `vy`.
pub const VY: usize = 7;
/// Index of `vz`.
pub const VZ: usize = 8;
/// Index of `p = dphi/dt`.
pub const P: usize = 9;
/// Index of `q = dtheta/dt`.
pub const Q: usize = 10;
/// Index of `r = dpsi/dt`.
pub const R: usize = 11;

/// Plant state: position (inertial, z up), Euler angles, velocities and Euler-angle rates.
///
/// `p, q, r` are the Euler-angle rates exactly as MODEL.md §1 writes eq. (2).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct State(pub [f64; 12]);

impl State {
    /// Position `[x, y, z]` in m.
    pub fn position(&self) -> [f64; 3] {
        [self.0[X], self.0[Y], self.0[Z]]
    }
    /// Euler angles `[phi, theta, psi]` in rad.
    pub fn angles(&self) -> [f64; 3] {
        [self.0[PHI], self.0[THETA], self.0[PSI]]
    }
    /// Velocity `[vx, vy, vz]` in m/s.
    pub fn velocity(&self) -> [f64; 3] {
        [self.0[VX], self.0[VY], self.0[VZ]]
    }
    /// Euler-angle rates `[p, q, r]` in rad/s.
    pub fn rates(&self) -> [f64; 3] {
        [self.0[P], self.0[Q], self.0[R]]
    }
    /// The first non-finite component, by name, if any.
    #[inline]
    pub fn first_non_finite(&self) -> Option<&'static str> {
        // Branch-free check first (the common case), the search only on failure.
        if self.0.iter().fold(true, |ok, v| ok & v.is_finite()) {
            return None;
        }
        self.0
            .iter()
            .position(|v| !v.is_finite())
            .map(|i| STATE_NAMES[i])
    }
}

//! What makes a control law that law: its brackets ([`Law`]) and what it compensates them
//! with ([`Compensation`]). A leaf: a law module implements [`Law`] on its own gains and
//! options (given as arguments to its constructor), and never sees the scenario; the
//! registry ([`super::registry`]) builds every law from a scenario.

/// What a law adds to its brackets as the disturbance estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Compensation {
    /// The ESO estimates D̂/m and L̂.
    Estimates,
    /// No estimate in the position loop; the known gyroscopic term in place of L̂.
    Gyroscopic,
    /// Nothing (D̂ ≡ 0, L̂ ≡ 0).
    Nothing,
}

/// One control law's brackets: what makes it that law. The rest of the step (virtual inputs,
/// thrust, inversion, torques, integrators) is [`ControlLaw`](super::ControlLaw)'s, shared by all.
pub trait Law: Sized {
    /// What the law compensates with.
    const COMPENSATION: Compensation;
    /// Whether the law integrates its errors ([`LawState::integral`](super::LawState::integral), for `integral` below).
    const INTEGRATES: bool;

    /// `(v, s)` of a position channel for error `e`, error rate `de` and `integral` = ∫e.
    fn position(&self, e: f64, de: f64, integral: f64) -> (f64, f64);

    /// `(v, s)` of an attitude channel for error `e`, error rate `de` and `integral` = ∫e.
    fn attitude(&self, e: f64, de: f64, integral: f64) -> (f64, f64);
}

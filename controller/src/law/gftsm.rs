//! GFTSM (MODEL.md §6): the CNGFTSM brackets and gains without the observer (D̂ ≡ 0, L̂ ≡ 0).

use super::cngftsm::Cngftsm;
use super::{Compensation, Law};
use crate::scenario::Scenario;

/// The GFTSM brackets: those of CNGFTSM.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gftsm(Cngftsm);

impl Law for Gftsm {
    const COMPENSATION: Compensation = Compensation::Nothing;
    const INTEGRATES: bool = false;

    fn from_scenario(scenario: &Scenario) -> Self {
        Self(Cngftsm::from_scenario(scenario))
    }

    #[inline]
    fn position(&self, e: f64, de: f64, integral: f64) -> (f64, f64) {
        self.0.position(e, de, integral)
    }

    #[inline]
    fn attitude(&self, e: f64, de: f64, integral: f64) -> (f64, f64) {
        self.0.attitude(e, de, integral)
    }
}

//! GFTSM (MODEL.md §6): the CNGFTSM brackets and gains without the observer (D̂ ≡ 0, L̂ ≡ 0).

use super::cngftsm::{Cngftsm, CngftsmGains};
use crate::options::Options;
use super::bracket::{Compensation, Law};

/// The GFTSM brackets: those of CNGFTSM.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gftsm(Cngftsm);

impl Gftsm {
    /// The GFTSM brackets for the CNGFTSM gains `gains` and `options`.
    pub fn new(gains: &CngftsmGains, options: &Options) -> Self {
        Self(Cngftsm::new(gains, options))
    }
}

impl Law for Gftsm {
    const COMPENSATION: Compensation = Compensation::Nothing;
    const INTEGRATES: bool = false;

    #[inline]
    fn position(&self, e: f64, de: f64, integral: f64) -> (f64, f64) {
        self.0.position(e, de, integral)
    }

    #[inline]
    fn attitude(&self, e: f64, de: f64, integral: f64) -> (f64, f64) {
        self.0.attitude(e, de, integral)
    }
}

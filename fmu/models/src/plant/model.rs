//! The plant model's own types: [`Plant`] (what it gives the generic adapter), [`PlantFmu`]
//! (the exported instance), its inputs and its running loop.

use crate::adapter::Adapter;
use amsim_controller::closed_loop::{PlantStack, Truth};

/// The plant model (its [`crate::adapter::ScenarioModel`] implementation is in the `plant`
/// module).
#[derive(Debug, Clone, Copy)]
pub struct Plant;

/// One instance of the plant FMU.
pub type PlantFmu = Adapter<Plant>;

/// The plant's inputs.
#[derive(Debug, Clone, Default)]
pub struct Inputs {
    /// Inputs U1–U4.
    pub(crate) u: [f64; 4],
}

/// The running loop of one instance.
#[derive(Debug, Clone)]
pub struct Run {
    /// The plant with its sensors and actuators.
    pub(crate) stack: PlantStack,
    /// The sample period the plant is in: its time is t_k + `offset`.
    pub(crate) k: u64,
    /// Time since t_k, s (0 ≤ offset < h; exactly 0 on the grid).
    pub(crate) offset: f64,
    /// The truth of `(k, offset bits)`, computed once per communication point.
    pub(crate) truth: Option<(u64, u64, Truth)>,
}

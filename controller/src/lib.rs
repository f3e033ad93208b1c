//! The amsim controller side: extended state observers, the CNGFTSM law and its four
//! baselines, references, the one discrete loop every runtime shares (MODEL.md §7), scenario
//! files and metrics.
//!
//! Pure: no I/O, no FFI, no IPC. The observer ([`observer::Observer`]) and the control law
//! ([`law::ControlLaw`]) are separate pieces with explicit inputs and outputs
//! ([`signals`]), so they can run in different processes.

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod closed_loop;
pub mod contact_metrics;
mod delay_fit;
pub mod discretize;
pub mod echo;
pub mod gains;
#[macro_use]
pub mod law;
pub mod limits;
pub mod metrics;
pub mod metrics_stream;
pub mod observer;
pub mod options;
pub mod reference;
pub mod sample;
pub mod scenario;
pub mod signals;
pub mod trig;

pub use amsim_plant::maths;
pub use closed_loop::{simulate, ClosedLoop, ControllerStack, Divergence, PlantStack, RunLog};
pub use law::{ControllerKind, UnknownLaw};
pub use sample::{Sample, COLUMNS};
pub use scenario::{Scenario, ScenarioError};

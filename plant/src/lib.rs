//! The amsim plant: the 6-DoF quadrotor-with-arm model of MODEL.md §1, the disturbance
//! profiles of §2, an optional contact surface touched by the arm's tool tip (§11) and a
//! fixed-step RK4 integrator.
//!
//! The crate is pure: no I/O, no FFI, no IPC. Everything here is a deterministic function of its
//! inputs, so every runtime that calls it (in-process, FMU, IPC) produces the same bits.

#![warn(missing_docs)]

pub mod contact;
pub mod disturbance;
pub mod dynamics;
pub mod integrator;
pub mod noise;
pub mod params;
pub mod plant;
pub mod state;
pub mod validate;

pub use contact::{ContactModel, ContactParams, SensorParams, Surface};
pub use disturbance::{Disturbance, DisturbanceProfile, DisturbanceTerm};
pub use params::PlantParams;
pub use plant::Plant;
pub use state::{State, STATE_NAMES};

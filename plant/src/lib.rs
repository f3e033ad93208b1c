//! The amsim plant: the 6-DoF quadrotor-with-arm model of MODEL.md §1, the disturbance
//! profiles of §2, an optional contact surface touched by the arm's tool tip ([`contact`],
//! MODEL.md §11) and a fixed-step RK4 integrator, plus the realism extensions (MODEL.md §12):
//! rotors with mixer, limits and lag ([`actuator`]), sensor noise ([`sensor`], seeded through
//! [`noise`]) and model mismatch ([`mismatch`]).
//!
//! The crate is pure: no I/O, no FFI, no IPC. Everything here is a deterministic function of its
//! inputs, so every runtime that calls it (in-process, FMU, IPC) produces the same bits.

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod actuator;
pub mod contact;
pub mod disturbance;
pub mod dynamics;
pub mod geometry;
pub mod integrator;
pub mod maths;
pub mod mismatch;
pub mod noise;
pub mod params;
pub mod plant;
pub mod sensor;
pub mod state;
pub mod validate;

pub use actuator::{ActuatorConfig, Actuators, Desaturation, Layout, Mixer};
pub use contact::{ContactModel, ContactParams, SensorParams, Surface};
pub use disturbance::{Disturbance, DisturbanceProfile, DisturbanceTerm};
pub use geometry::Vec3;
pub use mismatch::Mismatch;
pub use params::PlantParams;
pub use plant::Plant;
pub use sensor::{AttitudeNoise, SensorNoise};
pub use state::{State, STATE_NAMES};

//! The `amsim_controller` FMU's shared library: the 34 `fmi2*` symbols for
//! [`amsim_fmu_models::ControllerFmu`]. Packaged as `binaries/linux64/amsim_controller.so` by
//! `cargo xtask fmu` (listed in
//! [`amsim_fmu_models::MODELS`]).

#![warn(missing_docs)]
#![deny(unsafe_op_in_unsafe_fn)]

use amsim_fmu_models::ControllerFmu;

amsim_fmi2::export_fmi2!(ControllerFmu);

//! The FMI 2.0 Co-Simulation functions the importer calls, resolved from the FMU's library.
//! Statuses are read as `c_int` (an FMU may return any int) and converted by
//! [`crate::instance`].

use crate::error::ImportError;
use amsim_fmi2::types::{
    Fmi2Boolean, Fmi2CallbackFunctions, Fmi2Component, Fmi2Integer, Fmi2Real, Fmi2String, Fmi2Type,
    Fmi2ValueReference,
};
use std::ffi::c_int;

/// `fmi2Instantiate`.
pub type InstantiateFn = unsafe extern "C" fn(
    Fmi2String,
    Fmi2Type,
    Fmi2String,
    Fmi2String,
    *const Fmi2CallbackFunctions,
    Fmi2Boolean,
    Fmi2Boolean,
) -> Fmi2Component;
/// `fmi2FreeInstance`.
pub type FreeFn = unsafe extern "C" fn(Fmi2Component);
/// `fmi2SetupExperiment`.
pub type SetupFn = unsafe extern "C" fn(
    Fmi2Component,
    Fmi2Boolean,
    Fmi2Real,
    Fmi2Real,
    Fmi2Boolean,
    Fmi2Real,
) -> c_int;
/// A function taking only the component (`fmi2EnterInitializationMode`, …).
pub type PlainFn = unsafe extern "C" fn(Fmi2Component) -> c_int;
/// `fmi2SetReal` / `fmi2GetReal` shape.
pub type RealFn =
    unsafe extern "C" fn(Fmi2Component, *const Fmi2ValueReference, usize, *mut Fmi2Real) -> c_int;
/// `fmi2SetInteger` / `fmi2GetInteger` shape.
pub type IntegerFn = unsafe extern "C" fn(
    Fmi2Component,
    *const Fmi2ValueReference,
    usize,
    *mut Fmi2Integer,
) -> c_int;
/// `fmi2SetBoolean` / `fmi2GetBoolean` shape.
pub type BooleanFn = unsafe extern "C" fn(
    Fmi2Component,
    *const Fmi2ValueReference,
    usize,
    *mut Fmi2Boolean,
) -> c_int;
/// `fmi2SetString`.
pub type SetStringFn = unsafe extern "C" fn(
    Fmi2Component,
    *const Fmi2ValueReference,
    usize,
    *const Fmi2String,
) -> c_int;
/// `fmi2DoStep`.
pub type DoStepFn = unsafe extern "C" fn(Fmi2Component, Fmi2Real, Fmi2Real, Fmi2Boolean) -> c_int;

/// The resolved functions (copied out of the library, which the [`crate::Fmu`] keeps loaded).
#[derive(Debug, Clone, Copy)]
pub struct Api {
    /// `fmi2Instantiate`.
    pub instantiate: InstantiateFn,
    /// `fmi2FreeInstance`.
    pub free_instance: FreeFn,
    /// `fmi2SetupExperiment`.
    pub setup_experiment: SetupFn,
    /// `fmi2EnterInitializationMode`.
    pub enter_initialization_mode: PlainFn,
    /// `fmi2ExitInitializationMode`.
    pub exit_initialization_mode: PlainFn,
    /// `fmi2Terminate`.
    pub terminate: PlainFn,
    /// `fmi2SetReal` (the values pointer is `const` in C).
    pub set_real: RealFn,
    /// `fmi2GetReal`.
    pub get_real: RealFn,
    /// `fmi2SetInteger`.
    pub set_integer: IntegerFn,
    /// `fmi2GetInteger`.
    pub get_integer: IntegerFn,
    /// `fmi2SetBoolean`.
    pub set_boolean: BooleanFn,
    /// `fmi2GetBoolean`.
    pub get_boolean: BooleanFn,
    /// `fmi2SetString`.
    pub set_string: SetStringFn,
    /// `fmi2DoStep`.
    pub do_step: DoStepFn,
}

impl Api {
    /// Resolve every function from `lib` of FMU `model`.
    pub fn resolve(lib: &libloading::Library, model: &str) -> Result<Self, ImportError> {
        fn get<T: Copy>(
            lib: &libloading::Library,
            model: &str,
            name: &str,
        ) -> Result<T, ImportError> {
            // SAFETY: the symbol is the FMI 2.0 function of that name, whose C signature is `T`
            // (the standard's); the library stays loaded as long as the `Fmu` that owns it.
            unsafe { lib.get::<T>(name.as_bytes()) }
                .map(|s| *s)
                .map_err(|e| ImportError::Load {
                    model: model.to_string(),
                    what: format!("function {name}"),
                    reason: e.to_string(),
                })
        }
        Ok(Self {
            instantiate: get(lib, model, "fmi2Instantiate")?,
            free_instance: get(lib, model, "fmi2FreeInstance")?,
            setup_experiment: get(lib, model, "fmi2SetupExperiment")?,
            enter_initialization_mode: get(lib, model, "fmi2EnterInitializationMode")?,
            exit_initialization_mode: get(lib, model, "fmi2ExitInitializationMode")?,
            terminate: get(lib, model, "fmi2Terminate")?,
            set_real: get(lib, model, "fmi2SetReal")?,
            get_real: get(lib, model, "fmi2GetReal")?,
            set_integer: get(lib, model, "fmi2SetInteger")?,
            get_integer: get(lib, model, "fmi2GetInteger")?,
            set_boolean: get(lib, model, "fmi2SetBoolean")?,
            get_boolean: get(lib, model, "fmi2GetBoolean")?,
            set_string: get(lib, model, "fmi2SetString")?,
            do_step: get(lib, model, "fmi2DoStep")?,
        })
    }
}

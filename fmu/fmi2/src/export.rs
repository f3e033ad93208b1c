//! [`export_fmi2!`](crate::export_fmi2): defines the 34 `fmi2*` C symbols of a model's cdylib.
//! Invoke it once, in the cdylib crate itself (exports living in a dependency are dropped by
//! the linker).

/// Export the FMI 2.0 Co-Simulation API for model type `$model` (all 34 functions).
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        mod fmi2_exports {
            #![allow(non_snake_case, clippy::missing_safety_doc)]
            use super::*;
            use $crate::abi;
            use $crate::lifecycle as lc;
            use $crate::types::*;

            type M = $model;

            /// `fmi2GetTypesPlatform`: `"default"`.
            #[no_mangle]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
                c"default".as_ptr()
            }

            /// `fmi2GetVersion`: `"2.0"`.
            #[no_mangle]
            pub extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
                c"2.0".as_ptr()
            }

            /// `fmi2SetDebugLogging`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: Fmi2Component,
                on: Fmi2Boolean,
                n: usize,
                categories: *const Fmi2String,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe { abi::set_debug_logging::<M>(c, on, n, categories) }
            }

            /// `fmi2Instantiate`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: Fmi2String,
                fmu_type: Fmi2Type,
                guid: Fmi2String,
                resources: Fmi2String,
                functions: *const Fmi2CallbackFunctions,
                visible: Fmi2Boolean,
                logging_on: Fmi2Boolean,
            ) -> Fmi2Component {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe {
                    abi::instantiate::<M>(
                        name, fmu_type, guid, resources, functions, visible, logging_on,
                    )
                }
            }

            /// `fmi2FreeInstance`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe { abi::free_instance::<M>(c) }
            }

            /// `fmi2SetupExperiment`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: Fmi2Component,
                tolerance_defined: Fmi2Boolean,
                tolerance: Fmi2Real,
                start: Fmi2Real,
                stop_defined: Fmi2Boolean,
                stop: Fmi2Real,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe {
                    abi::setup_experiment::<M>(
                        c,
                        tolerance_defined,
                        tolerance,
                        start,
                        stop_defined,
                        stop,
                    )
                }
            }

            /// `fmi2EnterInitializationMode`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Fmi2Component) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe { abi::enter_initialization_mode::<M>(c) }
            }

            /// `fmi2ExitInitializationMode`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Fmi2Component) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe { abi::exit_initialization_mode::<M>(c) }
            }

            /// `fmi2Terminate`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Terminate(c: Fmi2Component) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe { abi::terminate::<M>(c) }
            }

            /// `fmi2Reset`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Reset(c: Fmi2Component) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe { abi::reset::<M>(c) }
            }

            /// `fmi2GetReal`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetReal(
                c: Fmi2Component,
                vr: *const Fmi2ValueReference,
                n: usize,
                value: *mut Fmi2Real,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe { abi::get_real::<M>(c, vr, n, value) }
            }

            /// `fmi2GetInteger`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: Fmi2Component,
                vr: *const Fmi2ValueReference,
                n: usize,
                value: *mut Fmi2Integer,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe { abi::get_integer::<M>(c, vr, n, value) }
            }

            /// `fmi2GetBoolean`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: Fmi2Component,
                vr: *const Fmi2ValueReference,
                n: usize,
                value: *mut Fmi2Boolean,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe { abi::get_boolean::<M>(c, vr, n, value) }
            }

            /// `fmi2GetString`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetString(
                c: Fmi2Component,
                vr: *const Fmi2ValueReference,
                n: usize,
                value: *mut Fmi2String,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe { abi::get_string::<M>(c, vr, n, value) }
            }

            /// `fmi2SetReal`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetReal(
                c: Fmi2Component,
                vr: *const Fmi2ValueReference,
                n: usize,
                value: *const Fmi2Real,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe { abi::set_real::<M>(c, vr, n, value) }
            }

            /// `fmi2SetInteger`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: Fmi2Component,
                vr: *const Fmi2ValueReference,
                n: usize,
                value: *const Fmi2Integer,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe { abi::set_integer::<M>(c, vr, n, value) }
            }

            /// `fmi2SetBoolean`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: Fmi2Component,
                vr: *const Fmi2ValueReference,
                n: usize,
                value: *const Fmi2Boolean,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe { abi::set_boolean::<M>(c, vr, n, value) }
            }

            /// `fmi2SetString`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetString(
                c: Fmi2Component,
                vr: *const Fmi2ValueReference,
                n: usize,
                value: *const Fmi2String,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe { abi::set_string::<M>(c, vr, n, value) }
            }

            /// `fmi2GetFMUstate`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: Fmi2Component,
                state: *mut Fmi2FmuState,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe { abi::get_fmu_state::<M>(c, state) }
            }

            /// `fmi2SetFMUstate`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetFMUstate(
                c: Fmi2Component,
                state: Fmi2FmuState,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe { abi::set_fmu_state::<M>(c, state) }
            }

            /// `fmi2FreeFMUstate`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: Fmi2Component,
                state: *mut Fmi2FmuState,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe { abi::free_fmu_state::<M>(c, state) }
            }

            /// `fmi2SerializedFMUstateSize`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: Fmi2Component,
                state: Fmi2FmuState,
                size: *mut usize,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe { abi::serialized_fmu_state_size::<M>(c, state, size) }
            }

            /// `fmi2SerializeFMUstate`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: Fmi2Component,
                state: Fmi2FmuState,
                buffer: *mut Fmi2Byte,
                size: usize,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe { abi::serialize_fmu_state::<M>(c, state, buffer, size) }
            }

            /// `fmi2DeSerializeFMUstate`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: Fmi2Component,
                buffer: *const Fmi2Byte,
                size: usize,
                state: *mut Fmi2FmuState,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe { abi::deserialize_fmu_state::<M>(c, buffer, size, state) }
            }

            /// `fmi2GetDirectionalDerivative`: not supported.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: Fmi2Component,
                _unknown: *const Fmi2ValueReference,
                _n_unknown: usize,
                _known: *const Fmi2ValueReference,
                _n_known: usize,
                _dv_known: *const Fmi2Real,
                _dv_unknown: *mut Fmi2Real,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe {
                    abi::unsupported::<M>(
                        c,
                        "fmi2GetDirectionalDerivative",
                        lc::GET_DIRECTIONAL_DERIVATIVE,
                        "providesDirectionalDerivative = false",
                    )
                }
            }

            /// `fmi2SetRealInputDerivatives`: not supported.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: Fmi2Component,
                _vr: *const Fmi2ValueReference,
                _n: usize,
                _order: *const Fmi2Integer,
                _value: *const Fmi2Real,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe {
                    abi::unsupported::<M>(
                        c,
                        "fmi2SetRealInputDerivatives",
                        lc::SET_REAL_INPUT_DERIVATIVES,
                        "canInterpolateInputs = false",
                    )
                }
            }

            /// `fmi2GetRealOutputDerivatives`: not supported.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: Fmi2Component,
                _vr: *const Fmi2ValueReference,
                _n: usize,
                _order: *const Fmi2Integer,
                _value: *mut Fmi2Real,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe {
                    abi::unsupported::<M>(
                        c,
                        "fmi2GetRealOutputDerivatives",
                        lc::GET_REAL_OUTPUT_DERIVATIVES,
                        "maxOutputDerivativeOrder = 0",
                    )
                }
            }

            /// `fmi2DoStep`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DoStep(
                c: Fmi2Component,
                current: Fmi2Real,
                step: Fmi2Real,
                no_set_prior: Fmi2Boolean,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe { abi::do_step::<M>(c, current, step, no_set_prior) }
            }

            /// `fmi2CancelStep`: not supported (steps are synchronous).
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CancelStep(c: Fmi2Component) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe {
                    abi::unsupported::<M>(
                        c,
                        "fmi2CancelStep",
                        lc::CANCEL_STEP,
                        "fmi2DoStep is synchronous, there is no step to cancel",
                    )
                }
            }

            /// `fmi2GetStatus`: not supported (no asynchronous steps).
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: Fmi2Component,
                _kind: Fmi2StatusKind,
                _value: *mut Fmi2Status,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe {
                    abi::unsupported::<M>(
                        c,
                        "fmi2GetStatus",
                        lc::GET_STATUS,
                        "fmi2DoStep never returns fmi2Pending",
                    )
                }
            }

            /// `fmi2GetRealStatus` (`fmi2LastSuccessfulTime`).
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: Fmi2Component,
                kind: Fmi2StatusKind,
                value: *mut Fmi2Real,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe { abi::get_real_status::<M>(c, kind, value) }
            }

            /// `fmi2GetIntegerStatus`: not supported (no Integer status exists in FMI 2.0).
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: Fmi2Component,
                _kind: Fmi2StatusKind,
                _value: *mut Fmi2Integer,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe {
                    abi::unsupported::<M>(
                        c,
                        "fmi2GetIntegerStatus",
                        lc::GET_STATUS,
                        "FMI 2.0 defines no Integer status",
                    )
                }
            }

            /// `fmi2GetBooleanStatus` (`fmi2Terminated`).
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: Fmi2Component,
                kind: Fmi2StatusKind,
                value: *mut Fmi2Boolean,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe { abi::get_boolean_status::<M>(c, kind, value) }
            }

            /// `fmi2GetStringStatus`: not supported (no asynchronous steps).
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: Fmi2Component,
                _kind: Fmi2StatusKind,
                _value: *mut Fmi2String,
            ) -> Fmi2Status {
                // SAFETY: the FMI 2.0 contract of this function (valid instance, arrays of the
                // stated lengths, NUL-terminated strings) is the contract of its `abi` body.
                unsafe {
                    abi::unsupported::<M>(
                        c,
                        "fmi2GetStringStatus",
                        lc::GET_STATUS,
                        "fmi2PendingStatus only exists for asynchronous steps",
                    )
                }
            }
        }
    };
}

/// The 34 function names the macro exports (checked against the built libraries).
pub const FUNCTIONS: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

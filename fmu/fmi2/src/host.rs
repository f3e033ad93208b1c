//! A safe in-process importer of one model: [`Slave`] calls the very `abi` bodies an importer
//! reaches through the shared library (same state checks, same state serialization), without
//! loading it. For tools that need an FMU's behaviour from Rust (`cargo xtask golden` writes
//! the golden FMU states with it) and for tests.

use crate::abi;
use crate::instance::Instance;
use crate::logger::Sink;
use crate::model::Model;
use crate::types::*;
use std::ffi::CString;
use std::marker::PhantomData;

/// A failed call: the function, its status and the messages it logged.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{function} returned {}: {}", status.name(), messages.join("; "))]
pub struct HostError {
    /// The `fmi2*` function.
    pub function: &'static str,
    /// What it returned.
    pub status: Fmi2Status,
    /// The messages logged during the call.
    pub messages: Vec<String>,
}

/// One instance of `M`, driven through the FMI 2.0 Co-Simulation API in process.
pub struct Slave<M: Model> {
    c: Fmi2Component,
    sink: Sink,
    _model: PhantomData<M>,
}

impl<M: Model> Slave<M> {
    /// `fmi2Instantiate` (Co-Simulation, the model's GUID, logging on).
    pub fn new(name: &str) -> Result<Self, HostError> {
        let fail = |messages| HostError {
            function: "fmi2Instantiate",
            status: Fmi2Status::Error,
            messages,
        };
        let name = CString::new(name).map_err(|e| fail(vec![e.to_string()]))?;
        let guid = CString::new(M::INFO.guid).map_err(|e| fail(vec![e.to_string()]))?;
        // SAFETY: both strings are NUL-terminated and outlive the call; NULL resource location
        // and NULL callbacks are allowed by `instantiate`'s contract.
        let c = unsafe {
            abi::instantiate::<M>(
                name.as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                std::ptr::null(),
                std::ptr::null(),
                FMI2_FALSE,
                FMI2_TRUE,
            )
        };
        if c.is_null() {
            return Err(fail(vec!["no instance".to_string()]));
        }
        let sink = Sink::default();
        // SAFETY: `c` is the live instance `instantiate` just returned for `M`, used by no one
        // else yet.
        let inst = unsafe { &mut *(c as *mut Instance<M>) };
        inst.logger.set_sink(sink.clone());
        Ok(Self {
            c,
            sink,
            _model: PhantomData,
        })
    }

    fn check(&self, function: &'static str, status: Fmi2Status) -> Result<Fmi2Status, HostError> {
        let messages: Vec<String> =
            std::mem::take(&mut *self.sink.lock().unwrap_or_else(|e| e.into_inner()))
                .into_iter()
                .map(|(_, m)| m)
                .collect();
        if status <= Fmi2Status::Warning {
            Ok(status)
        } else {
            Err(HostError {
                function,
                status,
                messages,
            })
        }
    }

    /// `fmi2SetupExperiment(start)`, `fmi2EnterInitializationMode`,
    /// `fmi2ExitInitializationMode`.
    pub fn initialize(&mut self, start: f64) -> Result<(), HostError> {
        // SAFETY: `self.c` is this slave's live instance.
        let s = unsafe { abi::setup_experiment::<M>(self.c, 0, 0.0, start, 0, 0.0) };
        self.check("fmi2SetupExperiment", s)?;
        // SAFETY: as above.
        let s = unsafe { abi::enter_initialization_mode::<M>(self.c) };
        self.check("fmi2EnterInitializationMode", s)?;
        // SAFETY: as above.
        let s = unsafe { abi::exit_initialization_mode::<M>(self.c) };
        self.check("fmi2ExitInitializationMode", s).map(|_| ())
    }

    /// `fmi2SetReal`.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), HostError> {
        assert_eq!(vrs.len(), values.len(), "one value per value reference");
        // SAFETY: `self.c` is live; both arrays hold `vrs.len()` elements.
        let s = unsafe { abi::set_real::<M>(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.check("fmi2SetReal", s).map(|_| ())
    }

    /// `fmi2SetInteger`.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), HostError> {
        assert_eq!(vrs.len(), values.len(), "one value per value reference");
        // SAFETY: `self.c` is live; both arrays hold `vrs.len()` elements.
        let s = unsafe { abi::set_integer::<M>(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.check("fmi2SetInteger", s).map(|_| ())
    }

    /// `fmi2GetReal`.
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), HostError> {
        assert_eq!(vrs.len(), values.len(), "one slot per value reference");
        // SAFETY: `self.c` is live; both arrays hold `vrs.len()` elements.
        let s = unsafe { abi::get_real::<M>(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
        self.check("fmi2GetReal", s).map(|_| ())
    }

    /// `fmi2DoStep(t, h)`: the status (`fmi2OK`, or `fmi2Discard` as an error).
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), HostError> {
        // SAFETY: `self.c` is live.
        let s = unsafe { abi::do_step::<M>(self.c, t, h, FMI2_TRUE) };
        self.check("fmi2DoStep", s).map(|_| ())
    }

    /// `fmi2GetFMUstate`, `fmi2SerializedFMUstateSize`, `fmi2SerializeFMUstate`,
    /// `fmi2FreeFMUstate`: the serialized state now.
    pub fn serialize_state(&mut self) -> Result<Vec<u8>, HostError> {
        let mut state: Fmi2FmuState = std::ptr::null_mut();
        // SAFETY: `self.c` is live; `state` is a valid slot holding NULL.
        let s = unsafe { abi::get_fmu_state::<M>(self.c, &mut state) };
        self.check("fmi2GetFMUstate", s)?;
        let mut size = 0usize;
        // SAFETY: `state` was just created by this FMU; `size` is a valid slot.
        let s = unsafe { abi::serialized_fmu_state_size::<M>(self.c, state, &mut size) };
        let sized = self.check("fmi2SerializedFMUstateSize", s);
        let mut bytes = vec![0u8; size];
        // SAFETY: `state` is this FMU's; `bytes` holds `size` bytes.
        let s = unsafe {
            abi::serialize_fmu_state::<M>(self.c, state, bytes.as_mut_ptr().cast(), size)
        };
        let serialized = self.check("fmi2SerializeFMUstate", s);
        // SAFETY: `state` is this FMU's and not used afterwards.
        let s = unsafe { abi::free_fmu_state::<M>(self.c, &mut state) };
        sized?;
        serialized?;
        self.check("fmi2FreeFMUstate", s)?;
        Ok(bytes)
    }
}

impl<M: Model> Drop for Slave<M> {
    fn drop(&mut self) {
        // SAFETY: `self.c` is this slave's live instance, freed exactly once here.
        unsafe { abi::free_instance::<M>(self.c) };
    }
}

// SAFETY: the slave owns its instance exclusively (the pointer is never shared), and models
// are `Send`; the logger's environment pointer is NULL here.
unsafe impl<M: Model> Send for Slave<M> {}

//! One FMI 2.0 Co-Simulation instance: instantiate, initialise, set and get values, step, and
//! terminate and free on drop. Every call's status is checked: `fmi2OK` and `fmi2Warning` pass,
//! anything else is an [`ImportError::Call`] naming the FMU and the call, with the FMU's last
//! logged error message.

use crate::crash::{self, Guard, Note};
use crate::error::ImportError;
use crate::fmu::Fmu;
use crate::logger::{self, LogEnv};
use amsim_fmi2::types::{
    Fmi2Boolean, Fmi2CallbackFunctions, Fmi2Component, Fmi2Status, Fmi2String, Fmi2ValueReference,
    FMI2_CO_SIMULATION, FMI2_FALSE, FMI2_TRUE,
};
use std::ffi::{c_int, c_void, CString};
use std::sync::Arc;

/// `fmi2CallbackAllocateMemory`: `calloc`.
unsafe extern "C" fn allocate(n: usize, size: usize) -> *mut c_void {
    // SAFETY: calloc accepts any sizes and returns NULL when it cannot allocate.
    unsafe { libc::calloc(n, size) }
}

/// `fmi2CallbackFreeMemory`: `free`.
unsafe extern "C" fn free(p: *mut c_void) {
    // SAFETY: the FMU frees only what `allocate` (calloc) gave it, or NULL.
    unsafe { libc::free(p) }
}

/// The status an FMU returned.
fn status_of(s: c_int) -> Fmi2Status {
    match s {
        0 => Fmi2Status::Ok,
        1 => Fmi2Status::Warning,
        2 => Fmi2Status::Discard,
        3 => Fmi2Status::Error,
        5 => Fmi2Status::Pending,
        _ => Fmi2Status::Fatal,
    }
}

/// Where an instance is in the FMI 2.0 state machine (for what drop must call).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Instantiated,
    Initializing,
    Stepping,
    Failed,
}

/// A Co-Simulation instance of an [`Fmu`].
#[derive(Debug)]
pub struct Instance {
    fmu: Arc<Fmu>,
    c: Fmi2Component,
    phase: Phase,
    // Both are read by the FMU through pointers until `fmi2FreeInstance`.
    _callbacks: Box<Fmi2CallbackFunctions>,
    env: Box<LogEnv>,
    note: Note,
}

// SAFETY: an FMI 2.0 instance may be used from any thread as long as one thread at a time calls
// it; `Instance` is not `Sync` and all its calls take `&mut self` or happen in drop.
unsafe impl Send for Instance {}

impl Instance {
    /// `fmi2Instantiate` a Co-Simulation instance called `name` (not visible, logging on).
    pub fn new(fmu: Arc<Fmu>, name: &str) -> Result<Self, ImportError> {
        let d = fmu.description();
        let model = d.model_name.clone();
        let cstr = |s: &str, what: &str| {
            CString::new(s).map_err(|_| ImportError::Load {
                model: model.clone(),
                what: what.to_string(),
                reason: "contains a NUL byte".into(),
            })
        };
        let name_c = cstr(name, "the instance name")?;
        let guid = cstr(&d.guid, "the guid")?;
        let resources = cstr(&fmu.resource_uri(), "the resource location")?;
        let env = Box::new(LogEnv::new(&model));
        let note = Note::new(&model);
        crash::install();
        let callbacks = Box::new(Fmi2CallbackFunctions {
            logger: logger::callback(),
            allocate_memory: Some(allocate),
            free_memory: Some(free),
            step_finished: None,
            component_environment: &*env as *const LogEnv as *mut c_void,
        });
        let guard = Guard::enter(&note, "fmi2Instantiate");
        // SAFETY: every pointer is a live NUL-terminated string or the boxed callbacks, which
        // outlive the instance (they are freed after fmi2FreeInstance in drop).
        let c = unsafe {
            (fmu.api().instantiate)(
                name_c.as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                resources.as_ptr(),
                &*callbacks,
                FMI2_FALSE,
                FMI2_TRUE,
            )
        };
        drop(guard);
        if c.is_null() {
            return Err(ImportError::Instantiate {
                model,
                log: env.take_last_error(),
            });
        }
        Ok(Self {
            fmu,
            c,
            phase: Phase::Instantiated,
            _callbacks: callbacks,
            env,
            note,
        })
    }

    /// The FMU.
    pub fn fmu(&self) -> &Fmu {
        &self.fmu
    }

    fn check(
        &mut self,
        status: c_int,
        call: impl FnOnce(&Self) -> String,
    ) -> Result<(), ImportError> {
        let status = status_of(status);
        if status <= Fmi2Status::Warning {
            return Ok(());
        }
        if status >= Fmi2Status::Error {
            self.phase = Phase::Failed;
        }
        let call = call(self);
        Err(ImportError::Call {
            model: self.fmu.model_name().to_string(),
            call,
            status,
            log: self.env.take_last_error(),
        })
    }

    /// `fmi2SetupExperiment` (no tolerance, no stop time) then `fmi2EnterInitializationMode`.
    pub fn enter_initialization(&mut self, start: f64) -> Result<(), ImportError> {
        let guard = Guard::enter(&self.note, "fmi2SetupExperiment");
        // SAFETY: `c` is a live instance of this library.
        let s = unsafe {
            (self.fmu.api().setup_experiment)(self.c, FMI2_FALSE, 0.0, start, FMI2_FALSE, 0.0)
        };
        drop(guard);
        self.check(s, |_| format!("fmi2SetupExperiment(startTime = {start})"))?;
        let guard = Guard::enter(&self.note, "fmi2EnterInitializationMode");
        // SAFETY: as above.
        let s = unsafe { (self.fmu.api().enter_initialization_mode)(self.c) };
        drop(guard);
        self.check(s, |_| "fmi2EnterInitializationMode".into())?;
        self.phase = Phase::Initializing;
        Ok(())
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization(&mut self) -> Result<(), ImportError> {
        let guard = Guard::enter(&self.note, "fmi2ExitInitializationMode");
        // SAFETY: `c` is a live instance of this library.
        let s = unsafe { (self.fmu.api().exit_initialization_mode)(self.c) };
        drop(guard);
        self.check(s, |_| "fmi2ExitInitializationMode".into())?;
        self.phase = Phase::Stepping;
        Ok(())
    }

    fn names(&self, vrs: &[Fmi2ValueReference]) -> String {
        let d = self.fmu.description();
        let names: Vec<&str> = vrs
            .iter()
            .map(|vr| {
                d.variables
                    .iter()
                    .find(|v| v.vr == *vr)
                    .map_or("?", |v| v.name.as_str())
            })
            .collect();
        names.join(", ")
    }

    /// `fmi2SetReal`.
    pub fn set_real(
        &mut self,
        vrs: &[Fmi2ValueReference],
        values: &[f64],
    ) -> Result<(), ImportError> {
        assert_eq!(vrs.len(), values.len(), "one value per reference");
        let guard = Guard::enter(&self.note, "fmi2SetReal");
        // SAFETY: both slices hold `vrs.len()` elements; the FMU only reads the values.
        let s = unsafe {
            (self.fmu.api().set_real)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr() as *mut f64)
        };
        drop(guard);
        self.check(s, |me| format!("fmi2SetReal({})", me.names(vrs)))
    }

    /// `fmi2GetReal`.
    pub fn get_real(
        &mut self,
        vrs: &[Fmi2ValueReference],
        values: &mut [f64],
    ) -> Result<(), ImportError> {
        assert_eq!(vrs.len(), values.len(), "one value per reference");
        let guard = Guard::enter(&self.note, "fmi2GetReal");
        // SAFETY: both slices hold `vrs.len()` elements; the FMU writes the values.
        let s = unsafe {
            (self.fmu.api().get_real)(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        };
        drop(guard);
        self.check(s, |me| format!("fmi2GetReal({})", me.names(vrs)))
    }

    /// `fmi2SetInteger`.
    pub fn set_integer(
        &mut self,
        vrs: &[Fmi2ValueReference],
        values: &[i32],
    ) -> Result<(), ImportError> {
        assert_eq!(vrs.len(), values.len(), "one value per reference");
        let guard = Guard::enter(&self.note, "fmi2SetInteger");
        // SAFETY: both slices hold `vrs.len()` elements; the FMU only reads the values.
        let s = unsafe {
            (self.fmu.api().set_integer)(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr() as *mut i32,
            )
        };
        drop(guard);
        self.check(s, |me| format!("fmi2SetInteger({})", me.names(vrs)))
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(
        &mut self,
        vrs: &[Fmi2ValueReference],
        values: &mut [i32],
    ) -> Result<(), ImportError> {
        assert_eq!(vrs.len(), values.len(), "one value per reference");
        let guard = Guard::enter(&self.note, "fmi2GetInteger");
        // SAFETY: both slices hold `vrs.len()` elements; the FMU writes the values.
        let s = unsafe {
            (self.fmu.api().get_integer)(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        };
        drop(guard);
        self.check(s, |me| format!("fmi2GetInteger({})", me.names(vrs)))
    }

    /// `fmi2SetBoolean`.
    pub fn set_boolean(
        &mut self,
        vrs: &[Fmi2ValueReference],
        values: &[bool],
    ) -> Result<(), ImportError> {
        assert_eq!(vrs.len(), values.len(), "one value per reference");
        // A few Booleans per sample: no heap allocation for up to 16 of them.
        let mut small = [FMI2_FALSE; 16];
        let mut big = Vec::new();
        let v: &mut [Fmi2Boolean] = if values.len() <= small.len() {
            &mut small[..values.len()]
        } else {
            big.resize(values.len(), FMI2_FALSE);
            &mut big
        };
        for (o, &b) in v.iter_mut().zip(values) {
            *o = if b { FMI2_TRUE } else { FMI2_FALSE };
        }
        let guard = Guard::enter(&self.note, "fmi2SetBoolean");
        // SAFETY: both slices hold `vrs.len()` elements; the FMU only reads the values.
        let s = unsafe {
            (self.fmu.api().set_boolean)(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                v.as_ptr() as *mut Fmi2Boolean,
            )
        };
        drop(guard);
        self.check(s, |me| format!("fmi2SetBoolean({})", me.names(vrs)))
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(
        &mut self,
        vrs: &[Fmi2ValueReference],
        values: &mut [bool],
    ) -> Result<(), ImportError> {
        assert_eq!(vrs.len(), values.len(), "one value per reference");
        let mut v = vec![FMI2_FALSE; vrs.len()];
        let guard = Guard::enter(&self.note, "fmi2GetBoolean");
        // SAFETY: both slices hold `vrs.len()` elements; the FMU writes the values.
        let s = unsafe {
            (self.fmu.api().get_boolean)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr())
        };
        drop(guard);
        self.check(s, |me| format!("fmi2GetBoolean({})", me.names(vrs)))?;
        for (out, b) in values.iter_mut().zip(v) {
            *out = b != FMI2_FALSE;
        }
        Ok(())
    }

    /// `fmi2SetString`.
    pub fn set_string(
        &mut self,
        vrs: &[Fmi2ValueReference],
        values: &[&str],
    ) -> Result<(), ImportError> {
        assert_eq!(vrs.len(), values.len(), "one value per reference");
        let owned: Vec<CString> = values
            .iter()
            .map(|s| CString::new(*s).unwrap_or_default())
            .collect();
        let ptrs: Vec<Fmi2String> = owned.iter().map(|s| s.as_ptr()).collect();
        let guard = Guard::enter(&self.note, "fmi2SetString");
        // SAFETY: both slices hold `vrs.len()` elements of live NUL-terminated strings.
        let s =
            unsafe { (self.fmu.api().set_string)(self.c, vrs.as_ptr(), vrs.len(), ptrs.as_ptr()) };
        drop(guard);
        self.check(s, |me| format!("fmi2SetString({})", me.names(vrs)))
    }

    /// `fmi2DoStep(t, h)` (no state was set back before it).
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), ImportError> {
        let guard = Guard::enter(&self.note, "fmi2DoStep");
        // SAFETY: `c` is a live instance of this library.
        let s = unsafe { (self.fmu.api().do_step)(self.c, t, h, FMI2_TRUE) };
        drop(guard);
        self.check(s, |_| format!("fmi2DoStep(t = {t}, h = {h})"))
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        let api = *self.fmu.api();
        if matches!(self.phase, Phase::Stepping) {
            let guard = Guard::enter(&self.note, "fmi2Terminate");
            // SAFETY: `c` is a live instance of this library.
            let s = unsafe { (api.terminate)(self.c) };
            drop(guard);
            if status_of(s) > Fmi2Status::Warning {
                tracing::warn!(
                    fmu = self.fmu.model_name(),
                    "fmi2Terminate returned {}",
                    status_of(s).name()
                );
            }
        }
        let _guard = Guard::enter(&self.note, "fmi2FreeInstance");
        // SAFETY: `c` came from fmi2Instantiate and is freed once; the callbacks and the
        // environment are dropped only after this call.
        unsafe { (api.free_instance)(self.c) };
    }
}

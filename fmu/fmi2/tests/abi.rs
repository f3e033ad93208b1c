//! The export layer's ABI bodies driven directly, with a small test model: logging through the
//! importer's callback (format `"%s"`, errors even with logging off), the GUID check, the
//! per-function state checks, a caught panic becoming `fmi2Fatal`, and states of another model
//! being refused.

use amsim_fmi2::abi;
use amsim_fmi2::types::*;
use amsim_fmi2::{
    Access, Causality, Dependencies, Model, ModelError, ModelInfo, Variability, Variable,
    VariableTable,
};
use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::Mutex;

/// y = gain · u + n (n = steps taken); a step with u = 13 panics, one with u = 7 diverges (the
/// model stays where it was), one of another size than 0.1 is refused.
struct Toy {
    gain: f64,
    u: f64,
    n: u64,
}

static TOY_VARS: &[Variable<Toy>] = &[
    Variable {
        name: "gain",
        description: "gain",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        access: Access::Real {
            unit: None,
            start: 2.0,
            get: |m, _| Ok(m.gain),
            set: Some(|m, _, v| m.gain = v),
        },
        dependencies: Dependencies::None,
    },
    Variable {
        name: "u",
        description: "input",
        causality: Causality::Input,
        variability: Variability::Continuous,
        access: Access::Real {
            unit: None,
            start: 0.0,
            get: |m, _| Ok(m.u),
            set: Some(|m, _, v| m.u = v),
        },
        dependencies: Dependencies::None,
    },
    Variable {
        name: "y",
        description: "output",
        causality: Causality::Output,
        variability: Variability::Continuous,
        access: Access::Real {
            unit: None,
            start: 0.0,
            get: |m, _| Ok(m.gain * m.u + m.n as f64),
            set: None,
        },
        dependencies: Dependencies::AllInputs,
    },
];

impl VariableTable for Toy {
    fn variables() -> &'static [Variable<Self>] {
        TOY_VARS
    }
}

impl Model for Toy {
    const INFO: ModelInfo = ModelInfo {
        model_name: "toy",
        model_identifier: "toy",
        guid: "toy-guid-1",
        description: "test model",
        version: "1",
        author: "test author",
        license: "MIT",
        copyright: "test copyright",
        default_experiment: (0.0, 1.0, 0.1),
        units: &[],
    };
    type State = u64;
    fn new() -> Self {
        Self {
            gain: 2.0,
            u: 0.0,
            n: 0,
        }
    }
    fn enter_initialization(&mut self, _: f64) -> Result<(), ModelError> {
        Ok(())
    }
    fn exit_initialization(&mut self) -> Result<(), ModelError> {
        Ok(())
    }
    fn do_step(&mut self, _: f64, h: f64) -> Result<(), ModelError> {
        if self.u == 13.0 {
            panic!("unlucky input");
        }
        if h != 0.1 {
            return Err(ModelError::StepSize {
                got: h,
                rule: "is not 0.1 s".to_string(),
            });
        }
        if self.u == 7.0 {
            return Err(ModelError::Diverged {
                what: "y became infinite".to_string(),
                t: self.time(),
                source: None,
            });
        }
        self.n += 1;
        Ok(())
    }
    fn time(&self) -> f64 {
        self.n as f64 * 0.1
    }
    fn save(&self) -> u64 {
        self.n
    }
    fn restore(&mut self, s: &u64) -> Result<(), ModelError> {
        self.n = *s;
        Ok(())
    }
}

/// The same model under another GUID.
struct Other(Toy);
impl VariableTable for Other {
    fn variables() -> &'static [Variable<Self>] {
        &[]
    }
}
impl Model for Other {
    const INFO: ModelInfo = ModelInfo {
        guid: "other-guid",
        ..Toy::INFO
    };
    type State = u64;
    fn new() -> Self {
        Self(Toy::new())
    }
    fn enter_initialization(&mut self, t: f64) -> Result<(), ModelError> {
        self.0.enter_initialization(t)
    }
    fn exit_initialization(&mut self) -> Result<(), ModelError> {
        Ok(())
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), ModelError> {
        self.0.do_step(t, h)
    }
    fn time(&self) -> f64 {
        0.0
    }
    fn save(&self) -> u64 {
        0
    }
    fn restore(&mut self, _: &u64) -> Result<(), ModelError> {
        Ok(())
    }
}

type Log = Mutex<Vec<(Fmi2Status, String, String)>>;

/// A logger with the fixed arguments of the variadic `fmi2CallbackLogger` plus the one `%s`
/// argument (same registers on x86-64 System V).
unsafe extern "C" fn record(
    env: Fmi2ComponentEnvironment,
    _name: Fmi2String,
    status: Fmi2Status,
    category: Fmi2String,
    format: Fmi2String,
    message: *const c_char,
) {
    let log = unsafe { &*(env as *const Log) };
    let fmt = unsafe { CStr::from_ptr(format) }
        .to_string_lossy()
        .into_owned();
    assert_eq!(fmt, "%s", "the logger must be called with a %s format");
    let cat = unsafe { CStr::from_ptr(category) }
        .to_string_lossy()
        .into_owned();
    let msg = unsafe { CStr::from_ptr(message) }
        .to_string_lossy()
        .into_owned();
    log.lock().unwrap().push((status, cat, msg));
}

fn callbacks(log: &Log) -> Fmi2CallbackFunctions {
    Fmi2CallbackFunctions {
        // SAFETY: see `record`.
        logger: Some(unsafe {
            std::mem::transmute::<
                unsafe extern "C" fn(
                    Fmi2ComponentEnvironment,
                    Fmi2String,
                    Fmi2Status,
                    Fmi2String,
                    Fmi2String,
                    *const c_char,
                ),
                unsafe extern "C" fn(
                    Fmi2ComponentEnvironment,
                    Fmi2String,
                    Fmi2Status,
                    Fmi2String,
                    Fmi2String,
                    ...
                ),
            >(record)
        }),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: log as *const Log as *mut c_void,
    }
}

fn new_toy(log: &Log, guid: &str, logging_on: bool) -> Fmi2Component {
    let f = callbacks(log);
    let name = CString::new("toy1").unwrap();
    let guid = CString::new(guid).unwrap();
    let res = CString::new("file:///tmp/x%20y/resources").unwrap();
    unsafe {
        abi::instantiate::<Toy>(
            name.as_ptr(),
            FMI2_CO_SIMULATION,
            guid.as_ptr(),
            res.as_ptr(),
            &f,
            0,
            logging_on as i32,
        )
    }
}

fn messages(log: &Log) -> Vec<String> {
    log.lock().unwrap().iter().map(|m| m.2.clone()).collect()
}

#[test]
fn wrong_guid_and_model_exchange_are_refused_with_a_logged_error() {
    let log = Log::default();
    assert!(new_toy(&log, "toy-guid-2", false).is_null());
    let m = messages(&log);
    assert!(
        m[0].contains("GUID mismatch") && m[0].contains("toy-guid-2"),
        "{m:?}"
    );
    let f = callbacks(&log);
    let g = CString::new("toy-guid-1").unwrap();
    let c = unsafe {
        abi::instantiate::<Toy>(
            std::ptr::null(),
            FMI2_MODEL_EXCHANGE,
            g.as_ptr(),
            std::ptr::null(),
            &f,
            0,
            0,
        )
    };
    assert!(c.is_null());
    assert!(messages(&log)[1].contains("Co-Simulation only"));
    // NULL callbacks and NULL resource location are tolerated.
    let c = unsafe {
        abi::instantiate::<Toy>(
            std::ptr::null(),
            FMI2_CO_SIMULATION,
            g.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0,
        )
    };
    assert!(!c.is_null());
    unsafe { abi::free_instance::<Toy>(c) };
}

#[test]
fn errors_are_always_logged_trace_only_when_enabled() {
    let log = Log::default();
    let c = new_toy(&log, "toy-guid-1", false);
    unsafe {
        assert_eq!(abi::do_step::<Toy>(c, 0.0, 0.1, 1), Fmi2Status::Error);
        assert_eq!(abi::enter_initialization_mode::<Toy>(c), Fmi2Status::Ok);
    }
    let all = log.lock().unwrap().clone();
    assert_eq!(all.len(), 1, "{all:?}");
    assert_eq!(all[0].0, Fmi2Status::Error);
    assert_eq!(all[0].1, "logStatusError");
    assert!(
        all[0]
            .2
            .starts_with("fmi2DoStep: not allowed in state instantiated"),
        "{}",
        all[0].2
    );
    let cat = CString::new("logCalls").unwrap();
    let cats = [cat.as_ptr()];
    unsafe {
        assert_eq!(
            abi::set_debug_logging::<Toy>(c, 1, 1, cats.as_ptr()),
            Fmi2Status::Ok
        );
        assert_eq!(abi::exit_initialization_mode::<Toy>(c), Fmi2Status::Ok);
        let bad = CString::new("logNonsense").unwrap();
        let cats = [bad.as_ptr()];
        assert_eq!(
            abi::set_debug_logging::<Toy>(c, 1, 1, cats.as_ptr()),
            Fmi2Status::Error
        );
        abi::free_instance::<Toy>(c);
    }
    let m = messages(&log);
    assert!(m.iter().any(|s| s == "fmi2ExitInitializationMode"), "{m:?}");
    assert!(m.last().unwrap().contains("logNonsense"), "{m:?}");
}

#[test]
fn a_panic_becomes_fatal_and_only_free_remains() {
    let log = Log::default();
    let c = new_toy(&log, "toy-guid-1", false);
    let vr = [1u32];
    unsafe {
        abi::enter_initialization_mode::<Toy>(c);
        abi::exit_initialization_mode::<Toy>(c);
        assert_eq!(
            abi::set_real::<Toy>(c, vr.as_ptr(), 1, [13.0].as_ptr()),
            Fmi2Status::Ok
        );
        assert_eq!(abi::do_step::<Toy>(c, 0.0, 0.1, 1), Fmi2Status::Fatal);
        let mut y = [0.0];
        let out = [2u32];
        assert_eq!(
            abi::get_real::<Toy>(c, out.as_ptr(), 1, y.as_mut_ptr()),
            Fmi2Status::Error
        );
        assert_eq!(abi::reset::<Toy>(c), Fmi2Status::Error);
        abi::free_instance::<Toy>(c);
    }
    let m = messages(&log);
    assert!(
        m.iter()
            .any(|s| s.contains("panic") && s.contains("unlucky input")),
        "{m:?}"
    );
}

#[test]
fn bad_values_put_the_instance_in_error_until_reset() {
    let log = Log::default();
    let c = new_toy(&log, "toy-guid-1", false);
    unsafe {
        abi::enter_initialization_mode::<Toy>(c);
        abi::exit_initialization_mode::<Toy>(c);
        let u = [1u32];
        assert_eq!(
            abi::set_real::<Toy>(c, u.as_ptr(), 1, [f64::NAN].as_ptr()),
            Fmi2Status::Error
        );
        assert_eq!(abi::do_step::<Toy>(c, 0.0, 0.1, 1), Fmi2Status::Error);
        assert_eq!(abi::reset::<Toy>(c), Fmi2Status::Ok);
        abi::enter_initialization_mode::<Toy>(c);
        abi::exit_initialization_mode::<Toy>(c);
        assert_eq!(abi::do_step::<Toy>(c, 0.0, 0.1, 1), Fmi2Status::Ok);
        let gain = [0u32];
        assert_eq!(
            abi::set_real::<Toy>(c, gain.as_ptr(), 1, [3.0].as_ptr()),
            Fmi2Status::Error
        );
        abi::free_instance::<Toy>(c);
    }
    let m = messages(&log);
    assert!(
        m[0].contains("`u` (value reference 1): non-finite value NaN"),
        "{m:?}"
    );
    assert!(m[1].contains("not allowed in state error"), "{m:?}");
    assert!(
        m[2].contains("`gain` (value reference 0) is a fixed parameter"),
        "{m:?}"
    );
}

#[test]
fn a_state_of_another_model_is_refused() {
    let log = Log::default();
    let c = new_toy(&log, "toy-guid-1", false);
    let f = callbacks(&log);
    let g = CString::new("other-guid").unwrap();
    let o = unsafe {
        abi::instantiate::<Other>(
            std::ptr::null(),
            FMI2_CO_SIMULATION,
            g.as_ptr(),
            std::ptr::null(),
            &f,
            0,
            0,
        )
    };
    unsafe {
        let mut s: Fmi2FmuState = std::ptr::null_mut();
        assert_eq!(abi::get_fmu_state::<Other>(o, &mut s), Fmi2Status::Ok);
        assert_eq!(abi::set_fmu_state::<Toy>(c, s), Fmi2Status::Error);
        let mut size = 0usize;
        assert_eq!(
            abi::serialized_fmu_state_size::<Other>(o, s, &mut size),
            Fmi2Status::Ok
        );
        let mut buf = vec![0 as c_char; size];
        assert_eq!(
            abi::serialize_fmu_state::<Other>(o, s, buf.as_mut_ptr(), size),
            Fmi2Status::Ok
        );
        let mut mine: Fmi2FmuState = std::ptr::null_mut();
        assert_eq!(
            abi::deserialize_fmu_state::<Toy>(c, buf.as_ptr(), size, &mut mine),
            Fmi2Status::Error
        );
        assert!(mine.is_null());
        assert_eq!(abi::free_fmu_state::<Other>(o, &mut s), Fmi2Status::Ok);
        assert!(s.is_null());
        // The refusals did not break the instance.
        assert_eq!(abi::enter_initialization_mode::<Toy>(c), Fmi2Status::Ok);
        abi::free_instance::<Toy>(c);
        abi::free_instance::<Other>(o);
    }
    let m = messages(&log);
    assert!(m[0].contains("not created by toy"), "{m:?}");
    assert!(m[1].contains("belongs to another FMU"), "{m:?}");
}

fn terminated(c: Fmi2Component) -> (Fmi2Status, bool) {
    let mut v: Fmi2Boolean = 42;
    let status = unsafe { abi::get_boolean_status::<Toy>(c, FMI2_TERMINATED, &mut v) };
    (status, v == FMI2_TRUE)
}

fn y(c: Fmi2Component) -> (Fmi2Status, f64) {
    let mut v = [0.0];
    let status = unsafe { abi::get_real::<Toy>(c, [2u32].as_ptr(), 1, v.as_mut_ptr()) };
    (status, v[0])
}

/// FMI 2.0 §4.2.3: a diverged step returns `fmi2Discard`, the slave is in `stepFailed`, says
/// it wants to terminate and why (logged even with logging off), keeps its last good time and
/// outputs, refuses further steps and input changes, and accepts `fmi2Terminate`,
/// `fmi2Reset` and a state saved before the failure.
#[test]
fn a_diverged_step_discards_and_asks_to_terminate() {
    let log = Log::default();
    let c = new_toy(&log, "toy-guid-1", false);
    let u = [1u32];
    unsafe {
        abi::enter_initialization_mode::<Toy>(c);
        abi::exit_initialization_mode::<Toy>(c);
        assert_eq!(abi::do_step::<Toy>(c, 0.0, 0.1, 1), Fmi2Status::Ok);
        assert_eq!(terminated(c), (Fmi2Status::Ok, false));
        let mut good: Fmi2FmuState = std::ptr::null_mut();
        assert_eq!(abi::get_fmu_state::<Toy>(c, &mut good), Fmi2Status::Ok);
        assert_eq!(
            abi::set_real::<Toy>(c, u.as_ptr(), 1, [7.0].as_ptr()),
            Fmi2Status::Ok
        );
        assert_eq!(abi::do_step::<Toy>(c, 0.1, 0.1, 1), Fmi2Status::Discard);
        assert_eq!(terminated(c), (Fmi2Status::Ok, true));
        // Outputs and the last successful time are those before the failed step.
        assert_eq!(y(c), (Fmi2Status::Ok, 2.0 * 7.0 + 1.0));
        let mut t = -1.0;
        assert_eq!(
            abi::get_real_status::<Toy>(c, FMI2_LAST_SUCCESSFUL_TIME, &mut t),
            Fmi2Status::Ok
        );
        assert_eq!(t, 0.1);
        // No further step, no new inputs; the refusals keep the state stepFailed.
        assert_eq!(abi::do_step::<Toy>(c, 0.1, 0.1, 1), Fmi2Status::Error);
        assert_eq!(
            abi::set_real::<Toy>(c, u.as_ptr(), 1, [1.0].as_ptr()),
            Fmi2Status::Error
        );
        assert_eq!(terminated(c), (Fmi2Status::Ok, true));
        // Rolling back to the state saved before the failure makes the slave steppable again.
        let mut failed: Fmi2FmuState = std::ptr::null_mut();
        assert_eq!(abi::get_fmu_state::<Toy>(c, &mut failed), Fmi2Status::Ok);
        assert_eq!(abi::set_fmu_state::<Toy>(c, good), Fmi2Status::Ok);
        assert_eq!(terminated(c), (Fmi2Status::Ok, false));
        assert_eq!(abi::do_step::<Toy>(c, 0.1, 0.1, 1), Fmi2Status::Ok);
        // A state saved in stepFailed brings the failure back; terminate is allowed there and
        // the answer stays true afterwards; reset clears it.
        assert_eq!(abi::set_fmu_state::<Toy>(c, failed), Fmi2Status::Ok);
        assert_eq!(terminated(c), (Fmi2Status::Ok, true));
        assert_eq!(abi::do_step::<Toy>(c, 0.1, 0.1, 1), Fmi2Status::Error);
        assert_eq!(abi::terminate::<Toy>(c), Fmi2Status::Ok);
        assert_eq!(terminated(c), (Fmi2Status::Ok, true));
        assert_eq!(abi::reset::<Toy>(c), Fmi2Status::Ok);
        abi::enter_initialization_mode::<Toy>(c);
        abi::exit_initialization_mode::<Toy>(c);
        assert_eq!(terminated(c), (Fmi2Status::Ok, false));
        assert_eq!(abi::do_step::<Toy>(c, 0.0, 0.1, 1), Fmi2Status::Ok);
        abi::free_fmu_state::<Toy>(c, &mut good);
        abi::free_fmu_state::<Toy>(c, &mut failed);
        abi::free_instance::<Toy>(c);
    }
    let all = log.lock().unwrap().clone();
    let discards: Vec<_> = all.iter().filter(|m| m.0 == Fmi2Status::Discard).collect();
    assert_eq!(discards.len(), 1, "{all:?}");
    assert_eq!(discards[0].1, "logStatusDiscard");
    assert!(
        discards[0]
            .2
            .starts_with("fmi2DoStep: y became infinite; the state is kept at t = 0.1 s")
            && discards[0].2.contains("asks to terminate"),
        "{}",
        discards[0].2
    );
    assert!(
        all.iter()
            .any(|m| m.2.contains("fmi2DoStep: not allowed in state stepFailed")),
        "{all:?}"
    );
}

/// A rejected step request (a step size the model does not take) is `fmi2Error`, not a
/// discard: the instance is in the error state and does not ask to terminate.
#[test]
fn a_rejected_step_request_is_an_error_not_a_discard() {
    let log = Log::default();
    let c = new_toy(&log, "toy-guid-1", false);
    unsafe {
        abi::enter_initialization_mode::<Toy>(c);
        abi::exit_initialization_mode::<Toy>(c);
        assert_eq!(abi::do_step::<Toy>(c, 0.0, 0.25, 1), Fmi2Status::Error);
        // In the error state the status functions are not available (FMI 2.0 table).
        assert_eq!(terminated(c).0, Fmi2Status::Error);
        assert_eq!(abi::do_step::<Toy>(c, 0.0, 0.1, 1), Fmi2Status::Error);
        assert_eq!(abi::reset::<Toy>(c), Fmi2Status::Ok);
        abi::free_instance::<Toy>(c);
    }
    let m = messages(&log);
    assert!(
        m[0].contains("fmi2DoStep: communicationStepSize 0.25 s is not 0.1 s"),
        "{m:?}"
    );
    assert!(m[1].contains("not allowed in state error"), "{m:?}");
}

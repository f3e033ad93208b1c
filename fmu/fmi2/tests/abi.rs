//! The export layer's ABI bodies driven directly, with a small test model: logging through the
//! importer's callback (format `"%s"`, errors even with logging off), the GUID check, the
//! per-function state checks, a caught panic becoming `fmi2Fatal`, and states of another model
//! being refused.

use amsim_fmi2::abi;
use amsim_fmi2::types::*;
use amsim_fmi2::{
    Access, Causality, Dependencies, Model, ModelInfo, StepError, Variability, Variable,
    VariableTable,
};
use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::Mutex;

/// y = gain · u + n (n = steps taken); a step with u = 13 panics.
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
    fn enter_initialization(&mut self, _: f64) -> Result<(), String> {
        Ok(())
    }
    fn exit_initialization(&mut self) -> Result<(), String> {
        Ok(())
    }
    fn do_step(&mut self, _: f64, _: f64) -> Result<(), StepError> {
        if self.u == 13.0 {
            panic!("unlucky input");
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
    fn restore(&mut self, s: &u64) -> Result<(), String> {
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
    fn enter_initialization(&mut self, t: f64) -> Result<(), String> {
        self.0.enter_initialization(t)
    }
    fn exit_initialization(&mut self) -> Result<(), String> {
        Ok(())
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), StepError> {
        self.0.do_step(t, h)
    }
    fn time(&self) -> f64 {
        0.0
    }
    fn save(&self) -> u64 {
        0
    }
    fn restore(&mut self, _: &u64) -> Result<(), String> {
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

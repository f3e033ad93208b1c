//! The FMI call harness: arbitrary bytes as a sequence of FMI 2.0 Co-Simulation calls on one
//! instance of the controller or the plant model, through the export layer's ABI bodies (the
//! same functions the `.so` exports), checked against the standard's state machine.
//!
//! The reference ([`spec_allows`], [`spec_target`]) is written from the FMI 2.0 standard's
//! table of allowed calls per state (section 4.2.4), not from the export layer's masks; where
//! the table is not read the same way by every tool (the FMU-state functions in the `error`
//! state), nothing is asserted.

use amsim_fmi2::abi;
use amsim_fmi2::instance::Instance;
use amsim_fmi2::lifecycle::Lifecycle;
use amsim_fmi2::types::*;
use amsim_fmi2::variable::VarType;
use amsim_fmi2::{Model, VariableTable};
use amsim_fmu_models::{ControllerFmu, PlantFmu};
use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::Mutex;

/// Calls decoded from one input at most (each byte pair is a call, so this bounds the work).
pub const MAX_CALLS: usize = 96;

/// Communication step sizes a call may ask for, s: the sample period, fractions and multiples
/// of it, and the degenerate (0, negative, NaN, ∞, far above the per-step bound).
const STEPS: [f64; 12] = [
    1e-3,
    5e-4,
    2.5e-3,
    0.1,
    1e-12,
    0.0,
    -1e-3,
    f64::NAN,
    f64::INFINITY,
    1e9,
    0.01,
    0.25,
];

/// Values a real set may write.
const REALS: [f64; 16] = [
    0.0,
    1.0,
    -1.0,
    1e-3,
    1e-9,
    1e9,
    1e308,
    -1e308,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    5.0,
    0.5,
    3.0,
    7.0,
    -0.0,
];

/// Values an integer set may write.
const INTEGERS: [i32; 10] = [0, 1, -1, 2, 3, 5, 7, 1000, i32::MAX, i32::MIN];

/// Strings a string set may write (law names among them).
const STRINGS: [&str; 6] = ["cngftsm", "CPID", "ibc", "", "no-such-law", "gftsm"];

/// The FMI 2.0 functions the harness calls.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Call {
    /// `fmi2SetupExperiment`.
    SetupExperiment,
    /// `fmi2EnterInitializationMode`.
    EnterInitializationMode,
    /// `fmi2ExitInitializationMode`.
    ExitInitializationMode,
    /// `fmi2DoStep`.
    DoStep,
    /// `fmi2Terminate`.
    Terminate,
    /// `fmi2Reset`.
    Reset,
    /// `fmi2Get{Real,Integer,Boolean,String}`.
    Get,
    /// `fmi2Set{Real,Integer,Boolean,String}`.
    Set,
    /// `fmi2GetFMUstate`.
    GetFmuState,
    /// `fmi2SetFMUstate`.
    SetFmuState,
    /// `fmi2FreeFMUstate`.
    FreeFmuState,
    /// `fmi2SerializeFMUstate` then `fmi2DeSerializeFMUstate`.
    SerializeRoundTrip,
    /// `fmi2Get{Real,Boolean}Status`.
    GetStatus,
    /// `fmi2SetDebugLogging`.
    SetDebugLogging,
}

/// Whether the standard allows `call` in `state`: `Some(true)` allowed, `Some(false)`
/// forbidden, `None` read differently by different tools (no assertion).
pub fn spec_allows(call: Call, state: Lifecycle) -> Option<bool> {
    use Lifecycle::*;
    if state == Fatal {
        return Some(false);
    }
    let allowed = match call {
        Call::SetupExperiment | Call::EnterInitializationMode => state == Instantiated,
        Call::ExitInitializationMode => state == InitializationMode,
        Call::DoStep => state == StepComplete,
        Call::Terminate => matches!(state, StepComplete | StepFailed),
        Call::Reset | Call::SetDebugLogging => true,
        Call::Get => state != Instantiated,
        Call::Set => matches!(state, Instantiated | InitializationMode | StepComplete),
        Call::GetFmuState | Call::SetFmuState | Call::FreeFmuState | Call::SerializeRoundTrip => {
            if state == Error {
                return None;
            }
            true
        }
        Call::GetStatus => matches!(state, StepComplete | StepFailed | Terminated),
    };
    Some(allowed)
}

/// The state after `call` returned `fmi2OK` (or `fmi2Warning`) in `state`, where the standard
/// fixes it (`None`: restoring a state may change it).
pub fn spec_target(call: Call, state: Lifecycle) -> Option<Lifecycle> {
    use Lifecycle::*;
    match call {
        Call::EnterInitializationMode => Some(InitializationMode),
        Call::ExitInitializationMode | Call::DoStep => Some(StepComplete),
        Call::Terminate => Some(Terminated),
        Call::Reset => Some(Instantiated),
        Call::SetFmuState | Call::SerializeRoundTrip => None,
        _ => Some(state),
    }
}

type Log = Mutex<Vec<(Fmi2Status, String)>>;

/// The fixed arguments of the variadic logger plus its one `%s` argument (the export layer
/// always logs with format `"%s"`; same registers on x86-64 System V).
unsafe extern "C" fn record(
    env: Fmi2ComponentEnvironment,
    _name: Fmi2String,
    status: Fmi2Status,
    _category: Fmi2String,
    _format: Fmi2String,
    message: *const c_char,
) {
    // SAFETY: `env` is the `Log` the harness passed at instantiation, alive for the instance.
    let log = unsafe { &*(env as *const Log) };
    // SAFETY: the export layer passes a NUL-terminated message.
    let msg = unsafe { CStr::from_ptr(message) }
        .to_string_lossy()
        .into_owned();
    if let Ok(mut l) = log.lock() {
        l.push((status, msg));
    }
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

/// A byte reader that yields zeros once the input is used up.
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn next(&mut self) -> u8 {
        match self.0.split_first() {
            Some((b, rest)) => {
                self.0 = rest;
                *b
            }
            None => 0,
        }
    }
    fn pick<T: Copy>(&mut self, table: &[T]) -> T {
        table[self.next() as usize % table.len()]
    }
}

/// What one input did, for the tests' coverage counts.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Report {
    /// Calls made.
    pub calls: usize,
    /// Calls that returned `fmi2OK`.
    pub ok: usize,
    /// Calls refused or failed with `fmi2Error`.
    pub errors: usize,
    /// Steps that returned `fmi2Discard`.
    pub discards: usize,
    /// Whether the instance reached `stepComplete` at least once.
    pub stepped: bool,
}

/// Decode `data` and run it: the first byte picks the model (even: controller, odd: plant).
/// Panics when an invariant breaks.
pub fn check(data: &[u8]) -> Report {
    let Some((&which, rest)) = data.split_first() else {
        return Report::default();
    };
    if which % 2 == 0 {
        run::<ControllerFmu>(rest)
    } else {
        run::<PlantFmu>(rest)
    }
}

fn state_of<M: Model>(c: Fmi2Component) -> Lifecycle {
    // SAFETY: `c` is a live instance made by `abi::instantiate::<M>`.
    unsafe { (*(c as *mut Instance<M>)).lifecycle }
}

fn run<M: Model>(data: &[u8]) -> Report {
    let log = Log::default();
    let f = callbacks(&log);
    let name = CString::new("fuzz").expect("no NUL");
    let guid = CString::new(M::INFO.guid).expect("no NUL");
    // SAFETY: valid NUL-terminated strings and callbacks, alive for the call.
    let c = unsafe {
        abi::instantiate::<M>(
            name.as_ptr(),
            FMI2_CO_SIMULATION,
            guid.as_ptr(),
            std::ptr::null(),
            &f,
            0,
            0,
        )
    };
    assert!(!c.is_null(), "fmi2Instantiate with the right GUID failed");
    let mut bytes = Bytes(data);
    let mut report = Report::default();
    let mut states: Vec<Fmi2FmuState> = Vec::new();
    let mut t = 0.0_f64;
    while report.calls < MAX_CALLS && !bytes.0.is_empty() {
        let before = state_of::<M>(c);
        let logged_before = log.lock().map(|l| l.len()).unwrap_or(0);
        let (call, status) = one_call::<M>(c, &mut bytes, &mut states, &mut t);
        let after = state_of::<M>(c);
        report.calls += 1;
        let context = || format!("{call:?} in {before:?} gave {status:?}, now {after:?}");
        assert_ne!(
            status,
            Fmi2Status::Fatal,
            "a panic was caught: {}",
            context()
        );
        assert_ne!(after, Lifecycle::Fatal, "{}", context());
        match spec_allows(call, before) {
            Some(false) => {
                assert_eq!(status, Fmi2Status::Error, "a forbidden call: {}", context());
                assert_eq!(
                    after,
                    before,
                    "a refused call changed the state: {}",
                    context()
                );
            }
            Some(true) | None => match status {
                Fmi2Status::Ok | Fmi2Status::Warning => {
                    report.ok += 1;
                    if let Some(target) = spec_target(call, before) {
                        assert_eq!(after, target, "{}", context());
                    }
                }
                Fmi2Status::Error => {
                    assert!(
                        after == before || after == Lifecycle::Error,
                        "{}",
                        context()
                    );
                }
                Fmi2Status::Discard => {
                    assert_eq!(call, Call::DoStep, "{}", context());
                    assert_eq!(after, Lifecycle::StepFailed, "{}", context());
                    report.discards += 1;
                }
                other => panic!("unexpected status {other:?}: {}", context()),
            },
        }
        if matches!(status, Fmi2Status::Error | Fmi2Status::Discard) {
            report.errors += usize::from(status == Fmi2Status::Error);
            let l = log.lock().expect("log lock");
            let new = &l[logged_before.min(l.len())..];
            assert!(
                new.iter()
                    .any(|(s, m)| *s == status && m.starts_with("fmi2") && m.len() > 12),
                "{status:?} without a logged message naming the function: {}: {new:?}",
                context()
            );
        }
        report.stepped |= after == Lifecycle::StepComplete;
    }
    for mut s in states {
        // SAFETY: each state came from fmi2GetFMUstate / fmi2DeSerializeFMUstate on `c`.
        unsafe { abi::free_fmu_state::<M>(c, &mut s) };
    }
    // SAFETY: `c` is live and not used afterwards.
    unsafe { abi::free_instance::<M>(c) };
    report
}

/// Decode and make one call; returns which and its status.
fn one_call<M: Model>(
    c: Fmi2Component,
    b: &mut Bytes<'_>,
    states: &mut Vec<Fmi2FmuState>,
    t: &mut f64,
) -> (Call, Fmi2Status) {
    let vars = <M as VariableTable>::variables();
    let op = b.next() % 14;
    // SAFETY (for every call below): `c` is a live instance of `M`; every pointer passed
    // points to as many valid elements as the count says, alive for the call.
    unsafe {
        match op {
            0 => {
                *t = b.pick(&[0.0, 1.0, -1.0, f64::NAN]);
                let stop = b.pick(&[50.0, 0.0, -1.0, f64::INFINITY, 1e300]);
                let st = abi::setup_experiment::<M>(c, 0, 0.0, *t, b.next() as i32 % 2, stop);
                (Call::SetupExperiment, st)
            }
            1 => (
                Call::EnterInitializationMode,
                abi::enter_initialization_mode::<M>(c),
            ),
            2 => (
                Call::ExitInitializationMode,
                abi::exit_initialization_mode::<M>(c),
            ),
            3 => {
                let h = b.pick(&STEPS);
                let current = if b.next() % 8 == 0 { *t + 1.0 } else { *t };
                let st = abi::do_step::<M>(c, current, h, FMI2_TRUE);
                if st == Fmi2Status::Ok {
                    *t += h;
                }
                (Call::DoStep, st)
            }
            4 => (Call::Terminate, abi::terminate::<M>(c)),
            5 => {
                let st = abi::reset::<M>(c);
                if st == Fmi2Status::Ok {
                    *t = 0.0;
                }
                (Call::Reset, st)
            }
            6 | 7 => {
                let n = (b.next() % 4) as usize;
                let vr: Vec<u32> = (0..n)
                    .map(|_| (b.next() as usize % (vars.len() + 3)) as u32)
                    .collect();
                let ty = match vr.first().and_then(|&r| vars.get(r as usize)) {
                    Some(v) if b.next() % 8 != 0 => v.var_type(),
                    _ => b.pick(&[
                        VarType::Real,
                        VarType::Integer,
                        VarType::Boolean,
                        VarType::String,
                    ]),
                };
                let call = if op == 6 { Call::Get } else { Call::Set };
                (call, values::<M>(c, b, op == 6, ty, &vr))
            }
            8 => {
                let mut s: Fmi2FmuState = std::ptr::null_mut();
                let st = abi::get_fmu_state::<M>(c, &mut s);
                if !s.is_null() {
                    states.push(s);
                }
                (Call::GetFmuState, st)
            }
            9 => match states.get(b.next() as usize % states.len().max(1)) {
                Some(&s) => (Call::SetFmuState, abi::set_fmu_state::<M>(c, s)),
                None => (
                    Call::SetFmuState,
                    abi::set_fmu_state::<M>(c, std::ptr::null_mut()),
                ),
            },
            10 => {
                if states.is_empty() {
                    let mut null: Fmi2FmuState = std::ptr::null_mut();
                    return (Call::FreeFmuState, abi::free_fmu_state::<M>(c, &mut null));
                }
                let i = b.next() as usize % states.len();
                let mut s = states.swap_remove(i);
                (Call::FreeFmuState, abi::free_fmu_state::<M>(c, &mut s))
            }
            11 => (
                Call::SerializeRoundTrip,
                serialize_round_trip::<M>(c, b, states),
            ),
            12 => {
                let kind = b.pick(&[
                    FMI2_DO_STEP_STATUS,
                    FMI2_PENDING_STATUS,
                    FMI2_LAST_SUCCESSFUL_TIME,
                    FMI2_TERMINATED,
                    17,
                ]);
                let st = if b.next() % 2 == 0 {
                    let mut v = 0.0;
                    abi::get_real_status::<M>(c, kind, &mut v)
                } else {
                    let mut v = 0;
                    abi::get_boolean_status::<M>(c, kind, &mut v)
                };
                (Call::GetStatus, st)
            }
            _ => {
                let on = b.next() as i32 % 2;
                (
                    Call::SetDebugLogging,
                    abi::set_debug_logging::<M>(c, on, 0, std::ptr::null()),
                )
            }
        }
    }
}

/// A get or set of `vr` as type `ty`; checks that an OK real get is finite.
///
/// # Safety
/// `c` is a live instance of `M`.
unsafe fn values<M: Model>(
    c: Fmi2Component,
    b: &mut Bytes<'_>,
    get: bool,
    ty: VarType,
    vr: &[u32],
) -> Fmi2Status {
    let n = vr.len();
    // SAFETY (for the calls below): `vr` and each value buffer hold `n` elements.
    unsafe {
        match (get, ty) {
            (true, VarType::Real) => {
                let mut v = vec![0.0; n];
                let st = abi::get_real::<M>(c, vr.as_ptr(), n, v.as_mut_ptr());
                if st == Fmi2Status::Ok {
                    assert!(
                        v.iter().all(|x| x.is_finite()),
                        "fmi2GetReal returned fmi2OK with {v:?} for {vr:?}"
                    );
                }
                st
            }
            (true, VarType::Integer) => {
                let mut v = vec![0; n];
                abi::get_integer::<M>(c, vr.as_ptr(), n, v.as_mut_ptr())
            }
            (true, VarType::Boolean) => {
                let mut v = vec![0; n];
                abi::get_boolean::<M>(c, vr.as_ptr(), n, v.as_mut_ptr())
            }
            (true, VarType::String) => {
                let mut v = vec![std::ptr::null(); n];
                abi::get_string::<M>(c, vr.as_ptr(), n, v.as_mut_ptr())
            }
            (false, VarType::Real) => {
                let v: Vec<f64> = (0..n).map(|_| b.pick(&REALS)).collect();
                abi::set_real::<M>(c, vr.as_ptr(), n, v.as_ptr())
            }
            (false, VarType::Integer) => {
                let v: Vec<i32> = (0..n).map(|_| b.pick(&INTEGERS)).collect();
                abi::set_integer::<M>(c, vr.as_ptr(), n, v.as_ptr())
            }
            (false, VarType::Boolean) => {
                let v: Vec<i32> = (0..n).map(|_| b.pick(&[0, 1, 2, -1])).collect();
                abi::set_boolean::<M>(c, vr.as_ptr(), n, v.as_ptr())
            }
            (false, VarType::String) => {
                let s: Vec<CString> = (0..n)
                    .map(|_| CString::new(b.pick(&STRINGS)).expect("no NUL"))
                    .collect();
                let p: Vec<Fmi2String> = s.iter().map(|s| s.as_ptr()).collect();
                abi::set_string::<M>(c, vr.as_ptr(), n, p.as_ptr())
            }
        }
    }
}

/// Serialize a kept state (or a fresh one) into a buffer, possibly damaged or cut, and
/// deserialize it into a new state. Returns the status of the last call made.
///
/// # Safety
/// `c` is a live instance of `M`; `states` hold its states.
unsafe fn serialize_round_trip<M: Model>(
    c: Fmi2Component,
    b: &mut Bytes<'_>,
    states: &mut Vec<Fmi2FmuState>,
) -> Fmi2Status {
    // SAFETY: `c` is live; the size and buffers are valid for the calls.
    unsafe {
        let Some(&s) = states.last() else {
            let mut s: Fmi2FmuState = std::ptr::null_mut();
            let st = abi::get_fmu_state::<M>(c, &mut s);
            if !s.is_null() {
                states.push(s);
            }
            return st;
        };
        let mut size = 0usize;
        let st = abi::serialized_fmu_state_size::<M>(c, s, &mut size);
        if st != Fmi2Status::Ok {
            return st;
        }
        let mut buf = vec![0 as Fmi2Byte; size];
        let st = abi::serialize_fmu_state::<M>(c, s, buf.as_mut_ptr(), size);
        if st != Fmi2Status::Ok {
            return st;
        }
        let damage = b.next();
        let len = match damage % 4 {
            0 => size,
            1 if size > 0 => {
                let i = b.next() as usize % size;
                buf[i] = (buf[i] as u8).wrapping_add(1 + b.next() % 255) as Fmi2Byte;
                size
            }
            2 => size / 2,
            _ => size,
        };
        let mut out: Fmi2FmuState = std::ptr::null_mut();
        let st = abi::deserialize_fmu_state::<M>(c, buf.as_ptr(), len, &mut out);
        if !out.is_null() {
            states.push(out);
        }
        st
    }
}

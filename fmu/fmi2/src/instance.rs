//! One FMU instance: the model, its life-cycle state, its logger and the buffers it owns
//! (strings returned by `fmi2GetString`). Every instance is a separate heap object; nothing is
//! shared between instances, so any number may live in one process and be called from any
//! thread (one thread at a time per instance, as FMI requires).

use crate::error::ModelError;
use crate::lifecycle::{Lifecycle, Mask};
use crate::logger::Logger;
use crate::model::Model;
use crate::snapshot::{Snapshot, Value};
use crate::types::Fmi2Status;
use crate::variable::{Access, Causality, VarType, Variability, Variable};
use std::ffi::CString;
use std::path::PathBuf;

/// How a call failed.
#[derive(Debug, Clone, PartialEq)]
pub enum Failure {
    /// `fmi2Error`; the instance enters the error state (recover with `fmi2Reset` or
    /// `fmi2SetFMUstate`).
    Error(String),
    /// `fmi2Error`, but nothing was changed: the instance stays in its state (unsupported
    /// functions, rejected serialized states).
    Rejected(String),
    /// `fmi2Discard` from `fmi2DoStep`: the model diverged and kept its last finite state; the
    /// instance enters `stepFailed` and asks the master to terminate.
    Discard(String),
}

impl Failure {
    /// The failure a model error causes: [`Failure::Discard`] for a divergence in
    /// `fmi2DoStep` (`step`), [`Failure::Error`] otherwise.
    pub fn from_model(e: &ModelError, step: bool) -> Self {
        let text = crate::error::message(e);
        if step && e.step_status() == Fmi2Status::Discard {
            Self::Discard(text)
        } else {
            Self::Error(text)
        }
    }
}

impl From<ModelError> for Failure {
    fn from(e: ModelError) -> Self {
        Self::from_model(&e, false)
    }
}

/// Result of an API call body.
pub type CallResult = Result<Fmi2Status, Failure>;

/// An instance of model `M`.
pub struct Instance<M: Model> {
    /// The model.
    pub model: M,
    /// Life-cycle state.
    pub lifecycle: Lifecycle,
    /// The importer's logger.
    pub logger: Logger,
    /// Resource directory from `fmuResourceLocation`, if it was a local file URI.
    pub resource_dir: Option<PathBuf>,
    /// Strings returned by the last `fmi2GetString` (valid until the next call).
    pub strings: Vec<CString>,
    /// Start time from `fmi2SetupExperiment`, s.
    pub start_time: f64,
    /// End time of the last successful step, s.
    pub last_successful_time: f64,
    /// Why the slave asked to terminate (a step returned `fmi2Discard`), for
    /// `fmi2GetBooleanStatus(fmi2Terminated)`.
    pub terminated_because: Option<String>,
}

impl<M: Model> Instance<M> {
    /// A fresh instance.
    pub fn new(logger: Logger, resource_dir: Option<PathBuf>) -> Self {
        Self {
            model: M::new(),
            lifecycle: Lifecycle::Instantiated,
            logger,
            resource_dir,
            strings: Vec::new(),
            start_time: 0.0,
            last_successful_time: 0.0,
            terminated_because: None,
        }
    }

    /// Check that a function whose allowed states are `allowed` may be called now.
    #[inline]
    pub fn check_state(&self, allowed: Mask) -> Result<(), Failure> {
        if self.lifecycle.permits(allowed) {
            Ok(())
        } else {
            Err(self.not_allowed(allowed))
        }
    }

    #[cold]
    #[inline(never)]
    fn not_allowed(&self, allowed: Mask) -> Failure {
        Failure::Rejected(format!(
            "not allowed in state {}; allowed in: {}",
            self.lifecycle.name(),
            allowed.names()
        ))
    }

    /// `fmi2Reset`: every variable back to its start value, life cycle to `instantiated`.
    pub fn reset(&mut self) {
        self.model = M::new();
        self.lifecycle = Lifecycle::Instantiated;
        self.strings.clear();
        self.start_time = 0.0;
        self.last_successful_time = 0.0;
        self.terminated_because = None;
    }

    /// The variable with value reference `vr` and type `ty`.
    #[inline]
    pub fn variable(vr: u32, ty: VarType) -> Result<&'static Variable<M>, Failure> {
        Self::variable_of(vr, ty, M::variables().get(vr as usize))
    }

    /// [`Instance::variable`] for an already looked-up table entry `found` (the entry at `vr`,
    /// if any).
    #[inline]
    pub fn variable_of(
        vr: u32,
        ty: VarType,
        found: Option<&'static Variable<M>>,
    ) -> Result<&'static Variable<M>, Failure> {
        match found {
            Some(var) if var.var_type() == ty => Ok(var),
            found => Err(wrong_variable(vr, ty, found)),
        }
    }

    /// Whether `var` may be set in the current state; the message names it otherwise.
    #[inline]
    pub fn check_settable(&self, var: &Variable<M>, vr: u32) -> Result<(), Failure> {
        let settable = match var.causality {
            Causality::Input => true,
            Causality::Parameter => {
                var.variability != Variability::Fixed
                    || matches!(
                        self.lifecycle,
                        Lifecycle::Instantiated | Lifecycle::InitializationMode
                    )
            }
            _ => false,
        };
        if settable {
            Ok(())
        } else {
            Err(self.not_settable(var, vr))
        }
    }

    #[cold]
    fn not_settable(&self, var: &Variable<M>, vr: u32) -> Failure {
        let who = format!("`{}` (value reference {vr})", var.name);
        match var.causality {
            Causality::Output => Failure::Error(format!("{who} is an output and cannot be set")),
            Causality::CalculatedParameter => {
                Failure::Error(format!("{who} is a calculated parameter and cannot be set"))
            }
            Causality::Local => Failure::Error(format!("{who} is a local variable and cannot be set")),
            _ => Failure::Error(format!(
                "{who} is a fixed parameter: set it before fmi2ExitInitializationMode (state is {})",
                self.lifecycle.name()
            )),
        }
    }

    /// The values of every settable variable, in table order.
    pub fn settable_values(&mut self) -> Result<Vec<Value>, ModelError> {
        let mut out = Vec::new();
        for (vr, var) in M::variables().iter().enumerate() {
            let vr = vr as u32;
            let m = &mut self.model;
            let v = match &var.access {
                Access::Real {
                    set: Some(_), get, ..
                } => Value::Real(get(m, vr)?),
                Access::Integer {
                    set: Some(_), get, ..
                } => Value::Integer(get(m, vr)?),
                Access::Boolean {
                    set: Some(_), get, ..
                } => Value::Boolean(get(m, vr)?),
                Access::String {
                    set: Some(_), get, ..
                } => Value::String(get(m, vr)?),
                _ => continue,
            };
            out.push(v);
        }
        Ok(out)
    }

    /// A complete snapshot.
    pub fn snapshot(&mut self) -> Result<Snapshot<M::State>, ModelError> {
        Ok(Snapshot {
            lifecycle: self.lifecycle,
            values: self.settable_values()?,
            last_successful_time: self.last_successful_time,
            model: self.model.save(),
        })
    }

    /// Restore a snapshot (checked against the variable table first; nothing changes if it
    /// does not fit).
    pub fn restore(&mut self, snap: &Snapshot<M::State>) -> Result<(), ModelError> {
        let settable: Vec<(u32, &Variable<M>)> = M::variables()
            .iter()
            .enumerate()
            .map(|(i, v)| (i as u32, v))
            .filter(|(_, v)| {
                matches!(
                    v.access,
                    Access::Real { set: Some(_), .. }
                        | Access::Integer { set: Some(_), .. }
                        | Access::Boolean { set: Some(_), .. }
                        | Access::String { set: Some(_), .. }
                )
            })
            .collect();
        if settable.len() != snap.values.len() {
            return Err(ModelError::State {
                reason: format!(
                    "it holds {} variable values, this FMU has {} settable variables",
                    snap.values.len(),
                    settable.len()
                ),
            });
        }
        for ((_, var), value) in settable.iter().zip(&snap.values) {
            let fits = matches!(
                (&var.access, value),
                (Access::Real { .. }, Value::Real(_))
                    | (Access::Integer { .. }, Value::Integer(_))
                    | (Access::Boolean { .. }, Value::Boolean(_))
                    | (Access::String { .. }, Value::String(_))
            );
            if !fits {
                return Err(ModelError::State {
                    reason: format!("it has a {value:?} for `{}`", var.name),
                });
            }
        }
        let mut model = M::new();
        for ((vr, var), value) in settable.iter().zip(&snap.values) {
            let vr = *vr;
            match (&var.access, value) {
                (Access::Real { set: Some(f), .. }, Value::Real(v)) => f(&mut model, vr, *v),
                (Access::Integer { set: Some(f), .. }, Value::Integer(v)) => f(&mut model, vr, *v),
                (Access::Boolean { set: Some(f), .. }, Value::Boolean(v)) => f(&mut model, vr, *v),
                (Access::String { set: Some(f), .. }, Value::String(v)) => f(&mut model, vr, v),
                _ => {}
            }
        }
        model.restore(&snap.model)?;
        self.model = model;
        self.lifecycle = snap.lifecycle;
        self.last_successful_time = snap.last_successful_time;
        self.terminated_because = (snap.lifecycle == Lifecycle::StepFailed)
            .then(|| "restored a state saved after a step returned fmi2Discard".to_string());
        Ok(())
    }
}

#[cold]
fn wrong_variable<M>(vr: u32, ty: VarType, found: Option<&Variable<M>>) -> Failure {
    match found {
        None => Failure::Error(format!("unknown value reference {vr}")),
        Some(var) => Failure::Error(format!(
            "value reference {vr} is `{}`, a {}, not a {}",
            var.name,
            var.var_type().xml(),
            ty.xml()
        )),
    }
}

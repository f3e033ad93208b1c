//! An imported FMU as one side of the loop: [`PreparedFmu`] opens and wires it (every wiring
//! problem in one error, before anything runs), [`FmuController`] and [`FmuPlant`] run one
//! instance each with the calls of MODEL.md §7 (measure → set → read → step). The same types
//! serve `amsim simulate` (in process) and the `amsim run` nodes.

use crate::error::PrepareError;
use crate::signals::{self as sig, ctl, plt};
use amsim_controller::closed_loop::{ControllerOutput, Truth};
use amsim_controller::signals::{Command, Estimates, Measurement, ReferenceSample};
use amsim_controller::Scenario;
use amsim_fmu_import::wiring::{self, Request, Wiring};
use amsim_fmu_import::{Fmu, ImportError, Instance};
use amsim_plant::State;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Which side of the loop an FMU takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Observer and control law (steps 2–3).
    Controller,
    /// The plant (steps 1 and 4).
    Plant,
}

impl Role {
    /// `controller` or `plant`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Controller => "controller",
            Self::Plant => "plant",
        }
    }
}

/// What the user asked for one FMU (also carried to a node in the run spec).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FmuSpec {
    /// The `.fmu` file.
    pub path: PathBuf,
    /// `--map FMU_NAME=COLUMN`.
    pub maps: Vec<(String, String)>,
    /// `--fmu-param NAME=VALUE`.
    pub params: Vec<(String, String)>,
}

/// An FMU opened and wired for one role.
#[derive(Debug)]
pub struct PreparedFmu {
    /// The unpacked, loaded FMU.
    pub fmu: Arc<Fmu>,
    /// Its connections.
    pub wiring: Wiring,
    /// Its role.
    pub role: Role,
    /// The sample period it is stepped with, s.
    pub h: f64,
}

/// The scenario's values as `dotted.key = text` (scalars only), for an FMU's parameters of
/// the same names.
fn scenario_values(sc: &Scenario) -> Vec<(String, String)> {
    fn walk(prefix: &str, v: &toml::Value, out: &mut Vec<(String, String)>) {
        let text = match v {
            toml::Value::Table(t) => {
                for (k, v) in t {
                    let key = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(&key, v, out);
                }
                return;
            }
            toml::Value::Float(x) => format!("{x:e}"),
            toml::Value::Integer(i) => i.to_string(),
            toml::Value::Boolean(b) => b.to_string(),
            toml::Value::String(s) => s.clone(),
            _ => return,
        };
        out.push((prefix.to_string(), text));
    }
    let mut out = Vec::new();
    if let Ok(v) = sc.to_toml().parse::<toml::Table>() {
        walk("", &toml::Value::Table(v), &mut out);
    }
    out
}

impl PreparedFmu {
    /// Open the FMU of `spec` and wire it as `role` for scenario `sc`. Its parameters named
    /// like scalar scenario keys (`plant.m`, `cngftsm.position.lambda`, `simulation.h`, …)
    /// take the scenario's values, and a controller FMU's Boolean `external_references` is set
    /// true (it follows the references amsim feeds), unless `--fmu-param` sets them.
    /// Unpacks into the system's temporary directory.
    pub fn prepare(spec: &FmuSpec, role: Role, sc: &Scenario) -> Result<Self, PrepareError> {
        Self::prepare_in(spec, role, sc, &std::env::temp_dir())
    }

    /// [`Self::prepare`], unpacking the FMU into a new directory under `parent` (a node puts it
    /// in its run's scratch directory, which the orchestrator removes even if the node is
    /// killed).
    pub fn prepare_in(
        spec: &FmuSpec,
        role: Role,
        sc: &Scenario,
        parent: &Path,
    ) -> Result<Self, PrepareError> {
        let fmu = Fmu::open_in(&spec.path, parent)?;
        let h = sc.simulation.h;
        let mut defaults = scenario_values(sc);
        if role == Role::Controller {
            // amsim's master feeds the scenario's references; a controller FMU that can take
            // them from its inputs (amsim's own has this switch) is told to.
            defaults.push(("external_references".into(), "true".into()));
        }
        let (sources, wanted) = match role {
            Role::Controller => (sig::CONTROLLER_SOURCES, sig::CONTROLLER_WANTED),
            Role::Plant => (sig::PLANT_SOURCES, sig::PLANT_WANTED),
        };
        let wiring = wiring::wire(
            fmu.description(),
            &Request {
                sources,
                wanted,
                maps: &spec.maps,
                params: &spec.params,
                defaults: &defaults,
                step: h,
            },
        )
        .map_err(|wiring| PrepareError::Wiring {
            role: role.name(),
            path: spec.path.clone(),
            wiring,
        })?;
        Ok(Self {
            fmu: Arc::new(fmu),
            wiring,
            role,
            h,
        })
    }

    /// The FMU's `modelName`.
    pub fn label(&self) -> &str {
        self.fmu.model_name()
    }

    /// A new instance, parameters set, initialised at t = 0.
    fn instantiate(&self) -> Result<Instance, ImportError> {
        let mut inst = Instance::new(self.fmu.clone(), &format!("amsim_{}", self.role.name()))?;
        for (_, vr, v) in &self.wiring.params {
            inst.set_value(*vr, v)?;
        }
        inst.enter_initialization(0.0)?;
        inst.exit_initialization()?;
        Ok(inst)
    }
}

/// The value references and scratch buffers of one instance's per-sample calls.
#[derive(Debug)]
struct Ports {
    real_in: Vec<u32>,
    real_src: Vec<usize>,
    real_buf: Vec<f64>,
    bool_in: Vec<u32>,
    bool_src: Vec<usize>,
    bool_buf: Vec<bool>,
    /// Whether `bool_buf` holds what the FMU was last set to (Boolean inputs are only set
    /// again when one changes: an FMU keeps an input's value until it is set).
    bool_sent: bool,
    out_vrs: Vec<u32>,
    out_idx: Vec<usize>,
    out_buf: Vec<f64>,
    /// Whether the outputs are the wanted list's first `out_vrs.len()` entries in order (then
    /// they are read straight into place).
    out_in_order: bool,
}

impl Ports {
    fn of(w: &Wiring) -> Self {
        Self {
            real_in: w.real_inputs.iter().map(|c| c.0).collect(),
            real_src: w.real_inputs.iter().map(|c| c.1).collect(),
            real_buf: vec![0.0; w.real_inputs.len()],
            bool_in: w.boolean_inputs.iter().map(|c| c.0).collect(),
            bool_src: w.boolean_inputs.iter().map(|c| c.1).collect(),
            bool_buf: vec![false; w.boolean_inputs.len()],
            bool_sent: false,
            out_vrs: w.outputs.iter().map(|c| c.0).collect(),
            out_idx: w.outputs.iter().map(|c| c.1).collect(),
            out_buf: vec![0.0; w.outputs.len()],
            out_in_order: w.outputs.iter().enumerate().all(|(i, c)| c.1 == i),
        }
    }

    /// Set the inputs from `values` (indexed like the role's sources): every Real input in one
    /// `fmi2SetReal`, the Boolean inputs in one `fmi2SetBoolean` at the first call and
    /// whenever one of them changes.
    fn set(&mut self, inst: &mut Instance, values: &[f64]) -> Result<(), ImportError> {
        for (b, &i) in self.real_buf.iter_mut().zip(&self.real_src) {
            *b = values[i];
        }
        if !self.real_in.is_empty() {
            inst.set_real(&self.real_in, &self.real_buf)?;
        }
        if !self.bool_in.is_empty() {
            let mut changed = !self.bool_sent;
            for (b, &i) in self.bool_buf.iter_mut().zip(&self.bool_src) {
                let v = values[i] != 0.0;
                changed |= *b != v;
                *b = v;
            }
            if changed {
                self.bool_sent = false;
                inst.set_boolean(&self.bool_in, &self.bool_buf)?;
                self.bool_sent = true;
            }
        }
        Ok(())
    }

    /// Read the outputs into `into` (indexed like the role's wanted list; absent ones stay).
    fn get(&mut self, inst: &mut Instance, into: &mut [f64]) -> Result<(), ImportError> {
        let n = self.out_vrs.len();
        if n > 0 && self.out_in_order && n <= into.len() {
            // A failed call stops the run: what it left in `into` is never used.
            return inst.get_real(&self.out_vrs, &mut into[..n]);
        }
        if !self.out_vrs.is_empty() {
            inst.get_real(&self.out_vrs, &mut self.out_buf)?;
        }
        for (&v, &i) in self.out_buf.iter().zip(&self.out_idx) {
            into[i] = v;
        }
        Ok(())
    }
}

/// A controller FMU in the loop.
#[derive(Debug)]
pub struct FmuController {
    inst: Instance,
    ports: Ports,
    outputs: Vec<f64>,
    own_estimator: bool,
    /// Whether the FMU gives `F_d` (else the reference's is logged).
    gives_f_d: bool,
}

impl PreparedFmu {
    /// Whether this controller FMU has its own estimator: it has an output wired to one of
    /// the estimate columns `Dhat_x_m … Lhat_psi` (docs/fmu-import.md). Otherwise amsim's
    /// observer runs beside it, its estimates are offered as the FMU's inputs of those names
    /// and logged.
    pub fn has_own_estimator(&self) -> bool {
        self.wiring
            .outputs
            .iter()
            .any(|&(_, i)| (ctl::DHAT..ctl::LHAT + 3).contains(&i))
    }
}

impl FmuController {
    /// An initialised instance of `p` (a controller FMU).
    pub fn new(p: &PreparedFmu) -> Result<Self, ImportError> {
        let ports = Ports::of(&p.wiring);
        Ok(Self {
            inst: p.instantiate()?,
            gives_f_d: ports.out_idx.contains(&ctl::F_D),
            ports,
            // Diagnostics the FMU does not give are NaN in the log.
            outputs: vec![f64::NAN; sig::CONTROLLER_WANTED.len()],
            own_estimator: p.has_own_estimator(),
        })
    }

    /// Whether the FMU gives its own estimates ([`PreparedFmu::has_own_estimator`]).
    pub fn has_own_estimator(&self) -> bool {
        self.own_estimator
    }

    /// Steps 2–3 at a sample: set the measurement, the references and amsim's observer's
    /// `estimates` (NaN when no observer runs: an FMU with its own estimator), read the
    /// command. The output's estimates are the FMU's own if it has an estimator, else
    /// `estimates`.
    pub fn sample(
        &mut self,
        meas: &Measurement,
        reference: ReferenceSample,
        estimates: &Estimates,
    ) -> Result<ControllerOutput, ImportError> {
        let values = sig::controller_source_values(meas, &reference, estimates);
        self.ports.set(&mut self.inst, &values)?;
        self.ports.get(&mut self.inst, &mut self.outputs)?;
        let o = &self.outputs;
        let a3 = |i: usize| [o[i], o[i + 1], o[i + 2]];
        let mut reference = reference;
        if self.gives_f_d {
            reference.force = o[ctl::F_D];
        }
        Ok(ControllerOutput {
            reference,
            estimates: if self.own_estimator {
                Estimates {
                    d_m: a3(ctl::DHAT),
                    l: a3(ctl::LHAT),
                }
            } else {
                *estimates
            },
            command: Command {
                u: [o[ctl::U], o[ctl::U + 1], o[ctl::U + 2], o[ctl::U + 3]],
                virt: a3(ctl::VIRT),
            },
            diagnostics: amsim_controller::signals::LawDiagnostics {
                phi_d: o[ctl::PHI_D],
                theta_d: o[ctl::THETA_D],
                s: std::array::from_fn(|i| o[ctl::S + i]),
            },
        })
    }

    /// Step 4 for the controller: `fmi2DoStep(t, h)` commits the sample.
    pub fn commit(&mut self, t: f64, h: f64) -> Result<(), ImportError> {
        self.inst.do_step(t, h)
    }

    /// Advance the FMU over samples `from_k .. to_k` that it is not given (a realtime node
    /// that skipped stale inputs), with its inputs held: one `fmi2DoStep(t_from, n·h)` if it
    /// can handle a variable communication step, else `n` steps of `h`. Nothing if
    /// `to_k <= from_k`.
    pub fn skip(&mut self, from_k: u64, to_k: u64, h: f64) -> Result<(), ImportError> {
        if to_k <= from_k {
            return Ok(());
        }
        if self.inst.fmu().description().co_simulation.variable_step {
            return self
                .inst
                .do_step(from_k as f64 * h, (to_k - from_k) as f64 * h);
        }
        for k in from_k..to_k {
            self.inst.do_step(k as f64 * h, h)?;
        }
        Ok(())
    }
}

/// What a plant FMU reports at a sample.
#[derive(Debug, Clone, Copy)]
pub struct PlantReading {
    /// What the controller sees.
    pub meas: Measurement,
    /// What is logged.
    pub truth: Truth,
    /// The FMU's `F` output, if it has one.
    pub force_f: Option<f64>,
}

/// A plant FMU in the loop.
#[derive(Debug)]
pub struct FmuPlant {
    inst: Instance,
    ports: Ports,
    outputs: Vec<f64>,
}

impl FmuPlant {
    /// An initialised instance of `p` (a plant FMU).
    pub fn new(p: &PreparedFmu) -> Result<Self, ImportError> {
        Ok(Self {
            inst: p.instantiate()?,
            ports: Ports::of(&p.wiring),
            outputs: vec![f64::NAN; sig::PLANT_WANTED.len()],
        })
    }

    /// Step 1 at time `t`: read the plant's outputs.
    pub fn read(&mut self, t: f64) -> Result<PlantReading, ImportError> {
        self.ports.get(&mut self.inst, &mut self.outputs)?;
        let o = &self.outputs;
        let has = |i: usize| self.ports.out_idx.contains(&i);
        let or0 = |i: usize| if has(i) { o[i] } else { 0.0 };
        let state = State(std::array::from_fn(|i| o[plt::STATE + i]));
        let measured = or0(plt::F_MEAS);
        Ok(PlantReading {
            meas: Measurement {
                t,
                state,
                force: measured,
            },
            truth: Truth {
                state,
                d_m: [o[plt::D_M], o[plt::D_M + 1], o[plt::D_M + 2]],
                l: [o[plt::L], o[plt::L + 1], o[plt::L + 2]],
                contact: or0(plt::F_CONTACT),
                measured,
            },
            force_f: has(plt::F).then(|| o[plt::F]),
        })
    }

    /// Step 4: set the command and `fmi2DoStep(t, h)`.
    pub fn advance(&mut self, t: f64, h: f64, cmd: &Command) -> Result<(), ImportError> {
        let values = sig::plant_source_values(cmd);
        self.ports.set(&mut self.inst, &values)?;
        self.inst.do_step(t, h)
    }
}

//! What a run is: mode, timing, CPU placement — the specification the orchestrator
//! writes to `spec.json` and every node reads.

use crate::domain::Domain;
use crate::error::{IpcError, Result};
use crate::role::Role;
use amsim_controller::{ControllerKind, Scenario};
use amsim_fmu_cosim::FmuSpec;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// How the loop is paced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// As fast as possible; each sample waits for its predecessor; bit-identical to the
    /// in-process loop.
    Lockstep,
    /// The plant is the clock (absolute deadlines); late commands are not waited for.
    Realtime,
}

impl Mode {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Lockstep => "lockstep",
            Mode::Realtime => "realtime",
        }
    }
}

/// Realtime pacing and watchdog times, ns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Timing {
    /// Wall-clock period of one sample in realtime mode, ns (default 1 ms = 1 kHz).
    pub period_ns: u64,
    /// How long after a sample's release the plant waits for its command, ns
    /// (default half a period).
    pub deadline_ns: u64,
    /// Silence after which a node declares its upstream dead, ns (1 s lockstep, 100 ms
    /// realtime by default).
    pub watchdog_ns: u64,
}

impl Timing {
    /// The defaults of `mode`.
    pub fn default_for(mode: Mode) -> Self {
        Self {
            period_ns: 1_000_000,
            deadline_ns: 500_000,
            watchdog_ns: match mode {
                Mode::Lockstep => 1_000_000_000,
                Mode::Realtime => 100_000_000,
            },
        }
    }
}

/// What the plant does with a command outside the [`Envelope`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CommandPolicy {
    /// End the run at the first bad command (exit 1, naming the sending node and the sample).
    #[default]
    Stop,
    /// Clamp each input to its limit, apply it and count it (`run.json`: `plant.commands_clamped`).
    /// A non-finite command cannot be clamped: it always stops the run.
    Clamp,
}

impl CommandPolicy {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            CommandPolicy::Stop => "stop",
            CommandPolicy::Clamp => "clamp",
        }
    }
}

/// The commands the plant node accepts (docs/ipc-protocol.md, "Command envelope"): every input
/// finite, |U1| ≤ `max_thrust`, |U2|, |U3|, |U4| ≤ `max_torque` (the torque inputs of MODEL.md
/// §1, whose torques are l·U).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Envelope {
    /// Largest |U1|, N.
    pub max_thrust: f64,
    /// Largest |U2|, |U3|, |U4|, N.
    pub max_torque: f64,
    /// What to do with a command outside.
    pub policy: CommandPolicy,
}

/// The default limit of |U1| in multiples of the scenario's hover thrust m·g. The paper and
/// wall runs of all five laws reach at most 7.5 m g in lockstep, but a realtime run on a loaded
/// machine (commands held over missed deadlines) reached 1 420 m g within 0.1 s: the default
/// refuses only what no law sends (docs/ipc-protocol.md, "Command envelope").
pub const THRUST_HOVER_MULTIPLE: f64 = 1_000_000.0;

/// The default limit of |U2|, |U3|, |U4| in multiples of m·g. The paper runs reach up to
/// 902 m g (GFTSM's U2; the torque inputs are the torques divided by the arm l, MODEL.md
/// §1 and eq. 25 in §5), and more in a realtime run that misses deadlines. A command no
/// plausible law sends (10¹² N) is still refused.
pub const TORQUE_HOVER_MULTIPLE: f64 = 100_000_000.0;

impl Envelope {
    /// The default envelope of `scenario` ([`THRUST_HOVER_MULTIPLE`] and
    /// [`TORQUE_HOVER_MULTIPLE`] × the nominal m g, policy stop). With the rotor model on
    /// (`actuators.enabled`) the rotors bound what reaches the plant (each within
    /// `[thrust_min, thrust_max]`), and a law winding up against them commands far more
    /// (U1 ≈ 10¹⁶ m g within 3 s): the default then checks finiteness only (limits `f64::MAX`).
    pub fn default_for(scenario: &Scenario) -> Self {
        let hover = scenario.plant.m * scenario.plant.g;
        let (max_thrust, max_torque) = if scenario.actuators.enabled {
            (f64::MAX, f64::MAX)
        } else {
            (THRUST_HOVER_MULTIPLE * hover, TORQUE_HOVER_MULTIPLE * hover)
        };
        Self {
            max_thrust,
            max_torque,
            policy: CommandPolicy::Stop,
        }
    }

    /// The limit of input `i` (0 = U1).
    pub fn limit(&self, i: usize) -> f64 {
        if i == 0 {
            self.max_thrust
        } else {
            self.max_torque
        }
    }

    /// The first input of `u` outside the envelope, if any: `(index, value)`.
    pub fn violation(&self, u: &[f64; 4]) -> Option<(usize, f64)> {
        u.iter()
            .enumerate()
            .find(|&(i, v)| !v.is_finite() || v.abs() > self.limit(i))
            .map(|(i, &v)| (i, v))
    }

    /// `u` with each input clamped to its limit (finite inputs only).
    pub fn clamp(&self, u: [f64; 4]) -> [f64; 4] {
        std::array::from_fn(|i| u[i].clamp(-self.limit(i), self.limit(i)))
    }
}

/// Per-role CPU placement and scheduling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Placement {
    /// CPU of each role (indexed by [`crate::role::Role::index`]), `None` = let the scheduler decide.
    pub cpu: [Option<usize>; 3],
    /// SCHED_FIFO priority for the nodes, if requested.
    pub fifo: Option<i32>,
}

/// Imported FMUs that nodes run in place of amsim's law or plant (docs/fmu-import.md, "As a
/// node"): the path, `--map` and `--fmu-param` of each, as the user gave them.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct NodeFmus {
    /// The controller node runs this FMU instead of the law.
    pub controller: Option<FmuSpec>,
    /// The plant node runs this FMU instead of amsim's plant.
    pub plant: Option<FmuSpec>,
    /// The name of the run's CSV (without `.csv`) when a controller FMU is the law: its
    /// file-safe `modelName` (`--recover` names the recovered CSV with it).
    #[serde(default)]
    pub csv_name: Option<String>,
}

impl NodeFmus {
    /// The FMU of `role`'s node, if it runs one (the observer never does).
    pub fn of(&self, role: Role) -> Option<&FmuSpec> {
        match role {
            Role::Controller => self.controller.as_ref(),
            Role::Plant => self.plant.as_ref(),
            Role::Observer => None,
        }
    }
}

/// Everything a node needs to know about its run (written by the orchestrator as JSON).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunSpec {
    /// The iceoryx2 domain of the run.
    pub domain: Domain,
    /// Pacing mode.
    pub mode: Mode,
    /// The control law.
    pub controller: ControllerKind,
    /// Timing.
    pub timing: Timing,
    /// CPU placement.
    pub placement: Placement,
    /// The scenario, as complete TOML (parsed back by each node).
    pub scenario_toml: String,
    /// Where the plant writes its binary log.
    pub log_path: PathBuf,
    /// Where the plant writes its timing report (JSON).
    pub report_path: PathBuf,
    /// The commands the plant accepts (absent in specs of older runs: the default of the
    /// scenario is then used).
    #[serde(default)]
    pub envelope: Option<Envelope>,
    /// Imported FMUs run by the nodes (none in specs of older runs).
    #[serde(default)]
    pub fmus: NodeFmus,
}

impl RunSpec {
    /// The scenario of the run. Fails if it does not parse.
    pub fn scenario(&self) -> Result<Scenario> {
        Scenario::parse(&self.scenario_toml, "<run spec>", &[])
            .map_err(|source| IpcError::Scenario { source })
    }

    /// Read a spec written by [`RunSpec::write`].
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| IpcError::io(format!("reading {}", path.display()), e))?;
        serde_json::from_str(&text).map_err(|e| IpcError::json(format!("{}", path.display()), e))
    }

    /// The run's scratch directory (where the log is; removed by the orchestrator at the end,
    /// whatever happened to the nodes): a node unpacks its FMU here.
    pub fn scratch_dir(&self) -> &Path {
        self.log_path.parent().unwrap_or(Path::new("."))
    }

    /// Where `role`'s node writes why it failed, for the orchestrator's report (an FMU call
    /// that failed, crashed or blocked).
    pub fn failure_path(&self, role: Role) -> PathBuf {
        failure_file(self.scratch_dir(), role)
    }

    /// Write as JSON to `path`.
    pub fn write(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| IpcError::json("serializing the run spec", e))?;
        std::fs::write(path, text)
            .map_err(|e| IpcError::io(format!("writing {}", path.display()), e))
    }
}

/// The failure file of `role`'s node in the scratch directory `dir` ([`RunSpec::failure_path`]).
pub fn failure_file(dir: &Path, role: Role) -> PathBuf {
    dir.join(format!("{}-failure.txt", role.name()))
}

/// `scenario` as the TOML of [`RunSpec::scenario_toml`], checked to read back to the same
/// scenario (every node parses it).
pub fn scenario_toml(scenario: &Scenario) -> Result<String> {
    let text = scenario.to_toml();
    let reparsed = Scenario::parse(&text, "<run spec>", &[])
        .map_err(|e| IpcError::Spec(format!("the scenario does not survive TOML: {e}")))?;
    if &reparsed != scenario {
        return Err(IpcError::Spec(
            "the scenario changes when written as TOML and read back".into(),
        ));
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_envelope_names_the_first_input_outside_and_clamps_to_the_limits() {
        let e = Envelope {
            max_thrust: 100.0,
            max_torque: 10.0,
            policy: CommandPolicy::Clamp,
        };
        assert_eq!(e.violation(&[99.0, -10.0, 10.0, 0.0]), None);
        assert_eq!(e.violation(&[101.0, 0.0, 0.0, 0.0]), Some((0, 101.0)));
        assert_eq!(e.violation(&[1.0, 0.0, -10.5, 0.0]), Some((2, -10.5)));
        let nan = e
            .violation(&[1.0, 0.0, 0.0, f64::NAN])
            .expect("NaN is outside");
        assert_eq!(nan.0, 3);
        assert_eq!(
            e.violation(&[f64::INFINITY, 0.0, 0.0, 0.0]),
            Some((0, f64::INFINITY))
        );
        assert_eq!(e.clamp([1e12, -30.0, 5.0, 0.0]), [100.0, -10.0, 5.0, 0.0]);
        let d = Envelope::default_for(&Scenario::paper());
        let hover = 1.8 * 9.8;
        assert!((d.max_thrust - 1e6 * hover).abs() < 1e-3, "{d:?}");
        assert!((d.max_torque - 1e8 * hover).abs() < 1e-1, "{d:?}");
        assert_eq!(d.policy, CommandPolicy::Stop);
        let mut rotors = Scenario::paper();
        rotors.actuators.enabled = true;
        let r = Envelope::default_for(&rotors);
        assert_eq!((r.max_thrust, r.max_torque), (f64::MAX, f64::MAX));
        assert_eq!(r.violation(&[1e300, 0.0, 0.0, 0.0]), None);
        assert!(r.violation(&[f64::INFINITY, 0.0, 0.0, 0.0]).is_some());
    }

    #[test]
    fn the_fmus_survive_the_spec_file_and_older_specs_have_none() {
        let spec = RunSpec {
            domain: Domain::unique(),
            mode: Mode::Lockstep,
            controller: ControllerKind::PAPER,
            timing: Timing::default_for(Mode::Lockstep),
            placement: Placement::default(),
            scenario_toml: String::new(),
            log_path: PathBuf::from("/run/x/.amsim-run-a/plant.log"),
            report_path: PathBuf::from("/run/x/.amsim-run-a/plant-report.json"),
            envelope: None,
            fmus: NodeFmus {
                controller: Some(FmuSpec {
                    path: PathBuf::from("/m/pd.fmu"),
                    maps: vec![("u_thrust".into(), "U1".into())],
                    params: vec![("kp".into(), "6".into())],
                }),
                plant: None,
                csv_name: Some("pd".into()),
            },
        };
        let text = serde_json::to_string(&spec).unwrap();
        let back: RunSpec = serde_json::from_str(&text).unwrap();
        assert_eq!(back.fmus, spec.fmus);
        assert_eq!(
            back.fmus.of(Role::Controller),
            spec.fmus.controller.as_ref()
        );
        assert_eq!(back.fmus.of(Role::Observer), None);
        // The node's unpack and failure-file places are the scratch directory of the log.
        assert_eq!(spec.scratch_dir(), Path::new("/run/x/.amsim-run-a"));
        assert_eq!(
            spec.failure_path(Role::Plant),
            PathBuf::from("/run/x/.amsim-run-a/plant-failure.txt")
        );
        // A spec written before FMU nodes existed has no `fmus`: none.
        let mut old: serde_json::Value = serde_json::from_str(&text).unwrap();
        old.as_object_mut().unwrap().remove("fmus");
        let old: RunSpec = serde_json::from_value(old).unwrap();
        assert_eq!(old.fmus, NodeFmus::default());
    }
}

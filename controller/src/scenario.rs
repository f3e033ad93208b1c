//! Scenario files: every parameter, gain, option and disturbance of a run, in TOML.
//!
//! The paper scenario is embedded ([`PAPER_TOML`]) and is the default. A scenario file of one's
//! own only needs the keys it changes. Unknown keys, wrong types and invalid values are
//! rejected with the file name, line and key; `--set key=value` overrides are applied on top and
//! named in their own errors.

use crate::gains::ObserverGains;
use crate::limits;
use crate::metrics::config::MetricsConfig;
use crate::observer;
use crate::options::Options;
use crate::reference::ReferenceConfig;
use amsim_plant::{
    validate, ActuatorConfig, ContactParams, Disturbance, Mismatch, PlantParams, SensorNoise, State,
};
use serde::{Deserialize, Serialize};

/// The embedded paper scenario (MODEL.md §3), with comments.
pub const PAPER_TOML: &str = include_str!("../scenarios/paper.toml");

/// The embedded wall scenario (MODEL.md §11): the paper's flight experiment against a board
/// with a force sensor.
pub const WALL_TOML: &str = include_str!("../scenarios/wall.toml");

/// Names of the embedded scenarios.
pub const EMBEDDED: &[&str] = &["paper", "wall"];

/// The embedded scenario called `name`, as TOML text.
pub fn embedded(name: &str) -> Option<&'static str> {
    match name {
        "paper" => Some(PAPER_TOML),
        "wall" => Some(WALL_TOML),
        _ => None,
    }
}

/// Sampling and integration settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimulationConfig {
    /// Sample period h of the discrete loop, s.
    #[serde(deserialize_with = "validate::positive")]
    pub h: f64,
    /// Duration of the run, s (a whole number of periods).
    #[serde(deserialize_with = "validate::positive")]
    pub duration: f64,
    /// RK4 substeps per sample period.
    #[serde(deserialize_with = "validate::at_least_one")]
    pub substeps: u32,
}

impl Default for SimulationConfig {
    fn default() -> Self {
        Self {
            h: 0.001,
            duration: 50.0,
            substeps: 1,
        }
    }
}

/// The initial plant state.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[allow(missing_docs)]
pub struct InitialState {
    #[serde(deserialize_with = "validate::finite")]
    pub x: f64,
    #[serde(deserialize_with = "validate::finite")]
    pub y: f64,
    #[serde(deserialize_with = "validate::finite")]
    pub z: f64,
    #[serde(deserialize_with = "validate::finite")]
    pub phi: f64,
    #[serde(deserialize_with = "validate::finite")]
    pub theta: f64,
    #[serde(deserialize_with = "validate::finite")]
    pub psi: f64,
    #[serde(deserialize_with = "validate::finite")]
    pub vx: f64,
    #[serde(deserialize_with = "validate::finite")]
    pub vy: f64,
    #[serde(deserialize_with = "validate::finite")]
    pub vz: f64,
    #[serde(deserialize_with = "validate::finite")]
    pub p: f64,
    #[serde(deserialize_with = "validate::finite")]
    pub q: f64,
    #[serde(deserialize_with = "validate::finite")]
    pub r: f64,
}

impl InitialState {
    /// As a plant state.
    pub fn state(&self) -> State {
        State([
            self.x, self.y, self.z, self.phi, self.theta, self.psi, self.vx, self.vy, self.vz,
            self.p, self.q, self.r,
        ])
    }
}

/// Generates [`Scenario`] with one gains section per law of the table that has gains.
macro_rules! define_scenario {
    (() $($name:ident : $V:ident => $law:ty, $label:literal, $descr:literal,
          new($s:ident) $new:expr $(, gains $G:ty)?;)*) => {
        /// A complete scenario.
        #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct Scenario {
            /// Sampling and integration.
            pub simulation: SimulationConfig,
            /// Nominal plant parameters: the controllers' model, and the true plant unless
            /// `[mismatch]` says otherwise.
            pub plant: PlantParams,
            /// Initial state.
            pub initial: InitialState,
            /// References and force sequencing.
            pub reference: ReferenceConfig,
            /// Disturbances per channel.
            pub disturbance: Disturbance,
            /// The contact surface and its force sensor (disabled in the paper scenario).
            pub contact: ContactParams,
            /// Observer gains.
            pub observer: ObserverGains,
            /// Interpretation options.
            pub options: Options,
            $($(
                #[doc = concat!($label, " gains.")]
                pub $name: $G,
            )?)*
            /// Metric settings.
            pub metrics: MetricsConfig,
            /// Sensor noise on the measurement the controller sees (off in the paper).
            pub sensors: SensorNoise,
            /// Rotors: mixer, thrust limits, motor lag (off in the paper).
            pub actuators: ActuatorConfig,
            /// How the true plant differs from `[plant]` (factors 1 in the paper).
            pub mismatch: Mismatch,
        }
    };
}

for_each_law!(define_scenario);

/// Why a scenario was rejected.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file is not valid TOML or a key/value is unknown, mistyped or invalid.
    #[error("{source_name}: {message}")]
    File {
        /// File name (or `<embedded paper>`).
        source_name: String,
        /// The parser's message, with line, column and the offending key.
        message: String,
    },
    /// A `--set key=value` override could not be applied.
    #[error("--set {arg}: {message}")]
    Override {
        /// The override as given.
        arg: String,
        /// What is wrong with it.
        message: String,
    },
    /// A value set by key ([`Scenario::with_values`]) could not be applied.
    #[error("{key}: {message}")]
    Value {
        /// The dotted key.
        key: String,
        /// What is wrong with the value.
        message: String,
    },
    /// Values that are individually valid but inconsistent together.
    #[error("{source_name}: {key}: {message}")]
    Inconsistent {
        /// File name.
        source_name: String,
        /// Dotted key.
        key: &'static str,
        /// What is wrong.
        message: String,
    },
}

impl Scenario {
    /// The paper scenario.
    pub fn paper() -> Self {
        Self::default()
    }

    /// The embedded wall scenario (MODEL.md §11).
    pub fn wall() -> Self {
        Self::parse(WALL_TOML, "wall", &[]).expect("the embedded wall scenario is valid")
    }

    /// The true plant's parameters (`[plant]` with `[mismatch]` applied).
    pub fn true_plant(&self) -> PlantParams {
        self.mismatch.apply(&self.plant)
    }

    /// The true disturbance (`[disturbance]` scaled by `mismatch.disturbance`).
    pub fn true_disturbance(&self) -> Disturbance {
        self.disturbance.scaled(self.mismatch.disturbance)
    }

    /// Number of sample intervals N = duration / h (rows logged: N + 1).
    pub fn intervals(&self) -> u64 {
        (self.simulation.duration / self.simulation.h).round() as u64
    }

    /// Parse scenario text, then apply `key=value` overrides (dotted keys, TOML values;
    /// a value that is not valid TOML is taken as a string).
    pub fn parse(
        text: &str,
        source_name: &str,
        overrides: &[String],
    ) -> Result<Self, ScenarioError> {
        let override_err = |arg: &str, message: &str| ScenarioError::Override {
            arg: crate::echo::cut(arg).into_owned(),
            message: crate::echo::cut_lines(message.trim_end()),
        };
        // The overrides up to the first that is not `key=value`, which fails after them.
        let mut values = Vec::new();
        let mut malformed = None;
        for arg in overrides {
            match parse_override(arg) {
                Ok((key, value)) => values.push((arg.as_str(), key, value)),
                Err(m) => {
                    malformed = Some(override_err(arg, &m));
                    break;
                }
            }
        }
        let scenario =
            Self::with_labelled(text, source_name, values, &|arg, _, m| override_err(arg, m))?;
        if let Some(e) = malformed {
            return Err(e);
        }
        scenario.check(source_name)?;
        Ok(scenario)
    }

    /// Parse scenario text, then set each `(dotted key, value)` in order: typed values, no
    /// text in between, checked as the file's own values and `--set` overrides are (a key that
    /// does not exist, a value of the wrong type or out of range is refused with
    /// [`ScenarioError::Value`] naming the first key that fails), then the cross-field checks.
    pub fn with_values<'a>(
        text: &str,
        source_name: &str,
        values: impl IntoIterator<Item = (&'a str, toml::Value)>,
    ) -> Result<Self, ScenarioError> {
        let values: Vec<_> = values.into_iter().map(|(k, v)| (k, k, v)).collect();
        let scenario = Self::with_labelled(text, source_name, values, &|_, key, m| {
            ScenarioError::Value {
                key: crate::echo::cut(key).into_owned(),
                message: crate::echo::cut_lines(m.trim_end()),
            }
        })?;
        scenario.check(source_name)?;
        Ok(scenario)
    }

    /// The scenario of `text` with each `(label, key, value)` set in order, before the
    /// cross-field checks. A value that cannot be applied fails as `err(label, key, message)`
    /// for the first one that fails, as if each were applied and deserialized in turn (it is
    /// deserialized once when all apply).
    fn with_labelled(
        text: &str,
        source_name: &str,
        values: Vec<(&str, &str, toml::Value)>,
        err: &dyn Fn(&str, &str, &str) -> ScenarioError,
    ) -> Result<Self, ScenarioError> {
        let file_err = |e: toml::de::Error| ScenarioError::File {
            source_name: source_name.to_string(),
            message: crate::echo::cut_lines(e.to_string().trim_end()),
        };
        let scenario: Scenario = toml::from_str(text).map_err(file_err)?;
        if values.is_empty() {
            return Ok(scenario);
        }
        let base: toml::Table = toml::from_str(text).map_err(file_err)?;
        let mut all = base.clone();
        let inserted = values
            .iter()
            .all(|(_, key, value)| insert_value(&mut all, key, value.clone()).is_ok());
        if inserted {
            if let Ok(s) = from_table(all) {
                return Ok(s);
            }
        }
        // One fails: find the first, applying them one by one.
        let mut table = base;
        let mut scenario = scenario;
        for (label, key, value) in &values {
            insert_value(&mut table, key, value.clone()).map_err(|m| err(label, key, &m))?;
            scenario = from_table(table.clone()).map_err(|e| err(label, key, e.message()))?;
        }
        Ok(scenario)
    }

    /// Cross-field checks that a single value cannot express.
    fn check(&self, source_name: &str) -> Result<(), ScenarioError> {
        let sim = &self.simulation;
        let inconsistent = |key, message: String| ScenarioError::Inconsistent {
            source_name: source_name.to_string(),
            key,
            message,
        };
        if !(limits::MIN_H..=limits::MAX_H).contains(&sim.h) {
            return Err(inconsistent(
                "simulation.h",
                format!(
                    "{:?} s is outside the limits {} s ..= {} s (docs/scenarios.md, Limits)",
                    sim.h,
                    limits::MIN_H,
                    limits::MAX_H
                ),
            ));
        }
        if sim.substeps > limits::MAX_SUBSTEPS {
            return Err(inconsistent(
                "simulation.substeps",
                format!(
                    "{} is above the limit of {} RK4 substeps per sample (docs/scenarios.md, \
                     Limits)",
                    sim.substeps,
                    limits::MAX_SUBSTEPS
                ),
            ));
        }
        if sim.h > sim.duration {
            return Err(inconsistent(
                "simulation.h",
                format!(
                    "the sample period {} s is longer than the duration {} s",
                    sim.h, sim.duration
                ),
            ));
        }
        let n = sim.duration / sim.h;
        if (n - n.round()).abs() > 1e-6 * n.max(1.0) {
            return Err(inconsistent(
                "simulation.duration",
                format!(
                    "{} s is not a whole number of sample periods h = {} s",
                    sim.duration, sim.h
                ),
            ));
        }
        if !self.reference.phases_sorted() {
            return Err(inconsistent(
                "reference.phases",
                "phase start times must not decrease".to_string(),
            ));
        }
        let act = &self.actuators;
        if act.thrust_max <= act.thrust_min {
            return Err(inconsistent(
                "actuators.thrust_max",
                format!(
                    "{} N is not above actuators.thrust_min = {} N",
                    act.thrust_max, act.thrust_min
                ),
            ));
        }
        if n > limits::MAX_INTERVALS as f64 {
            return Err(inconsistent(
                "simulation.duration",
                format!(
                    "{:?} s / h = {:?} s is {} sample intervals, above the limit of {} \
                     (MAX_INTERVALS, docs/scenarios.md, Limits)",
                    sim.duration,
                    sim.h,
                    count(n),
                    limits::MAX_INTERVALS
                ),
            ));
        }
        let rk4_steps = n.round() * f64::from(sim.substeps);
        if rk4_steps > limits::MAX_RK4_STEPS as f64 {
            return Err(inconsistent(
                "simulation.substeps",
                format!(
                    "{} sample intervals x {} substeps is {} RK4 steps, above the limit of {} \
                     (docs/scenarios.md, Limits)",
                    count(n),
                    sim.substeps,
                    count(rk4_steps),
                    limits::MAX_RK4_STEPS
                ),
            ));
        }
        let obs = &self.observer;
        for (key, eta_a, eta_b) in [
            ("observer.eta1", obs.eta1, obs.eta2),
            ("observer.eta3", obs.eta3, obs.eta4),
        ] {
            let norm = observer::discretisation_norm(eta_a, eta_b, sim.h);
            if norm.is_nan() || norm > limits::MAX_EXPM_NORM {
                return Err(inconsistent(
                    key,
                    format!(
                        "the ESO's (|eta_a| + |eta_b|) h = {norm:e} (eta_a = {eta_a}, eta_b = \
                         {eta_b}, h = {} s) is above the limit of {:e} for its discretisation \
                         (docs/scenarios.md, Limits)",
                        sim.h,
                        limits::MAX_EXPM_NORM
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The scenario as TOML text (complete, every key).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# cannot serialize scenario: {e}\n"))
    }
}

/// `key=value` as a dotted key and its TOML value (a value that is not valid TOML is taken
/// as a string).
fn parse_override(arg: &str) -> Result<(&str, toml::Value), String> {
    let (key, raw) = arg
        .split_once('=')
        .ok_or_else(|| "expected key=value, e.g. plant.m=2.0".to_string())?;
    let raw = raw.trim();
    let value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| toml::Value::String(raw.into())),
        Err(_) => toml::Value::String(raw.to_string()),
    };
    Ok((key.trim(), value))
}

/// The scenario of a TOML table (one instance of the large deserializer, however many
/// callers).
#[inline(never)]
fn from_table(table: toml::Table) -> Result<Scenario, toml::de::Error> {
    Scenario::deserialize(toml::Value::Table(table))
}

/// Set the dotted `key` of `table` to `value`, creating the tables on its way.
fn insert_value(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    let parts: Vec<&str> = key.split('.').map(str::trim).collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(format!("`{key}` is not a dotted key"));
    }
    let (last, path) = parts.split_last().ok_or_else(|| "empty key".to_string())?;
    let mut cur = table;
    for (i, part) in path.iter().enumerate() {
        let entry = cur
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = entry
            .as_table_mut()
            .ok_or_else(|| format!("`{}` is not a table", parts[..=i].join(".")))?;
    }
    cur.insert(last.to_string(), value);
    Ok(())
}

/// A work count for a message: every digit while short, exponent form when huge (a value of
/// 10³⁰⁰ must not fill the 200 characters an error may echo and hide the limit).
fn count(n: f64) -> String {
    if n < 1e15 {
        format!("{n:.0}")
    } else {
        format!("{n:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_paper_file_is_the_default_scenario() {
        let s = Scenario::parse(PAPER_TOML, "paper", &[]).unwrap();
        assert_eq!(s, Scenario::default());
        assert_eq!(s.intervals(), 50_000);
    }

    #[test]
    fn partial_file_overrides_only_its_keys() {
        let s = Scenario::parse("[plant]\nm = 2.5\n", "mine.toml", &[]).unwrap();
        assert_eq!(s.plant.m, 2.5);
        assert_eq!(s.plant.g, 9.8);
        assert_eq!(s.observer, Scenario::default().observer);
    }

    fn err(text: &str) -> String {
        Scenario::parse(text, "bad.toml", &[])
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn unknown_key_is_named_with_file_and_line() {
        let e = err("[simulation]\nh = 0.001\n\n[plant]\nmass = 2.0\n");
        assert!(e.starts_with("bad.toml:"), "{e}");
        assert!(e.contains("line 5"), "{e}");
        assert!(e.contains("mass"), "{e}");
    }

    #[test]
    fn zero_h_and_a_positive_observer_gain_are_rejected() {
        let e = err("[simulation]\nh = 0\n");
        assert!(e.contains("line 2") && e.contains("h = 0"), "{e}");
        let e = err("[observer]\neta1 = 20\n");
        assert!(e.contains("eta1") && e.contains("< 0"), "{e}");
    }

    #[test]
    fn wrong_type_is_rejected() {
        let e = err("[plant]\nm = \"heavy\"\n");
        assert!(e.contains("line 2") && e.contains("m = "), "{e}");
        let e = err("[options]\nswitching = \"smooth\"\n");
        assert!(e.contains("switching") && e.contains("sat"), "{e}");
    }

    #[test]
    fn overrides_apply_and_name_themselves_in_errors() {
        let s = Scenario::parse(
            PAPER_TOML,
            "paper",
            &["plant.m=2.5".into(), "options.switching=sign".into()],
        )
        .unwrap();
        assert_eq!(s.plant.m, 2.5);
        assert_eq!(s.options.switching, crate::options::Switching::Sign);
        let e = Scenario::parse("", "x", &["simulation.substeps=0".into()])
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("--set simulation.substeps=0:") && e.contains(">= 1"),
            "{e}"
        );
        let e = Scenario::parse("", "x", &["plant.mass=2".into()])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--set plant.mass=2") && e.contains("mass"),
            "{e}"
        );
        let e = Scenario::parse("", "x", &["plant".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("key=value"), "{e}");
    }

    #[test]
    fn typed_values_set_keys_with_their_bits_and_refusals_name_the_first_bad_key() {
        let m = f64::from_bits(0.1f64.to_bits() + 1);
        let s = Scenario::with_values(
            PAPER_TOML,
            "paper",
            [
                ("plant.m", toml::Value::Float(m)),
                ("initial.x", toml::Value::Float(-0.0)),
                ("simulation.substeps", toml::Value::Integer(3)),
                ("options.switching", toml::Value::String("sign".into())),
            ],
        )
        .unwrap();
        assert_eq!(s.plant.m.to_bits(), m.to_bits());
        assert_eq!(s.initial.x.to_bits(), (-0.0f64).to_bits());
        assert_eq!(s.simulation.substeps, 3);
        assert_eq!(s.options.switching, crate::options::Switching::Sign);
        // The same as the text path.
        let t = Scenario::parse(
            PAPER_TOML,
            "paper",
            &[
                format!("plant.m={m:?}"),
                "initial.x=-0.0".into(),
                "simulation.substeps=3".into(),
                "options.switching=sign".into(),
            ],
        )
        .unwrap();
        assert_eq!(format!("{s:?}"), format!("{t:?}"));
        // The first value that fails is named, by its key; a cross-field check still runs.
        let e = Scenario::with_values(
            "",
            "x",
            [
                ("plant.m", toml::Value::Float(2.0)),
                ("simulation.substeps", toml::Value::Integer(0)),
                ("plant.mass", toml::Value::Float(2.0)),
            ],
        )
        .unwrap_err();
        assert!(
            matches!(&e, ScenarioError::Value { key, .. } if key == "simulation.substeps"),
            "{e:?}"
        );
        assert!(e.to_string().starts_with("simulation.substeps: "), "{e}");
        let e = Scenario::with_values("", "x", [("plant.mass", toml::Value::Float(2.0))])
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("plant.mass: ") && e.contains("mass"), "{e}");
        let e = Scenario::with_values("", "x", [("simulation.h", toml::Value::Float(0.003))])
            .unwrap_err();
        assert!(matches!(e, ScenarioError::Inconsistent { .. }), "{e:?}");
    }

    /// Every number that sizes a run's work is bounded, and the refusal names the key and the
    /// limit (docs/scenarios.md, Limits). Before the limits, `duration = 1e5` aborted on a 36 GB
    /// allocation, `h = 1e-9` likewise, `substeps = 1e9` was accepted (5·10¹¹ RK4 steps) and
    /// `h = 1e305` hung in 2³¹ matrix squarings.
    #[test]
    fn work_sizing_numbers_are_bounded_with_key_and_limit() {
        let over = |sets: &[&str]| {
            let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            Scenario::parse(PAPER_TOML, "paper", &sets)
                .unwrap_err()
                .to_string()
        };
        let e = over(&["simulation.duration=1e6"]);
        assert!(
            e.contains("simulation.duration") && e.contains("1000000000 sample intervals"),
            "{e}"
        );
        assert!(e.contains(&limits::MAX_INTERVALS.to_string()), "{e}");
        for h in ["1e-9", "1e305", "2.0"] {
            let e = over(&["simulation.duration=2e305", &format!("simulation.h={h}")]);
            assert!(
                e.contains("simulation.h") && e.contains("outside the limits 0.000001 s ..= 1 s"),
                "{h}: {e}"
            );
        }
        let e = over(&["simulation.substeps=1000000000"]);
        assert!(
            e.contains("simulation.substeps") && e.contains("above the limit of 1000"),
            "{e}"
        );
        // 50 000 intervals × 1000 substeps = 5·10⁷ RK4 steps: allowed; 2·10⁷ × 1000 is not.
        Scenario::parse(PAPER_TOML, "paper", &["simulation.substeps=1000".into()]).unwrap();
        let e = over(&["simulation.duration=20000", "simulation.substeps=1000"]);
        assert!(
            e.contains("simulation.substeps") && e.contains("2000000000"),
            "{e}"
        );
        let e = over(&["observer.eta4=-1e300"]);
        assert!(
            e.contains("observer.eta3") && e.contains("discretisation"),
            "{e}"
        );
        // At the limits themselves: accepted.
        Scenario::parse(
            PAPER_TOML,
            "paper",
            &[
                "simulation.duration=2000".into(),
                "simulation.h=0.001".into(),
            ],
        )
        .unwrap();
        Scenario::parse(
            PAPER_TOML,
            "paper",
            &["simulation.duration=2".into(), "simulation.h=1".into()],
        )
        .unwrap();
    }

    #[test]
    fn duration_must_be_whole_periods() {
        let e = err("[simulation]\nh = 0.003\nduration = 1.0\n");
        assert!(e.contains("simulation.duration"), "{e}");
    }

    #[test]
    fn realism_keys_parse_and_bad_values_name_file_line_and_key() {
        let s = Scenario::parse(
            "[sensors]\nseed = 7\nattitude = \"uniform\"\nposition_sigma = 0.01\n\
             [actuators]\nenabled = true\nlayout = \"x\"\ntau = 0.05\n\
             [mismatch]\nmass = 1.2\ninertia = 0.9\ndisturbance = 1.5\n",
            "mine.toml",
            &[],
        )
        .unwrap();
        assert_eq!(s.sensors.seed, 7);
        assert_eq!(s.sensors.attitude, amsim_plant::AttitudeNoise::Uniform);
        assert_eq!(s.sensors.attitude_bound, 0.03);
        assert_eq!(s.actuators.layout, amsim_plant::Layout::X);
        assert_eq!(s.true_plant().m, 1.8 * 1.2);
        assert_eq!(s.plant, PlantParams::default());
        let e = err("[sensors]\nposition_sigma = -0.1\n");
        assert!(
            e.contains("line 2") && e.contains("position_sigma") && e.contains(">= 0"),
            "{e}"
        );
        let e = err("[sensors]\nattitude = \"laplace\"\n");
        assert!(e.contains("attitude") && e.contains("uniform"), "{e}");
        let e = err("[mismatch]\nmass = 0\n");
        assert!(
            e.contains("line 2") && e.contains("mass") && e.contains("> 0"),
            "{e}"
        );
        let e = err("[actuators]\ntau = -1\n");
        assert!(e.contains("line 2") && e.contains("tau"), "{e}");
        let e = err("[actuators]\nthrust_min = 5\nthrust_max = 4\n");
        assert!(e.contains("actuators.thrust_max"), "{e}");
        let e = err("[sensors]\nseed = -3\n");
        assert!(e.contains("line 2") && e.contains("seed"), "{e}");
    }

    #[test]
    fn serialized_scenario_parses_back_identically() {
        let s = Scenario::default();
        assert_eq!(Scenario::parse(&s.to_toml(), "round-trip", &[]).unwrap(), s);
        let w = Scenario::wall();
        assert_eq!(Scenario::parse(&w.to_toml(), "round-trip", &[]).unwrap(), w);
    }

    #[test]
    fn wall_scenario_has_an_enabled_board_and_phases() {
        let w = Scenario::wall();
        assert!(w.contact.enabled);
        assert!(w.reference.phases.len() >= 4);
        assert!(!Scenario::paper().contact.enabled);
    }

    #[test]
    fn contact_values_are_checked() {
        let e = err("[contact]\nnormal = [0.0, 0.0, 0.0]\n");
        assert!(e.contains("line 2") && e.contains("non-zero"), "{e}");
        let e = err("[contact]\nstiffness = -1\n");
        assert!(e.contains("stiffness") && e.contains(">= 0"), "{e}");
        let e = err("[contact]\nmodel = \"rubber\"\n");
        assert!(
            e.contains("kelvin_voigt") && e.contains("hunt_crossley"),
            "{e}"
        );
        let e = err("[contact.sensor]\nrate = -5\n");
        assert!(e.contains("rate"), "{e}");
        let e = err("[[reference.phases]]\nstart = 5.0\n[[reference.phases]]\nstart = 1.0\n");
        assert!(e.contains("reference.phases"), "{e}");
    }
}

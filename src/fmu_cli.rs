//! The FMU options of `amsim simulate` and `amsim compare` (`--controller-fmu`, `--plant-fmu`,
//! `--map`, `--fmu-param`) and opening the FMUs they name, with every problem of both reported
//! in one error before anything runs.

use crate::study::Fmus;
use amsim_controller::Scenario;
use amsim_fmu_cosim::{FmuSpec, PreparedFmu, Role};
use anyhow::{bail, Result};
use clap::Args;
use std::path::PathBuf;

/// Bring your own FMU (docs/fmu-import.md).
#[derive(Args, Clone, Default, Debug)]
pub struct FmuArgs {
    /// An FMI 2.0 Co-Simulation FMU as the controller (observer and law): its inputs wired by
    /// name to the measured state x … r, F_meas, t and the references x_d, y_d, z_d, psi_d,
    /// F_d, dF_d, force_mode; its outputs to U1 … U4 and the CSV's diagnostic columns.
    /// `simulate` runs it instead of -c; `compare` adds it as one more row, labelled by its
    /// modelName.
    #[arg(long, value_name = "FMU")]
    pub controller_fmu: Option<PathBuf>,
    /// An FMI 2.0 Co-Simulation FMU as the plant: inputs U1 … U4, outputs x … r (and F_meas,
    /// F, F_contact, Dx_m … Dz_m, L_phi … L_psi if it has them). Every run flies it.
    #[arg(long, value_name = "FMU")]
    pub plant_fmu: Option<PathBuf>,
    /// Wire the FMU's variable FMU_NAME to the signal COLUMN (repeatable); with both FMUs,
    /// prefix `controller:` or `plant:`.
    #[arg(long = "map", value_name = "FMU_NAME=COLUMN")]
    pub maps: Vec<String>,
    /// Set an FMU parameter (or hold an input) before initialisation (repeatable), e.g.
    /// --fmu-param external_references=true; with both FMUs, prefix `controller:` or `plant:`.
    #[arg(long = "fmu-param", value_name = "NAME=VALUE")]
    pub params: Vec<String>,
}

/// The opened FMUs.
#[derive(Debug, Default)]
pub struct PreparedFmus {
    /// The controller FMU.
    pub controller: Option<PreparedFmu>,
    /// The plant FMU.
    pub plant: Option<PreparedFmu>,
}

impl PreparedFmus {
    /// As the study takes them.
    pub fn as_study(&self) -> Fmus<'_> {
        Fmus {
            controller: self.controller.as_ref(),
            plant: self.plant.as_ref(),
        }
    }
}

/// The `(NAME, VALUE)` pairs of `items` for `role`.
fn for_role(items: &[String], flag: &str, role: Role, both: bool) -> Result<Vec<(String, String)>> {
    let mut out = Vec::new();
    for item in items {
        let (target, rest) = match item.split_once(':') {
            Some((p @ ("controller" | "plant"), rest)) => (Some(p), rest),
            _ => (None, item.as_str()),
        };
        match target {
            Some(t) if t != role.name() => continue,
            None if both => bail!(
                "{flag} {item}: both --controller-fmu and --plant-fmu are given; say which FMU \
                 it is for with `controller:{item}` or `plant:{item}`"
            ),
            _ => {}
        }
        out.push(parse_pair(rest, flag)?);
    }
    Ok(out)
}

/// The FMU of `role` in `args`, as the spec a node gets (absolute path, its maps and
/// parameters); `None` if `args` has none for `role`.
pub fn spec_of(args: &FmuArgs, role: Role) -> Result<Option<FmuSpec>> {
    let both = args.controller_fmu.is_some() && args.plant_fmu.is_some();
    let path = match role {
        Role::Controller => &args.controller_fmu,
        Role::Plant => &args.plant_fmu,
    };
    let Some(path) = path else {
        return Ok(None);
    };
    Ok(Some(FmuSpec {
        path: std::path::absolute(path).unwrap_or_else(|_| path.clone()),
        maps: for_role(&args.maps, "--map", role, both)?,
        params: for_role(&args.params, "--fmu-param", role, both)?,
    }))
}

/// Open and wire the FMUs of `args` for scenario `sc`.
pub fn prepare(args: &FmuArgs, sc: &Scenario) -> Result<PreparedFmus> {
    if args.controller_fmu.is_none() && args.plant_fmu.is_none() {
        if let Some(first) = args.maps.first().or(args.params.first()) {
            bail!("`{first}`: --map and --fmu-param need --controller-fmu or --plant-fmu");
        }
        return Ok(PreparedFmus::default());
    }
    let mut errors = Vec::new();
    let mut open = |path: &Option<PathBuf>, role: Role| -> Option<PreparedFmu> {
        path.as_ref()?;
        let spec = spec_of(args, role).map(|s| s.expect("the FMU is given"));
        match spec.and_then(|s| Ok(PreparedFmu::prepare(&s, role, sc)?)) {
            Ok(p) => Some(p),
            Err(e) => {
                errors.push(e.to_string());
                None
            }
        }
    };
    let controller = open(&args.controller_fmu, Role::Controller);
    let plant = open(&args.plant_fmu, Role::Plant);
    if !errors.is_empty() {
        bail!("{}", errors.join("\n"));
    }
    Ok(PreparedFmus { controller, plant })
}

/// `--fmu-param`/`--map` text `NAME=VALUE` split at the first `=`.
pub fn parse_pair(text: &str, flag: &str) -> Result<(String, String)> {
    match text.split_once('=') {
        Some((k, v)) if !k.is_empty() => Ok((k.to_string(), v.to_string())),
        _ => bail!("{flag} `{text}`: expected NAME=VALUE"),
    }
}

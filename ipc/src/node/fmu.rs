//! A node that runs an imported FMU (docs/fmu-import.md, "As a node"): opening it for the
//! node's role, unpacked under the run's scratch directory (which the orchestrator removes
//! even if the node is killed), with the FMU's crash and blocked-call reports also written to
//! the node's failure file, which the orchestrator adds to its report.

use super::context::Context;
use crate::error::{IpcError, Result};
use crate::role::Role;
use amsim_fmu_cosim::{PreparedFmu, Role as Side};

/// The FMU of the node's role, opened and wired for the run's scenario, if the run gives one.
pub fn open(ctx: &Context) -> Result<Option<PreparedFmu>> {
    let Some(spec) = ctx.spec.fmus.of(ctx.role) else {
        return Ok(None);
    };
    let side = match ctx.role {
        Role::Controller => Side::Controller,
        _ => Side::Plant,
    };
    let path = ctx.spec.failure_path(ctx.role);
    let file = std::fs::File::create(&path)
        .map_err(|e| IpcError::io(format!("creating {}", path.display()), e))?;
    amsim_fmu_import::crash::also_report_to(file);
    let fmu = PreparedFmu::prepare_in(spec, side, &ctx.scenario, ctx.spec.scratch_dir())?;
    tracing::info!(
        node = ctx.role.name(),
        model = fmu.label(),
        "running FMU {}",
        spec.path.display()
    );
    Ok(Some(fmu))
}

//! Collecting what the plant node left in the scratch directory: its binary log (the rows)
//! and its report.

use crate::error::Result;
use crate::log::read_log;
use crate::node::PlantReport;
use crate::spec::RunSpec;
use amsim_controller::sample::Sample;

/// The rows of the plant's log and its report (if it wrote one). A missing or unreadable log
/// is an error only when the run was not `ended_early` (by a failure or an interrupt).
pub fn plant_outputs(
    spec: &RunSpec,
    ended_early: bool,
) -> Result<(Vec<Sample>, Option<PlantReport>)> {
    let (rows, torn) = match read_log(&spec.log_path) {
        Ok(r) => r,
        Err(e) if ended_early => {
            tracing::warn!("no usable log: {e}");
            (Vec::new(), false)
        }
        Err(e) => return Err(e),
    };
    if torn {
        tracing::warn!("the plant log ended in a partial row (dropped)");
    }
    let plant = std::fs::read_to_string(&spec.report_path)
        .ok()
        .and_then(|t| serde_json::from_str::<PlantReport>(&t).ok());
    Ok((rows, plant))
}

/// Whether the plant's log holds at least one whole row (worth keeping for recovery).
pub fn log_has_rows(spec: &RunSpec) -> bool {
    std::fs::metadata(&spec.log_path).is_ok_and(|m| m.len() >= crate::log::min_len_with_rows())
}

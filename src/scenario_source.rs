//! Loading a scenario from an embedded name or a file, with `--set` overrides.

use amsim_controller::scenario::{embedded, EMBEDDED};
use amsim_controller::Scenario;
use anyhow::{Context, Result};
use std::path::Path;

/// Where a scenario came from, for messages and `metrics.json`.
#[derive(Debug, Clone)]
pub struct LoadedScenario {
    /// The parsed scenario.
    pub scenario: Scenario,
    /// `paper` (embedded) or the file path.
    pub source: String,
}

/// Load `spec` — an embedded scenario name (`paper`) or a TOML file path; `None` is the paper
/// scenario — and apply `overrides` (`key=value`).
pub fn load(spec: Option<&str>, overrides: &[String]) -> Result<LoadedScenario> {
    let name = spec.unwrap_or("paper");
    let (text, source) = match embedded(name) {
        Some(text) if !Path::new(name).exists() => (text.to_string(), name.to_string()),
        _ => {
            let text = std::fs::read_to_string(name).with_context(|| {
                format!(
                    "cannot read scenario file `{name}` (embedded scenarios: {})",
                    EMBEDDED.join(", ")
                )
            })?;
            (text, name.to_string())
        }
    };
    let scenario = Scenario::parse(&text, &source, overrides)?;
    Ok(LoadedScenario { scenario, source })
}

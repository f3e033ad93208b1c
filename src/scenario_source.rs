//! Loading a scenario from an embedded name or a file, with `--set` overrides.

use amsim_controller::limits::MAX_SCENARIO_BYTES;
use amsim_controller::scenario::{embedded, EMBEDDED};
use amsim_controller::Scenario;
use anyhow::{Context, Result};
use std::io::Read;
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
            let text = read_limited(Path::new(name), MAX_SCENARIO_BYTES).with_context(|| {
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

/// The text of `path`, refused without reading further when it holds more than `limit` bytes
/// (at most `limit + 1` bytes are read, so `/dev/zero` is refused at once).
pub fn read_limited(path: &Path, limit: u64) -> Result<String> {
    let file = std::fs::File::open(path)?;
    let mut bytes = Vec::new();
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        anyhow::bail!(
            "the file is larger than the limit of {limit} bytes (MAX_SCENARIO_BYTES, \
             docs/scenarios.md, Limits); nothing was parsed"
        );
    }
    String::from_utf8(bytes).context("the file is not UTF-8 text")
}

//! `manifest.json`: what a run was, so that it can be reproduced and so that
//! every configuration value is shown as the value actually in force.

use isac_scenario::Scenario;
use serde::{Deserialize, Serialize};

/// The run manifest.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Manifest {
    /// `isac-pipeline` crate version.
    pub version: String,
    /// Git revision the binary was built from (`-dirty` when the tree had changes), if known.
    pub git_revision: Option<String>,
    /// Scenario file as given.
    pub scenario_file: String,
    /// Scenario file text, verbatim (before overrides).
    pub scenario_source: String,
    /// `--set` overrides applied, in order.
    pub overrides: Vec<String>,
    /// Seed of every random stream of the run.
    pub seed: u64,
    /// The validated scenario: every value in force, with derived quantities.
    pub scenario: serde_json::Value,
    /// Values that are easy to get wrong, echoed once more as in force.
    pub in_force: InForce,
}

/// The constants the paper found were configured but not in force.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct InForce {
    /// Range-bias correction the tracker adds, m.
    pub range_bias_m: f64,
    /// Tracker mode (`3d` or `2d`).
    pub tracker_mode: String,
    /// Baseline the tracker adds back to excess range, m.
    pub baseline_m: f64,
    /// Clutter-deflation rank.
    pub clutter_rank: usize,
    /// Detector capacity mode.
    pub capacity_mode: String,
}

impl Manifest {
    /// Build the manifest of a run.
    pub fn new(
        scenario: &Scenario,
        scenario_file: &str,
        scenario_source: &str,
        overrides: &[String],
        seed: u64,
    ) -> Manifest {
        let rev = env!("ISAC_GIT_REVISION");
        let value = serde_json::to_value(scenario).unwrap_or(serde_json::Value::Null);
        let name = |v: serde_json::Value| v.as_str().unwrap_or_default().to_string();
        Manifest {
            version: env!("CARGO_PKG_VERSION").to_string(),
            git_revision: (!rev.is_empty()).then(|| rev.to_string()),
            scenario_file: scenario_file.to_string(),
            scenario_source: scenario_source.to_string(),
            overrides: overrides.to_vec(),
            seed,
            scenario: value,
            in_force: InForce {
                range_bias_m: scenario.tracker.range_bias_m,
                tracker_mode: name(serde_json::to_value(scenario.tracker.mode).unwrap_or_default()),
                baseline_m: scenario.geometry().baseline_m(),
                clutter_rank: scenario.detector.clutter_rank,
                capacity_mode: name(
                    serde_json::to_value(scenario.detector.capacity_mode).unwrap_or_default(),
                ),
            },
        }
    }
}

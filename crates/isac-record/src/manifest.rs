//! `manifest.json`: what a run was, so that it can be reproduced and so that
//! every configuration value is shown as the value actually in force. Built
//! from a scenario by `isac_scenario::Scenario::manifest`; read back by
//! [`crate::RunDir::manifest`].

use serde::{Deserialize, Serialize};

/// The run manifest.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Manifest {
    /// Workspace (crate) version of the binary.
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
    /// Every stage's settings as the stage itself holds them.
    pub stages: StageSettings,
}

/// Each stage's in-force settings: what the channel emulator reports of
/// itself, the PHY's composed settings, the tracker's and the evaluation's.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StageSettings {
    /// `ChannelEmulator::manifest()`: model, noise, OFDM path, ground, paths, shape.
    pub channel: serde_json::Value,
    /// `isac_phy::PhySettings`: `[detector]` plus the waveform and array facts.
    pub phy: serde_json::Value,
    /// `isac_tracker::TrackerConfig`.
    pub tracker: serde_json::Value,
    /// The evaluation settings in force (`[eval]` after `eval.*` overrides).
    #[serde(default)]
    pub eval: isac_eval::EvalSettings,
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

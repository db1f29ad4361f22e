//! `isac run`: the main job. Loads a scenario, runs the chain CPI by CPI on the
//! sensor timeline and writes the run directory (DESIGN.md section 4).

use crate::manifest::Manifest;
use crate::truth::{truth_at_cpi, write_truth_csv};
use anyhow::{Context, Result};
use isac_scenario::Scenario;
use std::fs;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// What to run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Scenario file.
    pub scenario_file: String,
    /// `key=value` overrides.
    pub overrides: Vec<String>,
    /// Seed of every random stream.
    pub seed: u64,
    /// Output directory (default `runs/<scenario>-seed<N>`).
    pub out_dir: Option<PathBuf>,
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// The run directory.
    pub dir: PathBuf,
    /// CPIs processed.
    pub cpis: u64,
}

/// Load a scenario with overrides, returning it and its source text.
pub fn load(file: &str, overrides: &[String]) -> Result<(Scenario, String)> {
    let text = fs::read_to_string(file).with_context(|| format!("{file}: cannot read"))?;
    let s = Scenario::from_toml_str(&text, file, overrides)?;
    Ok((s, text))
}

/// Run the chain and write the run directory.
pub fn run(opts: &RunOptions) -> Result<RunOutput> {
    let (scenario, source) = load(&opts.scenario_file, &opts.overrides)?;
    let dir = opts
        .out_dir
        .clone()
        .unwrap_or_else(|| Path::new("runs").join(format!("{}-seed{}", scenario.name, opts.seed)));
    fs::create_dir_all(&dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    let manifest = Manifest::new(
        &scenario,
        &opts.scenario_file,
        &source,
        &opts.overrides,
        opts.seed,
    );
    write_json(&dir.join("manifest.json"), &manifest)?;
    let mut truth = Vec::new();
    for k in 0..scenario.cpi_count {
        truth.extend(truth_at_cpi(&scenario, k));
    }
    let f = fs::File::create(dir.join("truth.csv"))?;
    write_truth_csv(BufWriter::new(f), &truth)?;
    tracing::info!(dir = %dir.display(), cpis = scenario.cpi_count, "run written");
    Ok(RunOutput {
        dir,
        cpis: scenario.cpi_count,
    })
}

/// Write a value as pretty JSON.
pub fn write_json<T: serde::Serialize>(path: &Path, v: &T) -> Result<()> {
    let f = fs::File::create(path).with_context(|| format!("{}: cannot create", path.display()))?;
    serde_json::to_writer_pretty(BufWriter::new(f), v)?;
    Ok(())
}

//! Whole runs: `isac run`'s engine, the run-directory reader, a recorded
//! CPI's range-Doppler map, `isac score` and `isac campaign`.

use crate::scenario::Scenario;
use crate::{chain_err, from_json, scenario_err, to_json};
use isac_record::{RunDir, RunFile};
use isac_types::{DetectionReport, TrackRecord, TruthSample};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use std::collections::BTreeMap;
use std::path::PathBuf;

fn record_err(e: isac_record::RecordError) -> PyErr {
    PyRuntimeError::new_err(e.to_string())
}

/// Run the chain as `isac run SCENARIO --seed SEED --out OUT --c2 none`
/// (in process, E2 as a function call, no SAPIENT export), without the GIL.
/// Returns the run directory.
#[pyfunction]
#[pyo3(signature = (scenario, seed, out, force = false))]
pub fn run(
    py: Python<'_>,
    scenario: &Scenario,
    seed: u64,
    out: PathBuf,
    force: bool,
) -> PyResult<String> {
    let (file, text) = scenario.run_source();
    let mut opts = isac_pipeline::run::RunOptions::new(file, seed);
    opts.scenario_text = text;
    opts.overrides = scenario.parsed_overrides()?;
    opts.out_dir = Some(out);
    opts.force = force;
    let o = py
        .allow_threads(|| isac_pipeline::run::run(&opts))
        .map_err(chain_err)?;
    Ok(o.dir.display().to_string())
}

/// Read a run directory through isac-record's reader: a dict of JSON texts
/// `summary`, `truth`, `detections`, `tracks` (the records of each file)
/// and `metrics_per_cpi` (`{"columns": [...], "rows": [[...], ...]}`).
#[pyfunction]
pub fn read_run(dir: PathBuf) -> PyResult<BTreeMap<String, String>> {
    let run = RunDir::open(&dir).map_err(record_err)?;
    let mut out = BTreeMap::new();
    let summary: serde_json::Value = run.read_json(RunFile::Summary).map_err(record_err)?;
    out.insert("summary".into(), to_json(&summary)?);
    out.insert("truth".into(), to_json(&run.truth().map_err(record_err)?)?);
    out.insert(
        "detections".into(),
        to_json(&run.reports().map_err(record_err)?)?,
    );
    out.insert(
        "tracks".into(),
        to_json(&run.tracks().map_err(record_err)?)?,
    );
    if run.has(RunFile::MetricsPerCpi) {
        let rows: Vec<Vec<String>> = run.csv_rows(RunFile::MetricsPerCpi).map_err(record_err)?;
        let path = run.file(RunFile::MetricsPerCpi);
        let header = std::fs::read_to_string(&path)
            .map_err(|e| PyRuntimeError::new_err(format!("{}: {e}", path.display())))?;
        let columns: Vec<&str> = header
            .lines()
            .next()
            .unwrap_or_default()
            .split(',')
            .collect();
        out.insert(
            "metrics_per_cpi".into(),
            to_json(&serde_json::json!({ "columns": columns, "rows": rows }))?,
        );
    }
    Ok(out)
}

/// The range-Doppler map of CPI `cpi` of `scenario` run with `seed`
/// (recomputed: neither the channel nor the PHY keeps state between CPIs),
/// as JSON (isac-phy's `RdMap`).
#[pyfunction]
pub fn rd_map(py: Python<'_>, scenario: &Scenario, seed: u64, cpi: u64) -> PyResult<String> {
    let s = scenario.inner.clone();
    let map = py
        .allow_threads(|| isac_pipeline::engine::Sensing::map_of_cpi(&s, seed, cpi))
        .map_err(|e| PyRuntimeError::new_err(format!("rd map, cpi {cpi}: {e}")))?;
    to_json(&map)
}

/// Score track records against truth (and detections, for the detection
/// metrics) with the scenario's settings, as `isac score` does (the same
/// checks that every record lies on the scenario's CPI grid). Inputs and the
/// returned summary are JSON texts of the run directory's records.
#[pyfunction]
#[pyo3(signature = (scenario, truth_json, tracks_json, detections_json = None))]
pub fn score(
    py: Python<'_>,
    scenario: &Scenario,
    truth_json: &str,
    tracks_json: &str,
    detections_json: Option<&str>,
) -> PyResult<String> {
    let s = &scenario.inner;
    let grid = s.cpi_grid();
    let truth: Vec<TruthSample> = from_json(truth_json, "truth")?;
    let tracks: Vec<TrackRecord> = from_json(tracks_json, "tracks")?;
    isac_record::check_truth_on_grid(&truth, "truth", &grid).map_err(record_err)?;
    isac_record::check_tracks_on_grid(&tracks, "tracks", &grid).map_err(record_err)?;
    let reports: Vec<DetectionReport> = match detections_json {
        Some(d) => {
            let r: Vec<DetectionReport> = from_json(d, "detections")?;
            isac_record::check_reports_on_grid(&r, "detections", &grid).map_err(record_err)?;
            r
        }
        None => Vec::new(),
    };
    let summary = py
        .allow_threads(|| isac_pipeline::run::score_run(s, &truth, &tracks, &reports))
        .map_err(chain_err)?;
    to_json(&summary)
}

/// Run a paired campaign as `isac campaign SCENARIO --seeds N --seed-start
/// S --vs ... --out OUT`, without the GIL. Returns `(directory, summary
/// JSON)`, the summary isac-eval's `CampaignSummary`.
#[pyfunction]
#[pyo3(signature = (scenario, seeds, seed_start, vs, out, jobs = None))]
pub fn campaign(
    py: Python<'_>,
    scenario: &Scenario,
    seeds: u64,
    seed_start: u64,
    vs: Vec<String>,
    out: PathBuf,
    jobs: Option<usize>,
) -> PyResult<(String, String)> {
    let (scenario_file, scenario_text) = scenario.run_source();
    let opts = isac_experiment::campaign::CampaignOptions {
        scenario_file,
        scenario_text,
        seeds,
        seed_start,
        out_dir: Some(out),
        overrides: scenario.parsed_overrides()?,
        vs: isac_scenario::Overrides::parse(&vs).map_err(scenario_err)?,
        shard: None,
        jobs,
        progress: false,
    };
    let o = py
        .allow_threads(|| isac_experiment::campaign::campaign(&opts))
        .map_err(chain_err)?;
    let summary = o
        .summary
        .ok_or_else(|| PyRuntimeError::new_err("campaign: no summary (a shard)"))?;
    Ok((o.dir.display().to_string(), to_json(&summary)?))
}

//! `isac campaign`: N seeded runs of one scenario, aggregated by
//! `isac_eval::campaign_summary` and `isac report`.
//!
//! Layout of a campaign directory:
//!
//! ```text
//! DIR/campaign.json          what the campaign is (scenario text, --set, --vs, seeds)
//! DIR/seeds/<seed>/          arm A: one `isac run` directory per seed
//! DIR/vs/seeds/<seed>/       arm B (with --vs): a replay of arm A's seed, or a fresh run
//! DIR/summary.json           CampaignSummary (unsharded campaign, or after merge)
//! DIR/shard-K-of-N.json      marker written by a finished `--shard K/N` slice
//! ```
//!
//! Seeds run in parallel (rayon, one single-threaded run per seed). A seed whose
//! `summary.json` exists and parses is not rerun, so an interrupted campaign
//! resumes and a larger `--seeds` extends one. Every per-seed summary is read
//! back from disk before aggregation, and the aggregation depends only on the
//! set of `(seed, summary)` pairs, so merged shards give the unsharded
//! `summary.json` byte for byte.

mod compare;
mod merge;
mod report;

pub use compare::{compare, CompareOutput};
pub use merge::{merge, MergeOutput};
pub use report::{write_report, ReportOutput};

use crate::error::CampaignError;
use crate::replay::{apply_eval, check_replay_keys, is_replay_key, replay, ReplayOptions};
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use isac_eval::EvalSettings;
use isac_eval::{campaign_of_metrics, CampaignSummary, Summary};
use isac_pipeline::run::{run, RunOptions};
use isac_record::write_json;
use isac_scenario::catalog::load_or_text;
use isac_scenario::Overrides;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How arm B of a `--vs` campaign is produced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ArmB {
    /// Only tracker / eval settings differ: replay arm A's detections (paired by seed).
    Replay,
    /// The scene differs: fresh runs on the same seeds (unpaired, Welch).
    Fresh,
}

/// A deterministic slice of the seeds: seed `i` belongs to shard
/// `(i - seed_start) mod count + 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// 1-based shard index `K`.
    pub index: u64,
    /// Number of shards `N`.
    pub count: u64,
}

impl std::str::FromStr for Shard {
    type Err = CampaignError;
    fn from_str(s: &str) -> std::result::Result<Self, CampaignError> {
        let bad = |message| CampaignError::Shard {
            given: s.to_string(),
            message,
        };
        let (k, n) = s.split_once('/').ok_or(bad("expected K/N, e.g. 2/8"))?;
        let k: u64 = k.trim().parse().map_err(|_| bad("K is not a number"))?;
        let n: u64 = n.trim().parse().map_err(|_| bad("N is not a number"))?;
        if n == 0 || k == 0 || k > n {
            return Err(bad("need 1 <= K <= N"));
        }
        Ok(Shard { index: k, count: n })
    }
}

/// Shard (1-based) of `seed` among `count` shards starting at `seed_start`.
pub fn shard_of(seed: u64, seed_start: u64, count: u64) -> u64 {
    (seed - seed_start) % count + 1
}

/// What a campaign is, written to `DIR/campaign.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampaignSpec {
    /// Scenario file as given.
    pub scenario_file: String,
    /// Scenario name.
    pub scenario_name: String,
    /// Scenario file text, verbatim.
    pub scenario_source: String,
    /// The scenario came as text, not a file: every seed runs
    /// `scenario_source` itself.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub scenario_inline: bool,
    /// `--set` overrides of both arms.
    pub overrides: Overrides,
    /// `--vs` overrides of arm B.
    pub vs: Overrides,
    /// How arm B is produced (with `--vs`).
    pub arm_b: Option<ArmB>,
    /// First seed.
    pub seed_start: u64,
    /// Number of seeds.
    pub seeds: u64,
    /// Target names in scenario order (for reports).
    pub targets: Vec<String>,
}

impl CampaignSpec {
    /// The seeds, in order.
    pub fn seed_list(&self) -> Vec<u64> {
        (0..self.seeds)
            .map_while(|k| self.seed_start.checked_add(k))
            .collect()
    }

    /// The text each seed runs when the scenario came as text.
    fn inline_text(&self) -> Option<String> {
        self.scenario_inline.then(|| self.scenario_source.clone())
    }

    fn same_settings(&self, o: &CampaignSpec) -> bool {
        self.scenario_source == o.scenario_source
            && self.overrides == o.overrides
            && self.vs == o.vs
    }
}

/// The marker a finished shard leaves: `DIR/shard-K-of-N.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShardMarker {
    /// The campaign.
    pub spec: CampaignSpec,
    /// This slice.
    pub shard: Shard,
    /// Its seeds.
    pub seeds: Vec<u64>,
}

/// What to run.
#[derive(Debug, Clone)]
pub struct CampaignOptions {
    /// Scenario file (or embedded name); with `scenario_text`, only its name.
    pub scenario_file: String,
    /// The scenario's TOML text when it has no file (a library caller's).
    pub scenario_text: Option<String>,
    /// Number of seeds.
    pub seeds: u64,
    /// First seed.
    pub seed_start: u64,
    /// Output directory (default `campaigns/<scenario>[-set-...][-vs-...]`).
    pub out_dir: Option<PathBuf>,
    /// `--set` overrides (scenario keys) for both arms.
    pub overrides: Overrides,
    /// `--vs` overrides for arm B.
    pub vs: Overrides,
    /// Run only this slice of the seeds.
    pub shard: Option<Shard>,
    /// Worker threads (default: available cores).
    pub jobs: Option<usize>,
    /// Show a progress bar.
    pub progress: bool,
}

/// What a campaign did.
#[derive(Debug, Clone)]
pub struct CampaignOutput {
    /// The campaign directory.
    pub dir: PathBuf,
    /// The campaign.
    pub spec: CampaignSpec,
    /// The aggregate (`None` for a shard: merge the shards).
    pub summary: Option<CampaignSummary>,
    /// Seeds whose arm A was run now (the others were already finished).
    pub ran_a: Vec<u64>,
    /// Seeds whose arm B was produced now.
    pub ran_b: Vec<u64>,
    /// Seeds of this invocation (the shard's, or all).
    pub seeds: Vec<u64>,
    /// Wall time of the invocation, s.
    pub elapsed_s: f64,
}

fn default_dir(name: &str, overrides: &Overrides, vs: &Overrides) -> PathBuf {
    let mut n = name.to_string();
    if !overrides.is_empty() {
        n += &format!("-set-{}", overrides.texts().join("-"));
    }
    if !vs.is_empty() {
        n += &format!("-vs-{}", vs.texts().join("-"));
    }
    // One safe component, shortened with a hash when long.
    Path::new("campaigns").join(isac_record::sanitize_component(&n))
}

/// The arm-B kind the `--vs` keys call for; errors on a mix of `eval.*` and scene keys.
pub fn arm_b_kind(vs: &Overrides) -> Result<Option<ArmB>> {
    if vs.is_empty() {
        return Ok(None);
    }
    let keys: Vec<&str> = vs.iter().map(|o| o.key.as_str()).collect();
    if keys.iter().all(|k| is_replay_key(k)) {
        return Ok(Some(ArmB::Replay));
    }
    if let Some(k) = keys.iter().find(|k| k.starts_with("eval.")) {
        return Err(CampaignError::MixedArmB { key: k.to_string() }.into());
    }
    Ok(Some(ArmB::Fresh))
}

/// Read a per-seed `summary.json`; errors name the file and line.
pub fn read_summary(path: &Path) -> Result<Summary> {
    let text =
        fs::read_to_string(path).with_context(|| format!("{}: cannot read", path.display()))?;
    serde_json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{}: line {}: {e}", path.display(), e.line()))
}

/// Read a per-seed `summary.json` as the run report wrote it; errors name
/// the file and line.
pub fn read_report(path: &Path) -> Result<isac_pipeline::report::RunReport> {
    let text =
        fs::read_to_string(path).with_context(|| format!("{}: cannot read", path.display()))?;
    serde_json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{}: line {}: {e}", path.display(), e.line()))
}

/// The campaign record `DIR/campaign.json`.
pub fn read_spec(dir: &Path) -> Result<CampaignSpec> {
    let p = dir.join(isac_record::RunFile::Campaign.name());
    let text = fs::read_to_string(&p)
        .with_context(|| format!("{}: cannot read (not a campaign directory?)", p.display()))?;
    serde_json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{}: line {}: {e}", p.display(), e.line()))
}

/// One seed's campaign metrics: its summary and its parts' blocks (tracker
/// counters, links), flattened by name; the run's speed is not a metric.
fn seed_metrics(path: &Path) -> Result<isac_eval::SeedMetrics> {
    let r = read_report(path)?;
    let scored = isac_pipeline::report::RunReport::scored(r.summary, r.blocks);
    Ok(isac_eval::flatten(&serde_json::to_value(&scored)?))
}

/// A seed directory is finished when its `summary.json` reads back.
fn finished(dir: &Path) -> bool {
    let p = dir.join(isac_record::RunFile::Summary.name());
    match read_summary(&p) {
        Ok(_) => true,
        Err(e) => {
            if p.exists() {
                tracing::warn!("{e:#}; rerunning that seed");
            }
            false
        }
    }
}

/// Arm A and arm B directories of `seed` under campaign directory `dir`.
pub fn seed_dirs(dir: &Path, seed: u64) -> (PathBuf, PathBuf) {
    (
        dir.join("seeds").join(seed.to_string()),
        dir.join("vs").join("seeds").join(seed.to_string()),
    )
}

/// Aggregate the seeds of `spec`, reading each seed's summary from the
/// directory `locate(seed)` returns.
pub(super) fn aggregate(
    spec: &CampaignSpec,
    locate: impl Fn(u64) -> PathBuf,
) -> Result<CampaignSummary> {
    let mut a = Vec::new();
    let mut b = Vec::new();
    for seed in spec.seed_list() {
        let (da, db) = seed_dirs(&locate(seed), seed);
        a.push((
            seed,
            seed_metrics(&da.join(isac_record::RunFile::Summary.name()))?,
        ));
        if spec.arm_b.is_some() {
            b.push((
                seed,
                seed_metrics(&db.join(isac_record::RunFile::Summary.name()))?,
            ));
        }
    }
    let paired = spec.arm_b == Some(ArmB::Replay);
    Ok(campaign_of_metrics(
        &a,
        spec.arm_b.map(|_| b.as_slice()),
        paired,
        &Default::default(),
    )?)
}

/// Run (or resume) a campaign.
pub fn campaign(opts: &CampaignOptions) -> Result<CampaignOutput> {
    let t0 = Instant::now();
    if opts.seeds == 0 {
        return Err(CampaignError::NoSeeds.into());
    }
    if opts.seed_start.checked_add(opts.seeds - 1).is_none() {
        return Err(CampaignError::SeedOverflow {
            start: opts.seed_start,
            count: opts.seeds,
        }
        .into());
    }
    if let Some(k) = opts
        .overrides
        .iter()
        .find(|o| o.key.starts_with("eval."))
        .map(|o| &o.text)
    {
        return Err(CampaignError::EvalKeyOnArmA { key: k.clone() }.into());
    }
    let text = opts.scenario_text.as_deref();
    let (scenario, source) = load_or_text(&opts.scenario_file, text, &opts.overrides)?;
    isac_scenario::budget::check_budget(&scenario, &isac_scenario::budget::Budget::default())?;
    let arm_b = arm_b_kind(&opts.vs)?;
    // Check the arm-B settings before running anything.
    match arm_b {
        Some(ArmB::Replay) => {
            check_replay_keys(&opts.vs)?;
            apply_eval(&EvalSettings::default(), &opts.vs)?;
            let all = opts
                .overrides
                .then(&opts.vs.filter(|k| k.starts_with("tracker.")));
            load_or_text(&opts.scenario_file, text, &all).map_err(CampaignError::ArmB)?;
        }
        Some(ArmB::Fresh) => {
            load_or_text(&opts.scenario_file, text, &opts.overrides.then(&opts.vs))
                .map_err(CampaignError::ArmB)?;
        }
        None => {}
    }
    let spec = CampaignSpec {
        scenario_file: opts.scenario_file.clone(),
        scenario_name: scenario.name.clone(),
        scenario_source: source,
        scenario_inline: text.is_some(),
        overrides: opts.overrides.clone(),
        vs: opts.vs.clone(),
        arm_b,
        seed_start: opts.seed_start,
        seeds: opts.seeds,
        targets: scenario.targets.iter().map(|t| t.name.clone()).collect(),
    };
    let seeds: Vec<u64> = spec
        .seed_list()
        .into_iter()
        .filter(|&s| match opts.shard {
            None => true,
            Some(sh) => shard_of(s, spec.seed_start, sh.count) == sh.index,
        })
        .collect();
    if seeds.is_empty() {
        return Err(CampaignError::EmptyShard {
            shard: opts
                .shard
                .map_or("-".into(), |s| format!("{}/{}", s.index, s.count)),
            seeds: spec.seeds,
        }
        .into());
    }
    let dir = opts
        .out_dir
        .clone()
        .unwrap_or_else(|| default_dir(&spec.scenario_name, &spec.overrides, &spec.vs));
    // Refused now if it cannot take files, not after the work.
    isac_record::prepare_out_dir(&dir)?;
    let spec_path = dir.join(isac_record::RunFile::Campaign.name());
    if spec_path.exists() {
        let text = fs::read_to_string(&spec_path)
            .with_context(|| format!("{}: cannot read", spec_path.display()))?;
        let old: CampaignSpec = serde_json::from_str(&text)
            .map_err(|e| anyhow::anyhow!("{}: line {}: {e}", spec_path.display(), e.line()))?;
        if !old.same_settings(&spec) {
            return Err(CampaignError::OtherSettings {
                path: spec_path.clone(),
            }
            .into());
        }
    }
    if opts.shard.is_none() {
        write_json(&spec_path, &spec)?;
    }

    let arms = if arm_b.is_some() { 2 } else { 1 };
    let bar = if opts.progress {
        ProgressBar::new((seeds.len() * arms) as u64)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs ({elapsed}, eta {eta}) {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let jobs = opts
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(jobs).build()?;
    let outcomes: Vec<Result<(u64, bool, bool)>> = pool.install(|| {
        seeds
            .par_iter()
            .map(|&seed| run_seed(&dir, &spec, seed, &bar).with_context(|| format!("seed {seed}")))
            .collect()
    });
    bar.finish_and_clear();
    let (mut ran_a, mut ran_b) = (vec![], vec![]);
    for o in outcomes {
        let (seed, a, b) = o?;
        if a {
            ran_a.push(seed);
        }
        if b {
            ran_b.push(seed);
        }
    }
    let summary = match opts.shard {
        Some(shard) => {
            let marker = ShardMarker {
                spec: spec.clone(),
                shard,
                seeds: seeds.clone(),
            };
            write_json(
                &dir.join(format!("shard-{}-of-{}.json", shard.index, shard.count)),
                &marker,
            )?;
            None
        }
        None => {
            let s = aggregate(&spec, |_| dir.clone())?;
            write_json(&dir.join(isac_record::RunFile::Summary.name()), &s)?;
            Some(s)
        }
    };
    Ok(CampaignOutput {
        dir,
        spec,
        summary,
        ran_a,
        ran_b,
        seeds,
        elapsed_s: t0.elapsed().as_secs_f64(),
    })
}

/// Run what is missing of one seed: arm A, then arm B. Returns what ran.
fn run_seed(
    dir: &Path,
    spec: &CampaignSpec,
    seed: u64,
    bar: &ProgressBar,
) -> Result<(u64, bool, bool)> {
    let (da, db) = seed_dirs(dir, seed);
    let mut ran_a = false;
    if !finished(&da) {
        run(&RunOptions {
            scenario_file: spec.scenario_file.clone(),
            scenario_text: spec.inline_text(),
            overrides: spec.overrides.clone(),
            seed,
            out_dir: Some(da.clone()),
            progress: false,
            e2: Default::default(),
            c2: Default::default(),
            pd_curve: None,
            // A seed directory that did not finish is rerun in place.
            force: true,
            budget: Default::default(),
            threads: 1,
        })?;
        ran_a = true;
    }
    bar.inc(1);
    let mut ran_b = false;
    if let Some(kind) = spec.arm_b {
        if !finished(&db) {
            match kind {
                ArmB::Replay => {
                    replay(&ReplayOptions {
                        run_dir: da,
                        overrides: spec.vs.clone(),
                        settings: EvalSettings::default(),
                        out_dir: Some(db),
                        force: true,
                    })?;
                }
                ArmB::Fresh => {
                    run(&RunOptions {
                        scenario_file: spec.scenario_file.clone(),
                        scenario_text: spec.inline_text(),
                        overrides: spec.overrides.then(&spec.vs),
                        seed,
                        out_dir: Some(db),
                        progress: false,
                        e2: Default::default(),
                        c2: Default::default(),
                        pd_curve: None,
                        // A seed directory that did not finish is rerun in place.
                        force: true,
                        budget: Default::default(),
                        threads: 1,
                    })?;
                }
            }
            ran_b = true;
        }
        bar.inc(1);
    }
    Ok((seed, ran_a, ran_b))
}

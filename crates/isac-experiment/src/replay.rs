//! `isac replay`: re-run only the tracker on a run's recorded detections, with
//! any tracker setting changed, and rescore.
//!
//! The scenario is rebuilt from the run's `manifest.json` (its verbatim
//! `scenario_source` plus the run's overrides), so the truth can be evaluated
//! at any instant. New `--set` keys may only be `tracker.*` (re-run the
//! tracker) or `eval.*` (rescore): a detector, channel, scene or target key
//! would change the detections, which a replay does not regenerate.
//!
//! `eval.*` keys: `eval.timeline` (`sensor` | `wall`), `eval.dilation`,
//! `eval.ttl_s`, `eval.poll_s`, `eval.oracle` (`off` | `own` | `nearest`:
//! one tracker per target fed by the truth, [`crate::oracle`]), and any
//! field of `isac_eval::EvalConfig` (`eval.scoring_gate_m`, `eval.gospa.c_m`,
//! `eval.distance`, ...).
//!
//! On the sensor timeline the tracker steps CPI by CPI exactly as in the run
//! and every published record is scored at its CPI time, so a replay with
//! nothing changed reproduces the run's `summary.json` exactly. The wall
//! timeline is in [`crate::wall`].

pub use crate::error::ReplayError;
use crate::oracle::OracleTracking;
use crate::wall::{ceiling_over_gaps, replay_wall, WallTimeline};
use anyhow::{Context, Result};
use isac_eval::{EvalSettings, Oracle, Summary, Timeline};
use isac_pipeline::engine::{Chain, Quiet, Source, TrackStage, TrackerCounters, Tracking};
use isac_pipeline::record::{git_revision, scoring};
use isac_record::Manifest;
use isac_record::{
    write_tracks_csv, write_tracks_jsonl, write_truth_csv, RunDir, RunDirWriter, RunFile,
};
use isac_scenario::{Overrides, Scenario};
use isac_types::{DetectionReport, TrackRecord};
use serde::{Deserialize, Serialize};
use std::fs;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// True for keys a replay can change: `tracker.*` and `eval.*`.
pub fn is_replay_key(key: &str) -> bool {
    key.starts_with("tracker.") || key.starts_with("eval.")
}

/// Refuse any replay override other than `tracker.*` / `eval.*`, naming it.
pub fn check_replay_keys(o: &Overrides) -> Result<(), ReplayError> {
    match o.outside(&["tracker", "eval"]) {
        None => Ok(()),
        Some(bad) => {
            let section = bad.key.split('.').next().unwrap_or_default();
            Err(ReplayError::Key {
                key: bad.key.clone(),
                message: format!(
                    "a replay re-runs only the tracker on the recorded detections, so `{section}.*` \
                     keys cannot change; use tracker.* or eval.* keys, or a fresh run"
                ),
            })
        }
    }
}

/// `settings` with the `eval.*` overrides among `o` applied in order, then checked.
pub fn apply_eval(settings: &EvalSettings, o: &Overrides) -> Result<EvalSettings, ReplayError> {
    let mut out = settings.clone();
    let err = |e: isac_eval::EvalError| match e {
        isac_eval::EvalError::Config { field, message } => ReplayError::Setting { field, message },
        other => ReplayError::Setting {
            field: "eval".into(),
            message: other.to_string(),
        },
    };
    for x in o.iter() {
        if let Some(k) = x.key.strip_prefix("eval.") {
            let v = serde_json::to_value(&x.value).map_err(|e| ReplayError::Setting {
                field: x.key.clone(),
                message: e.to_string(),
            })?;
            out.set(k, &v).map_err(err)?;
        }
    }
    out.check().map_err(err)?;
    Ok(out)
}

/// What to replay.
#[derive(Debug, Clone)]
pub struct ReplayOptions {
    /// The recorded run directory.
    pub run_dir: PathBuf,
    /// New `tracker.*` / `eval.*` overrides.
    pub overrides: Overrides,
    /// Timeline, TTL, polls and scoring (before `eval.*` overrides).
    pub settings: EvalSettings,
    /// Output directory (default `<RUN_DIR>-replay-<timeline>[-set-<overrides>]`).
    pub out_dir: Option<PathBuf>,
    /// Replace a non-empty output directory (only a run directory).
    pub force: bool,
}

/// A run directory read back.
#[derive(Debug, Clone)]
pub struct RecordedRun {
    /// The directory.
    pub dir: PathBuf,
    /// Its manifest.
    pub manifest: Manifest,
    /// Its detection reports, in CPI order.
    pub reports: Vec<DetectionReport>,
    /// `Some(n)`: the run was interrupted after `n` CPIs (its summary says
    /// `"interrupted": true`); a replay covers those CPIs only.
    pub interrupted_at: Option<u64>,
}

/// What a run's `summary.json` says of an interruption.
#[derive(Deserialize)]
struct Interruption {
    #[serde(default)]
    interrupted: bool,
    cpis: Option<u64>,
}

/// Each CPI's first report: its pair 1's (or only) one.
fn first_pairs(reports: &[DetectionReport]) -> impl Iterator<Item = &DetectionReport> {
    reports.iter().filter(|r| r.pair.is_none_or(|p| p <= 1))
}

/// Read `manifest.json` and `detections.jsonl` of a run directory; errors name
/// the file and line.
pub fn read_run(dir: &Path) -> Result<RecordedRun> {
    let run = RunDir::open(dir)?;
    let manifest: Manifest = run.read_json(RunFile::Manifest)?;
    let reports = run.reports()?;
    let stop: Interruption = run.read_json(RunFile::Summary)?;
    Ok(RecordedRun {
        dir: dir.to_path_buf(),
        manifest,
        interrupted_at: stop
            .interrupted
            .then(|| stop.cpis.unwrap_or(reports.len() as u64)),
        reports,
    })
}

impl RecordedRun {
    /// Rebuild the run's scenario with `extra` overrides after its own.
    pub fn scenario(&self, extra: &Overrides) -> Result<(Scenario, Overrides)> {
        let m = &self.manifest;
        let all = Overrides::parse(&m.overrides)
            .with_context(|| {
                format!(
                    "{}: overrides",
                    self.dir.join(RunFile::Manifest.name()).display()
                )
            })?
            .then(extra);
        let mut s = Scenario::from_toml_str(&m.scenario_source, &m.scenario_file, &all)
            .with_context(|| {
                format!(
                    "{}: scenario_source",
                    self.dir.join(RunFile::Manifest.name()).display()
                )
            })?;
        let det = self.dir.join(RunFile::Detections.name());
        if let Some(n) = self.interrupted_at {
            // An interrupted run is replayed over the CPIs it reached: the
            // scenario ends there, so truth and scores end there too.
            // A scene of several UEs holds one report per pair per CPI.
            let cpis = first_pairs(&self.reports).count();
            if n != cpis as u64 || n > s.cpi_count {
                anyhow::bail!(
                    "{}: the run stopped after {n} CPIs (summary.json) but holds {} reports",
                    det.display(),
                    cpis
                );
            }
            s.cpi_count = n;
        }
        isac_record::check_reports_on_grid(
            &self.reports,
            &det.display().to_string(),
            &s.cpi_grid(),
        )?;
        Ok((s, all))
    }
}

/// A replay's result, before anything is written.
#[derive(Debug, Clone)]
pub struct ReplayResult {
    /// Every record the tracker published (sensor-stamped).
    pub tracks: Vec<TrackRecord>,
    /// Wall timeline only: the scored view (records visible at polls).
    pub visible: Option<Vec<TrackRecord>>,
    /// The scored summary.
    pub summary: Summary,
    /// The tracking stage's counters, as the run writes them (the oracle:
    /// its feed counts).
    pub tracker: Option<TrackerCounters>,
    /// `sum(min(gap, TTL)) / sum(gap)` over the CPI gaps on the timeline's clock.
    pub coverage_ceiling: Option<f64>,
    /// Metric polls (wall timeline), or CPIs scored (sensor timeline).
    pub polls: usize,
    /// Mean gap between CPIs on the timeline's clock, s.
    pub gap_mean_s: Option<f64>,
    /// Largest such gap, s.
    pub gap_max_s: Option<f64>,
}

/// Replay `reports` through a fresh tracker built from `s.tracker`, on the
/// timeline of `settings`, and score.
pub fn replay_records(
    s: &Scenario,
    reports: &[DetectionReport],
    settings: &EvalSettings,
) -> Result<ReplayResult> {
    settings.check()?;
    let gap_stats = |gaps: &[f64]| {
        let mean = (!gaps.is_empty()).then(|| gaps.iter().sum::<f64>() / gaps.len() as f64);
        (mean, gaps.iter().copied().reduce(f64::max))
    };
    match settings.timeline {
        Timeline::Sensor => {
            let tracking: Box<dyn TrackStage + '_> = if settings.oracle == Oracle::Off {
                Box::new(Tracking::new(s)?)
            } else {
                let gate = settings.eval.availability_gate.unwrap_or(s.tracker.gate);
                Box::new(OracleTracking::new(s, settings.oracle, gate)?)
            };
            let mut chain = Chain::new(Source::Recorded(reports.to_vec()));
            chain.scenario = Some(s);
            chain.tracking = Some(tracking);
            let mut scoring = scoring(s, &settings.eval)?;
            let stats = chain.run(&mut scoring, &mut Quiet)?;
            let (tracks, summary) = scoring.finish_scores();
            let times: Vec<f64> = first_pairs(reports).map(|r| r.t).collect();
            let gaps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
            let (gap_mean_s, gap_max_s) = gap_stats(&gaps);
            Ok(ReplayResult {
                tracks,
                visible: None,
                summary,
                tracker: stats.tracker,
                coverage_ceiling: ceiling_over_gaps(&gaps, settings.ttl_s),
                polls: times.len(),
                gap_mean_s,
                gap_max_s,
            })
        }
        Timeline::Wall => {
            if reports.iter().any(|r| r.pair.is_some_and(|p| p > 1)) {
                anyhow::bail!(
                    "the wall-clock timeline replays one report per CPI; these reports \
                     come from several UEs (bistatic pairs): replay them on the sensor \
                     timeline"
                );
            }
            let clock = match settings.dilation {
                Some(x) => WallTimeline::dilated(reports, x)?,
                None => WallTimeline::recorded(reports)?,
            };
            let w = replay_wall(
                s,
                reports,
                &clock,
                settings.ttl_s,
                settings.poll_s,
                &settings.eval,
            )?;
            let (gap_mean_s, gap_max_s) = gap_stats(&clock.gaps_s());
            Ok(ReplayResult {
                tracks: w.tracks,
                visible: Some(w.visible),
                summary: w.summary,
                tracker: Some(TrackerCounters::Tracker(w.tracker)),
                coverage_ceiling: w.coverage_ceiling,
                polls: w.polls.len(),
                gap_mean_s,
                gap_max_s,
            })
        }
    }
}

/// What a replay was, recorded in its manifest under `replay`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ReplayInfo {
    /// The run directory replayed.
    pub replay_of: String,
    /// Overrides added by the replay (`tracker.*`, `eval.*`).
    pub added_overrides: Vec<String>,
    /// Timeline, TTL, polls and scoring in force.
    pub settings: EvalSettings,
    /// Coverage ceiling over the CPI gaps on the timeline's clock.
    pub coverage_ceiling: Option<f64>,
    /// Polls (wall) or CPIs (sensor) scored.
    pub polls: usize,
    /// Mean CPI gap on the timeline's clock, s.
    pub gap_mean_s: Option<f64>,
    /// Largest CPI gap on the timeline's clock, s.
    pub gap_max_s: Option<f64>,
}

/// A replay's `manifest.json`: the run manifest (so a replay can be replayed)
/// plus what the replay was.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ReplayManifest {
    /// The rebuilt run's manifest (overrides include the replay's `tracker.*`).
    #[serde(flatten)]
    pub run: Manifest,
    /// The replay.
    pub replay: ReplayInfo,
}

/// What a replay wrote.
#[derive(Debug, Clone)]
pub struct ReplayOutput {
    /// Output directory.
    pub dir: PathBuf,
    /// The replay's result.
    pub result: ReplayResult,
    /// What the replay was.
    pub info: ReplayInfo,
}

/// Default output directory of a replay: `<RUN_DIR>-replay-<timeline>`, with
/// `-set-<overrides>` when there are any (readable, as a run's).
pub fn default_replay_dir_with(
    run_dir: &Path,
    settings: &EvalSettings,
    overrides: &Overrides,
) -> PathBuf {
    let d = default_replay_dir(run_dir, settings);
    if overrides.is_empty() {
        return d;
    }
    let name = d
        .file_name()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    d.with_file_name(isac_record::sanitize_component(&format!(
        "{name}{}",
        isac_record::readable_set(&overrides.texts())
    )))
}

/// Default output directory of a replay without overrides.
pub fn default_replay_dir(run_dir: &Path, settings: &EvalSettings) -> PathBuf {
    let base = run_dir
        .file_name()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "run".into());
    let suffix = match (settings.timeline, settings.dilation) {
        (Timeline::Sensor, _) => "sensor".to_string(),
        (Timeline::Wall, None) => "wall".to_string(),
        (Timeline::Wall, Some(x)) => format!("wall-x{x}"),
    };
    run_dir.with_file_name(format!("{base}-replay-{suffix}"))
}

/// Replay a run directory and write the replay's run files.
pub fn replay(opts: &ReplayOptions) -> Result<ReplayOutput> {
    check_replay_keys(&opts.overrides)?;
    let settings = apply_eval(&opts.settings, &opts.overrides)?;
    let run = read_run(&opts.run_dir)?;
    let (s, all) = run.scenario(&opts.overrides.filter(|k| k.starts_with("tracker.")))?;
    let result = replay_records(&s, &run.reports, &settings)?;
    let dir = opts
        .out_dir
        .clone()
        .unwrap_or_else(|| default_replay_dir_with(&opts.run_dir, &settings, &opts.overrides));
    if dir == opts.run_dir {
        anyhow::bail!(
            "{}: a replay may not overwrite the run it replays",
            dir.display()
        );
    }
    let out = RunDirWriter::create(&dir, opts.force)?;
    let m = &run.manifest;
    let info = ReplayInfo {
        replay_of: opts.run_dir.display().to_string(),
        added_overrides: opts.overrides.texts(),
        settings,
        coverage_ceiling: result.coverage_ceiling,
        polls: result.polls,
        gap_mean_s: result.gap_mean_s,
        gap_max_s: result.gap_max_s,
    };
    let manifest = ReplayManifest {
        run: s.manifest(
            &m.scenario_file,
            &m.scenario_source,
            &all,
            m.seed,
            m.stages.channel.clone(),
            git_revision(),
        ),
        replay: info.clone(),
    };
    if manifest.run.git_revision != m.git_revision {
        tracing::warn!(
            recorded = ?m.git_revision,
            now = ?manifest.run.git_revision,
            "the run was recorded by another build; a replay reproduces it only if the tracker and scorer are unchanged"
        );
    }
    out.write_json(RunFile::Manifest, &manifest)?;
    let create = |f: RunFile| -> Result<BufWriter<fs::File>> {
        let p = out.file(f);
        Ok(BufWriter::new(fs::File::create(&p).with_context(|| {
            format!("{}: cannot create", p.display())
        })?))
    };
    let recorded = RunDir::open(&opts.run_dir)?;
    for f in [RunFile::Detections, RunFile::DetectionSummary] {
        out.copy_from(&recorded, f)?;
    }
    write_truth_csv(create(RunFile::Truth)?, &s.all_truth())?;
    write_tracks_csv(create(RunFile::TracksCsv)?, &result.tracks)?;
    write_tracks_jsonl(create(RunFile::TracksJsonl)?, &result.tracks)?;
    if let Some(v) = &result.visible {
        write_tracks_jsonl(create(RunFile::Visible)?, v)?;
    }
    let report = isac_pipeline::report::RunReport::scored(
        result.summary.clone(),
        isac_pipeline::report::RunBlocks {
            tracker: result.tracker.clone(),
            ..Default::default()
        },
    );
    out.write_json(RunFile::Summary, &report)?;
    let dir = out.commit()?;
    Ok(ReplayOutput { dir, result, info })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_tracker_and_eval_keys_are_replayable() {
        let o = Overrides::parse(&["tracker.association=jpda", "eval.scoring_gate_m=10"]).unwrap();
        check_replay_keys(&o).unwrap();
        let st = apply_eval(&EvalSettings::default(), &o).unwrap();
        assert_eq!(st.eval.scoring_gate_m, 10.0);
        for bad in [
            "detector.pfa=1e-3",
            "channel.noise=false",
            "targets.0.rcs_dbsm=0",
        ] {
            let e = check_replay_keys(&Overrides::parse(&[bad]).unwrap())
                .unwrap_err()
                .to_string();
            assert!(
                e.contains(bad.split('=').next().unwrap()) && e.contains("tracker"),
                "{e}"
            );
        }
        let wall = EvalSettings {
            timeline: Timeline::Wall,
            ..EvalSettings::default()
        };
        let st = apply_eval(&wall, &Overrides::parse(&["eval.dilation=17"]).unwrap()).unwrap();
        assert_eq!(st.dilation, Some(17.0));
        let e = apply_eval(&wall, &Overrides::parse(&["eval.oracle=own"]).unwrap())
            .unwrap_err()
            .to_string();
        assert!(e.contains("eval.oracle") && e.contains("sensor"), "{e}");
    }
}

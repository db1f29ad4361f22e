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

use crate::engine::{Chain, Quiet, Source, TrackStage, TrackerCounters, Tracking};
use crate::manifest::Manifest;
use crate::oracle::{Oracle, OracleTracking};
use crate::recorder::Scoring;
use crate::run::all_truth;
use crate::wall::{ceiling_over_gaps, replay_wall, WallTimeline};
use anyhow::{Context, Result};
use isac_eval::{EvalConfig, Summary};
use isac_record::{
    write_tracks_csv, write_tracks_jsonl, write_truth_csv, RunDir, RunDirWriter, RunFile,
};
use isac_scenario::overrides::{parse_override, parse_value};
use isac_scenario::Scenario;
use isac_types::{DetectionReport, TrackRecord};
use serde::{Deserialize, Serialize};
use std::fs;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// A replay input or setting that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// A `--set` key a replay cannot honour.
    #[error("--set `{key}`: {message}")]
    Key {
        /// The key as given.
        key: String,
        /// Why.
        message: String,
    },
    /// A replay or evaluation setting with a bad value.
    #[error("setting `{field}`: {message}")]
    Setting {
        /// The setting (`dilation`, `ttl_s`, `eval.scoring_gate_m`, ...).
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A malformed line of a run file.
    #[error("{file}: line {line}: {message}")]
    Input {
        /// The file.
        file: String,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// Which clock publication and scoring follow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Timeline {
    /// The sensor's own CPI cadence: every record scored at its CPI time.
    #[default]
    Sensor,
    /// A wall clock (recorded or dilated) with a TTL track store and polls.
    Wall,
}

impl std::str::FromStr for Timeline {
    type Err = ReplayError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().trim_matches('"') {
            "sensor" => Ok(Timeline::Sensor),
            "wall" => Ok(Timeline::Wall),
            other => Err(ReplayError::Setting {
                field: "timeline".into(),
                message: format!("expected `sensor` or `wall`, got `{other}`"),
            }),
        }
    }
}

/// How a replay publishes and scores (everything that is not a scenario key).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplaySettings {
    /// Sensor or wall timeline.
    pub timeline: Timeline,
    /// Wall timeline only: sensor time x this factor instead of the recorded `wall_s`.
    pub dilation: Option<f64>,
    /// Track-store TTL on the wall clock, s.
    pub ttl_s: f64,
    /// Metric poll period on the wall clock, s.
    pub poll_s: f64,
    /// Scoring constants.
    pub eval: EvalConfig,
    /// Sensor timeline only: one tracker per target fed by the truth (`eval.oracle`).
    #[serde(default)]
    pub oracle: Oracle,
}

impl Default for ReplaySettings {
    fn default() -> Self {
        ReplaySettings {
            timeline: Timeline::Sensor,
            dilation: None,
            ttl_s: 5.0,
            poll_s: 1.0,
            eval: EvalConfig::default(),
            oracle: Oracle::Off,
        }
    }
}

/// True for keys a replay can change: `tracker.*` and `eval.*`.
pub fn is_replay_key(key: &str) -> bool {
    key.starts_with("tracker.") || key.starts_with("eval.")
}

/// `--set` arguments of a replay, split by what they change.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SplitOverrides {
    /// `tracker.*` overrides, applied to the rebuilt scenario.
    pub tracker: Vec<String>,
    /// `eval.*` settings as `(key without "eval.", value)`.
    pub eval: Vec<(String, String)>,
}

/// Split replay `--set` arguments; any key other than `tracker.*` / `eval.*` is
/// refused, naming it.
pub fn split_overrides(args: &[String]) -> Result<SplitOverrides, ReplayError> {
    let mut out = SplitOverrides::default();
    for a in args {
        let (k, v) = parse_override(a).map_err(|e| ReplayError::Key {
            key: a.clone(),
            message: e.to_string(),
        })?;
        if let Some(rest) = k.strip_prefix("eval.") {
            out.eval.push((rest.to_string(), v));
        } else if k.starts_with("tracker.") {
            out.tracker.push(a.clone());
        } else {
            let section = k.split('.').next().unwrap_or_default();
            return Err(ReplayError::Key {
                key: k.clone(),
                message: format!(
                    "a replay re-runs only the tracker on the recorded detections, so `{section}.*` \
                     keys cannot change; use tracker.* or eval.* keys, or a fresh `isac run`"
                ),
            });
        }
    }
    Ok(out)
}

fn positive_seconds(field: &str, v: &str) -> Result<f64, ReplayError> {
    let x: f64 = v.trim().parse().map_err(|_| ReplayError::Setting {
        field: field.into(),
        message: format!("expected a number, got `{v}`"),
    })?;
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(ReplayError::Setting {
            field: field.into(),
            message: format!("must be positive and finite, got {x}"),
        })
    }
}

impl ReplaySettings {
    /// Apply `eval.*` settings (keys without the `eval.` prefix) in order.
    pub fn apply(&mut self, eval: &[(String, String)]) -> Result<(), ReplayError> {
        for (k, v) in eval {
            match k.as_str() {
                "timeline" => self.timeline = v.parse()?,
                "dilation" => self.dilation = Some(positive_seconds("eval.dilation", v)?),
                "ttl_s" => self.ttl_s = positive_seconds("eval.ttl_s", v)?,
                "poll_s" => self.poll_s = positive_seconds("eval.poll_s", v)?,
                "oracle" => {
                    self.oracle = v.parse().map_err(|m| ReplayError::Setting {
                        field: "eval.oracle".into(),
                        message: m,
                    })?
                }
                _ => self.eval = set_eval_field(&self.eval, k, v)?,
            }
        }
        self.check()
    }

    /// Check the settings; errors name the field.
    pub fn check(&self) -> Result<(), ReplayError> {
        for (field, v) in [("ttl_s", self.ttl_s), ("poll_s", self.poll_s)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ReplayError::Setting {
                    field: field.into(),
                    message: format!("must be positive and finite, got {v}"),
                });
            }
        }
        if self.oracle != Oracle::Off && self.timeline == Timeline::Wall {
            return Err(ReplayError::Setting {
                field: "eval.oracle".into(),
                message: "the oracle replays the sensor timeline only (drop eval.timeline=wall)"
                    .into(),
            });
        }
        if let Some(x) = self.dilation {
            if self.timeline == Timeline::Sensor {
                return Err(ReplayError::Setting {
                    field: "dilation".into(),
                    message: "a dilation applies to the wall timeline only (--timeline wall)"
                        .into(),
                });
            }
            if !(x.is_finite() && x > 0.0) {
                return Err(ReplayError::Setting {
                    field: "dilation".into(),
                    message: format!("must be positive and finite, got {x}"),
                });
            }
        }
        self.eval.validate().map_err(|e| ReplayError::Setting {
            field: "eval".into(),
            message: e.to_string(),
        })
    }
}

/// Set one dotted field of an `EvalConfig` through its JSON form, so unknown
/// fields and wrong types are refused by its own deserializer.
fn set_eval_field(cfg: &EvalConfig, key: &str, value: &str) -> Result<EvalConfig, ReplayError> {
    let err = |m: String| ReplayError::Setting {
        field: format!("eval.{key}"),
        message: m,
    };
    let mut root = serde_json::to_value(cfg).map_err(|e| err(e.to_string()))?;
    let v = serde_json::to_value(parse_value(value)).map_err(|e| err(e.to_string()))?;
    let parts: Vec<&str> = key.split('.').collect();
    let mut cur = &mut root;
    for p in &parts {
        let obj = cur
            .as_object_mut()
            .ok_or_else(|| err(format!("`{p}` goes below a value that is not a table")))?;
        if !obj.contains_key(*p) {
            return Err(err(format!(
                "unknown key `{p}`; eval keys are timeline, dilation, ttl_s, poll_s and the \
                 EvalConfig fields (docs/metrics.md)"
            )));
        }
        cur = obj.entry(p.to_string()).or_insert(serde_json::Value::Null);
    }
    *cur = v;
    serde_json::from_value(root).map_err(|e| err(e.to_string()))
}

/// What to replay.
#[derive(Debug, Clone)]
pub struct ReplayOptions {
    /// The recorded run directory.
    pub run_dir: PathBuf,
    /// New `tracker.*` / `eval.*` overrides.
    pub overrides: Vec<String>,
    /// Timeline, TTL, polls and scoring (before `eval.*` overrides).
    pub settings: ReplaySettings,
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
    pub fn scenario(&self, extra: &[String]) -> Result<(Scenario, Vec<String>)> {
        let m = &self.manifest;
        let mut all = m.overrides.clone();
        all.extend(extra.iter().cloned());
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
            if n != self.reports.len() as u64 || n > s.cpi_count {
                anyhow::bail!(
                    "{}: the run stopped after {n} CPIs (summary.json) but holds {} reports",
                    det.display(),
                    self.reports.len()
                );
            }
            s.cpi_count = n;
        }
        isac_record::check_reports_on_grid(
            &self.reports,
            &det.display().to_string(),
            &cpi_grid(&s),
        )?;
        Ok((s, all))
    }
}

/// The CPI reference times of `s`, which every record of its runs lies on.
pub fn cpi_grid(s: &Scenario) -> isac_record::CpiGrid {
    isac_record::CpiGrid {
        cpis: s.cpi_count,
        first_s: s.cpi_time_s(0),
        step_s: s.waveform.cpi_duration_s,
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
    settings: &ReplaySettings,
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
            let mut scoring = Scoring::new(s, &settings.eval)?;
            let stats = chain.run(&mut scoring, &mut Quiet)?;
            let (tracks, summary) = scoring.finish_scores();
            let gaps: Vec<f64> = reports.windows(2).map(|w| w[1].t - w[0].t).collect();
            let (gap_mean_s, gap_max_s) = gap_stats(&gaps);
            Ok(ReplayResult {
                tracks,
                visible: None,
                summary,
                tracker: stats.tracker,
                coverage_ceiling: ceiling_over_gaps(&gaps, settings.ttl_s),
                polls: reports.len(),
                gap_mean_s,
                gap_max_s,
            })
        }
        Timeline::Wall => {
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
    pub settings: ReplaySettings,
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
    settings: &ReplaySettings,
    overrides: &[String],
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
        isac_record::readable_set(overrides)
    )))
}

/// Default output directory of a replay without overrides.
pub fn default_replay_dir(run_dir: &Path, settings: &ReplaySettings) -> PathBuf {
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
    let split = split_overrides(&opts.overrides)?;
    let mut settings = opts.settings.clone();
    settings.apply(&split.eval)?;
    let run = read_run(&opts.run_dir)?;
    let (s, all) = run.scenario(&split.tracker)?;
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
        added_overrides: opts.overrides.clone(),
        settings,
        coverage_ceiling: result.coverage_ceiling,
        polls: result.polls,
        gap_mean_s: result.gap_mean_s,
        gap_max_s: result.gap_max_s,
    };
    let manifest = ReplayManifest {
        run: Manifest::new(
            &s,
            &m.scenario_file,
            &m.scenario_source,
            &all,
            m.seed,
            m.stages.channel.clone(),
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
    write_truth_csv(create(RunFile::Truth)?, &all_truth(&s))?;
    write_tracks_csv(create(RunFile::TracksCsv)?, &result.tracks)?;
    write_tracks_jsonl(create(RunFile::TracksJsonl)?, &result.tracks)?;
    if let Some(v) = &result.visible {
        write_tracks_jsonl(create(RunFile::Visible)?, v)?;
    }
    let report = crate::report::RunReport::scored(
        result.summary.clone(),
        crate::report::RunBlocks {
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
        let s = split_overrides(&[
            "tracker.association=jpda".into(),
            "eval.scoring_gate_m=10".into(),
        ])
        .unwrap();
        assert_eq!(s.tracker, vec!["tracker.association=jpda".to_string()]);
        assert_eq!(s.eval, vec![("scoring_gate_m".into(), "10".into())]);
        for bad in [
            "detector.pfa=1e-3",
            "channel.noise=false",
            "targets.0.rcs_dbsm=0",
        ] {
            let e = split_overrides(&[bad.into()]).unwrap_err().to_string();
            assert!(
                e.contains(bad.split('=').next().unwrap()) && e.contains("tracker"),
                "{e}"
            );
        }
    }

    #[test]
    fn eval_settings_parse_and_bad_ones_are_named() {
        let mut st = ReplaySettings::default();
        st.apply(&[
            ("timeline".into(), "wall".into()),
            ("dilation".into(), "17".into()),
            ("scoring_gate_m".into(), "10".into()),
            ("gospa.c_m".into(), "30".into()),
            ("distance".into(), "3d".into()),
        ])
        .unwrap();
        assert_eq!(st.timeline, Timeline::Wall);
        assert_eq!(st.dilation, Some(17.0));
        assert_eq!(st.eval.scoring_gate_m, 10.0);
        assert_eq!(st.eval.gospa.c_m, 30.0);
        assert_eq!(st.eval.distance, isac_eval::DistanceMode::ThreeD);
        let e = ReplaySettings::default()
            .apply(&[("radius".into(), "1".into())])
            .unwrap_err()
            .to_string();
        assert!(e.contains("eval.radius"), "{e}");
        let e = ReplaySettings::default()
            .apply(&[("dilation".into(), "17".into())])
            .unwrap_err()
            .to_string();
        assert!(e.contains("dilation") && e.contains("wall"), "{e}");
        let e = ReplaySettings::default()
            .apply(&[("scoring_gate_m".into(), "-1".into())])
            .unwrap_err()
            .to_string();
        assert!(e.contains("scoring_gate_m"), "{e}");
        let mut st = ReplaySettings::default();
        st.apply(&[("oracle".into(), "nearest".into())]).unwrap();
        assert_eq!(st.oracle, Oracle::Nearest);
        let e = ReplaySettings::default()
            .apply(&[("oracle".into(), "truth".into())])
            .unwrap_err()
            .to_string();
        assert!(e.contains("eval.oracle") && e.contains("`truth`"), "{e}");
        let e = ReplaySettings::default()
            .apply(&[
                ("timeline".into(), "wall".into()),
                ("oracle".into(), "own".into()),
            ])
            .unwrap_err()
            .to_string();
        assert!(e.contains("eval.oracle") && e.contains("sensor"), "{e}");
    }
}

//! `isac run`: the main job. Loads a scenario, runs channel -> PHY -> tracker
//! CPI by CPI on the sensor timeline, scores the result and writes the run
//! directory (DESIGN.md section 4).

use crate::manifest::Manifest;
use crate::runner::{run_chain, run_chain_over_link, Observer, Sensing, Tracking};
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use isac_eval::detector::TargetDetections;
use isac_eval::{EvalConfig, RunData, Summary};
use isac_record::{write_json, write_truth_csv};
use isac_record::{DetectionsFile, TracksFiles};
use isac_runtime::{Collect, DetectionSink, TrackSink};
use isac_scenario::Scenario;
use isac_types::{DetectionReport, PdCurve, PdCurvePoint, TrackRecord, TrackSet, TruthSample};
use serde::Serialize;
use std::fs;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::Instant;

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
    /// Show a progress bar (when stderr is a terminal).
    pub progress: bool,
    /// The E2 arrow: in process (default) or E2AP over a loopback socket.
    pub e2: E2Link,
    /// The SAPIENT export: to an embedded fusion node (the `isac run`
    /// default), an external one, or off (campaigns, tests of the chain alone).
    pub c2: C2Link,
    /// The detector's Pd(S/N) curve for the SAPIENT confidence (default: the
    /// paper profile's characterization shipped with the binary).
    pub pd_curve: Option<PdCurve>,
    /// Replace a non-empty output directory (only a run directory).
    pub force: bool,
    /// Size limits checked before anything is written.
    pub budget: crate::rundir::Budget,
}

/// How the detection reports reach the tracker.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum E2Link {
    /// A function call (no E2AP).
    #[default]
    InProcess,
    /// E2AP over TCP on loopback (non-standard 4-byte length framing), with
    /// `e2.pcap` of every PDU.
    Tcp,
}

/// Where the tracks are exported over SAPIENT.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum C2Link {
    /// No export.
    #[default]
    Off,
    /// An embedded validating fusion node on loopback, recording
    /// `sapient.capture` and `sapient.jsonl` into the run directory.
    Embedded,
    /// An external fusion node or middleware at `HOST:PORT`.
    External(String),
}

impl RunOptions {
    /// Options for `scenario_file` with `seed`: no overrides, default
    /// directory, no progress bar, links in process, no export.
    pub fn new(scenario_file: impl Into<String>, seed: u64) -> RunOptions {
        RunOptions {
            scenario_file: scenario_file.into(),
            overrides: Vec::new(),
            seed,
            out_dir: None,
            progress: false,
            e2: E2Link::InProcess,
            c2: C2Link::Off,
            pd_curve: None,
            force: false,
            budget: crate::rundir::Budget::default(),
        }
    }
}

/// The paper profile's Pd(S/N) curve as `isac characterize` measured it
/// (`data/characterization-paper.json`, written by `isac characterize --seeds 1,2,3,4,5,6,7,8,9,10`
/// on the paper-profile scenarios).
pub fn default_pd_curve() -> PdCurve {
    let c: crate::characterize::Characterization =
        serde_json::from_str(include_str!("../data/characterization-paper.json"))
            .expect("the shipped characterization parses");
    pd_curve_of(&c)
}

/// The Pd(S/N) curve of a characterization (points with a measured S/N).
pub fn pd_curve_of(c: &crate::characterize::Characterization) -> PdCurve {
    PdCurve::new(
        c.pd_curve
            .iter()
            .filter_map(|p| {
                p.snr_db_median
                    .map(|snr_db| PdCurvePoint { snr_db, pd: p.pd })
            })
            .collect(),
    )
}

/// The ASM's settings for a scenario: the array and UE where the scene has
/// them, the gate the detector processes, a node id fixed by the scenario
/// and seed (so reruns register as the same sensor).
pub fn asm_config(s: &Scenario, seed: u64) -> isac_sapient::AsmConfig {
    let g = s.geometry();
    let (_, gate_max) = s.range_gate_m();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in s.name.bytes().chain(seed.to_le_bytes()) {
        h = (h ^ b as u64).wrapping_mul(0x1000_0000_01b3);
    }
    let lo = h.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    // A version-4, variant-1 UUID from the two hashes.
    let hex = format!("{h:016x}{lo:016x}");
    let node_id = format!(
        "{}-{}-4{}-{}{}-{}",
        &hex[0..8],
        &hex[8..12],
        &hex[13..16],
        ["8", "9", "a", "b"][(lo & 3) as usize],
        &hex[17..20],
        &hex[20..32]
    );
    isac_sapient::AsmConfig {
        node_id,
        gnb_enu_m: [g.gnb_m.x, g.gnb_m.y, g.gnb_m.z],
        ue_enu_m: [g.ue_m.x, g.ue_m.y, g.ue_m.z],
        array_boresight_deg: s.gnb.boresight_deg,
        max_excess_range_m: gate_max,
        ..isac_sapient::AsmConfig::default()
    }
}

/// Wall-clock cost of a run, per stage.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Timing {
    /// CPIs processed.
    pub cpis: u64,
    /// Sensor time covered, s.
    pub sensor_s: f64,
    /// Channel synthesis, s.
    pub channel_s: f64,
    /// PHY sensing, s.
    pub phy_s: f64,
    /// Tracker, s.
    pub tracker_s: f64,
    /// Whole run including scoring and I/O, s.
    pub total_s: f64,
    /// Sensor time / total wall time (> 1: faster than real time).
    pub realtime_factor: f64,
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// The run directory.
    pub dir: PathBuf,
    /// CPIs processed.
    pub cpis: u64,
    /// The scored summary (also in `summary.json`).
    pub summary: Summary,
    /// Per-target detection summary.
    pub detections: Vec<TargetDetections>,
    /// Timing.
    pub timing: Timing,
    /// Detections the detector dropped to a capacity cap, summed over CPIs.
    pub dropped: u64,
}

/// Load a scenario (a file, or the name of an embedded one) with overrides,
/// returning it and its source text.
pub fn load(file: &str, overrides: &[String]) -> Result<(Scenario, String)> {
    Ok(isac_scenario::catalog::load(file, overrides)?)
}

/// Truth of every CPI of the run.
pub fn all_truth(s: &Scenario) -> Vec<TruthSample> {
    (0..s.cpi_count).flat_map(|k| s.truth_at_cpi(k)).collect()
}

/// Score tracks against truth and detections with the scenario's settings.
pub fn score_run(
    s: &Scenario,
    truth: &[TruthSample],
    tracks: &[TrackRecord],
    reports: &[DetectionReport],
) -> Result<Summary> {
    Ok(score_run_with_table(s, truth, tracks, reports)?.0)
}

/// A progress bar as a runner observer.
struct Progress(ProgressBar);

impl Observer for Progress {
    fn cpi_done(&mut self, _cpi: u64, _total: u64) {
        self.0.inc(1);
    }
}

/// Run the chain and write the run directory.
pub fn run(opts: &RunOptions) -> Result<RunOutput> {
    run_observed(opts, &mut crate::observe::NoRunObserver)
}

/// [`run`], telling `observer` about the run as it goes (a dashboard).
pub fn run_observed(
    opts: &RunOptions,
    observer: &mut dyn crate::observe::RunObserver,
) -> Result<RunOutput> {
    let t_start = Instant::now();
    let (scenario, source) = load(&opts.scenario_file, &opts.overrides)?;
    let s = &scenario;
    // Every stage's settings and the run's size are checked before anything exists.
    let projected = crate::rundir::check_budget(s, &opts.budget)?;
    let sensing = Sensing::new(s, opts.seed)?;
    let tracking = Tracking::new(s)?;
    let final_dir = opts
        .out_dir
        .clone()
        .unwrap_or_else(|| crate::rundir::default_run_dir(&s.name, opts.seed, &opts.overrides));
    let staging = crate::rundir::Staging::begin(&final_dir, opts.force)?;
    let dir = staging.path().to_path_buf();
    tracing::info!(scenario = %s.name, seed = opts.seed, cpis = s.cpi_count,
        projected_mb = projected.output_bytes / 1_000_000, dir = %final_dir.display(), "run start");
    let channel = serde_json::to_value(sensing.channel().manifest())?;
    let manifest = Manifest::new(
        s,
        &opts.scenario_file,
        &source,
        &opts.overrides,
        opts.seed,
        channel,
    );
    write_json(&dir.join("manifest.json"), &manifest)?;

    let mut det_file = DetectionsFile::create(&dir.join("detections.jsonl"))?;
    let mut track_files = TracksFiles::create(&dir)?;
    let mut sets: Collect<TrackSet> = Collect::default();
    let bar = if opts.progress {
        ProgressBar::new(s.cpi_count)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} CPIs ({per_sec}, {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut progress = Progress(bar);
    observer.run_started(s, opts.seed, &dir);

    // SAPIENT: a fusion node (embedded or external) and our ASM as a track sink.
    let (fusion, c2_addr) = start_c2(&opts.c2, &dir)?;
    let mut exporter = match &c2_addr {
        Some(addr) => Some(isac_sapient::SapientExporter::spawn(
            asm_config(s, opts.seed),
            opts.pd_curve.clone().unwrap_or_else(default_pd_curve),
            addr.clone(),
        )?),
        None => None,
    };
    if let Some(x) = &exporter {
        observer.sapient_attached(x.live());
    }

    let mut e2_summary = None;
    let (stats, reports) = {
        let mut sinks: Vec<&mut dyn TrackSink> = vec![&mut track_files, &mut sets];
        if let Some(x) = exporter.as_mut() {
            sinks.push(x);
        }
        match opts.e2 {
            E2Link::InProcess => {
                let mut reports: Collect<DetectionReport> = Collect::default();
                let stats = run_chain(
                    sensing,
                    tracking,
                    &mut [&mut det_file, &mut reports],
                    &mut sinks,
                    &mut crate::observe::Both(&mut progress, &mut *observer),
                )?;
                (stats, reports.items)
            }
            E2Link::Tcp => {
                let loopback: std::net::SocketAddr = "127.0.0.1:0".parse()?;
                let (mut xapp, xapp_stats) = isac_e2::XApp::listen(
                    loopback,
                    isac_e2::XAppConfig {
                        pcap: Some(dir.join("e2.pcap")),
                        ..isac_e2::XAppConfig::default()
                    },
                )?;
                let (node, node_stats) =
                    isac_e2::E2Node::connect(xapp.local_addr(), isac_e2::NodeConfig::default())?;
                let (stats, reports) = run_chain_over_link(
                    sensing,
                    tracking,
                    node,
                    &mut xapp,
                    &mut sinks,
                    &mut crate::observe::Both(&mut progress, &mut *observer),
                )?;
                for r in &reports {
                    det_file.send_report(r)?;
                }
                det_file.finish()?;
                xapp.shutdown();
                e2_summary = Some(xapp_stats.snapshot().summary(Some(&node_stats.snapshot())));
                (stats, reports)
            }
        }
    };
    progress.0.finish_and_clear();
    if stats.dropped > 0 {
        tracing::warn!(
            dropped = stats.dropped,
            "detector capacity caps dropped cells; see detections.jsonl `dropped`"
        );
    }
    let tracks: Vec<TrackRecord> = sets.items.into_iter().flat_map(|t| t.records).collect();
    let mut detsum = crate::detsummary::for_scenario(s);
    for r in &reports {
        crate::detsummary::add(&mut detsum, s, r);
    }

    let truth = all_truth(s);
    write_truth_csv(
        BufWriter::new(fs::File::create(dir.join("truth.csv"))?),
        &truth,
    )?;
    let (mut summary, rows) = score_run_with_table(s, &truth, &tracks, &reports)?;
    write_metrics_per_cpi(&dir.join("metrics_per_cpi.csv"), &rows)?;
    summary.e2 = e2_summary.map(serde_json::to_value).transpose()?;
    summary.tracker = Some(serde_json::to_value(stats.tracker)?);
    if let Some(x) = exporter {
        let outcome = x.outcome();
        let fusion_summary = fusion.map(|f| f.stop());
        summary.sapient = Some(sapient_block(&summary, &outcome, fusion_summary.as_ref())?);
    }
    let speed = crate::timing::chain_speed(&stats, t_start.elapsed().as_secs_f64());
    crate::timing::write_summary(&dir, &summary, &speed)?;
    let detections = detsum.rows();
    write_json(&dir.join("detection_summary.json"), &detections)?;
    let mut timing = Timing {
        cpis: stats.cpis,
        sensor_s: stats.sensor_s,
        channel_s: stats.stages.channel_s,
        phy_s: stats.stages.phy_s,
        tracker_s: stats.stages.tracker_s,
        ..Timing::default()
    };
    timing.total_s = t_start.elapsed().as_secs_f64();
    timing.realtime_factor = timing.sensor_s / timing.total_s.max(1e-9);
    write_json(&dir.join("timing.json"), &timing)?;
    let dir = staging.commit()?;
    observer.run_finished(&dir);
    tracing::info!(dir = %dir.display(), cpis = s.cpi_count, realtime_factor = timing.realtime_factor, "run end");
    Ok(RunOutput {
        dir,
        cpis: s.cpi_count,
        summary,
        detections,
        timing,
        dropped: stats.dropped,
    })
}

/// The SAPIENT side of a run: the embedded fusion node (capturing into
/// `dir`) when asked for, and the address the exporter connects to.
pub(crate) fn start_c2(
    c2: &C2Link,
    dir: &Path,
) -> Result<(Option<isac_sapient::RunningFusion>, Option<String>)> {
    let fusion = match c2 {
        C2Link::Embedded => Some(
            isac_sapient::RunningFusion::start(
                "127.0.0.1:0",
                isac_sapient::FusionConfig {
                    capture: Some(dir.join("sapient.capture")),
                    jsonl: Some(dir.join("sapient.jsonl")),
                    ..isac_sapient::FusionConfig::default()
                },
            )
            .context("embedded SAPIENT fusion node")?,
        ),
        _ => None,
    };
    let addr = match (c2, &fusion) {
        (C2Link::External(a), _) => Some(a.clone()),
        (_, Some(f)) => Some(f.addr().to_string()),
        _ => None,
    };
    Ok((fusion, addr))
}

/// The `sapient` block of `summary.json`: the ASM's counters, the object
/// ids per track and per true target (through the tracks' scored truths),
/// and the fusion node's validation summary when it was ours.
pub(crate) fn sapient_block(
    summary: &Summary,
    outcome: &isac_sapient::AsmOutcome,
    fusion: Option<&isac_sapient::FusionSummary>,
) -> Result<serde_json::Value> {
    let mut per_target: std::collections::BTreeMap<String, std::collections::BTreeSet<String>> =
        summary
            .targets
            .keys()
            .map(|k| (k.clone(), Default::default()))
            .collect();
    for t in &summary.track_quality.tracks {
        if let Some(ids) = outcome.object_ids_by_track.get(&t.id) {
            for truth in &t.truths {
                per_target
                    .entry(truth.clone())
                    .or_default()
                    .extend(ids.iter().cloned());
            }
        }
    }
    let mut v = serde_json::to_value(&outcome.stats)?;
    let obj = v.as_object_mut().expect("stats serialize as an object");
    obj.insert(
        "object_ids_by_track".into(),
        serde_json::to_value(&outcome.object_ids_by_track)?,
    );
    obj.insert(
        "object_ids_by_target".into(),
        serde_json::to_value(&per_target)?,
    );
    if let Some(f) = fusion {
        obj.insert("fusion_node".into(), serde_json::to_value(f)?);
    }
    Ok(v)
}

/// Score and also return the per-CPI rows of `metrics_per_cpi.csv`.
pub fn score_run_with_table(
    s: &Scenario,
    truth: &[TruthSample],
    tracks: &[TrackRecord],
    reports: &[DetectionReport],
) -> Result<(Summary, Vec<isac_eval::PerCpiRow>)> {
    let g = s.geometry();
    let data = RunData {
        truth,
        tracks,
        detections: reports,
        geometry: &g,
        scoring: &crate::scoring::scoring_settings(&s.tracker),
    };
    Ok(isac_eval::score_with_table(&data, &EvalConfig::default())?)
}

/// Write `metrics_per_cpi.csv`: one row per CPI (GOSPA and its parts,
/// coverage, live and confirmed track counts; docs/metrics.md).
pub fn write_metrics_per_cpi(path: &Path, rows: &[isac_eval::PerCpiRow]) -> Result<()> {
    let f = fs::File::create(path).with_context(|| format!("{}: cannot create", path.display()))?;
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(BufWriter::new(f));
    for r in rows {
        w.serialize(r)?;
    }
    w.flush()?;
    Ok(())
}

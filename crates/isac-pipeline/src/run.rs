//! `isac run`: the main job. Loads a scenario, runs channel -> PHY -> tracker
//! CPI by CPI on the sensor timeline, scores the result and writes the run
//! directory (DESIGN.md section 4).

use crate::engine::{Chain, Link, Observer, Pacing, Sensing, Source, Threading, Tracking};
pub use crate::options::{C2Link, E2Link, RunOptions};
pub use crate::report::RunOutput;
use crate::report::{sapient_block, RunBlocks, RunReport};
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use isac_eval::{RunData, Summary};
use isac_record::Records;
use isac_record::Speed;
use isac_record::{RunDirWriter, RunFile};
use isac_runtime::TrackSink;
use isac_scenario::Scenario;
use isac_store::open_store;
use isac_types::{DetectionReport, TrackRecord, TruthSample};
use std::path::PathBuf;
use std::time::Instant;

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
        // A node of several pairs registers each pair's UE (pair 1 first).
        ues_enu_m: if s.ues.len() > 1 {
            s.ues
                .iter()
                .map(|u| [u.position_m.x, u.position_m.y, u.position_m.z])
                .collect()
        } else {
            Vec::new()
        },
        array_boresight_deg: s.gnb.boresight_deg,
        max_excess_range_m: gate_max,
        volume_m: s.tracker.volume.bounds.map(|b| {
            [
                [b.x_min_m, b.y_min_m, 0.0],
                [b.x_max_m, b.y_max_m, b.z_max_m],
            ]
        }),
        ..isac_sapient::AsmConfig::default()
    }
}

/// Score tracks against truth and detections with the scenario's settings.
pub fn score_run(
    s: &Scenario,
    truth: &[TruthSample],
    tracks: &[TrackRecord],
    reports: &[DetectionReport],
) -> Result<Summary> {
    let g = s.geometry();
    let data = RunData {
        truth,
        tracks,
        detections: reports,
        geometry: &g,
        scoring: &isac_scenario::scoring::scoring_settings(&s.tracker),
    };
    Ok(isac_eval::score(&data, &s.eval.eval)?)
}

/// A progress bar as a run observer (hidden unless asked for).
struct Progress(ProgressBar);

impl Progress {
    fn new(show: bool, total: u64) -> Progress {
        let bar = if show {
            ProgressBar::new(total)
        } else {
            ProgressBar::hidden()
        };
        bar.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} CPIs ({per_sec}, {eta})")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        Progress(bar)
    }
}

impl Observer for Progress {
    fn cpi_done(&mut self, _cpi: u64, _total: u64) {
        self.0.inc(1);
    }
}

impl crate::observe::RunObserver for Progress {}

/// Run the chain and write the run directory.
pub fn run(opts: &RunOptions) -> Result<RunOutput> {
    run_observed(opts, &mut crate::observe::NoRunObserver)
}

/// [`run`], telling `observer` about the run as it goes (a dashboard).
pub fn run_observed(
    opts: &RunOptions,
    observer: &mut dyn crate::observe::RunObserver,
) -> Result<RunOutput> {
    Ok(execute(opts, None, observer)?.0)
}

/// The E2 link of a run with both ends in this process: an xApp listening
/// on loopback (capturing into `pcap`) and an E2 node connected to it,
/// configured for `scenario` (its KPM KPIs' SRS PRBs and CPI).
fn loopback_e2(
    pcap: PathBuf,
    queue_depth: Option<usize>,
    scenario: &isac_scenario::Scenario,
) -> Result<(
    Link<'static>,
    isac_e2::StatsHandle<isac_e2::XAppStats>,
    isac_e2::StatsHandle<isac_e2::NodeStats>,
)> {
    let mut xcfg = isac_e2::XAppConfig {
        pcap: Some(pcap),
        ..isac_e2::XAppConfig::default()
    };
    let mut ncfg = isac_e2::NodeConfig::default()
        .for_scenario(scenario.waveform.srs_prbs, scenario.waveform.cpi_duration_s);
    if let Some(q) = queue_depth {
        xcfg.queue_depth = q.max(1);
        ncfg.queue_depth = q.max(1);
    }
    // Both ends spawn onto the process's one runtime.
    let rt = isac_runtime::rt::handle()?;
    let (xapp, xapp_stats) = isac_e2::XApp::listen(&rt, "127.0.0.1:0".parse()?, xcfg)?;
    let (node, node_stats) = isac_e2::E2Node::connect(&rt, xapp.local_addr(), ncfg)?;
    Ok((
        Link::E2 {
            node: Box::new(node),
            xapp: Box::new(xapp),
        },
        xapp_stats,
        node_stats,
    ))
}

/// Depth of each queue between the stages of an in-process run with
/// several sensing threads, CPIs: slack for a CPI whose tracking (a burst
/// of births) or sensing takes longer than the others, a few reports' memory.
const STAGED_QUEUE_CPIS: usize = 4;

/// Every mode of `isac run`: the one-thread in-process chain, E2 over
/// loopback TCP, and the staged chain (`live`: track store, paced or not).
pub(crate) fn execute(
    opts: &RunOptions,
    live: Option<&crate::options::LiveOptions>,
    observer: &mut dyn crate::observe::RunObserver,
) -> Result<(RunOutput, Option<crate::report::LiveReport>)> {
    let t_start = Instant::now();
    if let Some(x) = live.and_then(|l| l.speed) {
        if !(x.is_finite() && x > 0.0) {
            anyhow::bail!("pacing speed: must be a positive factor, got {x}");
        }
    }
    if let Some(l) = live {
        isac_store::check_store_settings(&l.store, l.store_ttl_s, &l.store_limits)
            .map_err(anyhow::Error::msg)?;
    }
    let text = opts.scenario_text.as_deref();
    let (scenario, source) =
        isac_scenario::catalog::load_or_text(&opts.scenario_file, text, &opts.overrides)?;
    let s = &scenario;
    // Every stage's settings and the run's size are checked before anything exists.
    let projected = isac_scenario::budget::check_budget(s, &opts.budget)?;
    let sensing = Sensing::with_threads(s, opts.seed, opts.threads)?;
    let tracking = Tracking::new(s)?;
    let final_dir = opts.out_dir.clone().unwrap_or_else(|| {
        isac_record::default_run_dir(&s.name, opts.seed, &opts.overrides.texts())
    });
    let dir = RunDirWriter::create(&final_dir, opts.force)?;
    // A full disk is refused now, not after the last CPI.
    isac_record::check_free_space(dir.staging_path(), projected.output_bytes)?;
    tracing::info!(scenario = %s.name, seed = opts.seed, cpis = s.cpi_count,
        projected_mb = projected.output_bytes / 1_000_000, dir = %final_dir.display(),
        live = live.is_some(), "run start");
    let channel = serde_json::to_value(sensing.channel().manifest())?;
    let manifest = s.manifest(
        &isac_scenario::catalog::origin_or_text(&opts.scenario_file, text),
        &source,
        &opts.overrides,
        opts.seed,
        channel,
        crate::record::git_revision(),
    );
    dir.write_json(RunFile::Manifest, &manifest)?;
    let scene = isac_record::RunScene::of_manifest(&manifest, RunFile::Manifest.name())?;
    let pairs: Vec<_> = (0..s.pair_count())
        .filter_map(|k| s.pair(k).map(|p| p.geometry()))
        .collect();
    observer.run_started(&crate::observe::RunStart {
        scene: &scene,
        seed: opts.seed,
        dir: dir.staging_path(),
        truth_at_cpi: &|k| s.truth_at_cpi(k),
        pairs: &pairs,
    });

    // Everything that can refuse (store, sockets) before the first CPI.
    let (fusion, c2_addr) = start_c2(&opts.c2, &dir)?;
    let exporter = match &c2_addr {
        Some(addr) => {
            let mut cfg = asm_config(s, opts.seed);
            // An external C2 checks message times against its own clock; an
            // unpaced run's sensor time runs far ahead of it.
            if matches!(opts.c2, C2Link::External(_)) {
                cfg.clock = isac_sapient::TimestampClock::Wall;
            }
            if let Some(l) = live {
                cfg.channel_cpis = l.sapient_channel_cpis.max(1);
                cfg.buffer_reports = l.sapient_buffer_reports.max(1);
                cfg.ack_timeout_ms =
                    l.sapient_ack_timeout.as_millis().clamp(1, u64::MAX as u128) as u64;
            }
            Some(isac_sapient::SapientExporter::spawn(
                &isac_runtime::rt::handle()?,
                cfg,
                opts.pd_curve
                    .clone()
                    .unwrap_or_else(isac_eval::detector::characterization::default_pd_curve),
                addr.clone(),
            )?)
        }
        None => None,
    };
    if let Some(x) = &exporter {
        observer.sapient_attached(x.live());
    }
    let real_e2 = match live {
        Some(l) => l.links == crate::options::Links::Real,
        None => opts.e2 == E2Link::Tcp,
    };
    let (link, e2_stats) = if real_e2 {
        let (link, xs, ns) = loopback_e2(dir.file(RunFile::E2Pcap), live.map(|l| l.queue_cpis), s)?;
        (link, Some((xs, ns)))
    } else {
        (Link::InProcess, None)
    };
    let threading = match live {
        Some(l) => Threading::StagePerThread {
            queue_cpis: l.queue_cpis,
        },
        None if real_e2 => Threading::StagePerThread {
            queue_cpis: isac_e2::XAppConfig::default().queue_depth,
        },
        // With several sensing threads the tracker and the track sinks get
        // a thread of their own too (the recorder stays here), so the next
        // CPIs are made while this one is tracked and recorded, and a slow
        // CPI on one side is taken up by queued work on the other. An
        // observer that wants each CPI's PHY map stays on one thread (the
        // staged chain hands views without it).
        // The staged chain carries one pair's reports: a scene of several
        // UEs keeps its sensing threads and tracks on this thread.
        None if sensing.threads() > 1 && s.pair_count() == 1 && !observer.wants_views() => {
            Threading::StagePerThread {
                queue_cpis: STAGED_QUEUE_CPIS,
            }
        }
        None => Threading::OneThread,
    };
    let mut direct = None;
    let mut staged = None;
    match live {
        Some(l) => {
            let prefix = format!("isac:{}-seed{}", s.name, opts.seed);
            let store = open_store(
                &l.store,
                l.store_ttl_s,
                l.store_clock,
                &prefix,
                l.store_limits,
            )?;
            staged = Some(crate::export::StoreExport::new(
                store,
                &l.store.to_string(),
                l.store_clock,
                exporter,
                l.sapient_queue_cpis,
                l.sapient_finish_wait,
            )?);
        }
        None => direct = exporter,
    }
    let mut track_sinks: Vec<Box<dyn TrackSink + Send + '_>> = Vec::new();
    if let Some(x) = direct.as_mut() {
        track_sinks.push(Box::new(x));
    }
    if let Some(x) = staged.as_mut() {
        track_sinks.push(Box::new(x));
    }
    let mut recorder = crate::record::recorder(&dir, s, &s.eval.eval, Records::default())?;
    let chain = Chain {
        source: Source::Sensing(Box::new(sensing)),
        scenario: Some(s),
        pacing: match live.and_then(|l| l.speed) {
            Some(speed) => Pacing::Sensor { speed },
            None => Pacing::Unpaced,
        },
        stop: live.map(|l| l.stop.clone()),
        link,
        tracking: Some(Box::new(tracking)),
        track_sinks,
        threading,
    };
    let mut progress = Progress::new(opts.progress, s.cpi_count);
    let stats = chain.run(
        &mut recorder,
        &mut crate::observe::Both(&mut progress, &mut *observer),
    )?;
    progress.0.finish_and_clear();
    if stats.dropped > 0 {
        tracing::warn!(
            dropped = stats.dropped,
            "detector capacity caps dropped cells; see detections.jsonl `dropped`"
        );
    }
    let (summary, detections) = recorder.finish_scores();
    let mut blocks = RunBlocks {
        tracker: stats.tracker.clone(),
        e2: e2_stats
            .as_ref()
            .map(|(xs, ns)| xs.snapshot().summary(Some(&ns.snapshot()))),
        sapient: None,
    };
    let fusion_summary = fusion.map(|f| f.stop());
    let mut stages = stats.stages;
    if let Some(x) = direct {
        blocks.sapient = Some(sapient_block(
            &summary,
            &x.outcome(),
            fusion_summary.as_ref(),
        ));
    }
    let mut store_out = None;
    let mut sinks_failed = Vec::new();
    if let Some(mut st) = staged {
        store_out = Some(st.store_out());
        sinks_failed.extend(st.failure().cloned());
        if let Some(out) = st.take_sapient() {
            stages.export_s += out.sapient_s;
            blocks.sapient = Some(match &out.outcome {
                Some(o) => sapient_block(&summary, o, fusion_summary.as_ref()),
                None => isac_sapient::SapientReport::TimedOut {
                    finish_timed_out: true,
                },
            });
        }
    }
    dir.write_json(RunFile::DetectionSummary, &detections)?;
    let speed = Speed::from_stages(
        stats.cpis,
        stats.sensor_s,
        &stages,
        t_start.elapsed().as_secs_f64(),
    );
    let was_interrupted = stats.stopped || stats.cpis < s.cpi_count;
    let live_report = live.map(|l| crate::report::LiveReport {
        interrupted: was_interrupted,
        cpis_planned: s.cpi_count,
        cpis: stats.cpis,
        links: l.links,
        speed: l.speed,
        store: l.store.to_string(),
        store_clock: l.store_clock,
        store_ttl_s: l.store_ttl_s,
        store_stats: store_out.unwrap_or_default(),
        lost_on_link: stats.lost_on_link,
        queue_cpis: l.queue_cpis,
        paced_s: stats.stages.paced_s,
        speed_report: speed.clone(),
    });
    let report = RunReport::of_run(summary, blocks, &speed, live_report, sinks_failed.clone());
    dir.write_json(RunFile::Summary, &report)?;
    dir.write_json(RunFile::Timing, &speed)?;
    let dir = dir.commit()?;
    observer.run_finished(&dir);
    tracing::info!(dir = %dir.display(), cpis = stats.cpis, interrupted = was_interrupted,
        realtime_factor = speed.realtime_factor, "run end");
    Ok((
        RunOutput {
            dir,
            cpis: stats.cpis,
            summary: report.summary,
            blocks: report.blocks,
            detections,
            timing: speed,
            dropped: stats.dropped,
            sinks_failed,
        },
        report.live,
    ))
}

/// The SAPIENT side of a run: the embedded fusion node (capturing into
/// the run directory) when asked for, and the address the exporter connects to.
pub(crate) fn start_c2(
    c2: &C2Link,
    dir: &RunDirWriter,
) -> Result<(Option<isac_sapient::RunningFusion>, Option<String>)> {
    let fusion = match c2 {
        C2Link::Embedded => Some(
            isac_sapient::RunningFusion::start(
                &isac_runtime::rt::handle()?,
                "127.0.0.1:0",
                isac_sapient::FusionConfig {
                    capture: Some(dir.file(RunFile::SapientCapture)),
                    jsonl: Some(dir.file(RunFile::SapientJsonl)),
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

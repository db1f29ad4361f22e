//! The live chain: `isac run --live` and `--links real`. Each stage is its
//! own tokio task (sensing -> E2 -> tracking -> track store -> SAPIENT, see
//! [`crate::stages`]) joined by bounded queues; the recorder and the
//! incremental scorer run on the calling thread, so nothing but the files
//! on disk grows with the length of the run. Paced to the sensor clock
//! times `speed`, or unpaced. Ctrl-C (or [`LiveOptions::stop`]) ends the
//! sensing stream; the stages drain and the run directory is written as for
//! a complete run, with `"interrupted": true` and the CPIs reached.

use crate::manifest::Manifest;
use crate::run::{asm_config, default_pd_curve, load, RunOptions, RunOutput, Timing};
use crate::runner::{Observer, Tracking};
use crate::stages::{self, Pace, QueueLink, QueueSource};
use crate::timing::{summary_with_speed, Speed};
use anyhow::{anyhow, Context, Result};
use isac_eval::detector::DetectionSummary;
use isac_eval::{CpiInput, EvalConfig, IncrementalScorer};
use isac_record::{write_json, DetectionsFile, TracksFiles};
use isac_runtime::{DetectionSink, DetectionSource, TrackSink};
use isac_store::{open_store, StoreClock, StoreSpec};
use isac_types::{DetectionReport, TrackSet};
use serde::Serialize;
use std::fs;
use std::io::{BufWriter, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How the E2 arrow is carried in the live chain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Links {
    /// E2AP over loopback TCP between an E2 node and the xApp (`e2.pcap`).
    #[default]
    Real,
    /// A bounded in-process queue.
    InProcess,
}

/// Settings of the live chain beyond [`RunOptions`].
#[derive(Debug, Clone)]
pub struct LiveOptions {
    /// The E2 arrow.
    pub links: Links,
    /// `Some(x)`: paced to the sensor clock times x (1 = real time).
    pub speed: Option<f64>,
    /// The track store.
    pub store: StoreSpec,
    /// The clock of the store's TTL.
    pub store_clock: StoreClock,
    /// TTL of a published record, s (the paper's 5 s).
    pub store_ttl_s: f64,
    /// Depth of each queue between stages, CPIs.
    pub queue_cpis: usize,
    /// Depth of the store -> SAPIENT queue, CPIs; a view that finds it full
    /// is dropped and counted, so a slow fusion node never holds the chain.
    pub sapient_queue_cpis: usize,
    /// CPIs the SAPIENT exporter itself may queue (its `channel_cpis`).
    pub sapient_channel_cpis: usize,
    /// Reports the exporter buffers while the fusion node lags (oldest dropped, counted).
    pub sapient_buffer_reports: usize,
    /// How long the SAPIENT finish may take before it is abandoned.
    pub sapient_finish_wait: Duration,
    /// Raise to stop the run (what Ctrl-C does).
    pub stop: Arc<AtomicBool>,
    /// Stop on Ctrl-C (SIGINT).
    pub ctrl_c: bool,
}

impl Default for LiveOptions {
    fn default() -> Self {
        LiveOptions {
            links: Links::Real,
            speed: None,
            store: StoreSpec::Memory,
            store_clock: StoreClock::Sensor,
            store_ttl_s: 5.0,
            queue_cpis: 4,
            sapient_queue_cpis: 64,
            sapient_channel_cpis: 64,
            sapient_buffer_reports: 4096,
            sapient_finish_wait: Duration::from_secs(10),
            stop: Arc::new(AtomicBool::new(false)),
            ctrl_c: true,
        }
    }
}

/// What the live chain reports beyond [`RunOutput`] (the `live` block of
/// `summary.json`).
#[derive(Debug, Clone, Serialize)]
pub struct LiveReport {
    /// The run was stopped before its last CPI.
    pub interrupted: bool,
    /// CPIs the scenario has.
    pub cpis_planned: u64,
    /// CPIs processed.
    pub cpis: u64,
    /// The E2 arrow.
    pub links: Links,
    /// Pacing, times real time (`None`: unpaced).
    pub speed: Option<f64>,
    /// `memory` or the Redis URL.
    pub store: String,
    /// Clock of the TTL.
    pub store_clock: StoreClock,
    /// TTL, s.
    pub store_ttl_s: f64,
    /// Store and SAPIENT hand-over counters.
    pub store_stats: stages::StoreOut,
    /// Depth of every inter-stage queue, CPIs.
    pub queue_cpis: usize,
    /// Wall time the sensing stage waited for its pace, s.
    pub paced_s: f64,
    /// Speed of the run.
    pub speed_report: Speed,
}

type Joined<T> = tokio::task::JoinHandle<Result<T, crate::runner::ChainError>>;

fn join<T>(rt: &tokio::runtime::Runtime, h: Joined<T>, what: &str) -> Result<T> {
    rt.block_on(h)
        .map_err(|e| anyhow!("{what} task: {e}"))?
        .with_context(|| format!("{what} stage"))
}

/// Run the chain live (or unpaced over real links) and write the run
/// directory; `observer` is told after every CPI (a progress bar).
pub fn run_live(
    opts: &RunOptions,
    live: &LiveOptions,
    observer: &mut dyn Observer,
) -> Result<(RunOutput, LiveReport)> {
    run_live_observed(opts, live, &mut crate::observe::CpisOnly(observer))
}

/// [`run_live`] with a whole-run observer (a dashboard): told the scenario
/// and directory at the start, every CPI's view (no range-Doppler map: it
/// stays in the sensing task) and the end of the run.
pub fn run_live_observed(
    opts: &RunOptions,
    live: &LiveOptions,
    observer: &mut dyn crate::observe::RunObserver,
) -> Result<(RunOutput, LiveReport)> {
    let t_start = Instant::now();
    if let Some(x) = live.speed {
        if !(x.is_finite() && x > 0.0) {
            anyhow::bail!("--speed: must be a positive factor, got {x}");
        }
    }
    let (scenario, source) = load(&opts.scenario_file, &opts.overrides)?;
    let scenario = Arc::new(scenario);
    let s = &*scenario;
    // The same staged, marked directory as the one-loop run (rundir.rs):
    // an interrupted live run still ends through the normal writing path and
    // is committed; a failed one stays marked incomplete.
    crate::rundir::check_budget(s, &opts.budget)?;
    let final_dir = opts
        .out_dir
        .clone()
        .unwrap_or_else(|| crate::rundir::default_run_dir(&s.name, opts.seed, &opts.overrides));
    let staging = crate::rundir::Staging::begin(&final_dir, opts.force)?;
    let dir = staging.path().to_path_buf();
    tracing::info!(scenario = %s.name, seed = opts.seed, cpis = s.cpi_count, dir = %dir.display(), links = ?live.links, speed = ?live.speed, store = %live.store, "live run start");
    observer.run_started(s, opts.seed, &dir);

    // Everything that can refuse (store, sockets) before the first CPI.
    let prefix = format!("isac:{}-seed{}", s.name, opts.seed);
    let track_store = open_store(&live.store, live.store_ttl_s, live.store_clock, &prefix)?;
    let (fusion, c2_addr) = crate::run::start_c2(&opts.c2, &dir)?;
    let exporter = match &c2_addr {
        Some(addr) => Some(isac_sapient::SapientExporter::spawn(
            isac_sapient::AsmConfig {
                channel_cpis: live.sapient_channel_cpis.max(1),
                buffer_reports: live.sapient_buffer_reports.max(1),
                ..asm_config(s, opts.seed)
            },
            opts.pd_curve.clone().unwrap_or_else(default_pd_curve),
            addr.clone(),
        )?),
        None => None,
    };
    if let Some(x) = &exporter {
        observer.sapient_attached(x.live());
    }
    let (e2_link, e2_source, e2_stats): (
        Box<dyn DetectionSink + Send>,
        Box<dyn DetectionSource + Send>,
        _,
    ) = match live.links {
        Links::Real => {
            let (xapp, xapp_stats) = isac_e2::XApp::listen(
                "127.0.0.1:0".parse()?,
                isac_e2::XAppConfig {
                    pcap: Some(dir.join("e2.pcap")),
                    queue_depth: live.queue_cpis.max(1),
                    ..isac_e2::XAppConfig::default()
                },
            )?;
            let (node, node_stats) = isac_e2::E2Node::connect(
                xapp.local_addr(),
                isac_e2::NodeConfig {
                    queue_depth: live.queue_cpis.max(1),
                    ..isac_e2::NodeConfig::default()
                },
            )?;
            (
                Box::new(node),
                Box::new(xapp),
                Some((xapp_stats, node_stats)),
            )
        }
        Links::InProcess => {
            let (tx, rx) = stages::queue(live.queue_cpis);
            (Box::new(QueueLink(tx)), Box::new(QueueSource(rx)), None)
        }
    };
    let tracking = Tracking::new(s)?;

    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .max_blocking_threads(8)
        .thread_name("isac-live")
        .enable_all()
        .build()
        .context("live runtime")?;
    let interrupted = Arc::new(AtomicBool::new(false));
    let (done_tx, done_rx) = tokio::sync::oneshot::channel::<()>();
    if live.ctrl_c {
        let (stop, flag) = (live.stop.clone(), interrupted.clone());
        rt.spawn(async move {
            tokio::select! {
                r = tokio::signal::ctrl_c() => {
                    if r.is_ok() {
                        tracing::warn!("Ctrl-C: stopping the source, draining the stages");
                        flag.store(true, Ordering::SeqCst);
                        stop.store(true, Ordering::SeqCst);
                    }
                }
                _ = done_rx => {}
            }
        });
    }

    // The stages, front to back.
    let q = live.queue_cpis;
    let (det_tx, det_rx) = stages::queue::<DetectionReport>(q);
    let (rec_det_tx, mut rec_det_rx) = stages::queue::<DetectionReport>(q);
    let (set_tx, set_rx) = stages::queue::<TrackSet>(q);
    let (rec_set_tx, mut rec_set_rx) = stages::queue::<TrackSet>(q);
    let (manifest_tx, manifest_rx) = std::sync::mpsc::channel();
    let pace = live.speed.map(|speed| Pace { speed });
    let h_sensing = {
        let (sc, stop, seed) = (scenario.clone(), live.stop.clone(), opts.seed);
        rt.spawn_blocking(move || stages::sensing(sc, seed, pace, stop, manifest_tx, det_tx))
    };
    let h_e2 = rt.spawn_blocking(move || stages::e2_node(e2_link, det_rx, rec_det_tx));
    let h_tracking = rt.spawn_blocking(move || stages::tracking(tracking, e2_source, set_tx));
    let (sap_tx, h_sapient) = match exporter {
        Some(x) => {
            let (tx, rx) = stages::queue::<TrackSet>(live.sapient_queue_cpis);
            let wait = live.sapient_finish_wait;
            (
                Some(tx),
                Some(rt.spawn_blocking(move || stages::sapient(x, rx, wait))),
            )
        }
        None => (None, None),
    };
    let (store_clock, store_start) = (live.store_clock, Instant::now());
    let h_store = rt.spawn_blocking(move || {
        stages::store(
            track_store,
            store_clock,
            store_start,
            set_rx,
            sap_tx,
            rec_set_tx,
        )
    });

    // Recorder and scorer on this thread.
    let mut record_s = 0.0;
    let recorded = (|| -> Result<(u64, IncrementalScorer, DetectionSummary, u64)> {
        let channel = match manifest_rx.recv() {
            Ok(m) => m,
            Err(_) => return Err(anyhow!("sensing stage ended before its first CPI")),
        };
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
        let mut truth_file = BufWriter::new(fs::File::create(dir.join("truth.csv"))?);
        let mut metrics = csv::WriterBuilder::new()
            .terminator(csv::Terminator::Any(b'\n'))
            .from_writer(BufWriter::new(fs::File::create(
                dir.join("metrics_per_cpi.csv"),
            )?));
        let g = s.geometry();
        let mut scorer = IncrementalScorer::new(
            &EvalConfig::default(),
            &crate::scoring::scoring_settings(&s.tracker),
            &g,
        )?;
        let mut detsum = crate::detsummary::for_scenario(s);
        let mut pending: Option<TrackSet> = None;
        let (mut n, mut dropped) = (0u64, 0u64);
        while let Some(report) = rec_det_rx.blocking_recv() {
            let k = report.cpi;
            // This CPI's tracks, unless the link lost the report on the way.
            if pending.is_none() {
                pending = rec_set_rx.blocking_recv();
            }
            let set = match pending.take() {
                Some(p) if p.cpi == k => p,
                other => {
                    pending = other;
                    TrackSet {
                        cpi: k,
                        t: report.t,
                        records: Vec::new(),
                    }
                }
            };
            let r0 = Instant::now();
            det_file.send_report(&report)?;
            track_files.publish(&set)?;
            let truth = s.truth_at_cpi(k);
            let mut buf = Vec::new();
            isac_record::write_truth_csv(&mut buf, &truth)?;
            let body = if n == 0 {
                &buf[..]
            } else {
                let nl = buf.iter().position(|&b| b == b'\n').map_or(0, |i| i + 1);
                &buf[nl..]
            };
            truth_file.write_all(body)?;
            let row = scorer.observe(&CpiInput {
                t: s.cpi_time_s(k),
                truth: &truth,
                tracks: &set.records,
                report: Some(&report),
            })?;
            metrics.serialize(&row)?;
            crate::detsummary::add(&mut detsum, s, &report);
            dropped += report.dropped as u64;
            record_s += r0.elapsed().as_secs_f64();
            if observer.wants_views() {
                observer.cpi_view(&crate::runner::CpiView {
                    cpi: k,
                    total: s.cpi_count,
                    report: &report,
                    tracks: &set,
                    truth: &truth,
                    rd_map: None,
                });
            }
            observer.cpi_done(n, s.cpi_count);
            n += 1;
        }
        det_file.finish()?;
        track_files.finish()?;
        truth_file.flush()?;
        metrics.flush()?;
        Ok((n, scorer, detsum, dropped))
    })();
    // Closing the recorder's queues unblocks any stage still sending (after
    // an error here), then every stage is joined.
    drop(rec_det_rx);
    drop(rec_set_rx);
    let sensed = join(&rt, h_sensing, "sensing");
    let e2 = join(&rt, h_e2, "e2");
    let tracker_s = join(&rt, h_tracking, "tracking");
    let stored = join(&rt, h_store, "store");
    let exported = h_sapient.map(|h| join(&rt, h, "sapient")).transpose();
    let _ = done_tx.send(());
    rt.shutdown_timeout(Duration::from_secs(1));
    let (n, scorer, detsum, dropped) = recorded?;
    let (sensed, e2, (tracker_s, tracker_stats), stored, exported) =
        (sensed?, e2?, tracker_s?, stored?, exported?);

    // Summary, as the batch run writes it, plus the live blocks.
    let mut summary = scorer.finish();
    summary.tracker = Some(serde_json::to_value(tracker_stats)?);
    if let Some((xs, ns)) = &e2_stats {
        summary.e2 = Some(serde_json::to_value(
            xs.snapshot().summary(Some(&ns.snapshot())),
        )?);
    }
    if let Some(out) = &exported {
        let fusion_summary = fusion.map(|f| f.stop());
        summary.sapient = Some(match &out.outcome {
            Some(o) => crate::run::sapient_block(&summary, o, fusion_summary.as_ref())?,
            None => serde_json::json!({ "finish_timed_out": true }),
        });
    }
    let sensor_s = n as f64 * s.waveform.cpi_duration_s;
    let mut speed = Speed {
        cpis: n,
        sensor_s,
        ..Speed::default()
    };
    speed.stage("channel", sensed.times.channel_s);
    speed.stage("phy", sensed.times.phy_s);
    speed.stage("e2", e2.send_s);
    speed.stage("tracker", tracker_s);
    speed.stage("store", stored.store_s);
    if let Some(x) = &exported {
        speed.stage("sapient", x.sapient_s);
    }
    speed.stage("record_score", record_s);
    let was_interrupted = interrupted.load(Ordering::SeqCst) || n < s.cpi_count;
    let detections = detsum.rows();
    write_json(&dir.join("detection_summary.json"), &detections)?;
    speed.wall_s = t_start.elapsed().as_secs_f64();
    let report = LiveReport {
        interrupted: was_interrupted,
        cpis_planned: s.cpi_count,
        cpis: n,
        links: live.links,
        speed: live.speed,
        store: live.store.to_string(),
        store_clock: live.store_clock,
        store_ttl_s: live.store_ttl_s,
        store_stats: stored,
        queue_cpis: live.queue_cpis,
        paced_s: sensed.paced_s,
        speed_report: speed.clone(),
    };
    let mut live_block = serde_json::to_value(&report)?;
    if let Some(o) = live_block.as_object_mut() {
        o.remove("speed_report");
    }
    let v = summary_with_speed(
        &summary,
        &speed,
        &[
            ("interrupted", serde_json::json!(was_interrupted)),
            ("cpis", serde_json::json!(n)),
            ("live", live_block),
        ],
    )?;
    write_json(&dir.join("summary.json"), &v)?;
    let timing = Timing {
        cpis: n,
        sensor_s,
        channel_s: sensed.times.channel_s,
        phy_s: sensed.times.phy_s,
        tracker_s,
        total_s: t_start.elapsed().as_secs_f64(),
        realtime_factor: sensor_s / t_start.elapsed().as_secs_f64().max(1e-9),
    };
    write_json(&dir.join("timing.json"), &timing)?;
    let dir = staging.commit()?;
    tracing::info!(dir = %dir.display(), cpis = n, interrupted = was_interrupted, realtime_factor = speed.realtime_factor(), "live run end");
    observer.run_finished(&dir);
    Ok((
        RunOutput {
            dir,
            cpis: n,
            summary,
            detections,
            timing,
            dropped,
        },
        report,
    ))
}

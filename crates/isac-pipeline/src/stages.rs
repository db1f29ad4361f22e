//! The stage tasks of the live chain ([`crate::live`]): sensing -> E2 ->
//! tracking -> track store -> SAPIENT. Each is a loop over a bounded input
//! queue that ends when its input ends (or, for sensing, when the stop flag
//! is raised) and then finishes its link, so that a stop drains the chain
//! front to back. Each returns its wall time and counters.

use crate::runner::{ChainError, Sensing, StageSeconds, Tracking};
use isac_runtime::{DetectionSink, DetectionSource, RuntimeError, TrackSink, TrackStore};
use isac_scenario::Scenario;
use isac_store::StoreClock;
use isac_types::{DetectionReport, TrackSet};
use serde::Serialize;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::mpsc::{self, error::TrySendError, Receiver, Sender};

/// Sensor-clock pacing: CPI time `t` is due `(t - t0) / speed` wall seconds
/// after the first CPI.
#[derive(Debug, Clone, Copy)]
pub struct Pace {
    /// Speed-up over real time (1 = real time).
    pub speed: f64,
}

/// What the sensing task did.
#[derive(Debug, Default)]
pub struct SensingOut {
    /// Channel and PHY time.
    pub times: StageSeconds,
    /// CPIs produced.
    pub cpis: u64,
    /// Wall time spent waiting for the pace, s.
    pub paced_s: f64,
}

/// Sleep until `due` in short slices, returning early when `stop` is raised.
fn sleep_until(due: Instant, stop: &AtomicBool) {
    loop {
        let now = Instant::now();
        if now >= due || stop.load(Ordering::Relaxed) {
            return;
        }
        std::thread::sleep((due - now).min(Duration::from_millis(20)));
    }
}

/// Channel + PHY, CPI by CPI, into `tx`. Sends the emulator's manifest on
/// `manifest` before the first CPI.
pub fn sensing(
    scenario: Arc<Scenario>,
    seed: u64,
    pace: Option<Pace>,
    stop: Arc<AtomicBool>,
    manifest: std::sync::mpsc::Sender<serde_json::Value>,
    tx: Sender<DetectionReport>,
) -> Result<SensingOut, ChainError> {
    let mut sensing = Sensing::new(&scenario, seed)?;
    let m = serde_json::to_value(sensing.channel().manifest())
        .map_err(|e| RuntimeError::stage("sensing", e))?;
    let _ = manifest.send(m);
    let mut out = SensingOut::default();
    let start = Instant::now();
    let t0 = scenario.cpi_time_s(0);
    for k in 0..scenario.cpi_count {
        if let Some(p) = pace {
            let due = start + Duration::from_secs_f64((scenario.cpi_time_s(k) - t0) / p.speed);
            let w0 = Instant::now();
            sleep_until(due, &stop);
            out.paced_s += w0.elapsed().as_secs_f64();
        }
        if stop.load(Ordering::Relaxed) {
            tracing::info!(cpi = k, "sensing: stop requested, ending the stream");
            break;
        }
        let report = sensing.step(k, &mut out.times)?;
        if tx.blocking_send(report).is_err() {
            break;
        }
        out.cpis += 1;
    }
    Ok(out)
}

/// What the E2 task did.
#[derive(Debug, Default)]
pub struct E2Out {
    /// Wall time handing reports to the link, s.
    pub send_s: f64,
}

/// The E2 link, node side: each report onto the link, then to the recorder.
/// `link` is an E2 node's sink, or the in-process hand-over to the tracker.
pub fn e2_node(
    mut link: Box<dyn DetectionSink + Send>,
    mut rx: Receiver<DetectionReport>,
    recorder: Sender<DetectionReport>,
) -> Result<E2Out, ChainError> {
    let mut out = E2Out::default();
    let result = (|| -> Result<(), ChainError> {
        while let Some(report) = rx.blocking_recv() {
            let s0 = Instant::now();
            link.send_report(&report)?;
            out.send_s += s0.elapsed().as_secs_f64();
            if recorder.blocking_send(report).is_err() {
                break;
            }
        }
        Ok(())
    })();
    // End of stream either way, so the tracking side stops waiting.
    let s0 = Instant::now();
    let finished = link.finish().map_err(ChainError::from);
    out.send_s += s0.elapsed().as_secs_f64();
    result.and(finished)?;
    Ok(out)
}

/// The in-process E2 arrow: a bounded queue to the tracking task.
pub struct QueueLink(pub Sender<DetectionReport>);

impl DetectionSink for QueueLink {
    fn send_report(&mut self, report: &DetectionReport) -> Result<(), RuntimeError> {
        self.0
            .blocking_send(report.clone())
            .map_err(|_| RuntimeError::Disconnected {
                what: "tracking task".into(),
            })
    }
}

/// The in-process E2 arrow, tracker side.
pub struct QueueSource(pub Receiver<DetectionReport>);

impl DetectionSource for QueueSource {
    fn next_report(&mut self) -> Result<Option<DetectionReport>, RuntimeError> {
        Ok(self.0.blocking_recv())
    }
}

/// The tracker over whatever the E2 link delivers, each CPI's tracks to `tx`;
/// returns its wall time, s, and its counters at the end (the summary's
/// `tracker` block, as the one-loop run writes it).
pub fn tracking(
    mut tracking: Tracking,
    mut source: Box<dyn DetectionSource + Send>,
    tx: Sender<TrackSet>,
) -> Result<(f64, isac_tracker::TrackerStats), ChainError> {
    let mut times = StageSeconds::default();
    while let Some(report) = source.next_report()? {
        let set = tracking.step(&report, &mut times)?;
        if tx.blocking_send(set).is_err() {
            break;
        }
    }
    Ok((times.tracker_s, tracking.tracker().stats()))
}

/// What the store task did.
#[derive(Debug, Default, Clone, Copy, Serialize)]
pub struct StoreOut {
    /// Wall time in the store (writes and the read for SAPIENT), s.
    #[serde(skip)]
    pub store_s: f64,
    /// Records written.
    pub puts: u64,
    /// Keys that expired.
    pub expired: u64,
    /// CPIs whose store view SAPIENT was too slow to take (dropped, not queued).
    pub sapient_throttled_cpis: u64,
    /// Records in those dropped views.
    pub sapient_throttled_records: u64,
}

/// Write each CPI's records into the store at `now` (sensor time, or wall
/// seconds since `start`), read back what is alive for SAPIENT (never
/// waiting on it: a full queue drops the view, counted) and pass the CPI's
/// own tracks on to the recorder.
pub fn store(
    mut store: Box<dyn TrackStore + Send>,
    clock: StoreClock,
    start: Instant,
    mut rx: Receiver<TrackSet>,
    sapient: Option<Sender<TrackSet>>,
    recorder: Sender<TrackSet>,
) -> Result<StoreOut, ChainError> {
    let mut out = StoreOut::default();
    while let Some(set) = rx.blocking_recv() {
        let s0 = Instant::now();
        let now = match clock {
            StoreClock::Sensor => set.t,
            StoreClock::Wall => start.elapsed().as_secs_f64(),
        };
        for r in &set.records {
            store.put(r, now)?;
        }
        if let Some(tx) = &sapient {
            let view = TrackSet {
                cpi: set.cpi,
                t: set.t,
                records: store.live(now)?,
            };
            match tx.try_send(view) {
                Ok(()) => {}
                Err(TrySendError::Full(v)) => {
                    out.sapient_throttled_cpis += 1;
                    out.sapient_throttled_records += v.records.len() as u64;
                }
                Err(TrySendError::Closed(_)) => {
                    return Err(RuntimeError::Disconnected {
                        what: "sapient task".into(),
                    }
                    .into())
                }
            }
        }
        out.store_s += s0.elapsed().as_secs_f64();
        if recorder.blocking_send(set).is_err() {
            break;
        }
    }
    let st = store.stats();
    out.puts = st.puts;
    out.expired = st.expired;
    Ok(out)
}

/// What the SAPIENT task did.
#[derive(Debug, Default)]
pub struct SapientOut {
    /// Wall time mapping and handing over, s.
    pub sapient_s: f64,
    /// The exporter's outcome (`None` if its finish did not end in time).
    pub outcome: Option<isac_sapient::AsmOutcome>,
}

/// Export each store view; at the end flush and say GOODBYE, giving up
/// after `finish_wait` (a stalled fusion node cannot hold the run).
pub fn sapient(
    mut exporter: isac_sapient::SapientExporter,
    mut rx: Receiver<TrackSet>,
    finish_wait: Duration,
) -> Result<SapientOut, ChainError> {
    let mut out = SapientOut::default();
    while let Some(view) = rx.blocking_recv() {
        let s0 = Instant::now();
        exporter.publish(&view)?;
        out.sapient_s += s0.elapsed().as_secs_f64();
    }
    let (done_tx, done_rx) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .name("sapient-finish".into())
        .spawn(move || {
            let r = exporter.finish().map(|_| exporter.outcome());
            let _ = done_tx.send(r);
        })
        .map_err(|e| RuntimeError::io("sapient finish thread", e))?;
    match done_rx.recv_timeout(finish_wait) {
        Ok(r) => out.outcome = Some(r?),
        Err(_) => tracing::error!(
            wait_s = finish_wait.as_secs_f64(),
            "sapient: the fusion node did not take the last reports in time; their count is unknown"
        ),
    }
    Ok(out)
}

/// A bounded queue of `depth` (at least 1).
pub fn queue<T>(depth: usize) -> (Sender<T>, Receiver<T>) {
    mpsc::channel(depth.max(1))
}

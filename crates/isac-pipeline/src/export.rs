//! The track consumers of a staged run, as one track sink: each CPI's
//! records go into the track store (TTL on the sensor or wall clock), and
//! what the store holds alive is handed to SAPIENT on a worker thread of
//! its own through a bounded queue that never waits: a view that finds it
//! full is dropped and counted, so a slow fusion node never holds the chain.
//!
//! A store that fails (its own retries spent) does not fail the run: the
//! sink stops using it, counts every record it could not write from then on
//! and names itself in [`StoreExport::failure`], so the run's own files are
//! still written and the summary says which sink lost what.

use isac_runtime::{RuntimeError, TrackSink, TrackStore};
use isac_store::StoreClock;
use isac_types::TrackSet;
use serde::{Deserialize, Serialize};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// What the store counted.
#[derive(Debug, Default, Clone, Copy, Serialize, Deserialize)]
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

/// A sink that failed during a run and was given up (the `sinks_failed`
/// entries of `summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct SinkFailure {
    /// Which sink: `track store memory` or `track store redis://HOST:PORT`.
    pub sink: String,
    /// Its first error, after its retries.
    pub error: String,
    /// CPI at which it failed.
    pub at_cpi: u64,
    /// Track records published to it that it never stored (the failing
    /// write's and every later one's).
    pub writes_lost: u64,
    /// CPIs from the failure on: their records were not stored and their
    /// store views never reached SAPIENT.
    pub cpis_lost: u64,
}

/// What the SAPIENT worker did.
#[derive(Debug, Default)]
pub struct SapientOut {
    /// Wall time mapping and handing over, s.
    pub sapient_s: f64,
    /// The exporter's outcome (`None` if its finish did not end in time).
    pub outcome: Option<isac_sapient::AsmOutcome>,
}

/// The queue into the SAPIENT worker and the worker itself.
type SapientWorker = (
    SyncSender<TrackSet>,
    JoinHandle<Result<SapientOut, RuntimeError>>,
);

/// The track store, then SAPIENT, as one track sink.
pub struct StoreExport {
    store: Box<dyn TrackStore + Send>,
    /// The store's name in a failure (`track store ...`).
    store_name: String,
    /// Set once the store failed: it is not used again.
    failure: Option<SinkFailure>,
    clock: StoreClock,
    start: Instant,
    out: StoreOut,
    sapient: Option<SapientWorker>,
    sapient_out: Option<SapientOut>,
}

/// Export each store view; at the end flush and say GOODBYE, giving up
/// after `finish_wait` (a stalled fusion node cannot hold the run).
fn sapient_worker(
    mut exporter: isac_sapient::SapientExporter,
    rx: Receiver<TrackSet>,
    finish_wait: Duration,
) -> Result<SapientOut, RuntimeError> {
    let mut out = SapientOut::default();
    while let Ok(view) = rx.recv() {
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

impl StoreExport {
    /// A store (named `store_name` in a failure, e.g. its URL) on `clock`
    /// (wall seconds count from now), and SAPIENT behind it when `exporter`
    /// is given, with a queue of `queue_cpis` views.
    pub fn new(
        store: Box<dyn TrackStore + Send>,
        store_name: &str,
        clock: StoreClock,
        exporter: Option<isac_sapient::SapientExporter>,
        queue_cpis: usize,
        finish_wait: Duration,
    ) -> Result<StoreExport, RuntimeError> {
        let sapient = match exporter {
            Some(x) => {
                let (tx, rx) = std::sync::mpsc::sync_channel(queue_cpis.max(1));
                let h = std::thread::Builder::new()
                    .name("isac-sapient".into())
                    .spawn(move || sapient_worker(x, rx, finish_wait))
                    .map_err(|e| RuntimeError::io("sapient thread", e))?;
                Some((tx, h))
            }
            None => None,
        };
        Ok(StoreExport {
            store,
            store_name: format!("track store {store_name}"),
            failure: None,
            clock,
            start: Instant::now(),
            out: StoreOut::default(),
            sapient,
            sapient_out: None,
        })
    }

    /// The store's counters.
    pub fn store_out(&self) -> StoreOut {
        self.out
    }

    /// The store's failure, if it failed during the run.
    pub fn failure(&self) -> Option<&SinkFailure> {
        self.failure.as_ref()
    }

    /// Write `set` into the store and read back its live view for SAPIENT
    /// (when there is a SAPIENT side); `Err` is the store's error and how
    /// many of the set's records were not written.
    fn store_cpi(
        &mut self,
        set: &TrackSet,
        now: f64,
    ) -> Result<Option<Vec<isac_types::TrackRecord>>, (RuntimeError, u64)> {
        for (i, r) in set.records.iter().enumerate() {
            self.store
                .put(r, now)
                .map_err(|e| (e, (set.records.len() - i) as u64))?;
        }
        if self.sapient.is_none() {
            return Ok(None);
        }
        self.store.live(now).map(Some).map_err(|e| (e, 0))
    }

    /// The SAPIENT worker's outcome, after [`TrackSink::finish`].
    pub fn take_sapient(&mut self) -> Option<SapientOut> {
        self.sapient_out.take()
    }
}

impl TrackSink for StoreExport {
    fn publish(&mut self, set: &TrackSet) -> Result<(), RuntimeError> {
        if let Some(f) = self.failure.as_mut() {
            f.writes_lost += set.records.len() as u64;
            f.cpis_lost += 1;
            return Ok(());
        }
        let s0 = Instant::now();
        let now = match self.clock {
            StoreClock::Sensor => set.t,
            StoreClock::Wall => self.start.elapsed().as_secs_f64(),
        };
        let view = match self.store_cpi(set, now) {
            Ok(v) => v,
            Err((e, unwritten)) => {
                tracing::error!(sink = %self.store_name, cpi = set.cpi, error = %e,
                    "the track store failed; the run goes on without it and counts what it loses");
                self.failure = Some(SinkFailure {
                    sink: self.store_name.clone(),
                    // The sink is named once, in `sink`.
                    error: match e {
                        RuntimeError::Stage { message, .. } => message,
                        e => e.to_string(),
                    },
                    at_cpi: set.cpi,
                    writes_lost: unwritten,
                    cpis_lost: 1,
                });
                self.out.store_s += s0.elapsed().as_secs_f64();
                return Ok(());
            }
        };
        if let (Some((tx, _)), Some(records)) = (&self.sapient, view) {
            let view = TrackSet {
                cpi: set.cpi,
                t: set.t,
                records,
            };
            match tx.try_send(view) {
                Ok(()) => {}
                Err(TrySendError::Full(v)) => {
                    self.out.sapient_throttled_cpis += 1;
                    self.out.sapient_throttled_records += v.records.len() as u64;
                }
                Err(TrySendError::Disconnected(_)) => {
                    return Err(RuntimeError::Disconnected {
                        what: "sapient worker".into(),
                    })
                }
            }
        }
        self.out.store_s += s0.elapsed().as_secs_f64();
        Ok(())
    }

    fn finish(&mut self) -> Result<(), RuntimeError> {
        let st = self.store.stats();
        self.out.puts = st.puts;
        self.out.expired = st.expired;
        if let Some((tx, h)) = self.sapient.take() {
            drop(tx);
            let out = h
                .join()
                .unwrap_or_else(|_| Err(RuntimeError::stage("sapient", "thread panicked")))?;
            self.sapient_out = Some(out);
        }
        Ok(())
    }
}

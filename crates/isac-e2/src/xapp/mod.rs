//! The xApp / RIC-side E2 terminator for SM-SENS: an
//! [`isac_runtime::DetectionSource`]. It listens, answers E2 Setup
//! (accepting the SM-SENS RAN function, rejecting others), subscribes to
//! SM-SENS with one report action, decodes and integrity-checks indications
//! into reports (reassembling split ones), and subscribes again whenever a
//! node reconnects. Services follow the mini-redis shape: a bound listener,
//! a shutdown signal, caps on connections (in total and per GlobalE2node-ID),
//! timeouts on silent peers, a bounded queue to the consumer, and frames
//! refused by size before they are read.
//!
//! A node that restarts starts a new stream: its sequence and sensor time
//! begin again. The xApp delivers every report of both streams, counts the
//! restart and gives the new stream the next epoch
//! ([`DetectionSource::stream_epoch`]), so the consumer re-bases per node
//! instead of seeing time go backwards.

mod handler;
mod streams;

use crate::codec::*;
use crate::pcap::PcapWriter;
use crate::smsens::ActionDefinition;
use crate::stats::{StatsHandle, XAppStats};
use crate::transport::{Listener, Transport};
use handler::Handler;
use isac_runtime::rt::{self, Handle};
use isac_runtime::{DetectionSource, RuntimeError};
use isac_types::DetectionReport;
use std::collections::{HashMap, VecDeque};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::sync::{mpsc, watch, Semaphore};

/// Configuration of the xApp.
#[derive(Debug, Clone)]
pub struct XAppConfig {
    /// Transport ([`Transport::Tcp`] is the non-standard length-prefixed one).
    pub transport: Transport,
    /// Write every PDU sent or received to this pcap file.
    pub pcap: Option<PathBuf>,
    /// The GlobalRIC-ID answered in E2 Setup.
    pub ric_id: GlobalRicId,
    /// ricRequestorID of the subscriptions.
    pub requestor_id: u16,
    /// The SM-SENS action definition sent with each subscription.
    pub action: ActionDefinition,
    /// At most this many connections at once; one more is closed at once
    /// (counted in `connections_refused`).
    pub max_connections: usize,
    /// At most this many associations per GlobalE2node-ID; a further E2
    /// Setup from that identity is answered with E2 Setup Failure (try
    /// again in 1 s) and closed.
    pub max_connections_per_node: usize,
    /// Reports buffered for the consumer (the link back-pressures beyond).
    pub queue_depth: usize,
    /// End the source (`next_report` -> `None`) when a node ends its stream.
    pub end_on_stream_end: bool,
    /// Largest reassembled report accepted, detections.
    pub max_report_detections: usize,
    /// How long a new connection may take to send E2 Setup.
    pub setup_timeout: Duration,
    /// After E2 Setup, how long a peer may go without a whole PDU (silent,
    /// setup-only, or sending a frame too slowly), or keep one of our sends
    /// blocked, before it is closed (counted in `closed_idle`).
    pub idle_timeout: Duration,
    /// Refuse indications without the SM-SENS `crc32` (an older node's).
    pub require_integrity: bool,
}

impl Default for XAppConfig {
    fn default() -> Self {
        XAppConfig {
            transport: Transport::Tcp,
            pcap: None,
            ric_id: GlobalRicId {
                plmn: Plmn::TEST,
                ric_id: 0x00001,
            },
            requestor_id: 1021,
            action: ActionDefinition::default(),
            max_connections: 8,
            max_connections_per_node: 1,
            queue_depth: 1024,
            end_on_stream_end: true,
            max_report_detections: 1 << 20,
            setup_timeout: Duration::from_secs(5),
            idle_timeout: Duration::from_secs(30),
            require_integrity: true,
        }
    }
}

enum Event {
    Report {
        report: Box<DetectionReport>,
        epoch: u64,
    },
    End,
}

/// GlobalE2node-IDs remembered for reconnect counting.
const MAX_NODES_SEEN: usize = 1024;

/// State shared by all connections.
#[derive(Default)]
struct Shared {
    /// Sequence accounting and stream epochs per report node id.
    streams: streams::Streams,
    /// GlobalE2node-IDs that have set up before (bounded, oldest first).
    nodes_seen: VecDeque<GlobalE2NodeId>,
    /// Live associations per GlobalE2node-ID.
    live: HashMap<GlobalE2NodeId, usize>,
    instance: u16,
}

/// Entry point of the xApp side.
pub struct XApp;

impl XApp {
    /// Bind `addr` (port 0 picks one: see [`XAppSource::local_addr`]) and
    /// serve E2 nodes in the background: the accept loop is a task on
    /// `runtime`, the application's runtime.
    ///
    /// Binding works anywhere; the source's blocking calls (`next_report`,
    /// `next_report_timeout`, `shutdown`) must be made from a plain thread,
    /// not from inside a tokio runtime (that is
    /// [`RuntimeError::InsideRuntime`]).
    pub fn listen(
        runtime: &Handle,
        addr: SocketAddr,
        cfg: XAppConfig,
    ) -> Result<(XAppSource, StatsHandle<XAppStats>), RuntimeError> {
        let listener = {
            let _g = runtime.enter();
            Listener::bind(addr, cfg.transport)
                .map_err(|e| RuntimeError::io(format!("bind {addr}"), e))?
        };
        let local = listener
            .local_addr()
            .map_err(|e| RuntimeError::io("local address", e))?;
        let pcap = match &cfg.pcap {
            Some(p) => Some(
                PcapWriter::create(p)
                    .map_err(|e| RuntimeError::io(format!("create {}", p.display()), e))?,
            ),
            None => None,
        };
        let (tx, rx) = mpsc::channel(cfg.queue_depth.max(1));
        let (shutdown_tx, shutdown_rx) = watch::channel(false);
        let stats = StatsHandle::<XAppStats>::default();
        let server = Server {
            limit: Arc::new(Semaphore::new(cfg.max_connections.max(1))),
            cfg: Arc::new(cfg),
            stats: stats.clone(),
            pcap,
            tx,
            shared: Arc::new(Mutex::new(Shared::default())),
        };
        let join = runtime.spawn(run(listener, server, shutdown_rx));
        tracing::info!(addr = %local, "xapp: listening for E2 nodes");
        Ok((
            XAppSource {
                rx,
                runtime: runtime.clone(),
                shutdown: Arc::new(shutdown_tx),
                join: Some(join),
                local,
                ended: false,
                epoch: 0,
                stats: stats.clone(),
            },
            stats,
        ))
    }
}

/// The xApp as a detection source.
pub struct XAppSource {
    rx: mpsc::Receiver<Event>,
    runtime: Handle,
    shutdown: Arc<watch::Sender<bool>>,
    join: Option<tokio::task::JoinHandle<()>>,
    local: SocketAddr,
    ended: bool,
    epoch: u64,
    stats: StatsHandle<XAppStats>,
}

/// Starts the xApp's orderly shutdown from anywhere (a signal handler's
/// thread): every subscription is deleted, the connections close, and the
/// source ends (`next_report` -> `None`) once the reports already queued
/// are taken.
#[derive(Debug, Clone)]
pub struct XAppShutdown(Arc<watch::Sender<bool>>);

impl XAppShutdown {
    /// Begin the shutdown (idempotent).
    pub fn shutdown(&self) {
        self.0.send_replace(true);
    }
}

impl XAppSource {
    /// The bound address.
    pub fn local_addr(&self) -> SocketAddr {
        self.local
    }

    /// The statistics handle.
    pub fn stats(&self) -> StatsHandle<XAppStats> {
        self.stats.clone()
    }

    /// A handle that starts the orderly shutdown from another thread.
    pub fn shutdown_handle(&self) -> XAppShutdown {
        XAppShutdown(self.shutdown.clone())
    }

    fn take(&mut self, ev: Option<Event>) -> Option<DetectionReport> {
        match ev {
            Some(Event::Report { report, epoch }) => {
                self.epoch = epoch;
                Some(*report)
            }
            Some(Event::End) | None => {
                self.ended = true;
                None
            }
        }
    }

    /// The next report, waiting at most `timeout`; `Ok(None)` on timeout or
    /// at the end of the stream (see [`XAppSource::is_ended`]).
    pub fn next_report_timeout(
        &mut self,
        timeout: Duration,
    ) -> Result<Option<DetectionReport>, RuntimeError> {
        if self.ended {
            return Ok(None);
        }
        let rx = &mut self.rx;
        let ev = rt::block_on(&self.runtime, "xapp next_report_timeout", async {
            tokio::time::timeout(timeout, rx.recv()).await
        })?;
        match ev {
            Err(_) => Ok(None),
            Ok(ev) => Ok(self.take(ev)),
        }
    }

    /// Whether the stream has ended.
    pub fn is_ended(&self) -> bool {
        self.ended
    }

    /// Stop gracefully: delete every subscription, close, release the port.
    pub fn shutdown(mut self) {
        self.stop();
    }

    /// Signal the shutdown and wait (3 s at most) for the accept loop and
    /// its connections to end; one still running then is stopped. From
    /// inside a runtime it only signals (the loop ends on its own).
    fn stop(&mut self) {
        self.shutdown.send_replace(true);
        let Some(mut j) = self.join.take() else {
            return;
        };
        if rt::inside_runtime() {
            return;
        }
        let _ = rt::block_on(&self.runtime, "xapp shutdown", async move {
            if tokio::time::timeout(Duration::from_secs(3), &mut j)
                .await
                .is_err()
            {
                j.abort();
            }
        });
    }

    /// Simulate a crash: stop at once, no subscription delete (the accept
    /// loop is aborted, and with it every connection's task). From a plain
    /// thread it returns once the port is released.
    pub fn kill(mut self) {
        if let Some(j) = self.join.take() {
            j.abort();
            let _ = rt::block_on(&self.runtime, "xapp kill", j);
        }
    }
}

impl DetectionSource for XAppSource {
    fn next_report(&mut self) -> Result<Option<DetectionReport>, RuntimeError> {
        if self.ended {
            return Ok(None);
        }
        let rx = &mut self.rx;
        let ev = rt::block_on(&self.runtime, "xapp next_report", rx.recv())?;
        Ok(self.take(ev))
    }

    /// The epoch of the last report's node stream: 0 for the node's first
    /// stream, +1 per restart (see the module doc).
    fn stream_epoch(&self) -> u64 {
        self.epoch
    }
}

impl Drop for XAppSource {
    fn drop(&mut self) {
        self.stop();
    }
}

#[derive(Clone)]
struct Server {
    cfg: Arc<XAppConfig>,
    stats: StatsHandle<XAppStats>,
    pcap: Option<PcapWriter>,
    tx: mpsc::Sender<Event>,
    shared: Arc<Mutex<Shared>>,
    limit: Arc<Semaphore>,
}

impl Server {
    fn shared(&self) -> std::sync::MutexGuard<'_, Shared> {
        self.shared.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// Resolves once shutdown is signalled (or its sender is gone).
async fn stopped(rx: &mut watch::Receiver<bool>) {
    let _ = rx.wait_for(|s| *s).await;
}

/// The accept loop: `run(listener, shutdown)` in the mini-redis shape. A
/// connection over the cap is accepted and closed at once, so it never
/// waits in the backlog behind silent peers.
async fn run(listener: Listener, server: Server, mut shutdown: watch::Receiver<bool>) {
    let mut handlers = tokio::task::JoinSet::new();
    loop {
        let conn = tokio::select! {
            c = listener.accept() => c,
            Some(_) = handlers.join_next(), if !handlers.is_empty() => continue,
            _ = stopped(&mut shutdown) => break,
        };
        let conn = match conn {
            Ok(conn) => conn,
            Err(e) => {
                tracing::warn!(error = %e, "xapp: accept failed");
                tokio::time::sleep(Duration::from_millis(50)).await;
                continue;
            }
        };
        let Ok(permit) = server.limit.clone().try_acquire_owned() else {
            server.stats.update(|s| s.connections_refused += 1);
            tracing::warn!(
                peer = %conn.peer(),
                max = server.cfg.max_connections,
                "xapp: connection refused, at the connection cap"
            );
            drop(conn);
            continue;
        };
        server.stats.update(|s| s.connections += 1);
        tracing::info!(peer = %conn.peer(), "xapp: E2 node connected");
        let s = server.clone();
        let sd = shutdown.clone();
        handlers.spawn(async move {
            Handler::new(s, conn).serve(sd).await;
            drop(permit);
        });
    }
    // Let the handlers delete their subscriptions.
    while handlers.join_next().await.is_some() {}
}

//! The mock fusion node (HLDMM): a bounded TCP server in the mini-redis
//! shape (a bound listener, a shutdown future, a connection cap) that
//! validates everything edge nodes send, answers RegistrationAck or Error,
//! records the exact received bytes to a capture file and a decoded JSONL,
//! and summarizes. [`check_capture`] re-reads a capture and re-validates it.
//!
//! Every connection is bounded in time: one silent between frames for
//! `idle_timeout_s` is closed, and so is one whose frame takes longer than
//! `frame_timeout_s` from its first byte to its last (a sender trickling a
//! byte at a time). At the connection cap a new connection evicts the
//! oldest connection that has not registered (a registered node is never
//! evicted); only when every slot holds a registered node is the new one
//! refused. Both are counted. What the summary keeps per closed connection
//! is bounded (`max_closed_kept`); the counts are always exact.

pub use crate::capture::check_capture;
use crate::capture::Recorder;
use crate::frame::{self, FrameError, FrameReader, HEADER_LEN};
use crate::mapping::{envelope, timestamp_from_unix, unix_now};
use crate::proto::{
    sapient_message::Content, Error as SapientError, RegistrationAck, SapientMessage,
};
pub use crate::summary::{FusionSummary, ValidationError};
use crate::validate::{check_decoded, check_message, content_name, dynamic, NodeState};
use isac_runtime::rt::{self, Handle};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};
use std::future::Future;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{oneshot, watch};

/// How the fusion node answers a registration it refuses by policy (a test
/// hook standing in for a C2 that refuses the sensor).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RejectWith {
    /// RegistrationAck with acceptance = false.
    AckFalse,
    /// An Error carrying the Registration (how Apex rejects).
    Error,
}

/// Fusion-node settings.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default)]
pub struct FusionConfig {
    /// Maximum frame payload, bytes.
    pub max_frame: usize,
    /// Simultaneous connections. At the cap a new connection evicts the
    /// oldest one that has not registered, or is refused if all have.
    pub max_connections: usize,
    /// Where to write the exact received bytes (`sapient.capture`).
    pub capture: Option<PathBuf>,
    /// Where to write one decoded JSON line per frame (`sapient.jsonl`).
    pub jsonl: Option<PathBuf>,
    /// Refuse every registration, answering this way (tests).
    pub reject: Option<RejectWith>,
    /// Validation errors kept in the summary (the count is always exact).
    pub max_errors_kept: usize,
    /// Abnormal-close reasons kept in the summary (the count is exact).
    pub max_closed_kept: usize,
    /// A connection silent this long between frames is closed, s. An ASM
    /// heartbeats every `status_interval_s` (1 s by default).
    pub idle_timeout_s: f64,
    /// A frame (header and payload) must arrive within this long of its
    /// first byte, s; a slower sender is closed.
    pub frame_timeout_s: f64,
}

impl Default for FusionConfig {
    fn default() -> Self {
        FusionConfig {
            max_frame: frame::DEFAULT_MAX_FRAME,
            max_connections: 64,
            capture: None,
            jsonl: None,
            reject: None,
            max_errors_kept: 10_000,
            max_closed_kept: 100,
            idle_timeout_s: 10.0,
            frame_timeout_s: 5.0,
        }
    }
}

impl FusionConfig {
    /// Check the settings (timeouts positive and finite, a cap of at least 1).
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("idle_timeout_s", self.idle_timeout_s),
            ("frame_timeout_s", self.frame_timeout_s),
        ] {
            if !(v > 0.0 && v <= 1e6) {
                return Err(format!("{name} must be in (0, 1e6] s, got {v}"));
            }
        }
        if self.max_connections == 0 || self.max_frame == 0 {
            return Err("max_connections and max_frame must be > 0".into());
        }
        Ok(())
    }
}

/// Why a connection is told to close from outside its task.
#[derive(Debug, Clone, Copy)]
enum Kill {
    Superseded,
    Evicted,
}

/// One open connection.
struct Conn {
    registered: bool,
    kill: Option<oneshot::Sender<Kill>>,
}

/// The open connections (at most `max_connections`) and which connection
/// each registered node id is on.
#[derive(Default)]
struct Table {
    conns: BTreeMap<u64, Conn>,
    nodes: HashMap<String, u64>,
}

impl Table {
    /// Make room for one more connection: `Ok(evicted)` or `Err(())` when
    /// every slot holds a registered node.
    fn admit(&mut self, cap: usize) -> Result<bool, ()> {
        if self.conns.len() < cap.max(1) {
            return Ok(false);
        }
        let oldest = self
            .conns
            .iter()
            .find(|(_, c)| !c.registered)
            .map(|(id, _)| *id)
            .ok_or(())?;
        if let Some(mut c) = self.conns.remove(&oldest) {
            if let Some(k) = c.kill.take() {
                let _ = k.send(Kill::Evicted);
            }
        }
        Ok(true)
    }
}

struct Shared {
    cfg: FusionConfig,
    summary: Mutex<FusionSummary>,
    recorder: Mutex<Recorder>,
    frame_index: AtomicU64,
    table: Mutex<Table>,
}

/// A running view of the summary (clone it from another task).
#[derive(Clone)]
pub struct SummaryHandle(Arc<Shared>);

impl SummaryHandle {
    /// The summary so far.
    pub fn get(&self) -> FusionSummary {
        self.0.summary.lock().expect("summary").clone()
    }

    /// Connections open now (at most `max_connections`).
    pub fn open_connections(&self) -> usize {
        self.0.table.lock().expect("table").conns.len()
    }

    /// Node ids registered on an open connection now.
    pub fn registered_nodes(&self) -> usize {
        self.0.table.lock().expect("table").nodes.len()
    }
}

/// The fusion node, bound and ready to run.
pub struct FusionNode {
    listener: TcpListener,
    shared: Arc<Shared>,
}

impl FusionNode {
    /// Bind `addr` (port 0 for any) and open the capture files.
    pub async fn bind(addr: &str, cfg: FusionConfig) -> std::io::Result<FusionNode> {
        cfg.validate()
            .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e))?;
        let listener = TcpListener::bind(addr).await?;
        let recorder = Recorder::open(cfg.capture.as_ref(), cfg.jsonl.as_ref())?;
        Ok(FusionNode {
            listener,
            shared: Arc::new(Shared {
                cfg,
                summary: Mutex::new(FusionSummary::default()),
                recorder: Mutex::new(recorder),
                frame_index: AtomicU64::new(0),
                table: Mutex::new(Table::default()),
            }),
        })
    }

    /// The bound address.
    pub fn local_addr(&self) -> SocketAddr {
        self.listener.local_addr().expect("bound listener")
    }

    /// A handle to read the summary while running.
    pub fn summary_handle(&self) -> SummaryHandle {
        SummaryHandle(self.shared.clone())
    }

    /// Serve until `shutdown` resolves; then close every connection (each
    /// still reads what is in flight for up to a second) and return the
    /// summary. The files are flushed after every frame.
    pub async fn run(self, shutdown: impl Future<Output = ()>) -> FusionSummary {
        let (stop_tx, stop_rx) = watch::channel(false);
        let mut tasks = tokio::task::JoinSet::new();
        let mut conn_id = 0u64;
        tokio::pin!(shutdown);
        loop {
            tokio::select! {
                _ = &mut shutdown => break,
                acc = self.listener.accept() => {
                    let (stream, peer) = match acc {
                        Ok(x) => x,
                        Err(e) => {
                            tracing::warn!("fusion: accept failed: {e}");
                            tokio::time::sleep(Duration::from_millis(50)).await;
                            continue;
                        }
                    };
                    let (kill_tx, kill_rx) = oneshot::channel();
                    let admitted = {
                        let mut t = self.shared.table.lock().expect("table");
                        let a = t.admit(self.shared.cfg.max_connections);
                        if a.is_ok() {
                            conn_id += 1;
                            t.conns.insert(conn_id, Conn { registered: false, kill: Some(kill_tx) });
                        }
                        a
                    };
                    match admitted {
                        Ok(evicted) => {
                            let mut s = self.shared.summary.lock().expect("summary");
                            s.connections += 1;
                            if evicted {
                                s.evicted_connections += 1;
                            }
                            drop(s);
                            let shared = self.shared.clone();
                            let stop = stop_rx.clone();
                            let id = conn_id;
                            tasks.spawn(async move {
                                serve(id, stream, peer, shared.clone(), stop, kill_rx).await;
                                forget(&shared, id);
                            });
                        }
                        Err(()) => {
                            tracing::warn!("fusion: connection from {peer} refused: every slot holds a registered node");
                            self.shared.summary.lock().expect("summary").refused_connections += 1;
                            drop(stream);
                        }
                    }
                }
                Some(_) = tasks.join_next(), if !tasks.is_empty() => {}
            }
        }
        let _ = stop_tx.send(true);
        let drain = async { while tasks.join_next().await.is_some() {} };
        if tokio::time::timeout(Duration::from_secs(5), drain)
            .await
            .is_err()
        {
            tasks.abort_all();
        }
        let s = self.shared.summary.lock().expect("summary").clone();
        s
    }
}

/// Drop a finished connection from the table (and its node, if still ours).
fn forget(shared: &Shared, conn: u64) {
    let mut t = shared.table.lock().expect("table");
    t.conns.remove(&conn);
    t.nodes.retain(|_, c| *c != conn);
}

/// One line of `sapient.jsonl`: the frame's facts, and the message in
/// protobuf's JSON mapping (fields in declaration order, written straight
/// from the decoded message; `null` when it does not decode).
#[derive(serde::Serialize)]
struct JsonLine<'a> {
    bytes: usize,
    conn: u64,
    errors: &'a [String],
    frame: u64,
    message: Option<&'a prost_reflect::DynamicMessage>,
    peer: String,
    recv_unix_s: f64,
    #[serde(rename = "type")]
    kind: Option<&'static str>,
}

fn reply_error(node: &str, packet: &[u8], reasons: Vec<String>) -> SapientMessage {
    envelope(
        node,
        timestamp_from_unix(unix_now()),
        Content::Error(SapientError {
            packet: Some(packet.to_vec()),
            error_message: vec![reasons.join("; ")],
        }),
    )
}

/// The fusion node's own id in its replies.
fn fusion_id() -> &'static str {
    static ID: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    ID.get_or_init(crate::ids::new_node_id)
}

/// How a connection ended abnormally: a kind for the counters and the text.
type Closed = (&'static str, String);

fn framing_kind(e: &FrameError) -> &'static str {
    match e {
        FrameError::Idle { .. } => "idle_timeout",
        FrameError::Stalled { .. } => "frame_timeout",
        FrameError::Io(_) => "io",
        _ => "framing",
    }
}

async fn serve(
    conn: u64,
    stream: TcpStream,
    peer: SocketAddr,
    shared: Arc<Shared>,
    mut stop: watch::Receiver<bool>,
    mut kill: oneshot::Receiver<Kill>,
) {
    let _ = stream.set_nodelay(true);
    let (rd, mut wr) = stream.into_split();
    let mut reader = FrameReader::new(rd, shared.cfg.max_frame);
    let mut state = NodeState::default();
    let idle = Duration::from_secs_f64(shared.cfg.idle_timeout_s);
    let frame_timeout = Duration::from_secs_f64(shared.cfg.frame_timeout_s);
    let keep = shared.cfg.max_errors_kept;
    // On shutdown, frames already on their way are still read until the
    // peer is quiet for a moment, so a stop right after the edge node's last
    // write loses nothing.
    let mut stopping: Option<tokio::time::Instant> = None;
    let mut kill_open = true;
    let reason: Option<Closed> = loop {
        let wait = match stopping {
            Some(deadline) => deadline
                .saturating_duration_since(tokio::time::Instant::now())
                .min(Duration::from_millis(100)),
            None => idle + frame_timeout,
        };
        let next = tokio::select! {
            r = tokio::time::timeout(wait, reader.read_frame_timed(idle, frame_timeout)) => r,
            _ = stop.changed(), if stopping.is_none() => {
                stopping = Some(tokio::time::Instant::now() + Duration::from_secs(1));
                continue;
            }
            k = &mut kill, if kill_open => match k {
                Ok(Kill::Superseded) => {
                    shared.summary.lock().expect("summary").superseded += 1;
                    break Some(("superseded", "superseded: the same node id registered on a newer connection".into()));
                }
                Ok(Kill::Evicted) => break Some(("evicted", "evicted: the oldest unregistered connection, to make room at the cap".into())),
                // The table let go of this connection's entry: nothing to wait for.
                Err(_) => {
                    kill_open = false;
                    continue;
                }
            },
        };
        let raw = match next {
            Err(_) if stopping.is_some() => break None,
            Err(_) => break Some(("idle_timeout", "idle timeout".into())),
            Ok(Ok(Some(raw))) => raw,
            Ok(Ok(None)) => break None,
            Ok(Err(_)) if stopping.is_some() => break None,
            Ok(Err(e)) => {
                let kind = framing_kind(&e);
                if kind == "framing" {
                    shared.summary.lock().expect("summary").error(
                        keep,
                        ValidationError {
                            frame: None,
                            conn,
                            node_id: state.node_id.clone(),
                            message_type: None,
                            error: format!("framing: {e}"),
                        },
                    );
                }
                break Some((kind, e.to_string()));
            }
        };
        let idx = shared.frame_index.fetch_add(1, Ordering::SeqCst);
        let payload = &raw[HEADER_LEN..];
        let (msg, errs, decoded) = match frame::decode_frame(&raw) {
            Err(e) => (None, vec![format!("payload: {e}")], None),
            Ok(m) => {
                // One dynamic decode for both the schema walk and the JSON.
                let decoded = dynamic(payload);
                let mut errs = check_decoded(&decoded);
                errs.extend(check_message(&m));
                (Some(m), errs, decoded.ok())
            }
        };
        let mut all = errs.clone();
        let mut reply = None;
        let mut close_after = None;
        if let Some(m) = &msg {
            let is_reg = matches!(m.content, Some(Content::Registration(_)));
            let accept = shared.cfg.reject.is_none();
            all.extend(state.check_order(m, errs.is_empty(), accept));
            let node = m.node_id.clone().unwrap_or_default();
            if is_reg {
                if all.is_empty() && accept {
                    reply = Some(envelope(
                        fusion_id(),
                        timestamp_from_unix(unix_now()),
                        Content::RegistrationAck(RegistrationAck {
                            acceptance: Some(true),
                            ack_response_reason: vec![],
                        }),
                    ));
                    let mut s = shared.summary.lock().expect("summary");
                    s.registrations_accepted += 1;
                    s.node_ids.insert(node.clone());
                    drop(s);
                    let mut t = shared.table.lock().expect("table");
                    if let Some(old) = t.nodes.insert(node.clone(), conn) {
                        if old != conn {
                            tracing::warn!("fusion: node {node} re-registered on connection {conn}; closing connection {old}");
                            if let Some(k) = t.conns.get_mut(&old).and_then(|c| c.kill.take()) {
                                let _ = k.send(Kill::Superseded);
                            }
                        }
                    }
                    if let Some(c) = t.conns.get_mut(&conn) {
                        c.registered = true;
                    }
                } else {
                    shared
                        .summary
                        .lock()
                        .expect("summary")
                        .registrations_rejected += 1;
                    let mut reasons = all.clone();
                    if reasons.is_empty() {
                        reasons.push("registration refused by this fusion node's policy".into());
                    }
                    reply = Some(match shared.cfg.reject {
                        Some(RejectWith::AckFalse) => envelope(
                            fusion_id(),
                            timestamp_from_unix(unix_now()),
                            Content::RegistrationAck(RegistrationAck {
                                acceptance: Some(false),
                                ack_response_reason: reasons,
                            }),
                        ),
                        _ => reply_error(fusion_id(), payload, reasons),
                    });
                }
            } else if !all.is_empty() {
                reply = Some(reply_error(fusion_id(), payload, all.clone()));
            }
        } else {
            reply = Some(reply_error(fusion_id(), payload, all.clone()));
            close_after = Some((
                "undecodable",
                format!("undecodable payload: {}", all.join("; ")),
            ));
        }
        {
            let mut s = shared.summary.lock().expect("summary");
            s.frames += 1;
            s.bytes += raw.len() as u64;
            if let Some(m) = &msg {
                s.count(m);
            }
            for e in &all {
                s.error(
                    keep,
                    ValidationError {
                        frame: Some(idx),
                        conn,
                        node_id: msg.as_ref().and_then(|m| m.node_id.clone()),
                        message_type: msg
                            .as_ref()
                            .and_then(|m| m.content.as_ref())
                            .map(|c| content_name(c).to_string()),
                        error: e.clone(),
                    },
                );
            }
        }
        let line = JsonLine {
            bytes: raw.len(),
            conn,
            errors: &all,
            frame: idx,
            message: decoded.as_ref(),
            peer: peer.to_string(),
            recv_unix_s: unix_now(),
            kind: msg
                .as_ref()
                .and_then(|m| m.content.as_ref())
                .map(content_name),
        };
        let write_errs = shared
            .recorder
            .lock()
            .expect("recorder")
            .record(&raw, &line);
        if !write_errs.is_empty() {
            let mut s = shared.summary.lock().expect("summary");
            for e in write_errs {
                if s.write_errors == 0 {
                    tracing::error!("fusion: {e} (further write errors are counted)");
                    s.first_write_error = Some(e);
                }
                s.write_errors += 1;
            }
        }
        if let Some(r) = reply {
            if let Err(e) = frame::write_message(&mut wr, &r, shared.cfg.max_frame).await {
                break Some(("reply_failed", format!("reply failed: {e}")));
            }
        }
        if let Some(why) = close_after {
            break Some(why);
        }
    };
    // Out of the table, then counted closed, and only then is the socket
    // dropped: a reader that sees the close sees the connection gone, and
    // a peer that sees EOF finds its close already counted.
    forget(&shared, conn);
    record_close(&shared, conn, peer, reason);
}

/// Count an abnormal close (kind and text) in the summary.
fn record_close(shared: &Shared, conn: u64, peer: SocketAddr, reason: Option<Closed>) {
    if let Some((kind, why)) = reason {
        tracing::warn!("fusion: closing connection {conn} from {peer}: {why}");
        shared.summary.lock().expect("summary").closed(
            shared.cfg.max_closed_kept,
            kind,
            format!("conn {conn} ({peer}): {why}"),
        );
    }
}

/// A fusion node served by a task on the application's runtime, for a
/// synchronous caller such as `isac run`'s embedded node on loopback.
/// `start` and `stop` block the calling thread: call them from a plain
/// thread, not from inside a tokio runtime.
pub struct RunningFusion {
    addr: SocketAddr,
    handle: SummaryHandle,
    runtime: Handle,
    stop: Option<oneshot::Sender<()>>,
    task: Option<tokio::task::JoinHandle<FusionSummary>>,
}

/// An [`std::io::Error`] for a blocking call refused inside a runtime.
fn inside_runtime_io(e: isac_runtime::RuntimeError) -> std::io::Error {
    std::io::Error::other(e.to_string())
}

impl RunningFusion {
    /// Bind `addr` (e.g. `127.0.0.1:0`) and serve as a task on `runtime`.
    pub fn start(
        runtime: &Handle,
        addr: &str,
        cfg: FusionConfig,
    ) -> std::io::Result<RunningFusion> {
        let node = rt::block_on(runtime, "fusion start", FusionNode::bind(addr, cfg))
            .map_err(inside_runtime_io)??;
        let addr = node.local_addr();
        let handle = node.summary_handle();
        let (stop_tx, stop_rx) = oneshot::channel::<()>();
        let task = runtime.spawn(node.run(async move {
            let _ = stop_rx.await;
        }));
        Ok(RunningFusion {
            addr,
            handle,
            runtime: runtime.clone(),
            stop: Some(stop_tx),
            task: Some(task),
        })
    }

    /// The bound address (give it to the ASM).
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The summary so far.
    pub fn summary(&self) -> FusionSummary {
        self.handle.get()
    }

    /// Stop (reading what is already in flight), flush the files and return
    /// the summary. Call it after the ASM's `finish`.
    pub fn stop(mut self) -> FusionSummary {
        self.shutdown()
    }

    /// Signal the stop and wait for the node's task. From inside a runtime
    /// it does not wait (the task ends on its own) and returns the summary
    /// so far.
    fn shutdown(&mut self) -> FusionSummary {
        if let Some(tx) = self.stop.take() {
            let _ = tx.send(());
        }
        match self.task.take() {
            Some(t) => match rt::block_on(&self.runtime, "fusion stop", t) {
                Ok(Ok(summary)) => summary,
                Ok(Err(e)) => {
                    tracing::error!("fusion: node task failed: {e}");
                    self.handle.get()
                }
                Err(e) => {
                    tracing::warn!("{e}");
                    self.handle.get()
                }
            },
            None => self.handle.get(),
        }
    }
}

impl Drop for RunningFusion {
    fn drop(&mut self) {
        if self.task.is_some() {
            self.shutdown();
        }
    }
}

/// The signal that stopped [`run_until_signal`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopSignal {
    /// SIGINT (Ctrl-C).
    Interrupt,
    /// SIGTERM.
    Terminate,
}

impl StopSignal {
    /// The conventional exit status of a process ended by it: 130 or 143.
    pub fn exit_code(self) -> i32 {
        match self {
            StopSignal::Interrupt => 130,
            StopSignal::Terminate => 143,
        }
    }
}

/// Run a fusion node on `addr` until SIGINT or SIGTERM (for `isac c2`):
/// the summary and which signal ended it. The handlers are installed
/// before `on_bound` is called. Blocks the calling thread on `runtime`
/// (call it from a plain thread).
pub fn run_until_signal(
    runtime: &Handle,
    addr: &str,
    cfg: FusionConfig,
    on_bound: impl FnOnce(SocketAddr),
) -> std::io::Result<(FusionSummary, StopSignal)> {
    rt::block_on(runtime, "fusion run_until_signal", async {
        let node = FusionNode::bind(addr, cfg).await?;
        #[cfg(unix)]
        let (mut int, mut term) = {
            use tokio::signal::unix::{signal, SignalKind};
            (
                signal(SignalKind::interrupt())?,
                signal(SignalKind::terminate())?,
            )
        };
        let got = Arc::new(Mutex::new(StopSignal::Interrupt));
        let seen = got.clone();
        let stopped = async move {
            #[cfg(unix)]
            tokio::select! {
                _ = int.recv() => {}
                _ = term.recv() => *seen.lock().expect("signal") = StopSignal::Terminate,
            }
            #[cfg(not(unix))]
            {
                let _ = tokio::signal::ctrl_c().await;
                drop(seen);
            }
        };
        on_bound(node.local_addr());
        let summary = node.run(stopped).await;
        let sig = *got.lock().expect("signal");
        Ok((summary, sig))
    })
    .map_err(inside_runtime_io)?
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cap_evicts_the_oldest_unregistered_and_refuses_when_all_registered() {
        let mut t = Table::default();
        let mut kills = Vec::new();
        for id in 1..=3 {
            let (tx, rx) = oneshot::channel();
            kills.push(rx);
            t.conns.insert(
                id,
                Conn {
                    registered: id == 1,
                    kill: Some(tx),
                },
            );
        }
        assert_eq!(t.admit(4), Ok(false));
        // Full: connection 2 is the oldest that has not registered.
        assert_eq!(t.admit(3), Ok(true));
        assert!(!t.conns.contains_key(&2) && t.conns.len() == 2);
        assert!(matches!(kills[1].try_recv(), Ok(Kill::Evicted)));
        t.conns.get_mut(&3).unwrap().registered = true;
        assert_eq!(t.admit(2), Err(()));
        assert_eq!(t.conns.len(), 2);
    }
}

//! The ASM: our sensor as a SAPIENT edge node. [`SapientExporter`] is the
//! `TrackSink` the pipeline publishes into; it maps each CPI to reports
//! (synchronously, in [`Mapper`]) and hands them over a bounded channel to a
//! tokio task on the application's runtime, which owns the socket: connect,
//! register, wait for the ack, heartbeat, report, reconnect with backoff,
//! GOODBYE.

use crate::frame::{self, FrameReader};
use crate::ids::UlidGen;
use crate::mapping::{self, envelope, AsmConfig, CpiBatch, Mapper, TimestampClock};
use crate::proto::{sapient_message::Content, status_report, DetectionReport, SapientMessage};
use isac_runtime::rt::{self, Handle};
use isac_runtime::{RuntimeError, TrackSink};
use isac_types::{PdCurve, TrackSet};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, VecDeque};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::io::AsyncWriteExt;
use tokio::net::tcp::OwnedWriteHalf;
use tokio::net::TcpStream;
use tokio::sync::mpsc;
use tokio::time::{sleep, timeout, Instant};

/// What the ASM did, for `summary.json` under `sapient`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SapientStats {
    /// Registrations accepted by the fusion node.
    pub registrations: u64,
    /// DetectionReports written to the socket.
    pub detection_reports: u64,
    /// StatusReports written (GOODBYE included).
    pub status_reports: u64,
    /// Error messages received from the fusion node (a C2's validation
    /// rejections, read until the connection closes after GOODBYE), plus a
    /// refused registration. Non-zero means the C2 did not take everything.
    pub errors: u64,
    /// The first error the fusion node reported, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_error: Option<String>,
    /// Distinct object ids minted.
    pub object_ids: u64,
    /// DetectionReports produced but never sent (buffer overflow while
    /// disconnected, a full channel, a rejection, or unsent at finish).
    pub dropped: u64,
    /// DetectionReports produced: `detection_reports + dropped` once finished.
    pub produced: u64,
    /// Connections lost after a successful registration.
    pub reconnects: u64,
    /// Why the fusion node rejected the registration, if it did.
    pub rejected: Option<String>,
    /// Confirmed track records withheld for lying outside the surveillance
    /// volume or the range gate (`AsmConfig::volume_m`).
    #[serde(default)]
    pub outside_volume: u64,
}

/// Everything the lead puts in the run summary.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct AsmOutcome {
    /// The counters.
    pub stats: SapientStats,
    /// The object ids each track was exported under, by track id.
    pub object_ids_by_track: BTreeMap<u64, Vec<String>>,
}

enum Cmd {
    Batch(CpiBatch),
    Finish,
}

/// The track sink that exports to a fusion node over SAPIENT.
pub struct SapientExporter {
    mapper: Mapper,
    tx: Option<mpsc::Sender<Cmd>>,
    stats: Arc<Mutex<SapientStats>>,
    runtime: Handle,
    task: Option<tokio::task::JoinHandle<()>>,
    live_ids: Arc<Mutex<BTreeMap<u64, String>>>,
}

/// A read-only live view of an exporter for another thread (a dashboard):
/// its counters and the object id each track is exported under now.
#[derive(Debug, Clone, Default)]
pub struct SapientLive {
    stats: Arc<Mutex<SapientStats>>,
    ids: Arc<Mutex<BTreeMap<u64, String>>>,
}

impl SapientLive {
    /// The counters so far.
    pub fn stats(&self) -> SapientStats {
        self.stats.lock().expect("stats lock").clone()
    }

    /// The latest object id of each track exported so far.
    pub fn object_ids(&self) -> BTreeMap<u64, String> {
        self.ids.lock().expect("ids lock").clone()
    }
}

impl SapientExporter {
    /// Start the ASM towards `addr` (host:port) as a task on `runtime` (the
    /// application's runtime). It connects in the background; reports
    /// published before the registration is accepted wait in the buffer.
    ///
    /// `publish` and `finish` block the calling thread and belong on a plain
    /// thread; from inside a runtime `publish` never blocks (a full channel
    /// drops the CPI, counted) and `finish` is [`RuntimeError::InsideRuntime`].
    pub fn spawn(
        runtime: &Handle,
        cfg: AsmConfig,
        curve: PdCurve,
        addr: impl Into<String>,
    ) -> Result<SapientExporter, RuntimeError> {
        cfg.validate()
            .map_err(|e| RuntimeError::stage("sapient", e))?;
        let (tx, rx) = mpsc::channel(cfg.channel_cpis);
        let stats = Arc::new(Mutex::new(SapientStats::default()));
        let addr = addr.into();
        let task = runtime.spawn(run_asm(cfg.clone(), addr, rx, stats.clone()));
        Ok(SapientExporter {
            mapper: Mapper::new(cfg, curve),
            tx: Some(tx),
            stats,
            runtime: runtime.clone(),
            task: Some(task),
            live_ids: Arc::default(),
        })
    }

    /// A live view of the counters and object ids for another thread.
    pub fn live(&self) -> SapientLive {
        SapientLive {
            stats: self.stats.clone(),
            ids: self.live_ids.clone(),
        }
    }

    /// The counters so far.
    pub fn stats(&self) -> SapientStats {
        self.stats.lock().expect("stats lock").clone()
    }

    /// The object ids each track was exported under.
    pub fn object_ids_by_track(&self) -> BTreeMap<u64, Vec<String>> {
        self.mapper.object_ids().clone()
    }

    /// Stats and identity map together.
    pub fn outcome(&self) -> AsmOutcome {
        AsmOutcome {
            stats: self.stats(),
            object_ids_by_track: self.object_ids_by_track(),
        }
    }

    fn send(&self, cmd: Cmd) -> Result<(), Cmd> {
        let Some(tx) = &self.tx else { return Err(cmd) };
        if rt::inside_runtime() {
            // Inside an async context blocking is not allowed: a full
            // channel drops the CPI (counted).
            tx.try_send(cmd).map_err(|e| match e {
                mpsc::error::TrySendError::Full(c) | mpsc::error::TrySendError::Closed(c) => c,
            })
        } else {
            tx.blocking_send(cmd).map_err(|e| e.0)
        }
    }
}

impl TrackSink for SapientExporter {
    fn publish(&mut self, tracks: &TrackSet) -> Result<(), RuntimeError> {
        let batch = self.mapper.map(tracks);
        {
            let mut st = self.stats.lock().expect("stats lock");
            st.produced += batch.reports.len() as u64;
            st.outside_volume = self.mapper.outside_volume();
            st.object_ids = self
                .mapper
                .object_ids()
                .values()
                .map(|v| v.len() as u64)
                .sum();
        }
        if !batch.reports.is_empty() {
            let mut ids = self.live_ids.lock().expect("ids lock");
            for (track, v) in self.mapper.object_ids() {
                if let Some(last) = v.last() {
                    if ids.get(track) != Some(last) {
                        ids.insert(*track, last.clone());
                    }
                }
            }
        }
        if batch.reports.is_empty() {
            return Ok(());
        }
        let n = batch.reports.len() as u64;
        if self.send(Cmd::Batch(batch)).is_err() {
            self.stats.lock().expect("stats lock").dropped += n;
        }
        Ok(())
    }

    /// Flush, send GOODBYE, disconnect and wait for the task to end.
    fn finish(&mut self) -> Result<(), RuntimeError> {
        if self.tx.is_some() {
            let _ = self.send(Cmd::Finish);
            self.tx = None;
        }
        // Inside a runtime the task still flushes and says GOODBYE; only
        // the wait for it is refused.
        rt::ensure_outside("sapient finish")?;
        if let Some(t) = self.task.take() {
            rt::block_on(&self.runtime, "sapient finish", t)?
                .map_err(|e| RuntimeError::stage("sapient", format!("ASM task failed: {e}")))?;
        }
        Ok(())
    }
}

impl Drop for SapientExporter {
    fn drop(&mut self) {
        if self.task.is_some() && !rt::inside_runtime() {
            let _ = TrackSink::finish(self);
        }
    }
}

/// A report waiting to be sent, with its CPI's timestamp.
type Pending = (prost_types::Timestamp, DetectionReport);

struct Asm {
    cfg: AsmConfig,
    addr: String,
    stats: Arc<Mutex<SapientStats>>,
    ids: UlidGen,
    buf: VecDeque<Pending>,
    finishing: bool,
    last_wall_ts: f64,
}

enum Registered {
    Ok(Session),
    Rejected(String),
    Failed(String),
}

struct Session {
    writer: OwnedWriteHalf,
    incoming: mpsc::Receiver<Option<SapientMessage>>,
    reader: tokio::task::JoinHandle<()>,
    last_dropped_reported: u64,
}

impl Asm {
    fn stat(&self, f: impl FnOnce(&mut SapientStats)) {
        f(&mut self.stats.lock().expect("stats lock"));
    }

    fn dropped(&self) -> u64 {
        self.stats.lock().expect("stats lock").dropped
    }

    fn buffer(&mut self, batch: CpiBatch) {
        for r in batch.reports {
            self.buf.push_back((batch.timestamp, r));
        }
        let mut over = 0;
        while self.buf.len() > self.cfg.buffer_reports {
            self.buf.pop_front();
            over += 1;
        }
        if over > 0 {
            self.stat(|s| s.dropped += over);
        }
    }

    /// A wall-clock stamp for non-detection messages, never going backwards.
    fn wall_stamp(&mut self) -> prost_types::Timestamp {
        let now = mapping::unix_now().max(self.last_wall_ts);
        self.last_wall_ts = now;
        mapping::timestamp_from_unix(now)
    }

    /// A message from the fusion node: Errors are counted.
    fn incoming(&self, m: SapientMessage) {
        match m.content {
            Some(Content::Error(e)) => {
                let text = e.error_message.join("; ");
                tracing::warn!("sapient: fusion node reports an error: {text}");
                self.stat(|s| {
                    s.errors += 1;
                    s.first_error.get_or_insert(text);
                });
            }
            Some(c) => tracing::debug!("sapient: received {}", crate::content_name(&c)),
            None => {}
        }
    }

    fn handle_cmd(&mut self, cmd: Option<Cmd>) {
        match cmd {
            Some(Cmd::Batch(b)) => self.buffer(b),
            Some(Cmd::Finish) | None => self.finishing = true,
        }
    }
}

async fn connect_and_register(cfg: AsmConfig, addr: String, reg: SapientMessage) -> Registered {
    let attempt = async {
        let stream = timeout(
            Duration::from_millis(cfg.ack_timeout_ms),
            TcpStream::connect(&addr),
        )
        .await
        .map_err(|_| format!("connect {addr}: timed out"))?
        .map_err(|e| format!("connect {addr}: {e}"))?;
        stream
            .set_nodelay(true)
            .map_err(|e| format!("TCP_NODELAY: {e}"))?;
        let (rd, mut wr) = stream.into_split();
        frame::write_message(&mut wr, &reg, cfg.max_frame)
            .await
            .map_err(|e| format!("send registration: {e}"))?;
        let mut reader = FrameReader::new(rd, cfg.max_frame);
        let wait = async {
            loop {
                let f = reader
                    .read_frame()
                    .await
                    .map_err(|e| format!("awaiting ack: {e}"))?
                    .ok_or_else(|| "connection closed awaiting RegistrationAck".to_string())?;
                let msg = frame::decode_frame(&f).map_err(|e| format!("awaiting ack: {e}"))?;
                match msg.content {
                    Some(Content::RegistrationAck(ack)) => {
                        return Ok::<_, String>(if ack.acceptance == Some(true) {
                            None
                        } else {
                            Some(format!(
                                "RegistrationAck acceptance=false: {}",
                                ack.ack_response_reason.join("; ")
                            ))
                        })
                    }
                    Some(Content::Error(e)) => {
                        return Ok(Some(format!(
                            "Error answering the Registration: {}",
                            e.error_message.join("; ")
                        )))
                    }
                    other => tracing::warn!(
                        "sapient: ignoring {:?} while awaiting RegistrationAck",
                        other.map(|c| crate::content_name(&c))
                    ),
                }
            }
        };
        let verdict = timeout(Duration::from_millis(cfg.ack_timeout_ms), wait)
            .await
            .map_err(|_| "timed out awaiting RegistrationAck".to_string())??;
        Ok::<_, String>((verdict, reader, wr))
    };
    match attempt.await {
        Err(e) => Registered::Failed(e),
        Ok((Some(reason), _, mut wr)) => {
            let _ = wr.shutdown().await;
            Registered::Rejected(reason)
        }
        Ok((None, mut reader, writer)) => {
            let (itx, irx) = mpsc::channel(64);
            let handle = tokio::spawn(async move {
                loop {
                    match reader.read_frame().await {
                        Ok(Some(f)) => match frame::decode_frame(&f) {
                            Ok(m) => {
                                if itx.send(Some(m)).await.is_err() {
                                    return;
                                }
                            }
                            Err(e) => {
                                tracing::warn!("sapient: undecodable frame from fusion node: {e}");
                                let _ = itx.send(None).await;
                                return;
                            }
                        },
                        Ok(None) | Err(_) => {
                            let _ = itx.send(None).await;
                            return;
                        }
                    }
                }
            });
            Registered::Ok(Session {
                writer,
                incoming: irx,
                reader: handle,
                last_dropped_reported: u64::MAX,
            })
        }
    }
}

async fn send_status(
    asm: &mut Asm,
    sess: &mut Session,
    system: status_report::System,
) -> Result<(), String> {
    let dropped = asm.dropped();
    let info = if sess.last_dropped_reported != dropped || system == status_report::System::Goodbye
    {
        status_report::Info::New
    } else {
        status_report::Info::Unchanged
    };
    let rid = asm.ids.next_string();
    let sr = mapping::status_report(&asm.cfg, rid, system, info, dropped);
    let ts = asm.wall_stamp();
    let msg = envelope(&asm.cfg.node_id, ts, Content::StatusReport(sr));
    frame::write_message(&mut sess.writer, &msg, asm.cfg.max_frame)
        .await
        .map_err(|e| format!("send status: {e}"))?;
    sess.last_dropped_reported = dropped;
    asm.stat(|s| s.status_reports += 1);
    Ok(())
}

/// Reports encoded into one buffer and handed to the socket together
/// ([`flush`]): one send, and one wake-up of the fusion node, for a CPI's
/// reports rather than one each.
const FLUSH_BATCH: usize = 64;

/// Send everything buffered, [`FLUSH_BATCH`] reports to a buffer. A report
/// counts as sent once all its bytes are written; on a failure the reports
/// not wholly written stay buffered, in order, as with one write a report.
async fn flush(asm: &mut Asm, sess: &mut Session) -> Result<(), String> {
    let mut bytes = Vec::new();
    let mut batch: Vec<(usize, prost_types::Timestamp, DetectionReport)> =
        Vec::with_capacity(FLUSH_BATCH);
    while !asm.buf.is_empty() {
        bytes.clear();
        batch.clear();
        while batch.len() < FLUSH_BATCH {
            let Some((ts, rep)) = asm.buf.pop_front() else {
                break;
            };
            let stamp = match asm.cfg.clock {
                TimestampClock::Sensor => ts,
                TimestampClock::Wall => asm.wall_stamp(),
            };
            let msg = envelope(
                &asm.cfg.node_id,
                stamp,
                Content::DetectionReport(rep.clone()),
            );
            match frame::encode_frame(&msg, asm.cfg.max_frame) {
                Ok(f) => {
                    bytes.extend_from_slice(&f);
                    batch.push((bytes.len(), ts, rep));
                }
                Err(e) => {
                    tracing::error!("sapient: report not encodable, dropped: {e}");
                    asm.stat(|s| s.dropped += 1);
                }
            }
        }
        let mut written = 0;
        let mut failed = None;
        while written < bytes.len() {
            match sess.writer.write(&bytes[written..]).await {
                Ok(0) => {
                    failed = Some(std::io::Error::from(std::io::ErrorKind::WriteZero));
                    break;
                }
                Ok(n) => written += n,
                Err(e) => {
                    failed = Some(e);
                    break;
                }
            }
        }
        let sent = batch.iter().take_while(|(end, ..)| *end <= written).count();
        asm.stat(|s| s.detection_reports += sent as u64);
        for (_, ts, rep) in batch.drain(sent..).rev() {
            asm.buf.push_front((ts, rep));
        }
        if let Some(e) = failed {
            return Err(format!("send report: {e}"));
        }
    }
    Ok(())
}

/// The ASM task.
async fn run_asm(
    cfg: AsmConfig,
    addr: String,
    mut rx: mpsc::Receiver<Cmd>,
    stats: Arc<Mutex<SapientStats>>,
) {
    let mut asm = Asm {
        cfg,
        addr,
        stats,
        ids: UlidGen::new(),
        buf: VecDeque::new(),
        finishing: false,
        last_wall_ts: 0.0,
    };
    let mut backoff = asm.cfg.reconnect_initial_ms.max(1);
    let mut finish_deadline: Option<Instant> = None;
    'outer: loop {
        if asm.finishing && finish_deadline.is_none() {
            finish_deadline =
                Some(Instant::now() + Duration::from_millis(asm.cfg.finish_timeout_ms));
        }
        if let Some(d) = finish_deadline {
            if Instant::now() >= d {
                break 'outer;
            }
        }
        // Connect and register, draining the channel meanwhile.
        let ts = asm.wall_stamp();
        let reg = envelope(
            &asm.cfg.node_id,
            ts,
            Content::Registration(mapping::registration(&asm.cfg)),
        );
        let fut = connect_and_register(asm.cfg.clone(), asm.addr.clone(), reg);
        tokio::pin!(fut);
        let registered = loop {
            tokio::select! {
                r = &mut fut => break r,
                cmd = rx.recv(), if !asm.finishing => asm.handle_cmd(cmd),
            }
        };
        let mut sess = match registered {
            Registered::Ok(s) => s,
            Registered::Rejected(reason) => {
                tracing::error!(
                    "sapient: registration rejected: {reason}; no reports will be sent"
                );
                asm.stat(|s| {
                    s.errors += 1;
                    s.first_error.get_or_insert(reason.clone());
                    s.rejected = Some(reason);
                });
                // Stop sending: everything produced from here on is dropped.
                let n = asm.buf.len() as u64;
                asm.buf.clear();
                asm.stat(|s| s.dropped += n);
                while !asm.finishing {
                    let c = rx.recv().await;
                    asm.handle_cmd(c);
                    let n = asm.buf.len() as u64;
                    asm.buf.clear();
                    asm.stat(|s| s.dropped += n);
                }
                return;
            }
            Registered::Failed(e) => {
                tracing::warn!("sapient: {e}; retrying in {backoff} ms");
                let wait = sleep(Duration::from_millis(backoff));
                tokio::pin!(wait);
                loop {
                    tokio::select! {
                        _ = &mut wait => break,
                        cmd = rx.recv(), if !asm.finishing => asm.handle_cmd(cmd),
                    }
                }
                backoff = (backoff * 2).min(asm.cfg.reconnect_max_ms.max(1));
                continue 'outer;
            }
        };
        backoff = asm.cfg.reconnect_initial_ms.max(1);
        asm.stat(|s| s.registrations += 1);
        // Status NEW first, then the backlog, then the live loop.
        let mut lost = send_status(&mut asm, &mut sess, status_report::System::Ok)
            .await
            .err();
        if lost.is_none() {
            lost = flush(&mut asm, &mut sess).await.err();
        }
        let period = Duration::from_secs_f64(asm.cfg.status_interval_s);
        let mut heartbeat = tokio::time::interval_at(Instant::now() + period, period);
        while lost.is_none() {
            if asm.finishing {
                let _ = send_status(&mut asm, &mut sess, status_report::System::Goodbye).await;
                let _ = sess.writer.shutdown().await;
                // The C2's answers to the last messages (Errors refusing
                // them) are still on their way: count them until it closes.
                let drain = Duration::from_millis(asm.cfg.drain_ms);
                let _ = timeout(drain, async {
                    while let Some(Some(m)) = sess.incoming.recv().await {
                        asm.incoming(m);
                    }
                })
                .await;
                sess.reader.abort();
                break 'outer;
            }
            tokio::select! {
                cmd = rx.recv() => {
                    asm.handle_cmd(cmd);
                    lost = flush(&mut asm, &mut sess).await.err();
                }
                _ = heartbeat.tick() => {
                    lost = send_status(&mut asm, &mut sess, status_report::System::Ok).await.err();
                }
                inc = sess.incoming.recv() => match inc {
                    Some(Some(m)) => asm.incoming(m),
                    _ => lost = Some("fusion node closed the connection".into()),
                },
            }
        }
        if let Some(e) = lost {
            tracing::warn!("sapient: connection lost: {e}; reconnecting");
            asm.stat(|s| s.reconnects += 1);
            sess.reader.abort();
        }
    }
    // Whatever could not be delivered by the end is dropped (counted).
    let n = asm.buf.len() as u64;
    asm.buf.clear();
    asm.stat(|s| s.dropped += n);
    // Drain anything still queued.
    rx.close();
    while let Ok(c) = rx.try_recv() {
        if let Cmd::Batch(b) = c {
            let n = b.reports.len() as u64;
            asm.stat(|s| s.dropped += n);
        }
    }
}

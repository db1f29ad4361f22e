//! The sensing E2 node: an [`isac_runtime::DetectionSink`] that sets up E2
//! with the SM-SENS RAN function, accepts a RIC subscription, sends one RIC
//! indication per CPI (several when a report must be split), honours
//! subscription deletes, and reconnects with exponential backoff, re-running
//! setup, when the association drops. Reports that arrive while there is no
//! subscription are counted in [`NodeStats::lost_cpis`], never queued
//! without bound and never dropped silently.

use crate::codec::*;
use crate::integrity;
use crate::pcap::PcapWriter;
use crate::smsens::{
    self, ActionDefinition, EventTrigger, IndicationHeader, IndicationMessage, SplitPolicy,
};
use crate::stats::{unix_ns, NodeStats, StatsHandle};
use crate::transport::{Conn, FrameError, Transport};
use isac_runtime::rt::{self, Handle};
use isac_runtime::{CpiFacts, DetectionSink, RuntimeError};
use isac_types::{BistaticGeometry, DetectionReport, DetectorOperatingData, Vec3};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;
use tokio::sync::{mpsc, oneshot, watch};

/// Configuration of an E2 node.
#[derive(Debug, Clone)]
pub struct NodeConfig {
    /// Transport ([`Transport::Tcp`] is the non-standard length-prefixed one).
    pub transport: Transport,
    /// Write every PDU sent or received to this pcap file.
    pub pcap: Option<PathBuf>,
    /// The node's GlobalE2node-ID (gNB).
    pub node_id: GlobalE2NodeId,
    /// RAN function id under which SM-SENS is offered.
    pub ran_function_id: u16,
    /// Whether SM-SENS is offered at all. `false` offers E2SM-KPM alone
    /// (`kpm_ran_function_id` must then be set): a stock FlexRIC nearRT-RIC
    /// has no SM-SENS plugin and its setup handler asserts on every RAN
    /// function it has none for (`check_flexric_stock_ric`). The node then
    /// counts a CPI delivered when it went out as a KPM indication, and
    /// `connect` waits for a KPM subscription.
    pub offer_smsens: bool,
    /// RAN function id under which E2SM-KPM v03.00 is offered beside it
    /// (`None`: SM-SENS only). FlexRIC's KPM monitor asks for 2.
    pub kpm_ran_function_id: Option<u16>,
    /// Reports buffered between `send_report` and the link task.
    pub queue_depth: usize,
    /// First reconnect delay; doubles per failed attempt up to `backoff_max`.
    pub backoff_initial: Duration,
    /// Largest reconnect delay.
    pub backoff_max: Duration,
    /// How long `connect` waits for the first subscription before returning
    /// (reports sent before it are counted lost).
    pub startup_wait: Duration,
    /// How long to wait for an E2 Setup Response.
    pub setup_timeout: Duration,
    /// Upper bound of one PDU, octets (FlexRIC's 32 KiB buffer, with margin).
    pub max_pdu_bytes: usize,
    /// PRBs the sensed SRS spans (`waveform.srs_prbs`), the KPM KPI
    /// `ISAC.SrsPrbs` (0: not configured).
    pub srs_prbs: u32,
    /// The CPI, ms: the granularity period of each KPM measurement (0: the
    /// one the subscription asked for).
    pub cpi_ms: u32,
}

impl NodeConfig {
    /// This configuration with the KPM facts of a scene: the PRBs its SRS
    /// spans and its CPI duration, s.
    pub fn for_scenario(self, srs_prbs: usize, cpi_duration_s: f64) -> NodeConfig {
        NodeConfig {
            srs_prbs: u32::try_from(srs_prbs).unwrap_or(u32::MAX),
            cpi_ms: (cpi_duration_s * 1e3).round().clamp(0.0, u32::MAX as f64) as u32,
            ..self
        }
    }
}

impl Default for NodeConfig {
    fn default() -> Self {
        NodeConfig {
            transport: Transport::Tcp,
            pcap: None,
            node_id: GlobalE2NodeId::gnb(Plmn::TEST, 1, 22),
            ran_function_id: 1,
            offer_smsens: true,
            kpm_ran_function_id: Some(crate::kpm::KPM_RAN_FUNCTION_ID),
            queue_depth: 256,
            backoff_initial: Duration::from_millis(50),
            backoff_max: Duration::from_secs(2),
            startup_wait: Duration::from_secs(5),
            setup_timeout: Duration::from_secs(2),
            max_pdu_bytes: smsens::MAX_E2AP_PDU,
            srs_prbs: 0,
            cpi_ms: 0,
        }
    }
}

enum Cmd {
    /// A report, its hand-off time (Unix ns) and what the chain measured.
    Report(Box<DetectionReport>, u64, CpiFacts),
    Finish(oneshot::Sender<()>),
}

/// Entry point of the node side.
pub struct E2Node;

impl E2Node {
    /// Start a node that connects to the RIC / xApp at `addr` in the
    /// background (a task on `runtime`, the application's runtime), and
    /// wait up to `cfg.startup_wait` for the first subscription.
    ///
    /// Call from a plain thread, not from inside a tokio runtime (that is
    /// [`RuntimeError::InsideRuntime`]); so are the sink's `send_report`
    /// and `finish`.
    pub fn connect(
        runtime: &Handle,
        addr: SocketAddr,
        cfg: NodeConfig,
    ) -> Result<(E2NodeSink, StatsHandle<NodeStats>), RuntimeError> {
        rt::ensure_outside("e2 node connect")?;
        let pcap = match &cfg.pcap {
            Some(p) => Some(
                PcapWriter::create(p)
                    .map_err(|e| RuntimeError::io(format!("create {}", p.display()), e))?,
            ),
            None => None,
        };
        let (tx, rx) = mpsc::channel(cfg.queue_depth.max(1));
        let (sub_tx, sub_rx) = watch::channel(false);
        let stats = StatsHandle::<NodeStats>::default();
        let wait = cfg.startup_wait;
        let task = NodeTask {
            addr,
            cfg,
            rx,
            stats: stats.clone(),
            pcap,
            subscribed: sub_tx,
            first_sequence: None,
            next_sequence: 0,
            last: None,
            transaction: 0,
            sn: 0,
            kpm: None,
            kpm_sn: 0,
        };
        let join = runtime.spawn(task.run());
        let sink = E2NodeSink {
            tx: Some(tx),
            runtime: runtime.clone(),
            join: Some(join),
            subscribed: sub_rx,
            stats: stats.clone(),
        };
        sink.wait_subscribed(wait);
        Ok((sink, stats))
    }
}

/// The node as a detection sink. `send_report` hands the report to the
/// link task through a bounded channel (blocking when it is full);
/// `finish` flushes, tells the subscriber the stream ended, and closes.
pub struct E2NodeSink {
    tx: Option<mpsc::Sender<Cmd>>,
    runtime: Handle,
    join: Option<tokio::task::JoinHandle<()>>,
    subscribed: watch::Receiver<bool>,
    stats: StatsHandle<NodeStats>,
}

impl E2NodeSink {
    /// Block until a subscription is active, at most `timeout`; whether it
    /// is (false at once when called from inside a runtime).
    pub fn wait_subscribed(&self, timeout: Duration) -> bool {
        let mut rx = self.subscribed.clone();
        rt::block_on(&self.runtime, "e2 node wait_subscribed", async move {
            tokio::time::timeout(timeout, rx.wait_for(|s| *s))
                .await
                .map(|r| r.is_ok())
                .unwrap_or(false)
        })
        .unwrap_or(false)
    }

    /// Whether a subscription is active now.
    pub fn is_subscribed(&self) -> bool {
        *self.subscribed.borrow()
    }

    /// The statistics handle.
    pub fn stats(&self) -> StatsHandle<NodeStats> {
        self.stats.clone()
    }

    /// Simulate a crash: stop at once, without flushing or an end of stream
    /// (for tests of the peer's recovery; `testkit` feature).
    #[cfg(feature = "testkit")]
    pub fn kill(mut self) {
        self.tx = None;
        if let Some(j) = self.join.take() {
            j.abort();
            let _ = rt::block_on(&self.runtime, "e2 node kill", j);
        }
    }
}

impl DetectionSink for E2NodeSink {
    fn send_report(&mut self, report: &DetectionReport) -> Result<(), RuntimeError> {
        self.send_report_with(report, CpiFacts::default())
    }

    fn send_report_with(
        &mut self,
        report: &DetectionReport,
        facts: CpiFacts,
    ) -> Result<(), RuntimeError> {
        let tx = self.tx.as_ref().ok_or_else(|| RuntimeError::Disconnected {
            what: "e2 node (finished)".into(),
        })?;
        rt::ensure_outside("e2 node send_report")?;
        tx.blocking_send(Cmd::Report(Box::new(report.clone()), unix_ns(), facts))
            .map_err(|_| RuntimeError::Disconnected {
                what: "e2 node task".into(),
            })
    }

    fn finish(&mut self) -> Result<(), RuntimeError> {
        let Some(tx) = self.tx.take() else {
            return Ok(());
        };
        if rt::inside_runtime() {
            // Cannot wait here: closing the queue ends the task on its own
            // (the end of stream is still sent after what is queued).
            drop(tx);
            return Err(RuntimeError::InsideRuntime {
                what: "e2 node finish".into(),
            });
        }
        let (ack_tx, ack_rx) = oneshot::channel();
        let sent = tx.blocking_send(Cmd::Finish(ack_tx)).is_ok();
        drop(tx);
        let join = self.join.take();
        let _ = rt::block_on(&self.runtime, "e2 node finish", async move {
            if sent {
                let _ = tokio::time::timeout(Duration::from_secs(5), ack_rx).await;
            }
            if let Some(mut j) = join {
                // A task still running after its grace period is stopped.
                if tokio::time::timeout(Duration::from_secs(5), &mut j)
                    .await
                    .is_err()
                {
                    j.abort();
                }
            }
        });
        Ok(())
    }
}

impl Drop for E2NodeSink {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

struct Subscription {
    request_id: RicRequestId,
    action_id: u8,
    max_detections: Option<usize>,
}

/// Why the connected phase ended.
enum Ended {
    /// Reconnect.
    Lost,
    /// `finish` was called: stop.
    Finished,
}

struct NodeTask {
    addr: SocketAddr,
    cfg: NodeConfig,
    rx: mpsc::Receiver<Cmd>,
    stats: StatsHandle<NodeStats>,
    pcap: Option<PcapWriter>,
    subscribed: watch::Sender<bool>,
    first_sequence: Option<u64>,
    next_sequence: u64,
    last: Option<(u64, BistaticGeometry, DetectorOperatingData, String)>,
    transaction: u8,
    sn: u16,
    kpm: Option<crate::kpm::serve::Subscription>,
    kpm_sn: u16,
}

impl NodeTask {
    async fn run(mut self) {
        let mut backoff = self.cfg.backoff_initial;
        let mut ever_connected = false;
        loop {
            let conn = tokio::select! {
                c = tokio::time::timeout(Duration::from_secs(2), Conn::connect(self.addr, self.cfg.transport)) => c,
                cmd = self.rx.recv() => {
                    if self.disconnected_cmd(cmd) { return; }
                    continue;
                }
            };
            let mut conn = match conn {
                Ok(Ok(c)) => c,
                Ok(Err(e)) => {
                    tracing::debug!(addr = %self.addr, error = %e, "e2 node: connect failed");
                    if self.idle(backoff).await {
                        return;
                    }
                    backoff = (backoff * 2).min(self.cfg.backoff_max);
                    continue;
                }
                Err(_) => {
                    tracing::debug!(addr = %self.addr, "e2 node: connect timed out");
                    continue;
                }
            };
            if ever_connected {
                self.stats.update(|s| s.reconnects += 1);
                tracing::info!(addr = %self.addr, "e2 node: reconnected, re-running E2 setup");
            }
            ever_connected = true;
            match self.session(&mut conn).await {
                Ended::Finished => {
                    conn.close().await;
                    return;
                }
                Ended::Lost => {
                    let _ = self.subscribed.send(false);
                    conn.close().await;
                    // A session that got as far as setup resets the backoff.
                    backoff = self.cfg.backoff_initial;
                    if self.idle(backoff).await {
                        return;
                    }
                }
            }
        }
    }

    /// A command while there is no subscription; true when finished.
    fn disconnected_cmd(&mut self, cmd: Option<Cmd>) -> bool {
        match cmd {
            Some(Cmd::Report(r, _, _)) => {
                self.note_report(&r);
                self.stats.update(|s| s.lost_cpis += 1);
                false
            }
            Some(Cmd::Finish(ack)) => {
                let _ = ack.send(());
                true
            }
            None => true,
        }
    }

    fn note_report(&mut self, r: &DetectionReport) {
        self.first_sequence.get_or_insert(r.sequence);
        self.next_sequence = r.sequence + 1;
        self.last = Some((r.cpi, r.geometry, r.operating, r.node_id.clone()));
        self.stats.update(|s| s.reports += 1);
    }

    /// Sleep `d` while counting arriving reports as lost; true when finished.
    async fn idle(&mut self, d: Duration) -> bool {
        let deadline = tokio::time::Instant::now() + d;
        loop {
            tokio::select! {
                _ = tokio::time::sleep_until(deadline) => return false,
                cmd = self.rx.recv() => if self.disconnected_cmd(cmd) { return true; },
            }
        }
    }

    async fn send(&mut self, conn: &mut Conn, pdu: &E2apPdu) -> std::io::Result<()> {
        let bytes = pdu.encode();
        if let Some(p) = &self.pcap {
            p.record(conn.local(), conn.peer(), &bytes);
        }
        conn.send(&bytes).await
    }

    async fn session(&mut self, conn: &mut Conn) -> Ended {
        // E2 Setup.
        self.transaction = self.transaction.wrapping_add(1);
        self.kpm = None;
        let mut setup = smsens::setup_request(
            self.transaction,
            self.cfg.node_id,
            self.cfg.ran_function_id,
            smsens::component_configuration(),
        );
        if let E2apPdu::E2SetupRequest(s) = &mut setup {
            if !self.cfg.offer_smsens {
                s.ran_functions.clear();
            }
            if let Some(id) = self.kpm_id() {
                s.ran_functions.push(crate::kpm::serve::ran_function(id));
            }
        }
        if let Err(e) = self.send(conn, &setup).await {
            tracing::warn!(error = %e, "e2 node: sending E2 setup failed");
            return Ended::Lost;
        }
        let deadline = tokio::time::Instant::now() + self.cfg.setup_timeout;
        loop {
            let frame = tokio::select! {
                f = conn.recv() => f,
                _ = tokio::time::sleep_until(deadline) => {
                    tracing::warn!("e2 node: no E2 setup response in time");
                    return Ended::Lost;
                }
                cmd = self.rx.recv() => {
                    if self.disconnected_cmd(cmd) { return Ended::Finished; }
                    continue;
                }
            };
            match self.read_pdu(conn, frame).await {
                Err(()) => return Ended::Lost,
                Ok(None) => continue,
                Ok(Some(E2apPdu::E2SetupResponse(r))) if r.transaction_id == self.transaction => {
                    if self.cfg.offer_smsens
                        && r.accepted
                            .iter()
                            .all(|(id, _)| *id != self.cfg.ran_function_id)
                    {
                        tracing::warn!("e2 node: the RIC did not accept SM-SENS");
                    }
                    self.stats.update(|s| s.setups += 1);
                    tracing::info!(peer = %conn.peer(), "e2 node: E2 setup done");
                    break;
                }
                Ok(Some(E2apPdu::E2SetupFailure(f))) => {
                    let wait = f.time_to_wait.map_or(1, |t| t.seconds());
                    tracing::warn!(cause = ?f.cause, wait_s = wait, "e2 node: E2 setup failed");
                    if self.idle(Duration::from_secs(wait)).await {
                        return Ended::Finished;
                    }
                    return Ended::Lost;
                }
                Ok(Some(other)) => self.unexpected(conn, &other).await,
            }
        }
        // Registered: serve subscriptions and send indications.
        let mut sub: Option<Subscription> = None;
        loop {
            tokio::select! {
                frame = conn.recv() => {
                    match self.read_pdu(conn, frame).await {
                        Err(()) => return Ended::Lost,
                        Ok(None) => {}
                        Ok(Some(pdu)) => if self.on_pdu(conn, pdu, &mut sub).await.is_err() { return Ended::Lost; },
                    }
                }
                cmd = self.rx.recv() => match cmd {
                    Some(Cmd::Report(r, handoff, facts)) => {
                        self.note_report(&r);
                        // KPM alone: a CPI is delivered as its KPM measurement
                        // (sent with its reporting period's indication).
                        let kpm_only_lost = !self.cfg.offer_smsens && self.kpm.is_none();
                        if self.send_kpm(conn, &r, handoff, facts).await.is_err() {
                            self.stats.update(|s| s.lost_cpis += 1);
                            return Ended::Lost;
                        }
                        if kpm_only_lost {
                            self.stats.update(|s| s.lost_cpis += 1);
                            continue;
                        }
                        if !self.cfg.offer_smsens {
                            continue;
                        }
                        match &sub {
                            Some(s) => if self.send_report(conn, s, &r, handoff).await.is_err() {
                                self.stats.update(|s| s.lost_cpis += 1);
                                return Ended::Lost;
                            },
                            None => self.stats.update(|s| s.lost_cpis += 1),
                        }
                    }
                    Some(Cmd::Finish(ack)) => {
                        let _ = self.flush_kpm(conn).await;
                        if let Some(s) = &sub {
                            let _ = self.send_end(conn, s).await;
                        }
                        let _ = ack.send(());
                        return Ended::Finished;
                    }
                    None => return Ended::Finished,
                }
            }
        }
    }

    /// Decode a received frame. `Err` closes the connection (framing error
    /// or peer gone); `Ok(None)` is a malformed PDU already answered.
    async fn read_pdu(
        &mut self,
        conn: &mut Conn,
        frame: Result<Option<Vec<u8>>, FrameError>,
    ) -> Result<Option<E2apPdu>, ()> {
        let bytes = match frame {
            Ok(Some(b)) => b,
            Ok(None) => {
                tracing::info!(peer = %conn.peer(), "e2 node: peer closed the association");
                return Err(());
            }
            Err(e) => {
                tracing::warn!(peer = %conn.peer(), error = %e, "e2 node: closing connection on a framing error");
                self.stats.update(|s| s.framing_errors += 1);
                return Err(());
            }
        };
        if let Some(p) = &self.pcap {
            p.record(conn.peer(), conn.local(), &bytes);
        }
        match E2apPdu::decode(&bytes) {
            Ok(p) => Ok(Some(p)),
            Err(e) => {
                tracing::warn!(peer = %conn.peer(), error = %e, "e2 node: malformed PDU, answering with an Error Indication");
                self.stats.update(|s| s.malformed += 1);
                let ei = E2apPdu::ErrorIndication(ErrorIndication {
                    cause: Some(error_cause(&e)),
                    ..Default::default()
                });
                if self.send(conn, &ei).await.is_err() {
                    return Err(());
                }
                Ok(None)
            }
        }
    }

    async fn unexpected(&mut self, conn: &mut Conn, pdu: &E2apPdu) {
        if let E2apPdu::ErrorIndication(e) = pdu {
            tracing::warn!(cause = ?e.cause, "e2 node: Error Indication from the RIC");
            return;
        }
        tracing::warn!(pdu = pdu.name(), "e2 node: unexpected PDU in this state");
        let ei = E2apPdu::ErrorIndication(ErrorIndication {
            cause: Some(Cause::Protocol(
                CauseProtocol::MessageNotCompatibleWithReceiverState,
            )),
            ..Default::default()
        });
        let _ = self.send(conn, &ei).await;
    }

    async fn on_pdu(
        &mut self,
        conn: &mut Conn,
        pdu: E2apPdu,
        sub: &mut Option<Subscription>,
    ) -> std::io::Result<()> {
        match pdu {
            E2apPdu::RicSubscriptionRequest(req) if Some(req.ran_function_id) == self.kpm_id() => {
                let (reply, admitted) = crate::kpm::serve::answer(&req);
                self.send(conn, &reply).await?;
                if admitted.is_some() {
                    self.stats.update(|s| s.kpm_subscriptions += 1);
                    self.kpm = admitted;
                    if !self.cfg.offer_smsens {
                        let _ = self.subscribed.send(true);
                    }
                }
                Ok(())
            }
            E2apPdu::RicSubscriptionDeleteRequest(d)
                if Some(d.ran_function_id) == self.kpm_id()
                    && self
                        .kpm
                        .as_ref()
                        .is_some_and(|k| k.request_id == d.request_id) =>
            {
                self.flush_kpm(conn).await?;
                self.kpm = None;
                if !self.cfg.offer_smsens {
                    let _ = self.subscribed.send(false);
                }
                self.stats.update(|s| s.deletes += 1);
                tracing::info!("e2 node: KPM subscription deleted");
                self.send(conn, &E2apPdu::RicSubscriptionDeleteResponse(d))
                    .await
            }
            E2apPdu::RicSubscriptionRequest(req) => {
                let fail = |cause| {
                    E2apPdu::RicSubscriptionFailure(RicSubscriptionFailure {
                        request_id: req.request_id,
                        ran_function_id: req.ran_function_id,
                        cause,
                    })
                };
                if !self.cfg.offer_smsens || req.ran_function_id != self.cfg.ran_function_id {
                    return self
                        .send(
                            conn,
                            &fail(Cause::RicRequest(CauseRicRequest::RanFunctionIdInvalid)),
                        )
                        .await;
                }
                if EventTrigger::decode(&req.event_trigger).is_err() {
                    return self
                        .send(conn, &fail(Cause::RicRequest(CauseRicRequest::Unspecified)))
                        .await;
                }
                let mut admitted = Vec::new();
                let mut not_admitted = Vec::new();
                let mut chosen: Option<Subscription> = None;
                for a in &req.actions {
                    let def = match &a.definition {
                        Some(d) => ActionDefinition::decode(d).ok(),
                        None => Some(ActionDefinition::default()),
                    };
                    match def {
                        Some(d)
                            if a.action_type == RicActionType::Report
                                && d.report_style == smsens::REPORT_STYLE_PER_CPI
                                && chosen.is_none() =>
                        {
                            admitted.push(a.id);
                            chosen = Some(Subscription {
                                request_id: req.request_id,
                                action_id: a.id,
                                max_detections: d.max_detections_per_indication.map(|m| m as usize),
                            });
                        }
                        _ => not_admitted
                            .push((a.id, Cause::RicRequest(CauseRicRequest::ActionNotSupported))),
                    }
                }
                let Some(chosen) = chosen else {
                    return self
                        .send(
                            conn,
                            &fail(Cause::RicRequest(CauseRicRequest::ActionNotSupported)),
                        )
                        .await;
                };
                let resp = E2apPdu::RicSubscriptionResponse(RicSubscriptionResponse {
                    request_id: req.request_id,
                    ran_function_id: req.ran_function_id,
                    admitted,
                    not_admitted: if not_admitted.is_empty() {
                        None
                    } else {
                        Some(not_admitted)
                    },
                });
                self.send(conn, &resp).await?;
                tracing::info!(
                    requestor = req.request_id.requestor,
                    instance = req.request_id.instance,
                    "e2 node: subscribed"
                );
                *sub = Some(chosen);
                self.stats.update(|s| s.subscriptions += 1);
                let _ = self.subscribed.send(true);
                Ok(())
            }
            E2apPdu::RicSubscriptionDeleteRequest(d) => {
                let matches = sub.as_ref().is_some_and(|s| s.request_id == d.request_id)
                    && d.ran_function_id == self.cfg.ran_function_id;
                if matches {
                    *sub = None;
                    let _ = self.subscribed.send(false);
                    self.stats.update(|s| s.deletes += 1);
                    tracing::info!("e2 node: subscription deleted");
                    self.send(conn, &E2apPdu::RicSubscriptionDeleteResponse(d))
                        .await
                } else {
                    let f = E2apPdu::RicSubscriptionDeleteFailure(RicSubscriptionFailure {
                        request_id: d.request_id,
                        ran_function_id: d.ran_function_id,
                        cause: Cause::RicRequest(CauseRicRequest::RequestIdUnknown),
                    });
                    self.send(conn, &f).await
                }
            }
            other => {
                self.unexpected(conn, &other).await;
                Ok(())
            }
        }
    }

    /// The KPM id when KPM is offered (never SM-SENS's own id).
    fn kpm_id(&self) -> Option<u16> {
        self.cfg
            .kpm_ran_function_id
            .filter(|&id| id != self.cfg.ran_function_id)
    }

    /// One KPM indication for the report, when KPM is subscribed.
    /// The KPI inputs beyond the report: the PHY's time, the wait since
    /// hand-off (`handoff`, Unix ns), the cells tested and the SRS PRBs. The
    /// CPI joins the subscription's reporting period; a complete period is
    /// sent.
    async fn send_kpm(
        &mut self,
        conn: &mut Conn,
        r: &DetectionReport,
        handoff: u64,
        facts: CpiFacts,
    ) -> std::io::Result<()> {
        let Some(k) = &mut self.kpm else {
            return Ok(());
        };
        let now = unix_ns();
        let cpi = crate::kpm::serve::CpiInputs {
            latency_ms: facts.phy_s * 1e3 + now.saturating_sub(handoff) as f64 * 1e-6,
            cells_tested: facts.cells_tested,
            srs_prbs: self.cfg.srs_prbs,
        };
        let item = crate::kpm::serve::record(&k.plan, r, &cpi);
        let period_s = k.plan.period_ms as f64 * 1e-3;
        let ready = k.batch.push(period_s, r.t, now / 1000, item);
        for b in ready {
            self.send_kpm_batch(conn, b).await?;
        }
        Ok(())
    }

    /// Send what the KPM subscription holds (end of stream or of the
    /// subscription), so no measured CPI goes unreported.
    async fn flush_kpm(&mut self, conn: &mut Conn) -> std::io::Result<()> {
        match self.kpm.as_mut().and_then(|k| k.batch.take()) {
            Some(b) => self.send_kpm_batch(conn, b).await,
            None => Ok(()),
        }
    }

    async fn send_kpm_batch(
        &mut self,
        conn: &mut Conn,
        b: crate::kpm::serve::Ready,
    ) -> std::io::Result<()> {
        let Some(k) = &self.kpm else {
            return Ok(());
        };
        self.kpm_sn = self.kpm_sn.wrapping_add(1);
        let pdu = crate::kpm::serve::batch_pdu(
            k,
            b,
            self.cfg.cpi_ms,
            self.kpm_sn,
            self.cfg.node_id.gnb.plmn.0,
        );
        self.send(conn, &pdu).await?;
        self.stats.update(|s| s.kpm_indications += 1);
        Ok(())
    }

    fn indication(
        &mut self,
        s: &Subscription,
        h: &IndicationHeader,
        m: &IndicationMessage,
    ) -> E2apPdu {
        self.sn = self.sn.wrapping_add(1);
        let header = h.encode();
        let message = integrity::seal(&header, m);
        E2apPdu::RicIndication(RicIndication {
            request_id: s.request_id,
            ran_function_id: self.cfg.ran_function_id,
            action_id: s.action_id,
            sn: Some(self.sn),
            indication_type: RicIndicationType::Report,
            header,
            message,
            call_process_id: None,
        })
    }

    async fn send_report(
        &mut self,
        conn: &mut Conn,
        s: &Subscription,
        r: &DetectionReport,
        handoff: u64,
    ) -> std::io::Result<()> {
        let policy = SplitPolicy {
            max_pdu_bytes: self.cfg.max_pdu_bytes,
            max_detections: s.max_detections,
        };
        let parts = smsens::split_report(
            r,
            handoff,
            self.first_sequence.unwrap_or(r.sequence),
            policy,
        )
        .map_err(std::io::Error::other)?;
        let n = parts.len() as u64;
        for (h, m) in &parts {
            let pdu = self.indication(s, h, m);
            self.send(conn, &pdu).await?;
        }
        self.stats.update(|st| {
            st.indications += n;
            if n > 1 {
                st.split_reports += 1;
            }
        });
        Ok(())
    }

    async fn send_end(&mut self, conn: &mut Conn, s: &Subscription) -> std::io::Result<()> {
        let (cpi, geometry, operating, node_id) = self.last.clone().unwrap_or((
            0,
            BistaticGeometry::new(Vec3::ZERO, Vec3::ZERO),
            DetectorOperatingData::paper_reference(),
            String::new(),
        ));
        let st = self.stats.snapshot();
        let first = self.first_sequence.unwrap_or(self.next_sequence);
        let h = IndicationHeader {
            schema_version: isac_types::DETECTION_SCHEMA_VERSION,
            node_id,
            sequence: self.next_sequence,
            cpi,
            sensor_time_s: 0.0,
            wall_time_s: None,
            handoff_unix_ns: unix_ns(),
            first_sequence: first,
            part: 0,
            parts: 1,
            geometry,
            pair: None,
            operating,
        };
        let m = IndicationMessage::EndOfStream {
            next_sequence: self.next_sequence,
            reports: st.reports,
            lost_cpis: st.lost_cpis,
        };
        let pdu = self.indication(s, &h, &m);
        self.send(conn, &pdu).await?;
        self.stats.update(|st| st.indications += 1);
        Ok(())
    }
}

/// The Error Indication cause for a PDU that did not decode.
pub(crate) fn error_cause(e: &crate::per::DecodeError) -> Cause {
    match e.kind {
        crate::per::DecodeErrorKind::Unsupported(_) => {
            Cause::Protocol(CauseProtocol::AbstractSyntaxErrorReject)
        }
        _ => Cause::Protocol(CauseProtocol::TransferSyntaxError),
    }
}

//! One E2 node's association at the xApp: E2 Setup, the SM-SENS
//! subscription, indications into reports, the delete on shutdown, and
//! the timeouts that close a silent or stalled peer.

use super::{stopped, Event, Server, Shared, MAX_NODES_SEEN};
use crate::codec::*;
use crate::integrity::{self, IndicationError};
use crate::node::error_cause;
use crate::smsens::{self, EventTrigger, IndicationMessage, Reassembler};
use crate::stats::unix_ns;
use crate::transport::Conn;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::sync::watch;

/// A live association of one GlobalE2node-ID, released on drop.
struct LiveSlot {
    shared: Arc<Mutex<Shared>>,
    id: GlobalE2NodeId,
}

impl Drop for LiveSlot {
    fn drop(&mut self) {
        let mut sh = self.shared.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(n) = sh.live.get_mut(&self.id) {
            *n = n.saturating_sub(1);
            if *n == 0 {
                sh.live.remove(&self.id);
            }
        }
    }
}

pub(super) struct Handler {
    s: Server,
    conn: Conn,
    reasm: Option<Reassembler>,
    _slot: Option<LiveSlot>,
}

fn out_of_procedure() -> E2apPdu {
    E2apPdu::ErrorIndication(ErrorIndication {
        cause: Some(Cause::Protocol(
            CauseProtocol::MessageNotCompatibleWithReceiverState,
        )),
        ..Default::default()
    })
}

impl Handler {
    pub(super) fn new(s: Server, conn: Conn) -> Handler {
        Handler {
            s,
            conn,
            reasm: None,
            _slot: None,
        }
    }

    /// Send one PDU; a peer that keeps the send blocked for `idle_timeout`
    /// is closed.
    async fn send(&mut self, pdu: &E2apPdu) -> std::io::Result<()> {
        let b = pdu.encode();
        if let Some(p) = &self.s.pcap {
            p.record(self.conn.local(), self.conn.peer(), &b);
        }
        match tokio::time::timeout(self.s.cfg.idle_timeout, self.conn.send(&b)).await {
            Ok(r) => r,
            Err(_) => {
                tracing::warn!(peer = %self.conn.peer(), "xapp: closing a peer that does not read");
                self.s.stats.update(|s| s.closed_idle += 1);
                Err(std::io::ErrorKind::TimedOut.into())
            }
        }
    }

    /// The next decoded PDU within `idle_timeout`; `None` closes the
    /// connection.
    async fn next(&mut self) -> Option<E2apPdu> {
        loop {
            let frame = tokio::time::timeout(self.s.cfg.idle_timeout, self.conn.recv()).await;
            let bytes = match frame {
                Err(_) => {
                    tracing::warn!(peer = %self.conn.peer(), timeout_s = self.s.cfg.idle_timeout.as_secs_f64(), "xapp: closing a silent or stalled peer");
                    self.s.stats.update(|s| s.closed_idle += 1);
                    return None;
                }
                Ok(Ok(Some(b))) => b,
                Ok(Ok(None)) => {
                    tracing::info!(peer = %self.conn.peer(), "xapp: E2 node closed the association");
                    return None;
                }
                Ok(Err(e)) => {
                    tracing::warn!(peer = %self.conn.peer(), error = %e, "xapp: closing connection on a framing error");
                    self.s.stats.update(|s| s.framing_errors += 1);
                    return None;
                }
            };
            if let Some(p) = &self.s.pcap {
                p.record(self.conn.peer(), self.conn.local(), &bytes);
            }
            match E2apPdu::decode(&bytes) {
                Ok(p) => return Some(p),
                Err(e) => {
                    tracing::warn!(peer = %self.conn.peer(), error = %e, "xapp: malformed PDU, answering with an Error Indication");
                    self.s.stats.update(|s| s.malformed += 1);
                    let ei = E2apPdu::ErrorIndication(ErrorIndication {
                        cause: Some(error_cause(&e)),
                        ..Default::default()
                    });
                    if self.send(&ei).await.is_err() {
                        return None;
                    }
                }
            }
        }
    }

    pub(super) async fn serve(&mut self, mut shutdown: watch::Receiver<bool>) {
        // E2 Setup.
        let setup = tokio::select! {
            r = tokio::time::timeout(self.s.cfg.setup_timeout, self.wait_setup()) => match r {
                Ok(Some(s)) => s,
                Ok(None) => return,
                Err(_) => {
                    tracing::warn!(peer = %self.conn.peer(), "xapp: no E2 setup in time");
                    self.s.stats.update(|s| s.closed_idle += 1);
                    return;
                }
            },
            _ = stopped(&mut shutdown) => return,
        };
        let Some(ran_function_id) = self.answer_setup(&setup).await else {
            return;
        };
        // Subscribe.
        let request_id = {
            let mut sh = self.s.shared();
            sh.instance = sh.instance.wrapping_add(1);
            RicRequestId {
                requestor: self.s.cfg.requestor_id,
                instance: sh.instance,
            }
        };
        let req = E2apPdu::RicSubscriptionRequest(RicSubscriptionRequest {
            request_id,
            ran_function_id,
            event_trigger: EventTrigger::EveryCpi.encode(),
            actions: vec![RicActionToBeSetup {
                id: 1,
                action_type: RicActionType::Report,
                definition: Some(self.s.cfg.action.encode()),
                subsequent: None,
            }],
        });
        if self.send(&req).await.is_err() {
            return;
        }
        self.reasm = Some(Reassembler::new(self.s.cfg.max_report_detections));
        loop {
            let pdu = tokio::select! {
                p = self.next() => match p { Some(p) => p, None => return },
                _ = stopped(&mut shutdown) => {
                    self.delete(request_id, ran_function_id).await;
                    return;
                }
            };
            match pdu {
                E2apPdu::RicSubscriptionResponse(r) if r.request_id == request_id => {
                    self.s.stats.update(|s| s.subscriptions += 1);
                    tracing::info!(peer = %self.conn.peer(), instance = request_id.instance, "xapp: subscribed to SM-SENS");
                }
                E2apPdu::RicSubscriptionFailure(f) => {
                    tracing::warn!(cause = ?f.cause, "xapp: subscription refused");
                }
                E2apPdu::RicIndication(ind) if ind.request_id == request_id => {
                    if !self.on_indication(&ind).await {
                        return;
                    }
                }
                E2apPdu::ErrorIndication(e) => {
                    tracing::warn!(cause = ?e.cause, "xapp: Error Indication from the node")
                }
                other => {
                    tracing::warn!(pdu = other.name(), "xapp: unexpected PDU");
                    self.s.stats.update(|s| s.unexpected_pdus += 1);
                    if self.send(&out_of_procedure()).await.is_err() {
                        return;
                    }
                }
            }
        }
    }

    async fn wait_setup(&mut self) -> Option<E2SetupRequest> {
        loop {
            match self.next().await? {
                E2apPdu::E2SetupRequest(r) => return Some(r),
                other => {
                    tracing::warn!(pdu = other.name(), "xapp: PDU before E2 setup");
                    self.s.stats.update(|s| s.unexpected_pdus += 1);
                    self.send(&out_of_procedure()).await.ok()?;
                }
            }
        }
    }

    async fn refuse_setup(&mut self, req: &E2SetupRequest, cause: Cause, wait: TimeToWait) {
        let f = E2apPdu::E2SetupFailure(E2SetupFailure {
            transaction_id: req.transaction_id,
            cause,
            time_to_wait: Some(wait),
        });
        let _ = self.send(&f).await;
        self.conn.close().await;
    }

    /// Take a live slot for `id` unless it is at `max_connections_per_node`.
    fn take_slot(&mut self, id: GlobalE2NodeId) -> bool {
        let mut sh = self.s.shared();
        let n = sh.live.entry(id).or_insert(0);
        if *n >= self.s.cfg.max_connections_per_node.max(1) {
            return false;
        }
        *n += 1;
        drop(sh);
        self._slot = Some(LiveSlot {
            shared: self.s.shared.clone(),
            id,
        });
        true
    }

    /// Answer E2 Setup; the SM-SENS function id when accepted.
    async fn answer_setup(&mut self, req: &E2SetupRequest) -> Option<u16> {
        let mut accepted = Vec::new();
        let mut rejected = Vec::new();
        let mut sens = None;
        for f in &req.ran_functions {
            if f.oid == smsens::SM_SENS_OID
                && smsens::RanFunctionDefinition::decode(&f.definition).is_ok()
            {
                accepted.push((f.id, f.revision));
                sens.get_or_insert(f.id);
            } else if f.oid == crate::kpm::KPM_OID
                && crate::kpm::RanFunctionDescription::decode(&f.definition).is_ok()
            {
                // Accepted (a rejected list aborts FlexRIC's agent, see
                // docs/e2-interop.md) but never subscribed: this xApp
                // reads SM-SENS only.
                accepted.push((f.id, f.revision));
            } else {
                rejected.push((
                    f.id,
                    Cause::RicService(CauseRicService::RanFunctionNotSupported),
                ));
            }
        }
        let Some(sens) = sens else {
            tracing::warn!(peer = %self.conn.peer(), "xapp: E2 node offers no SM-SENS RAN function");
            let cause = Cause::RicService(CauseRicService::RanFunctionNotSupported);
            self.refuse_setup(req, cause, TimeToWait::V10s).await;
            return None;
        };
        if !self.take_slot(req.node_id) {
            tracing::warn!(
                peer = %self.conn.peer(),
                node = ?req.node_id,
                max = self.s.cfg.max_connections_per_node,
                "xapp: E2 setup refused, this node identity is at its connection cap"
            );
            self.s.stats.update(|s| s.connections_refused += 1);
            let cause = Cause::Misc(CauseMisc::ControlProcessingOverload);
            self.refuse_setup(req, cause, TimeToWait::V1s).await;
            return None;
        }
        let resp = E2apPdu::E2SetupResponse(E2SetupResponse {
            transaction_id: req.transaction_id,
            ric_id: self.s.cfg.ric_id,
            accepted: accepted.clone(),
            rejected,
            component_acks: ComponentConfigAdditionAck::all_succeeded(&req.components),
        });
        self.send(&resp).await.ok()?;
        let again = {
            let mut sh = self.s.shared();
            let seen = sh.nodes_seen.contains(&req.node_id);
            if !seen {
                if sh.nodes_seen.len() >= MAX_NODES_SEEN {
                    sh.nodes_seen.pop_front();
                }
                sh.nodes_seen.push_back(req.node_id);
            }
            seen
        };
        self.s.stats.update(|s| {
            s.setups += 1;
            if again {
                s.reconnects += 1;
            }
        });
        tracing::info!(peer = %self.conn.peer(), reconnect = again, "xapp: E2 setup accepted");
        Some(sens)
    }

    async fn delete(&mut self, request_id: RicRequestId, ran_function_id: u16) {
        let d = E2apPdu::RicSubscriptionDeleteRequest(RicSubscriptionRef {
            request_id,
            ran_function_id,
        });
        if self.send(&d).await.is_err() {
            return;
        }
        tracing::info!(peer = %self.conn.peer(), "xapp: shutting down, subscription delete sent");
        let answered = tokio::time::timeout(Duration::from_secs(1), async {
            while let Some(p) = self.next().await {
                match p {
                    E2apPdu::RicSubscriptionDeleteResponse(r) if r.request_id == request_id => {
                        return true
                    }
                    E2apPdu::RicSubscriptionDeleteFailure(_) => return false,
                    // What the node sent before it took the delete is still
                    // the stream: read it, so the books balance with the
                    // node's (nothing it sent is dropped unseen).
                    E2apPdu::RicIndication(ind) if ind.request_id == request_id => {
                        if self.on_indication(&ind).await {
                            continue;
                        }
                        return false;
                    }
                    _ => {}
                }
            }
            false
        })
        .await;
        if answered == Ok(true) {
            self.s.stats.update(|s| s.subscriptions_deleted += 1);
        } else {
            tracing::warn!(peer = %self.conn.peer(), "xapp: the node did not confirm the subscription delete");
        }
        self.conn.close().await;
    }

    /// Handle one indication; false closes the connection.
    async fn on_indication(&mut self, ind: &RicIndication) -> bool {
        self.s.stats.update(|s| s.indications += 1);
        let (h, m) = match integrity::open_indication(ind, self.s.cfg.require_integrity) {
            Ok(x) => x,
            Err(IndicationError::Codec(e)) => {
                tracing::warn!(error = %e, "xapp: SM-SENS content does not decode, indication dropped");
                self.s.stats.update(|s| s.malformed += 1);
                return true;
            }
            Err(IndicationError::Integrity(e)) => {
                tracing::warn!(error = %e, "xapp: SM-SENS integrity check failed, indication dropped");
                self.s.stats.update(|s| s.integrity_failures += 1);
                return true;
            }
        };
        match m {
            IndicationMessage::Detections {
                crossers,
                dropped,
                detections,
            } => {
                let reasm = self.reasm.get_or_insert_with(|| Reassembler::new(1 << 20));
                let before = reasm.incomplete;
                let res = reasm.push(h.clone(), crossers, dropped, detections);
                let incomplete = reasm.incomplete - before;
                if incomplete > 0 {
                    self.s.stats.update(|s| s.incomplete_reports += incomplete);
                }
                match res {
                    Ok(Some((report, handoff))) => {
                        let latency_ms = unix_ns().saturating_sub(handoff) as f64 / 1e6;
                        let step = self.s.shared().streams.report(
                            &report.node_id,
                            report.sequence,
                            h.first_sequence,
                            report.t,
                        );
                        if step.restart {
                            tracing::warn!(
                                node = %report.node_id,
                                sequence = report.sequence,
                                t_s = report.t,
                                epoch = step.epoch,
                                "xapp: the node's stream started over (a restart): new stream epoch"
                            );
                        }
                        self.s.stats.update(|s| {
                            s.reports += 1;
                            s.lost_cpis += step.gap;
                            s.restarts += step.restart as u64;
                            if let Some(a) = s.stream(&report.node_id, step.epoch) {
                                a.reports += 1;
                                a.lost_cpis += step.gap;
                            }
                            if s.latency_ms.len() < 1_000_000 {
                                s.latency_ms.push(latency_ms);
                            }
                        });
                        // Back-pressure: wait for the consumer.
                        let ev = Event::Report {
                            report: Box::new(report),
                            epoch: step.epoch,
                        };
                        if self.s.tx.send(ev).await.is_err() {
                            return false;
                        }
                    }
                    Ok(None) => {}
                    Err(e) => tracing::warn!(error = %e, "xapp: report reassembly failed"),
                }
                true
            }
            IndicationMessage::EndOfStream {
                next_sequence,
                reports,
                lost_cpis,
            } => {
                let (epoch, trailing) =
                    self.s
                        .shared()
                        .streams
                        .end(&h.node_id, next_sequence, h.first_sequence);
                self.s.stats.update(|s| {
                    s.lost_cpis += trailing;
                    if let Some(a) = s.stream(&h.node_id, epoch) {
                        a.lost_cpis += trailing;
                        a.ended = true;
                    }
                });
                tracing::info!(node = %h.node_id, reports, node_lost = lost_cpis, trailing_lost = trailing, "xapp: E2 node ended its stream");
                if self.s.cfg.end_on_stream_end {
                    let _ = self.s.tx.send(Event::End).await;
                }
                true
            }
        }
    }
}

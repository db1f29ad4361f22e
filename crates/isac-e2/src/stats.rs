//! Link statistics: what each endpoint counts, and the `e2` record of a
//! run's `summary.json`.

use serde::{Deserialize, Serialize};
use std::sync::{Arc, Mutex};

/// What the E2 node counts.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct NodeStats {
    /// Reports handed to the sink.
    pub reports: u64,
    /// RIC indications sent (a split report sends several).
    pub indications: u64,
    /// Reports that needed more than one indication.
    pub split_reports: u64,
    /// Reports not sent: no connection, no setup or no subscription when
    /// they arrived, or the connection failed while sending them.
    pub lost_cpis: u64,
    /// Connections re-established after the first.
    pub reconnects: u64,
    /// Successful E2 setups.
    pub setups: u64,
    /// Subscriptions accepted.
    pub subscriptions: u64,
    /// Subscription deletes honoured.
    pub deletes: u64,
    /// Malformed PDUs received (each answered with an Error Indication).
    pub malformed: u64,
    /// Connections closed for a framing error.
    pub framing_errors: u64,
    /// E2SM-KPM subscriptions admitted.
    #[serde(default)]
    pub kpm_subscriptions: u64,
    /// E2SM-KPM indications sent (one per report while subscribed).
    #[serde(default)]
    pub kpm_indications: u64,
}

/// What the xApp counts.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct XAppStats {
    /// Connections accepted.
    pub connections: u64,
    /// Connections refused: over `max_connections` (closed at once) or over
    /// `max_connections_per_node` for their GlobalE2node-ID (E2 Setup
    /// Failure).
    pub connections_refused: u64,
    /// Connections closed for silence: no E2 Setup within `setup_timeout`,
    /// or no whole PDU (or a send blocked) for `idle_timeout` after it.
    pub closed_idle: u64,
    /// E2 setups answered with success.
    pub setups: u64,
    /// Setups from a node already seen (a reconnect), each resubscribed.
    pub reconnects: u64,
    /// Node streams that started over (sequence or sensor time went back):
    /// each a new stream epoch for the consumer.
    pub restarts: u64,
    /// Subscriptions confirmed by a node.
    pub subscriptions: u64,
    /// Subscriptions deleted on shutdown and confirmed by the node.
    pub subscriptions_deleted: u64,
    /// RIC indications decoded.
    pub indications: u64,
    /// Reports delivered to the source (after reassembly).
    pub reports: u64,
    /// CPIs this xApp never received: gaps in the nodes' sequence numbers,
    /// counted from each node's first sequence and up to its end of stream.
    pub lost_cpis: u64,
    /// Split reports abandoned for a missing part (also in `lost_cpis`).
    pub incomplete_reports: u64,
    /// Malformed PDUs or SM-SENS content received (each dropped; a PDU
    /// answered with an Error Indication).
    pub malformed: u64,
    /// Indications whose SM-SENS `crc32` was missing or wrong (dropped; the
    /// CPI counts in `lost_cpis`).
    pub integrity_failures: u64,
    /// PDUs that decode but do not fit the procedure (answered with an
    /// Error Indication), indications of an unknown request id included.
    pub unexpected_pdus: u64,
    /// Connections closed for a framing error.
    pub framing_errors: u64,
    /// Per-report transport latency, ms (hand-off at the node -> decoded here).
    #[serde(skip)]
    pub latency_ms: Vec<f64>,
    /// Each node stream (a node id's epoch) this xApp heard, in the order
    /// first heard: at most [`MAX_STREAM_ACCOUNTS`].
    #[serde(default)]
    pub streams: Vec<StreamAccount>,
    /// Streams heard beyond [`MAX_STREAM_ACCOUNTS`] (in the totals only).
    #[serde(default)]
    pub streams_untracked: u64,
}

/// Node streams an xApp accounts one by one.
pub const MAX_STREAM_ACCOUNTS: usize = 1024;

/// One node stream as the xApp saw it: what it delivered and lost, so a
/// caller can balance it against the node's own count
/// (`node reports = delivered + lost here + the node's lost_cpis`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct StreamAccount {
    /// The node's id (the reports' `node_id`).
    pub node_id: String,
    /// The stream epoch (0: the node's first stream heard here).
    pub epoch: u64,
    /// Reports delivered.
    pub reports: u64,
    /// CPIs missing from the stream's subscriptions (sequence gaps and the
    /// tail before its end of stream).
    pub lost_cpis: u64,
    /// The node ended the stream (its end-of-stream indication arrived).
    pub ended: bool,
}

/// The `e2` block of `summary.json` (fields in the order the file writes
/// them: by name). Counts are the xApp's unless said otherwise.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct E2Summary {
    /// Connections the xApp closed for silence.
    #[serde(default)]
    pub closed_idle: u64,
    /// Connections the xApp accepted.
    #[serde(default)]
    pub connections: u64,
    /// Connections it refused (over a cap).
    #[serde(default)]
    pub connections_refused: u64,
    /// Connections closed for a framing error.
    #[serde(default)]
    pub framing_errors: u64,
    /// Split reports abandoned for a missing part.
    #[serde(default)]
    pub incomplete_reports: u64,
    /// RIC indications decoded at the xApp.
    pub indications: u64,
    /// Indications failing the SM-SENS integrity check.
    #[serde(default)]
    pub integrity_failures: u64,
    /// Median per-report transport latency, ms (None without samples).
    pub latency_ms_median: Option<f64>,
    /// 95th percentile of the same, ms.
    pub latency_ms_p95: Option<f64>,
    /// CPIs lost (the xApp's sequence accounting).
    pub lost_cpis: u64,
    /// Malformed PDUs or SM-SENS content.
    #[serde(default)]
    pub malformed: u64,
    /// Reconnects (the larger of the node's and the xApp's count).
    pub reconnects: u64,
    /// Reports delivered by the xApp.
    #[serde(default)]
    pub reports: u64,
    /// Node streams that started over.
    #[serde(default)]
    pub restarts: u64,
    /// Subscriptions deleted on shutdown.
    #[serde(default)]
    pub subscriptions_deleted: u64,
    /// PDUs out of procedure.
    #[serde(default)]
    pub unexpected_pdus: u64,
}

/// Linear-interpolated quantile (numpy's default) of unsorted samples.
pub fn quantile(samples: &[f64], q: f64) -> Option<f64> {
    if samples.is_empty() {
        return None;
    }
    let mut s = samples.to_vec();
    s.sort_by(f64::total_cmp);
    let pos = q.clamp(0.0, 1.0) * (s.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    Some(s[lo] + (s[hi] - s[lo]) * (pos - lo as f64))
}

impl XAppStats {
    /// The account of `node`'s stream `epoch`, opened if new; `None` once
    /// [`MAX_STREAM_ACCOUNTS`] are open (counted in `streams_untracked`).
    pub(crate) fn stream(&mut self, node: &str, epoch: u64) -> Option<&mut StreamAccount> {
        // The stream heard last is the one a report most likely continues.
        let at = self
            .streams
            .iter()
            .rposition(|a| a.epoch == epoch && a.node_id == node);
        match at {
            Some(i) => Some(&mut self.streams[i]),
            None if self.streams.len() < MAX_STREAM_ACCOUNTS => {
                self.streams.push(StreamAccount {
                    node_id: node.to_string(),
                    epoch,
                    ..StreamAccount::default()
                });
                self.streams.last_mut()
            }
            None => {
                self.streams_untracked += 1;
                None
            }
        }
    }

    /// The summary record, taking the node's reconnects into account when
    /// the node runs in the same process.
    pub fn summary(&self, node: Option<&NodeStats>) -> E2Summary {
        E2Summary {
            indications: self.indications,
            lost_cpis: self.lost_cpis,
            reconnects: self.reconnects.max(node.map_or(0, |n| n.reconnects)),
            latency_ms_median: quantile(&self.latency_ms, 0.5),
            latency_ms_p95: quantile(&self.latency_ms, 0.95),
            reports: self.reports,
            connections: self.connections,
            connections_refused: self.connections_refused,
            closed_idle: self.closed_idle,
            restarts: self.restarts,
            subscriptions_deleted: self.subscriptions_deleted,
            malformed: self.malformed,
            integrity_failures: self.integrity_failures,
            unexpected_pdus: self.unexpected_pdus,
            framing_errors: self.framing_errors,
            incomplete_reports: self.incomplete_reports,
        }
    }

    /// Whether the link lost data it was meant to deliver: CPIs missing from
    /// a node's sequence (integrity failures and abandoned split reports
    /// included). A caller exits non-zero on it.
    pub fn lost_data(&self) -> bool {
        self.lost_cpis > 0 || self.incomplete_reports > 0 || self.integrity_failures > 0
    }

    /// Whether peers sent what the xApp had to refuse: malformed or
    /// out-of-procedure PDUs, framing errors, failed integrity checks.
    pub fn saw_bad_input(&self) -> bool {
        self.malformed + self.unexpected_pdus + self.framing_errors + self.integrity_failures > 0
    }
}

/// A live view of an endpoint's statistics.
#[derive(Debug, Clone, Default)]
pub struct StatsHandle<T>(pub(crate) Arc<Mutex<T>>);

impl<T: Clone> StatsHandle<T> {
    /// A copy of the current counters.
    pub fn snapshot(&self) -> T {
        self.0
            .lock()
            .map(|g| g.clone())
            .unwrap_or_else(|p| p.into_inner().clone())
    }
    pub(crate) fn update(&self, f: impl FnOnce(&mut T)) {
        let mut g = self.0.lock().unwrap_or_else(|p| p.into_inner());
        f(&mut g);
    }
}

/// Nanoseconds since the Unix epoch, now.
pub(crate) fn unix_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn quantiles_interpolate() {
        assert_eq!(quantile(&[3.0, 1.0, 2.0, 4.0], 0.5), Some(2.5));
        assert_eq!(quantile(&[1.0], 0.95), Some(1.0));
        assert_eq!(quantile(&[], 0.5), None);
    }
}

#[cfg(test)]
mod stream_tests {
    use super::*;

    #[test]
    fn stream_accounts_are_found_again_and_bounded() {
        let mut x = XAppStats::default();
        x.stream("a", 0).unwrap().reports += 2;
        x.stream("b", 0).unwrap().reports += 1;
        x.stream("a", 1).unwrap().lost_cpis += 4;
        x.stream("a", 0).unwrap().reports += 1;
        let a0 = &x.streams[0];
        assert_eq!((a0.node_id.as_str(), a0.epoch, a0.reports), ("a", 0, 3));
        assert_eq!((x.streams[2].epoch, x.streams[2].lost_cpis), (1, 4));
        for k in 0..MAX_STREAM_ACCOUNTS as u64 {
            x.stream("c", k);
        }
        assert_eq!(x.streams.len(), MAX_STREAM_ACCOUNTS);
        assert!(x.stream("d", 0).is_none());
        assert_eq!(x.streams_untracked, 1 + 3);
    }
}

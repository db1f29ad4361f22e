//! What the fusion node saw ([`FusionSummary`]) and each validation failure
//! it keeps ([`ValidationError`]): written by the live node (`fusion`) and
//! by the capture re-check (`capture`), so that neither depends on the
//! other for them.

use crate::proto::{sapient_message::Content, SapientMessage};
use crate::validate::content_name;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};

/// One validation failure (fields by name, the order `summary.json` writes them in).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ValidationError {
    /// Connection number (0 in a capture re-check).
    pub conn: u64,
    /// What is wrong, field path first.
    pub error: String,
    /// Frame index in the capture (0-based), if a whole frame was read.
    pub frame: Option<u64>,
    /// The content type, if it decoded.
    pub message_type: Option<String>,
    /// The envelope's node id, if it decoded.
    pub node_id: Option<String>,
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

/// What the fusion node saw: the `sapient.fusion_node` block of a run's
/// `summary.json` (fields by name, the order the file writes them in).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct FusionSummary {
    /// Bytes of the whole frames received (headers included).
    pub bytes: u64,
    /// Why connections were closed abnormally (the first `max_closed_kept`).
    pub closed: Vec<String>,
    /// Abnormal closes by kind: `idle_timeout`, `frame_timeout`, `framing`,
    /// `io`, `superseded`, `evicted`, `undecodable`, `reply_failed`.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub closed_by_kind: BTreeMap<String, u64>,
    /// Connections closed abnormally (exact; `closed` keeps the first few).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub closed_count: u64,
    /// Connections accepted.
    pub connections: u64,
    /// Distinct object ids in detection reports.
    pub distinct_object_ids: u64,
    /// Unregistered connections closed to make room at the cap.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub evicted_connections: u64,
    /// The first write error, naming the file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_write_error: Option<String>,
    /// Whole frames received.
    pub frames: u64,
    /// Messages by content type.
    pub messages_by_type: BTreeMap<String, u64>,
    /// Node ids that registered.
    pub node_ids: BTreeSet<String>,
    /// The distinct object ids in detection reports.
    pub object_ids: BTreeSet<String>,
    /// Connections refused at the cap (every slot held a registered node).
    pub refused_connections: u64,
    /// Registrations answered with an accepting RegistrationAck.
    pub registrations_accepted: u64,
    /// Registrations refused (invalid or by policy).
    pub registrations_rejected: u64,
    /// Connections closed because the same node id registered on a newer one.
    pub superseded: u64,
    /// Total validation errors.
    pub validation_error_count: u64,
    /// The validation errors (the first `max_errors_kept`).
    pub validation_errors: Vec<ValidationError>,
    /// Failed writes to the capture or JSONL (a full disk); the frame was
    /// still validated and answered.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub write_errors: u64,
}

impl FusionSummary {
    pub(crate) fn error(&mut self, keep: usize, e: ValidationError) {
        self.validation_error_count += 1;
        if self.validation_errors.len() < keep {
            self.validation_errors.push(e);
        }
    }

    pub(crate) fn count(&mut self, msg: &SapientMessage) {
        let ty = msg.content.as_ref().map(content_name).unwrap_or("none");
        *self.messages_by_type.entry(ty.to_string()).or_default() += 1;
        if let Some(Content::DetectionReport(d)) = &msg.content {
            if let Some(o) = &d.object_id {
                self.object_ids.insert(o.clone());
                self.distinct_object_ids = self.object_ids.len() as u64;
            }
        }
    }

    pub(crate) fn closed(&mut self, keep: usize, kind: &str, why: String) {
        self.closed_count += 1;
        *self.closed_by_kind.entry(kind.to_string()).or_default() += 1;
        if self.closed.len() < keep {
            self.closed.push(why);
        }
    }
}

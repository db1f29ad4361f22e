//! The `sapient` block of a run's `summary.json`: what the exporter
//! counted, the object ids it minted per track and per true target, and
//! what the embedded fusion node saw.

use crate::asm::AsmOutcome;
use crate::summary::FusionSummary;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};

/// The `sapient` block: a finished export, or one whose hand-over did not
/// finish in time (nothing else is known then).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum SapientReport {
    /// The exporter finished: its counters and identity maps.
    Finished(Box<SapientBlock>),
    /// The exporter's hand-over timed out at the end of the run.
    TimedOut {
        /// Always `true`.
        finish_timed_out: bool,
    },
}

impl SapientReport {
    /// The finished block, if the export finished.
    pub fn finished(&self) -> Option<&SapientBlock> {
        match self {
            SapientReport::Finished(b) => Some(b),
            SapientReport::TimedOut { .. } => None,
        }
    }
}

/// A finished export's counters and identity maps. Fields are in the order
/// `summary.json` writes them (by name); the counters are
/// [`crate::SapientStats`]'s.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SapientBlock {
    /// DetectionReports written to the socket.
    pub detection_reports: u64,
    /// DetectionReports produced but never sent.
    pub dropped: u64,
    /// Error messages received from the fusion node, plus a refused registration.
    pub errors: u64,
    /// The first error the fusion node reported, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_error: Option<String>,
    /// What the embedded fusion node saw (absent with an external C2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fusion_node: Option<FusionSummary>,
    /// Distinct object ids minted.
    pub object_ids: u64,
    /// The object ids exported per true target (through the tracks' scored
    /// truths), by target name.
    pub object_ids_by_target: BTreeMap<String, BTreeSet<String>>,
    /// The object ids each track was exported under, keyed by the track id
    /// in decimal (JSON object keys are text, and sort as text).
    pub object_ids_by_track: BTreeMap<String, Vec<String>>,
    /// Confirmed track records withheld for lying outside the surveillance
    /// volume or the range gate.
    #[serde(default)]
    pub outside_volume: u64,
    /// DetectionReports produced: `detection_reports + dropped` once finished.
    pub produced: u64,
    /// Connections lost after a successful registration.
    pub reconnects: u64,
    /// Registrations accepted by the fusion node.
    pub registrations: u64,
    /// Why the fusion node rejected the registration, if it did.
    pub rejected: Option<String>,
    /// StatusReports written (GOODBYE included).
    pub status_reports: u64,
}

impl SapientBlock {
    /// The block of a finished export: `outcome`'s counters and per-track
    /// ids, the per-target ids the caller attributed, and the fusion node's
    /// summary when the node was the run's own.
    pub fn new(
        outcome: &AsmOutcome,
        object_ids_by_target: BTreeMap<String, BTreeSet<String>>,
        fusion_node: Option<FusionSummary>,
    ) -> SapientBlock {
        let s = &outcome.stats;
        SapientBlock {
            detection_reports: s.detection_reports,
            dropped: s.dropped,
            errors: s.errors,
            first_error: s.first_error.clone(),
            fusion_node,
            object_ids: s.object_ids,
            object_ids_by_target,
            outside_volume: s.outside_volume,
            object_ids_by_track: outcome
                .object_ids_by_track
                .iter()
                .map(|(id, ids)| (id.to_string(), ids.clone()))
                .collect(),
            produced: s.produced,
            reconnects: s.reconnects,
            registrations: s.registrations,
            rejected: s.rejected.clone(),
            status_reports: s.status_reports,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::asm::SapientStats;

    #[test]
    fn the_block_writes_the_stats_keys_and_the_maps_by_name() {
        let outcome = AsmOutcome {
            stats: SapientStats {
                registrations: 1,
                detection_reports: 4,
                produced: 5,
                dropped: 1,
                outside_volume: 2,
                ..SapientStats::default()
            },
            object_ids_by_track: [(10, vec!["b".into()]), (2, vec!["a".into()])].into(),
        };
        let block = SapientReport::Finished(Box::new(SapientBlock::new(
            &outcome,
            [("UAV-A".to_string(), ["a".to_string()].into())].into(),
            None,
        )));
        let text = serde_json::to_string(&block).unwrap();
        // Keys by name, track ids as text (so "10" before "2").
        assert_eq!(
            text,
            r#"{"detection_reports":4,"dropped":1,"errors":0,"object_ids":0,"object_ids_by_target":{"UAV-A":["a"]},"object_ids_by_track":{"10":["b"],"2":["a"]},"outside_volume":2,"produced":5,"reconnects":0,"registrations":1,"rejected":null,"status_reports":0}"#
        );
        let back: SapientReport = serde_json::from_str(&text).unwrap();
        assert_eq!(back, block);
        let timed_out: SapientReport =
            serde_json::from_str(r#"{"finish_timed_out":true}"#).unwrap();
        assert_eq!(
            timed_out,
            SapientReport::TimedOut {
                finish_timed_out: true
            }
        );
        assert!(timed_out.finished().is_none());
    }
}

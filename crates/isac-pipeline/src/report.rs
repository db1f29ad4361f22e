//! The run report: `summary.json` as one typed value. The metrics
//! ([`Summary`]) come first, then the blocks of the parts that ran (E2
//! link, tracker, SAPIENT export), then the run's speed and a staged run's
//! `live` block. Each block's type lives in the crate that counts it.

use crate::engine::TrackerCounters;
use crate::export::StoreOut;
use crate::options::Links;
use isac_e2::E2Summary;
use isac_eval::detector::TargetDetections;
use isac_eval::Summary;
use isac_record::{Speed, StageMs};
use isac_sapient::{AsmOutcome, FusionSummary, SapientBlock, SapientReport};
use isac_store::StoreClock;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

/// The blocks of the parts that ran, each absent when its part did not
/// (an in-process link, a rescoring, an export that was off).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RunBlocks {
    /// The E2 link's counters and latency, when the run went over E2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub e2: Option<E2Summary>,
    /// The tracking stage's counters (a tracker's or an oracle's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tracker: Option<TrackerCounters>,
    /// The SAPIENT export's counters and object ids, when the run exported.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sapient: Option<SapientReport>,
}

impl RunBlocks {
    /// The finished SAPIENT block, if the run exported and the export finished.
    pub fn sapient_finished(&self) -> Option<&SapientBlock> {
        self.sapient.as_ref().and_then(SapientReport::finished)
    }
}

/// Everything `summary.json` holds, written once by [`crate::run`] and a
/// replay. A rescoring has no speed; only a staged run has `live`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunReport {
    /// Every metric.
    #[serde(flatten)]
    pub summary: Summary,
    /// The parts' blocks.
    #[serde(flatten)]
    pub blocks: RunBlocks,
    /// Sensor time over wall time of the whole run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub realtime_factor: Option<f64>,
    /// Wall time per CPI of each stage, ms.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stage_ms_per_cpi: Option<StageMs>,
    /// A staged run: whether it was stopped before its last CPI.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interrupted: Option<bool>,
    /// A staged run: CPIs processed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpis: Option<u64>,
    /// A staged run's store, pacing and queue figures.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub live: Option<LiveReport>,
    /// Sinks given up mid-run, with what they lost (absent when none failed).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sinks_failed: Vec<crate::export::SinkFailure>,
}

impl RunReport {
    /// The report of a scoring alone (a replay): metrics and blocks, no speed.
    pub fn scored(summary: Summary, blocks: RunBlocks) -> RunReport {
        RunReport {
            summary,
            blocks,
            realtime_factor: None,
            stage_ms_per_cpi: None,
            interrupted: None,
            cpis: None,
            live: None,
            sinks_failed: Vec::new(),
        }
    }

    /// The report of a run: metrics, blocks, its speed and, for a staged
    /// run, its `live` block (with `interrupted` and `cpis` beside it).
    pub fn of_run(
        summary: Summary,
        blocks: RunBlocks,
        speed: &Speed,
        live: Option<LiveReport>,
        sinks_failed: Vec<crate::export::SinkFailure>,
    ) -> RunReport {
        RunReport {
            summary,
            blocks,
            realtime_factor: Some(speed.realtime_factor),
            stage_ms_per_cpi: Some(speed.stage_ms_per_cpi),
            interrupted: live.as_ref().map(|l| l.interrupted),
            cpis: live.as_ref().map(|l| l.cpis),
            live,
            sinks_failed,
        }
    }
}

/// The `sapient` block of a finished export: the ASM's counters, the
/// object ids per track and per true target (through the tracks' scored
/// truths), and the fusion node's validation summary when it was ours.
pub fn sapient_block(
    summary: &Summary,
    outcome: &AsmOutcome,
    fusion: Option<&FusionSummary>,
) -> SapientReport {
    let mut per_target: BTreeMap<String, BTreeSet<String>> = summary
        .targets
        .keys()
        .map(|k| (k.clone(), BTreeSet::new()))
        .collect();
    for t in &summary.track_quality.tracks {
        if let Some(ids) = outcome.object_ids_by_track.get(&t.id) {
            for truth in &t.truths {
                per_target
                    .entry(truth.clone())
                    .or_default()
                    .extend(ids.iter().cloned());
            }
        }
    }
    SapientReport::Finished(Box::new(SapientBlock::new(
        outcome,
        per_target,
        fusion.cloned(),
    )))
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// The run directory.
    pub dir: PathBuf,
    /// CPIs processed.
    pub cpis: u64,
    /// The scored summary (also in `summary.json`).
    pub summary: Summary,
    /// The blocks of the parts that ran (also in `summary.json`).
    pub blocks: RunBlocks,
    /// Per-target detection summary.
    pub detections: Vec<TargetDetections>,
    /// The run's speed (also `timing.json`).
    pub timing: Speed,
    /// Detections the detector dropped to a capacity cap, summed over CPIs.
    pub dropped: u64,
    /// Sinks that failed during the run and were given up (also in
    /// `summary.json`); the run's own files are complete regardless.
    pub sinks_failed: Vec<crate::export::SinkFailure>,
}

/// What the live chain reports beyond [`RunOutput`] (the `live` block of
/// `summary.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LiveReport {
    /// The run was stopped before its last CPI.
    pub interrupted: bool,
    /// CPIs the scenario has.
    pub cpis_planned: u64,
    /// CPIs processed.
    pub cpis: u64,
    /// The E2 arrow.
    pub links: Links,
    /// Pacing, times real time (`None`: unpaced).
    pub speed: Option<f64>,
    /// `memory` or the Redis URL.
    pub store: String,
    /// Clock of the TTL.
    pub store_clock: StoreClock,
    /// TTL, s.
    pub store_ttl_s: f64,
    /// Store and SAPIENT hand-over counters.
    pub store_stats: StoreOut,
    /// Reports that reached the recorder without tracks because the E2 link
    /// lost them on the way to the tracker.
    pub lost_on_link: u64,
    /// Depth of every inter-stage queue, CPIs.
    pub queue_cpis: usize,
    /// Wall time the sensing stage waited for its pace, s.
    pub paced_s: f64,
    /// Speed of the run (in the summary's top level, not repeated in `live`).
    #[serde(skip)]
    pub speed_report: Speed,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::{RestartingCounters, StageSeconds};
    use isac_tracker::TrackerStats;

    /// The summary of one target that is never tracked.
    fn summary() -> Summary {
        let truth = [isac_types::TruthSample {
            t: 0.0,
            target: "UAV-A".into(),
            position_m: isac_types::Vec3::new(27.0, -10.0, 55.0),
            velocity_mps: isac_types::Vec3::new(0.0, 5.0, 0.0),
        }];
        let geometry = isac_types::BistaticGeometry::new(
            isac_types::Vec3::new(-75.0, 0.0, 10.0),
            isac_types::Vec3::new(55.0, 0.0, 1.5),
        );
        let data = isac_eval::RunData {
            truth: &truth,
            tracks: &[],
            detections: &[],
            geometry: &geometry,
            scoring: &Default::default(),
        };
        isac_eval::score(&data, &isac_eval::EvalConfig::default()).expect("scores")
    }

    fn full_report() -> RunReport {
        let mut outcome = AsmOutcome::default();
        outcome.stats.registrations = 1;
        outcome.stats.first_error = Some("field `x`: bad".into());
        outcome.object_ids_by_track.insert(12, vec!["01A".into()]);
        let fusion = FusionSummary {
            frames: 3,
            ..FusionSummary::default()
        };
        let s = summary();
        let blocks = RunBlocks {
            e2: Some(E2Summary {
                indications: 66,
                latency_ms_median: Some(0.316052),
                latency_ms_p95: Some(9.959307799999998),
                ..E2Summary::default()
            }),
            tracker: Some(TrackerCounters::Tracker(TrackerStats {
                reports: 65,
                ..TrackerStats::default()
            })),
            sapient: Some(sapient_block(&s, &outcome, Some(&fusion))),
        };
        let stages = StageSeconds {
            phy_s: 0.6,
            ..StageSeconds::default()
        };
        let speed = Speed::from_stages(65, 41.6, &stages, 1.7);
        let live = LiveReport {
            interrupted: false,
            cpis_planned: 65,
            cpis: 65,
            links: Links::Real,
            speed: Some(1.0),
            store: "memory".into(),
            store_clock: Default::default(),
            store_ttl_s: 5.0,
            store_stats: Default::default(),
            lost_on_link: 0,
            queue_cpis: 8,
            paced_s: 40.6,
            speed_report: speed.clone(),
        };
        let failed = crate::export::SinkFailure {
            sink: "track store redis://127.0.0.1:6399".into(),
            error: "connection refused".into(),
            at_cpi: 8,
            writes_lost: 34,
            cpis_lost: 12,
        };
        RunReport::of_run(s, blocks, &speed, Some(live), vec![failed])
    }

    #[test]
    fn a_report_reads_back_into_its_type_and_writes_the_same_bytes() {
        for report in [
            full_report(),
            RunReport::scored(summary(), RunBlocks::default()),
        ] {
            let text = serde_json::to_string_pretty(&report).unwrap();
            let back: RunReport = serde_json::from_str(&text).unwrap();
            assert_eq!(back.summary, report.summary);
            assert_eq!(back.blocks, report.blocks);
            assert_eq!(serde_json::to_string_pretty(&back).unwrap(), text);
        }
    }

    #[test]
    fn the_blocks_follow_the_metrics_and_precede_the_speed() {
        let v = serde_json::to_value(full_report()).unwrap();
        let text = serde_json::to_string(&full_report()).unwrap();
        let at = |k: &str| text.find(&format!("\"{k}\":")).unwrap();
        assert!(at("track_quality") < at("e2"));
        assert!(at("e2") < at("tracker") && at("tracker") < at("sapient"));
        assert!(at("sapient") < at("realtime_factor"));
        assert!(at("stage_ms_per_cpi") < at("interrupted") && at("cpis") < at("live"));
        assert_eq!(v["sapient"]["object_ids_by_track"]["12"][0], "01A");
        assert_eq!(v["sapient"]["fusion_node"]["frames"], 3);
        assert_eq!(
            v["sapient"]["object_ids_by_target"]["UAV-A"],
            serde_json::json!([])
        );
        assert_eq!(v["tracker"]["reports"], 65);
        assert_eq!(v["live"]["links"], "real");
        assert_eq!(v["sinks_failed"][0]["writes_lost"], 34);
        assert!(at("live") < at("sinks_failed"));
    }

    #[test]
    fn each_tracker_shape_reads_back_as_itself() {
        let shapes = [
            TrackerCounters::Tracker(TrackerStats {
                detections: 3,
                ..TrackerStats::default()
            }),
            TrackerCounters::Restarting(RestartingCounters {
                tracker: TrackerStats::default(),
                streams_restarted: 2,
            }),
            TrackerCounters::Oracle(crate::engine::OracleCounts {
                fed: 4,
                oracle: isac_eval::Oracle::Nearest,
                ..Default::default()
            }),
        ];
        for c in shapes {
            let text = serde_json::to_string(&c).unwrap();
            let back: TrackerCounters = serde_json::from_str(&text).unwrap();
            assert_eq!(back, c, "{text}");
        }
        let timed_out = RunBlocks {
            sapient: Some(SapientReport::TimedOut {
                finish_timed_out: true,
            }),
            ..RunBlocks::default()
        };
        let text = serde_json::to_string(&timed_out).unwrap();
        assert_eq!(text, r#"{"sapient":{"finish_timed_out":true}}"#);
        assert!(timed_out.sapient_finished().is_none());
    }
}

//! The one record shape every run's metrics come back in (`summary.json`;
//! a run's report adds the blocks of the parts that ran after these keys).
//! Keys marked *contract* are promised to the CLI, campaigns and reports; the
//! others are additions. A value that averages over an empty set is `null`.

use crate::consistency::Consistency;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// GOSPA averaged over frames (contract: `mean_m`, `localisation_m`, `missed_m`, `false_m`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GospaSummary {
    /// Mean per-frame GOSPA, metres.
    pub mean_m: Option<f64>,
    /// Mean per-frame localisation component, metres.
    pub localisation_m: Option<f64>,
    /// Mean per-frame missed component, metres.
    pub missed_m: Option<f64>,
    /// Mean per-frame false component, metres.
    pub false_m: Option<f64>,
    /// Mean number of false estimates per frame.
    pub false_tracks_per_frame: Option<f64>,
    /// Mean number of missed truths per frame.
    pub missed_targets_per_frame: Option<f64>,
    /// Mean GOSPA assignment switches per frame (full 1, half 1/2).
    #[serde(default)]
    pub switches_per_frame: Option<f64>,
    /// Mean per-frame switching component `(gamma^p n_switches)^(1/p)`, metres.
    #[serde(default)]
    pub switching_m: Option<f64>,
    /// Mean per-frame GOSPA with the switching penalty (`trackGOSPAMetric`), metres.
    #[serde(default)]
    pub mean_with_switching_m: Option<f64>,
}

/// Per-target metrics (contract keys first).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TargetSummary {
    /// CPIs (with a detection report) in which the target has its own gating detection
    /// under a one-to-one assignment, over CPIs it is present with a report. With
    /// several bistatic pairs: fused, its own detection in at least one pair's report.
    pub availability: Option<f64>,
    /// Truth samples with an attributed track inside the scoring gate, over truth samples.
    pub coverage: Option<f64>,
    /// Of the CPIs in which the target was available, the fraction in which it was also
    /// covered (attributed track inside the scoring gate).
    pub served_fraction: Option<f64>,
    /// Distinct track ids attributed to the target (per-CPI assignment, assignment radius).
    pub identifiers: u64,
    /// RMSE of the range component of the horizontal error, nearest-consistent pairs, m.
    pub range_rmse_m: Option<f64>,
    /// RMSE of the cross-range component of the horizontal error, nearest-consistent pairs, m.
    pub cross_range_rmse_m: Option<f64>,
    /// Position RMSE (configured distance), nearest-consistent pairs, ungated, m.
    pub position_rmse_m: Option<f64>,
    /// Mean altitude error of measured-altitude records, m.
    pub altitude_bias_m: Option<f64>,
    /// Sample SD of that error, m.
    pub altitude_sd_m: Option<f64>,
    /// Fraction of measured-altitude records whose error is within the published 1 sigma.
    pub altitude_within_1sigma: Option<f64>,
    /// Withheld-altitude records over records attributed to the target.
    pub altitude_withheld_fraction: Option<f64>,
    /// RMSE of the altitude error of measured-altitude records, m.
    pub altitude_rmse_m: Option<f64>,
    /// Availability with elevation left out of the detection distance.
    pub availability_no_elevation: Option<f64>,
    /// Frames with a nearest-consistent attribution, over frames present (inflated by fragmentation).
    pub continuity: Option<f64>,
    /// Attributed track inside the assignment radius (ungated), over truth samples.
    pub coverage_ungated: Option<f64>,
    /// The track id attributed most often (ties: lowest id).
    pub primary_identity: Option<u64>,
    /// RMSE of the primary identity over every frame it co-exists with the target, m.
    pub primary_identity_rmse_m: Option<f64>,
    /// Identity switches on this target.
    pub identity_switches: u64,
    /// Fragmentations of this target's covered sequence.
    pub fragmentations: u64,
    /// Frames in which the target is present.
    pub frames_present: u64,
    /// Present CPIs before the target was first covered (`null`: never covered).
    #[serde(default)]
    pub establishment_cpis: Option<u64>,
    /// Time from the target's first presence to its first coverage, s.
    #[serde(default)]
    pub establishment_latency_s: Option<f64>,
    /// Covered -> uncovered transitions after establishment.
    #[serde(default)]
    pub breaks: u64,
    /// Present, uncovered CPIs after establishment.
    #[serde(default)]
    pub break_cpis: u64,
    /// Covered CPIs with at least one redundant track inside the scoring gate.
    #[serde(default)]
    pub redundant_cpis: u64,
    /// Covered samples whose track's range rate is on the truth's fold,
    /// over covered samples whose report states the unambiguous interval
    /// (absent when none does).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range_rate_unfolded_fraction: Option<f64>,
}

/// One track's assignment history (`trackAssignmentMetrics` track summary).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackQuality {
    /// Track id.
    pub id: u64,
    /// CPIs the track is scored in.
    pub cpis: u64,
    /// CPIs it is assigned (covers a truth).
    pub assigned_cpis: u64,
    /// Truths it was assigned to, in order (consecutive repeats merged).
    pub truths: Vec<String>,
    /// Times it was assigned to a different truth than the last one.
    pub swaps: u64,
    /// Times it left the scoring gate of the truth it was last assigned to.
    pub divergences: u64,
    /// CPIs spent diverged.
    pub divergence_cpis: u64,
    /// Times it became a redundant (duplicate) track.
    pub redundancies: u64,
    /// CPIs spent redundant.
    pub redundant_cpis: u64,
    /// CPIs neither assigned nor redundant.
    pub false_cpis: u64,
    /// First CPI time, s.
    pub first_t_s: f64,
    /// Last CPI time, s.
    pub last_t_s: f64,
}

/// Scene-level track quality (`trackAssignmentMetrics` summaries).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct TrackQualitySummary {
    /// Track swaps, summed over tracks.
    pub swaps: u64,
    /// Most swaps of one track.
    pub max_swaps: u64,
    /// Divergences, summed over tracks.
    pub divergences: u64,
    /// Redundancies, summed over tracks.
    pub redundancies: u64,
    /// Redundant track-CPIs, summed over tracks.
    pub redundant_track_cpis: u64,
    /// Tracks never assigned to a truth and never redundant on one.
    pub false_tracks: u64,
    /// Breaks, summed over truths.
    pub breaks: u64,
    /// Targets never covered, by name.
    pub never_tracked: Vec<String>,
    /// Per track, by id.
    pub tracks: Vec<TrackQuality>,
}

/// Record counts, for reading every ratio above.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Counts {
    /// Frames scored (union of truth, track and detection-report times).
    pub frames: u64,
    /// Truth samples.
    pub truth_samples: u64,
    /// Track records scored.
    pub track_records: u64,
    /// Tentative track records left out.
    pub tentative_ignored: u64,
    /// Detection reports.
    pub detection_reports: u64,
    /// Distinct track ids scored.
    pub track_ids: u64,
    /// Frames with two or more targets present and a detection report.
    pub contention_frames: u64,
}

/// One target's availability in one bistatic pair.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairTargetSummary {
    /// CPIs in which the target has its own gating detection in this pair's
    /// report, over CPIs it is present with a report of this pair.
    pub availability: Option<f64>,
    /// Same, elevation left out.
    pub availability_no_elevation: Option<f64>,
}

/// One bistatic pair's detection-side metrics (as the single-pair ones,
/// from that pair's reports alone).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairSummary {
    /// Pooled availability: target-CPIs with an own gating detection in
    /// this pair, over target-CPIs present with a report of this pair.
    pub availability: Option<f64>,
    /// Same, elevation left out.
    pub availability_no_elevation: Option<f64>,
    /// Contested CPIs of this pair over its CPIs with two or more targets.
    pub contested_fraction: Option<f64>,
    /// Same, elevation left out.
    pub contested_fraction_no_elevation: Option<f64>,
    /// This pair's CPIs with two or more targets present.
    pub contention_frames: u64,
    /// This pair's detection reports.
    pub detection_reports: u64,
    /// Per target, keyed by scenario name.
    pub targets: BTreeMap<String, PairTargetSummary>,
}

/// Accuracy of the assigned (covered) target-CPIs in which the target was
/// available in a given number of pairs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairCountAccuracy {
    /// Covered target-CPIs (attributed track inside the scoring gate) with
    /// that many pairs holding the target available.
    pub samples: u64,
    /// RMSE of the 3-D position error of their tracks, m.
    pub position_rmse_m: Option<f64>,
    /// RMSE of the horizontal (ground-plane) position error, m.
    pub horizontal_rmse_m: Option<f64>,
}

/// The multistatic block of a run with two or more bistatic pairs
/// (absent in a single-pair run). Pairs are keyed by their 1-based UE index.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MultistaticSummary {
    /// Per pair, keyed `"1"`, `"2"`, ...
    pub pairs: BTreeMap<String, PairSummary>,
    /// Pooled fused availability: target-CPIs available in at least one
    /// pair, over target-CPIs present with at least one report (the
    /// per-target `availability` is the same quantity per target).
    pub availability: Option<f64>,
    /// Same, elevation left out.
    pub availability_no_elevation: Option<f64>,
    /// Accuracy of covered target-CPIs by the number of pairs in which the
    /// target was available at that CPI, keyed `"0"`, `"1"`, `"2"`, `"3+"`.
    pub rmse_by_pairs: BTreeMap<String, PairCountAccuracy>,
}

/// Every metric of one run (`summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// GOSPA (c, p, alpha from the config).
    pub gospa: GospaSummary,
    /// Identity F1 at the scoring gate.
    pub idf1: Option<f64>,
    /// Identity precision.
    pub idp: Option<f64>,
    /// Identity recall.
    pub idr: Option<f64>,
    /// Mean distinct identifiers over targets carried by at least one track.
    pub identifiers_per_target: Option<f64>,
    /// Identity switches, summed over targets.
    pub identity_switches: u64,
    /// Fragmentations, summed over targets.
    pub fragmentations: u64,
    /// Targets covered on at least `mostly_tracked_ratio` of their frames.
    pub mostly_tracked: u64,
    /// Targets neither mostly tracked nor mostly lost.
    pub partly_tracked: u64,
    /// Targets covered on fewer than `mostly_lost_ratio` of their frames.
    pub mostly_lost: u64,
    /// Pooled coverage over all truth samples (scoring gate).
    pub coverage: Option<f64>,
    /// Pooled RMSE of each target's primary identity, ungated, m.
    pub primary_identity_rmse_m: Option<f64>,
    /// Pooled RMSE of attributed pairs inside the scoring gate (configured distance), m.
    pub horizontal_rmse_m: Option<f64>,
    /// Contested CPIs over CPIs with two or more targets present. With several
    /// bistatic pairs: fused, two targets sharing a nearest detection in some pair
    /// and separated in none.
    pub contested_fraction: Option<f64>,
    /// Same, elevation left out.
    pub contested_fraction_no_elevation: Option<f64>,
    /// Per target, keyed by scenario name.
    pub targets: BTreeMap<String, TargetSummary>,
    /// Coverage with any attributed track (assignment radius, ungated).
    pub coverage_ungated: Option<f64>,
    /// Pooled RMSE of all attributed pairs (ungated), m.
    pub horizontal_rmse_ungated_m: Option<f64>,
    /// Pooled altitude RMSE of measured-altitude, nearest-consistent records, m.
    pub altitude_rmse_m: Option<f64>,
    /// Pooled track continuity (nearest-consistent frames over truth samples).
    pub continuity: Option<f64>,
    /// 6-D NEES over measured (not coasted) nearest-consistent records.
    pub nees: Option<Consistency>,
    /// 3-D position NEES over the same records.
    pub nees_position: Option<Consistency>,
    /// NIS, filled by the caller from [`crate::nis`] when the tracker exposes innovations.
    pub nis: Option<Consistency>,
    /// `min(gap, TTL) / gap`, filled by the caller when scoring a TTL-limited view.
    pub coverage_ceiling: Option<f64>,
    /// Record counts.
    pub counts: Counts,
    /// Track swaps, divergence, redundancy, never-tracked targets (absent in old files).
    #[serde(default)]
    pub track_quality: TrackQualitySummary,
    /// Covered samples whose track's range rate is on the truth's fold
    /// (within half the report's unambiguous interval `lambda / T_SRS`),
    /// over covered samples whose report states the interval (absent when
    /// none does, as in old files).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range_rate_unfolded_fraction: Option<f64>,
    /// Per-pair availability and contention, fused availability and RMSE by
    /// the number of pairs observing the target: only with two or more
    /// bistatic pairs (absent in a single-pair run and in old files).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub multistatic: Option<MultistaticSummary>,
}

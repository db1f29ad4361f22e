//! Evaluation of isac-uav runs: the paper's multi-target metrics, campaign
//! statistics and report tables.
//!
//! * [`IncrementalScorer`] scores a run CPI by CPI: one [`MetricGenerator`]
//!   per metric family ([`metrics`]), a [`IncrementalScorer::snapshot`] at any
//!   time, and a [`PerCpiRow`] per CPI; [`score`] is the same scorer driven
//!   over a recorded run. [`summary_line`] renders the one-line run summary.
//! * [`score`] turns one run's plain records (truth, published tracks,
//!   detection reports) into a [`Summary`]: GOSPA and its decomposition,
//!   IDF1 / IDP / IDR, identifiers per target, identity switches,
//!   fragmentations, mostly / partly / lost tracked, coverage, served
//!   fraction, continuity, primary-identity and pooled RMSE, per-target range /
//!   cross-range / position RMSE on nearest-consistent pairings, availability
//!   and contention with and without elevation, altitude bias / SD /
//!   within-1-sigma / withheld fraction, and NEES. [`nis`] scores innovations.
//! * [`campaign_summary`] aggregates per-seed summaries (mean, SD, per-seed
//!   values under dotted names from [`flatten`]) and compares two arms with the
//!   exact paired sign-flip test or Welch's t, plus a bootstrap interval.
//! * [`detector`] evaluates the detector alone: per-target availability and
//!   the ceiling its NMS rule sets (`detection_summary.json`).
//! * [`report_markdown`] renders the paper's tables with our numbers beside
//!   the paper's ([`paper`]).
//!
//! Every definition is written out in `docs/metrics.md`. The crate does no I/O:
//! records in, values out, so the pipeline can score a live run, a replay or a
//! TTL-filtered view with the same call.
#![deny(missing_docs)]

/// Optimal assignment, shared with the tracker (re-exported from `isac-types`).
pub use isac_types::assign;
pub mod availability;
pub mod bench;
pub mod campaign;
pub mod config;
pub mod consistency;
pub mod detector;
mod error;
mod frames;
pub mod gospa;
mod incremental;
mod line;
pub mod metrics;
pub mod paper;
pub mod report;
mod score;
pub mod section;
pub mod settings;
pub mod stats;
pub mod summary;
pub mod visibility;

pub use availability::{
    assign_detections, availability_frame, nearest_detections, AvailabilityFrame,
};
pub use campaign::{
    campaign_of_metrics, campaign_summary, campaign_summary_with, flatten, flatten_summary,
    CampaignSummary, Comparison, MetricStats, SeedMetrics,
};
pub use config::{DistanceMode, EvalConfig, GospaConfig};
pub use consistency::{nis, Consistency, InnovationSample};
pub use error::EvalError;
pub use gospa::{gospa, gospa_frame, gospa_frame_assigned, GospaFrame};
pub use incremental::{
    pair_of, CpiFrameView, CpiInput, CpiMatching, CpiPairsInput, IncrementalScorer,
    MetricGenerator, TargetIndex,
};
/// The workspace's one sigma type (degrees for the angles), re-exported.
pub use isac_types::MeasurementSigmas;
pub use line::summary_line;
pub use metrics::{per_cpi_row, PerCpiRow, PerCpiTable};
pub use report::{
    is_paper_scenario, paper_table, report_markdown, ReportOptions, ReportSource, PAPER_TABLES,
};
pub use score::{score, score_with_table, RunData};
pub use section::{EvalSettings, Oracle, Timeline};
pub use settings::{ScoringSettings, SigmaSource};
pub use stats::StatsConfig;
pub use summary::{
    Counts, GospaSummary, MultistaticSummary, PairCountAccuracy, PairSummary, PairTargetSummary,
    Summary, TargetSummary, TrackQuality, TrackQualitySummary,
};
pub use visibility::{coverage_ceiling, visible_at_polls, Poll};

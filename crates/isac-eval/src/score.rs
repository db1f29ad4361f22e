//! Batch scoring of one run: group the records into frames, then drive the
//! [`IncrementalScorer`] over them in time order. A live caller feeding the
//! same CPIs to the scorer itself gets the same summary, bit for bit.
//! Definitions are in docs/metrics.md.

use crate::config::EvalConfig;
use crate::error::EvalError;
use crate::frames::Frames;
use crate::incremental::IncrementalScorer;
use crate::metrics::PerCpiRow;
use crate::settings::ScoringSettings;
use crate::summary::Summary;
use isac_types::{BistaticGeometry, DetectionReport, TrackRecord, TruthSample};

/// Everything one run recorded, as plain slices.
#[derive(Debug, Clone, Copy)]
pub struct RunData<'a> {
    /// Ground truth, one sample per target per CPI (`t` = CPI reference time).
    pub truth: &'a [TruthSample],
    /// Published track records to score (already filtered by any TTL / poll rule).
    pub tracks: &'a [TrackRecord],
    /// Per-CPI detection reports (for availability and contention; may be
    /// empty); a multistatic run has one per pair per CPI, told apart by
    /// `pair`.
    pub detections: &'a [DetectionReport],
    /// The bistatic pair, for the range / cross-range split.
    pub geometry: &'a BistaticGeometry,
    /// Measurement sigmas, range bias and gate for availability and contention.
    pub scoring: &'a ScoringSettings,
}

/// Score one run. Errors name the first record or config field that cannot be scored.
pub fn score(data: &RunData, config: &EvalConfig) -> Result<Summary, EvalError> {
    Ok(score_with_table(data, config)?.0)
}

/// [`score`] and the per-CPI table (`metrics_per_cpi.csv` rows, in time order).
pub fn score_with_table(
    data: &RunData,
    config: &EvalConfig,
) -> Result<(Summary, Vec<PerCpiRow>), EvalError> {
    let mut scorer = IncrementalScorer::new(config, data.scoring, data.geometry)?;
    let frames = Frames::build(data.truth, data.tracks, data.detections, config)?;
    let mut rows = Vec::with_capacity(frames.frames.len());
    for f in &frames.frames {
        let truth: Vec<&TruthSample> = f.truth.iter().map(|&(_, k)| &data.truth[k]).collect();
        let tracks: Vec<&TrackRecord> = f.tracks.iter().map(|&k| &data.tracks[k]).collect();
        let reports: Vec<&DetectionReport> =
            f.reports.iter().map(|&k| &data.detections[k]).collect();
        rows.push(scorer.observe_sorted(f.t, &truth, &tracks, &reports, f.tentative));
    }
    scorer.count_tentative(frames.orphan_tentative);
    Ok((scorer.finish(), rows))
}

//! The run directory's recorder: the [`CpiSink`] that writes each CPI's
//! report, tracks and truth as it arrives, scores it with the incremental
//! scorer (`metrics_per_cpi.csv` row by row) and accumulates the detector's
//! per-target summary, so nothing of a run is held in memory to be written
//! at the end.

use crate::engine::{ChainError, CpiSink};
use isac_eval::detector::{DetectionSummary, TargetDetections};
use isac_eval::{CpiInput, EvalConfig, IncrementalScorer, PerCpiRow, Summary};
use isac_record::{CsvRows, DetectionsFile, RunDirWriter, RunFile, TracksFiles, TruthFile};
use isac_runtime::{DetectionSink, RuntimeError, TrackSink};
use isac_scenario::Scenario;
use isac_types::{DetectionReport, TrackSet};

/// Which of a run's per-CPI files the recorder writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Records {
    /// `detections.jsonl` and the detector summary (a replay copies the run's instead).
    pub detections: bool,
}

impl Default for Records {
    fn default() -> Self {
        Records { detections: true }
    }
}

/// Writes and scores a run CPI by CPI into a staged run directory.
pub struct Recorder<'s> {
    scenario: &'s Scenario,
    detections: Option<(DetectionsFile, DetectionSummary)>,
    tracks: TracksFiles,
    truth: TruthFile,
    metrics: CsvRows<PerCpiRow>,
    scorer: IncrementalScorer,
}

fn record_err(e: isac_record::RecordError) -> ChainError {
    ChainError::Runtime(RuntimeError::stage("recorder", e))
}

/// Score one CPI: its truth (returned, for truth.csv) against its records.
fn score_cpi(
    scorer: &mut IncrementalScorer,
    s: &Scenario,
    report: &DetectionReport,
    records: &[isac_types::TrackRecord],
) -> Result<(Vec<isac_types::TruthSample>, PerCpiRow), ChainError> {
    let truth = s.truth_at_cpi(report.cpi);
    let row = scorer
        .observe(&CpiInput {
            t: s.cpi_time_s(report.cpi),
            truth: &truth,
            tracks: records,
            report: Some(report),
        })
        .map_err(|e| ChainError::Runtime(RuntimeError::stage("scorer", e)))?;
    Ok((truth, row))
}

impl<'s> Recorder<'s> {
    /// Create the per-CPI files in `dir` for `scenario`, scoring with `eval`.
    pub fn create(
        dir: &RunDirWriter,
        scenario: &'s Scenario,
        eval: &EvalConfig,
        records: Records,
    ) -> anyhow::Result<Recorder<'s>> {
        let g = scenario.geometry();
        let scorer = IncrementalScorer::new(
            eval,
            &crate::scoring::scoring_settings(&scenario.tracker),
            &g,
        )?;
        let detections = if records.detections {
            Some((dir.detections()?, crate::detsummary::for_scenario(scenario)))
        } else {
            None
        };
        Ok(Recorder {
            scenario,
            detections,
            tracks: dir.tracks()?,
            truth: dir.truth()?,
            metrics: dir.csv_rows(RunFile::MetricsPerCpi)?,
            scorer,
        })
    }

    /// The scored summary and the detector's per-target rows (empty when
    /// the recorder did not record detections).
    pub fn finish_scores(self) -> (Summary, Vec<TargetDetections>) {
        let rows = self.detections.map(|(_, d)| d.rows()).unwrap_or_default();
        (self.scorer.finish(), rows)
    }
}

impl CpiSink for Recorder<'_> {
    fn cpi(
        &mut self,
        report: &DetectionReport,
        tracks: Option<&TrackSet>,
    ) -> Result<(), ChainError> {
        let s = self.scenario;
        let k = report.cpi;
        if let Some((file, summary)) = self.detections.as_mut() {
            file.send_report(report)?;
            crate::detsummary::add(summary, s, report);
        }
        let empty = TrackSet {
            cpi: k,
            t: report.t,
            records: Vec::new(),
        };
        let set = tracks.unwrap_or(&empty);
        self.tracks.publish(set)?;
        let (truth, row) = score_cpi(&mut self.scorer, s, report, &set.records)?;
        self.truth.write(&truth).map_err(record_err)?;
        self.metrics.write(&row).map_err(record_err)?;
        Ok(())
    }

    fn finish(&mut self) -> Result<(), ChainError> {
        if let Some((file, _)) = self.detections.as_mut() {
            file.finish()?;
        }
        self.tracks.finish()?;
        self.truth.finish().map_err(record_err)?;
        self.metrics.finish().map_err(record_err)?;
        Ok(())
    }
}

/// Scores a chain CPI by CPI without writing anything, keeping every
/// published record (a replay, which writes its files afterwards).
pub struct Scoring<'s> {
    scenario: &'s Scenario,
    scorer: IncrementalScorer,
    tracks: Vec<isac_types::TrackRecord>,
}

impl<'s> Scoring<'s> {
    /// A scorer for `scenario` with `eval`.
    pub fn new(scenario: &'s Scenario, eval: &EvalConfig) -> anyhow::Result<Scoring<'s>> {
        let g = scenario.geometry();
        Ok(Scoring {
            scenario,
            scorer: IncrementalScorer::new(
                eval,
                &crate::scoring::scoring_settings(&scenario.tracker),
                &g,
            )?,
            tracks: Vec::new(),
        })
    }

    /// Every published record, and the summary.
    pub fn finish_scores(self) -> (Vec<isac_types::TrackRecord>, Summary) {
        (self.tracks, self.scorer.finish())
    }
}

impl CpiSink for Scoring<'_> {
    fn cpi(
        &mut self,
        report: &DetectionReport,
        tracks: Option<&TrackSet>,
    ) -> Result<(), ChainError> {
        let s = self.scenario;
        let records = tracks.map(|t| &t.records[..]).unwrap_or(&[]);
        score_cpi(&mut self.scorer, s, report, records)?;
        self.tracks.extend_from_slice(records);
        Ok(())
    }
}

//! The run directory's recorder: writes each CPI's report, tracks and truth
//! as it arrives, scores it with the incremental scorer
//! (`metrics_per_cpi.csv` row by row, each row handed back to the caller so a
//! dashboard shows the recorder's scores rather than its own) and
//! accumulates the detector's per-target summary, so nothing of a run is
//! held in memory to be written at the end.
//!
//! The scene comes in as a [`RunTruth`]: the truth per CPI and the CPI clock,
//! nothing of the scenario format.

use crate::{CsvRows, DetectionsFile, RecordError, RunDirWriter, RunFile, TracksFiles, TruthFile};
use isac_eval::detector::{DetectionSummary, TargetDetections};
use isac_eval::{CpiPairsInput, IncrementalScorer, PerCpiRow, Summary};
use isac_runtime::{DetectionSink, RuntimeError, TrackSink};
use isac_types::{DetectionReport, TrackRecord, TrackSet, TruthSample, Vec3};

/// What the recorder and the scorer need of a run's scene.
pub trait RunTruth {
    /// Truth of every target live at CPI `cpi`.
    fn truth_at_cpi(&self, cpi: u64) -> Vec<TruthSample>;
    /// Sensor time of CPI `cpi`, s.
    fn cpi_time_s(&self, cpi: u64) -> f64;
    /// The targets live at `t_s` (indices) and their (position, velocity).
    fn live_states_at(&self, t_s: f64) -> (Vec<usize>, Vec<(Vec3, Vec3)>);
}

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
    scene: &'s dyn RunTruth,
    detections: Option<(DetectionsFile, DetectionSummary)>,
    tracks: TracksFiles,
    truth: TruthFile,
    metrics: CsvRows<PerCpiRow>,
    scorer: IncrementalScorer,
    last: Option<PerCpiRow>,
}

fn record_err(e: RecordError) -> RuntimeError {
    RuntimeError::stage("recorder", e)
}

/// Score one CPI: its truth (returned, for truth.csv) against its records
/// and every pair's report of it (one report in a one-UE scene), in pair order.
fn score_cpi(
    scorer: &mut IncrementalScorer,
    scene: &dyn RunTruth,
    reports: &[&DetectionReport],
    records: &[TrackRecord],
) -> Result<(Vec<TruthSample>, PerCpiRow), RuntimeError> {
    let cpi = reports.first().map_or(0, |r| r.cpi);
    let truth = scene.truth_at_cpi(cpi);
    let row = scorer
        .observe_pairs(&CpiPairsInput {
            t: scene.cpi_time_s(cpi),
            truth: &truth,
            tracks: records,
            reports,
        })
        .map_err(|e| RuntimeError::stage("scorer", e))?;
    Ok((truth, row))
}

impl<'s> Recorder<'s> {
    /// Create the per-CPI files in `dir` for `scene`, scoring with `scorer`;
    /// `detections` is the empty detector summary when the run records
    /// `detections.jsonl` ([`Records::detections`]), else `None`.
    pub fn create(
        dir: &RunDirWriter,
        scene: &'s dyn RunTruth,
        scorer: IncrementalScorer,
        detections: Option<DetectionSummary>,
    ) -> Result<Recorder<'s>, RecordError> {
        let detections = match detections {
            Some(summary) => Some((dir.detections()?, summary)),
            None => None,
        };
        Ok(Recorder {
            scene,
            detections,
            tracks: dir.tracks()?,
            truth: dir.truth()?,
            metrics: dir.csv_rows(RunFile::MetricsPerCpi)?,
            scorer,
            last: None,
        })
    }

    /// Record and score one CPI: its report, the tracks published for it
    /// (`None`: no tracking stage, an empty set is written) and its truth.
    /// Returns the CPI's metrics row, as written to `metrics_per_cpi.csv`.
    pub fn cpi(
        &mut self,
        report: &DetectionReport,
        tracks: Option<&TrackSet>,
    ) -> Result<&PerCpiRow, RuntimeError> {
        self.cpi_pairs(&[report], tracks)
    }

    /// [`Recorder::cpi`] for a scene of several UEs: every pair's report of
    /// the CPI, pair 1 first, each written to `detections.jsonl` and added
    /// to the detector summary in that order, and all of them scored with
    /// the CPI's one fused track set.
    pub fn cpi_pairs(
        &mut self,
        reports: &[&DetectionReport],
        tracks: Option<&TrackSet>,
    ) -> Result<&PerCpiRow, RuntimeError> {
        let Some(first) = reports.first() else {
            return Err(RuntimeError::stage("recorder", "a CPI without a report"));
        };
        if let Some((file, summary)) = self.detections.as_mut() {
            let (live, states) = self.scene.live_states_at(first.t);
            for r in reports {
                file.send_report(r)?;
                summary.add(r, &live, &states);
            }
        }
        let empty = TrackSet {
            cpi: first.cpi,
            t: first.t,
            records: Vec::new(),
        };
        let set = tracks.unwrap_or(&empty);
        self.tracks.publish(set)?;
        let (truth, row) = score_cpi(&mut self.scorer, self.scene, reports, &set.records)?;
        self.truth.write(&truth).map_err(record_err)?;
        self.metrics.write(&row).map_err(record_err)?;
        Ok(self.last.insert(row))
    }

    /// The metrics row of the last CPI recorded.
    pub fn last_row(&self) -> Option<&PerCpiRow> {
        self.last.as_ref()
    }

    /// The scorer, with the scores so far ([`IncrementalScorer::snapshot`]).
    pub fn scorer(&self) -> &IncrementalScorer {
        &self.scorer
    }

    /// Close every file (also after an error, best effort).
    pub fn finish(&mut self) -> Result<(), RuntimeError> {
        if let Some((file, _)) = self.detections.as_mut() {
            file.finish()?;
        }
        self.tracks.finish()?;
        self.truth.finish().map_err(record_err)?;
        self.metrics.finish().map_err(record_err)?;
        Ok(())
    }

    /// The scored summary and the detector's per-target rows (empty when
    /// the recorder did not record detections).
    pub fn finish_scores(self) -> (Summary, Vec<TargetDetections>) {
        let rows = self.detections.map(|(_, d)| d.rows()).unwrap_or_default();
        (self.scorer.finish(), rows)
    }
}

/// Scores a chain CPI by CPI without writing anything, keeping every
/// published record (a replay, which writes its files afterwards).
pub struct Scoring<'s> {
    scene: &'s dyn RunTruth,
    scorer: IncrementalScorer,
    tracks: Vec<TrackRecord>,
}

impl<'s> Scoring<'s> {
    /// A scorer of `scene`'s truth.
    pub fn with_scorer(scene: &'s dyn RunTruth, scorer: IncrementalScorer) -> Scoring<'s> {
        Scoring {
            scene,
            scorer,
            tracks: Vec::new(),
        }
    }

    /// Score one CPI and keep its records; returns its metrics row.
    pub fn cpi(
        &mut self,
        report: &DetectionReport,
        tracks: Option<&TrackSet>,
    ) -> Result<PerCpiRow, RuntimeError> {
        self.cpi_pairs(&[report], tracks)
    }

    /// [`Scoring::cpi`] with every pair's report of the CPI, pair 1 first.
    pub fn cpi_pairs(
        &mut self,
        reports: &[&DetectionReport],
        tracks: Option<&TrackSet>,
    ) -> Result<PerCpiRow, RuntimeError> {
        let records = tracks.map(|t| &t.records[..]).unwrap_or(&[]);
        let (_, row) = score_cpi(&mut self.scorer, self.scene, reports, records)?;
        self.tracks.extend_from_slice(records);
        Ok(row)
    }

    /// Every published record, and the summary.
    pub fn finish_scores(self) -> (Vec<TrackRecord>, Summary) {
        (self.tracks, self.scorer.finish())
    }
}

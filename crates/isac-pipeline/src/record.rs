//! The run directory's writers on the engine's seams: isac-record's
//! [`Recorder`] and [`Scoring`] as [`CpiSink`]s, built from a scenario
//! (its truth, its tracker's scoring settings, its detector's NMS facts),
//! and the binary's git revision that `Scenario::manifest` stamps.

use crate::engine::{ChainError, CpiScores, CpiSink};
use isac_eval::{EvalConfig, IncrementalScorer};
use isac_record::{Recorder, Records, RunDirWriter, Scoring};
use isac_scenario::Scenario;
use isac_types::{DetectionReport, TrackSet};

/// The git revision the binary was built from (`-dirty` when the tree had
/// changes), if known.
pub fn git_revision() -> Option<String> {
    let rev = env!("ISAC_GIT_REVISION");
    (!rev.is_empty()).then(|| rev.to_string())
}

/// The incremental scorer of a run of `s` with `eval`.
pub fn scorer(s: &Scenario, eval: &EvalConfig) -> anyhow::Result<IncrementalScorer> {
    let settings = isac_scenario::scoring::scoring_settings(&s.tracker);
    Ok(IncrementalScorer::new(eval, &settings, &s.geometry())?)
}

/// A recorder of a run of `scenario` into `dir`, scoring with `eval`.
pub fn recorder<'s>(
    dir: &RunDirWriter,
    scenario: &'s Scenario,
    eval: &EvalConfig,
    records: Records,
) -> anyhow::Result<Recorder<'s>> {
    let detections = records
        .detections
        .then(|| isac_scenario::detsummary::for_scenario(scenario));
    Ok(Recorder::create(
        dir,
        scenario,
        scorer(scenario, eval)?,
        detections,
    )?)
}

/// A scorer (no files) of a run of `scenario` with `eval`.
pub fn scoring<'s>(scenario: &'s Scenario, eval: &EvalConfig) -> anyhow::Result<Scoring<'s>> {
    Ok(Scoring::with_scorer(scenario, scorer(scenario, eval)?))
}

impl CpiSink for Recorder<'_> {
    fn cpi(
        &mut self,
        report: &DetectionReport,
        tracks: Option<&TrackSet>,
    ) -> Result<(), ChainError> {
        Recorder::cpi(self, report, tracks)?;
        Ok(())
    }

    fn cpi_pairs(
        &mut self,
        first: &DetectionReport,
        others: &[DetectionReport],
        tracks: Option<&TrackSet>,
    ) -> Result<(), ChainError> {
        let all: Vec<&DetectionReport> = std::iter::once(first).chain(others).collect();
        Recorder::cpi_pairs(self, &all, tracks)?;
        Ok(())
    }

    fn scores(&self) -> Option<CpiScores<'_>> {
        Some(CpiScores {
            row: self.last_row()?,
            scorer: self.scorer(),
        })
    }

    fn finish(&mut self) -> Result<(), ChainError> {
        Ok(Recorder::finish(self)?)
    }
}

impl CpiSink for Scoring<'_> {
    fn cpi(
        &mut self,
        report: &DetectionReport,
        tracks: Option<&TrackSet>,
    ) -> Result<(), ChainError> {
        Scoring::cpi(self, report, tracks)?;
        Ok(())
    }

    fn cpi_pairs(
        &mut self,
        first: &DetectionReport,
        others: &[DetectionReport],
        tracks: Option<&TrackSet>,
    ) -> Result<(), ChainError> {
        let all: Vec<&DetectionReport> = std::iter::once(first).chain(others).collect();
        Scoring::cpi_pairs(self, &all, tracks)?;
        Ok(())
    }
}

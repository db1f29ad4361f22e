//! Oracle association (`eval.oracle`): the run's tracker with the association
//! problem taken away, as a reference for how much of a scene's shortfall is
//! the detector's and how much the tracker's.
//!
//! Each true target gets a tracker of its own, built from the run's
//! `tracker.*` settings, and each CPI that tracker is fed only the
//! detections the truth gives its target:
//!
//! - `own`: the detection the availability assignment gives the target
//!   (one-to-one, `isac_eval::assign_detections`), so a target is fed exactly
//!   when it is *available*;
//! - `nearest`: the target's nearest gating detection, shared or not
//!   (`isac_eval::nearest_detections`), so one merged detection may feed two
//!   targets.
//!
//! Clutter and the other targets' detections never reach a tracker, so there
//! is nothing to confuse, but birth, confirmation, coasting, the notch and
//! deletion are the tracker's own. Track ids are offset by [`ID_STRIDE`] per
//! target (target index plus one, times the stride), so a target's track that
//! is deleted and re-born still counts as a new identifier. It is a
//! reference, not a bound: another filter or motion model could coast
//! further, and an associator that lets a merged detection serve two targets
//! can feed more than `own` does (`nearest` is that case).

use anyhow::Result;
use isac_eval::Oracle;
use isac_eval::{assign_detections, nearest_detections};
use isac_pipeline::engine::{ChainError, OracleCounts, TrackStage, TrackerCounters};
use isac_scenario::Scenario;
use isac_tracker::Tracker;
use isac_types::{DetectionReport, TrackSet};

/// Id offset per target: target `i`'s tracks are numbered from `(i + 1) x` this.
pub const ID_STRIDE: u64 = 1_000_000;

/// One tracker per target of a scenario, each fed its target's detections
/// by `mode` (never [`Oracle::Off`]), gating at `gate` (squared sigma units;
/// the evaluation's availability gate, so that `own` feeds a target exactly
/// when it is available): a tracking stage of the engine. Every published
/// record is renumbered by [`ID_STRIDE`]; the counters are the feed counts.
pub struct OracleTracking<'s> {
    scenario: &'s Scenario,
    mode: Oracle,
    gate: f64,
    trackers: Vec<Tracker>,
    sigmas: isac_types::MeasurementSigmas,
    bias: f64,
    counts: OracleCounts,
}

impl<'s> OracleTracking<'s> {
    /// The trackers of `s`'s targets, built from its `tracker.*` settings.
    pub fn new(s: &'s Scenario, mode: Oracle, gate: f64) -> Result<OracleTracking<'s>> {
        anyhow::ensure!(mode != Oracle::Off, "the oracle needs `own` or `nearest`");
        let trackers = s
            .targets
            .iter()
            .map(|_| Tracker::new(&s.tracker))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(OracleTracking {
            scenario: s,
            mode,
            gate,
            trackers,
            sigmas: isac_scenario::scoring::scoring_settings(&s.tracker).sigmas,
            bias: s.tracker.range_bias_m,
            counts: OracleCounts::default(),
        })
    }
}

impl TrackStage for OracleTracking<'_> {
    fn step(&mut self, r: &DetectionReport) -> Result<TrackSet, ChainError> {
        let s = self.scenario;
        let (idx, states) = s.live_states_at(r.t);
        let slots = match self.mode {
            Oracle::Nearest => nearest_detections(&states, r, &self.sigmas, self.bias, self.gate),
            _ => assign_detections(&states, r, &self.sigmas, self.bias, self.gate),
        };
        let mut feed: Vec<Option<usize>> = vec![None; s.targets.len()];
        for (&i, slot) in idx.iter().zip(&slots) {
            feed[i] = *slot;
        }
        let counts = &mut self.counts;
        counts.target_cpis += idx.len() as u64;
        let mut uses = vec![0u32; r.detections.len()];
        for &k in feed.iter().flatten() {
            uses[k] += 1;
        }
        counts.fed += feed.iter().flatten().count() as u64;
        counts.shared += uses.iter().filter(|&&u| u >= 2).count() as u64;
        counts.unused += uses.iter().filter(|&&u| u == 0).count() as u64;
        let mut sub = DetectionReport {
            detections: Vec::with_capacity(1),
            ..r.clone()
        };
        let mut records = Vec::new();
        for (i, tracker) in self.trackers.iter_mut().enumerate() {
            sub.detections.clear();
            sub.detections.extend(feed[i].map(|k| r.detections[k]));
            let offset = (i as u64 + 1) * ID_STRIDE;
            records.extend(tracker.step(r.t, &sub)?.into_iter().map(|mut rec| {
                rec.id += offset;
                rec
            }));
        }
        Ok(TrackSet {
            cpi: r.cpi,
            t: r.t,
            records,
        })
    }

    fn counters(&self) -> TrackerCounters {
        TrackerCounters::Oracle(OracleCounts {
            oracle: self.mode,
            ..self.counts.clone()
        })
    }
}

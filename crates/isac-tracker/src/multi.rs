//! [`MultiTargetTracker`]: the one verb every tracker answers (a report in,
//! the published tracks out), and [`SingleScanTracker`], the composition of
//! the roles whose association is decided scan by scan. GNN, PDA and JPDA
//! differ only in the `associator` plugged in; the track-oriented MHT
//! ([`crate::mht::MhtTracker`]) implements the same trait beside it.

use crate::associate::DataAssociator;
use crate::hypothesis::{Observations, TrackHypotheses};
use crate::lifecycle::{absorb, yield_to_confirmed, FoldParts, Lifecycle};
use crate::measurement::BistaticModel;
use isac_types::{DetectionReport, TrackRecord};

pub use crate::lifecycle::{Management, StepCounts, TrackerStats};

/// Role: a multi-target tracker. Fed one report per CPI, it publishes
/// every live track; between reports it can publish the confirmed tracks'
/// coast-bridged predictions.
pub trait MultiTargetTracker: Send {
    /// Process the report of sensor time `t_s` (not earlier than the
    /// previous one; [`crate::Tracker`] checks) and publish every live track
    /// (`coasted` when it had no hit this CPI).
    fn step(&mut self, t_s: f64, report: &DetectionReport) -> Vec<TrackRecord>;
    /// Time-driven coast-bridging at `t_s`: predictions of the confirmed
    /// tracks inside the bridging horizon, flagged coasted; never advances
    /// a filter. Empty before the first report or with bridging off.
    fn publish_bridged(&self, t_s: f64) -> Vec<TrackRecord>;
    /// Counters so far.
    fn stats(&self) -> TrackerStats;
    /// Live tracks (tentative and confirmed).
    fn live_tracks(&self) -> usize;
}

/// The single-scan tracker: hypothesise, associate (the swappable part),
/// update, confirm, initiate, delete.
pub struct SingleScanTracker<const N: usize, const M: usize, O: BistaticModel<N, M>> {
    /// Every other part, and the tracks.
    pub life: Lifecycle<N, M, O>,
    /// GNN, PDA or JPDA.
    pub associator: Box<dyn DataAssociator<N, M>>,
}

impl<const N: usize, const M: usize, O: BistaticModel<N, M>> SingleScanTracker<N, M, O> {
    /// One report's observations under `model`: associate, update, confirm,
    /// then births and deletions.
    pub fn scan(&mut self, model: &O, obs: &Observations<M>, t_s: f64) {
        let (hyps, used, explained) = self.associate(model, obs, t_s);
        self.life
            .birth_and_death(model, obs, &used, &explained, &hyps, t_s);
    }

    /// Hypothesise and associate with the single-scan associator, folding
    /// each track's association in; returns the hypotheses, the detections
    /// used and how much of each the tracks explain.
    fn associate(
        &mut self,
        model: &O,
        obs: &Observations<M>,
        t_s: f64,
    ) -> (Vec<TrackHypotheses<N, M>>, Vec<bool>, Vec<f64>) {
        let mut hyps: Vec<TrackHypotheses<N, M>> = self
            .life
            .tracks
            .iter()
            .map(|t| self.life.hypothesiser.hypothesise(t, model, obs, t_s))
            .collect();
        if let Some(u) = &self.life.unresolved {
            u.apply(&self.life.tracks, &mut hyps, obs);
        }
        if self.life.management.incumbent_priority {
            yield_to_confirmed(&self.life.tracks, &mut hyps, obs.len());
        }
        let life = &mut self.life;
        let associations = self.associator.associate(&hyps, obs.len());
        let mut used = vec![false; obs.len()];
        let mut explained = vec![0.0; obs.len()];
        for ((track, th), a) in life.tracks.iter_mut().zip(&hyps).zip(&associations) {
            for (h, w) in th.hypotheses.iter().zip(&a.weights) {
                if let (Some(j), true) = (h.detection(), *w > 0.0) {
                    used[j] = true;
                    explained[j] += *w;
                    tracing::trace!(
                        t_s,
                        track = track.id,
                        detection = j,
                        weight = *w,
                        "association"
                    );
                }
            }
            let was = track.status;
            absorb(
                track,
                th,
                a,
                model,
                obs,
                FoldParts {
                    updater: life.updater.as_ref(),
                    management: &life.management,
                    confirmer: life.confirmer.as_ref(),
                },
            );
            life.counts.confirmed += u64::from(was != track.status);
            if was != track.status {
                tracing::debug!(
                    t_s,
                    track = track.id,
                    age_cpis = track.age_cpis,
                    "track confirmed"
                );
            }
            if !track.hit_last_step {
                tracing::debug!(
                    t_s,
                    track = track.id,
                    status = track.status.as_str(),
                    misses = track.consecutive_misses,
                    blind = track.blind_last_step,
                    "track coasted"
                );
            }
            life.counts.not_positive_definite += u64::from(th.measurement_prediction.is_none());
            life.counts.inexact_associations += u64::from(!a.exact);
            life.counts.blind_misses += u64::from(track.blind_last_step);
        }
        (hyps, used, explained)
    }
}

impl<const N: usize, const M: usize, O: BistaticModel<N, M> + Send + 'static> MultiTargetTracker
    for SingleScanTracker<N, M, O>
{
    fn step(&mut self, t_s: f64, report: &DetectionReport) -> Vec<TrackRecord> {
        let (model, obs) = self.life.read(report);
        self.scan(&model, &obs, t_s);
        self.life.publish_report(model, t_s)
    }

    fn publish_bridged(&self, t_s: f64) -> Vec<TrackRecord> {
        self.life.publish_bridged(t_s)
    }

    fn stats(&self) -> TrackerStats {
        self.life.stats()
    }

    fn live_tracks(&self) -> usize {
        self.life.tracks.len()
    }
}

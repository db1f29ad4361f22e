//! [`MultiTargetTracker`]: the one verb every tracker answers (a report in,
//! the published tracks out), and [`ScanTracker`], its one implementation:
//! the shared parts of [`Lifecycle`] plus a pluggable [`ScanStep`] that
//! associates each report with the tracks. [`SingleScan`] decides scan by
//! scan (GNN, PDA and JPDA differ only in the associator plugged in); the
//! track-oriented MHT ([`crate::mht::MhtTracks`]) keeps branches across
//! scans. Births, deletions and publication are the same for both.

use crate::associate::DataAssociator;
use crate::hypothesis::{Observations, TrackHypotheses};
use crate::lifecycle::{yield_to_confirmed, Lifecycle};
use crate::measurement::BistaticModel;
use crate::track::Track;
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

/// What a scan step hands to the common birth and death step.
pub struct ScanOutcome<const N: usize, const M: usize> {
    /// Each track's hypotheses (birth inhibition reads their gates).
    pub hyps: Vec<TrackHypotheses<N, M>>,
    /// Detections some track uses.
    pub used: Vec<bool>,
    /// Per detection, how much of it the tracks explain (summed weights).
    pub explained: Vec<f64>,
}

/// Role: the association part of a tracker. It gates the tracks of `life`
/// against one report's observations, decides the associations and folds
/// them into the tracks ([`Lifecycle::fold`]); births and deletions follow.
pub trait ScanStep<const N: usize, const M: usize, O: BistaticModel<N, M>>: Send {
    /// Associate `obs` (under `model`, at `t_s`) with `life.tracks` and
    /// update them.
    fn associate(
        &mut self,
        life: &mut Lifecycle<N, M, O>,
        model: &O,
        obs: &Observations<M>,
        t_s: f64,
    ) -> ScanOutcome<N, M>;
    /// After births and deletions: drop any state kept for tracks no longer
    /// in `live`.
    fn retain(&mut self, live: &[Track<N>]);
}

/// The tracker: hypothesise and associate (the scan step), then confirm,
/// initiate, delete and publish (the lifecycle).
pub struct ScanTracker<const N: usize, const M: usize, O: BistaticModel<N, M>, S> {
    /// Every other part, and the tracks.
    pub life: Lifecycle<N, M, O>,
    /// Single-scan association or MHT hypothesis management.
    pub step: S,
}

/// The single-scan tracker (GNN, PDA, JPDA).
pub type SingleScanTracker<const N: usize, const M: usize, O> =
    ScanTracker<N, M, O, SingleScan<N, M>>;

impl<const N: usize, const M: usize, O: BistaticModel<N, M>, S: ScanStep<N, M, O>>
    ScanTracker<N, M, O, S>
{
    /// One report's observations under `model`: the scan step, then births
    /// and deletions.
    pub fn scan(&mut self, model: &O, obs: &Observations<M>, t_s: f64) {
        let out = self.step.associate(&mut self.life, model, obs, t_s);
        self.life
            .birth_and_death(model, obs, &out.used, &out.explained, &out.hyps, t_s);
        self.step.retain(&self.life.tracks);
    }
}

impl<const N: usize, const M: usize, O, S> MultiTargetTracker for ScanTracker<N, M, O, S>
where
    O: BistaticModel<N, M> + Send + 'static,
    S: ScanStep<N, M, O>,
{
    fn step(&mut self, t_s: f64, report: &DetectionReport) -> Vec<TrackRecord> {
        let (model, obs) = self.life.read(report);
        // A report of one pair of several: each track's fingerprint and
        // learned detection rate are that pair's while it is read.
        let pair = report.pair.map(|p| usize::from(p.max(1)) - 1);
        if let Some(k) = pair {
            self.life.tracks.iter_mut().for_each(|t| t.enter_pair(k));
        }
        self.scan(&model, &obs, t_s);
        if let Some(k) = pair {
            self.life.tracks.iter_mut().for_each(|t| t.leave_pair(k));
        }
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

/// Association decided scan by scan by one [`DataAssociator`].
pub struct SingleScan<const N: usize, const M: usize> {
    /// GNN, PDA or JPDA.
    pub associator: Box<dyn DataAssociator<N, M>>,
}

impl<const N: usize, const M: usize, O: BistaticModel<N, M>> ScanStep<N, M, O>
    for SingleScan<N, M>
{
    fn associate(
        &mut self,
        life: &mut Lifecycle<N, M, O>,
        model: &O,
        obs: &Observations<M>,
        t_s: f64,
    ) -> ScanOutcome<N, M> {
        let mut hyps: Vec<TrackHypotheses<N, M>> = life
            .tracks
            .iter()
            .map(|t| life.hypothesiser.hypothesise(t, model, obs, t_s))
            .collect();
        if let Some(u) = &life.unresolved {
            u.apply(&life.tracks, &mut hyps, obs);
        }
        if life.management.incumbent_priority {
            yield_to_confirmed(&life.tracks, &mut hyps, obs.len());
        }
        let associations =
            associate_with_folds(self.associator.as_ref(), &life.tracks, &hyps, obs.len());
        let mut used = vec![false; obs.len()];
        let mut explained = vec![0.0; obs.len()];
        for (i, (th, a)) in hyps.iter().zip(&associations).enumerate() {
            for (h, w) in th.hypotheses.iter().zip(&a.weights) {
                if let (Some(j), true) = (h.detection(), *w > 0.0) {
                    used[j] = true;
                    explained[j] += *w;
                    tracing::trace!(
                        t_s,
                        track = life.tracks[i].id,
                        detection = j,
                        weight = *w,
                        "association"
                    );
                }
            }
            life.fold(i, th, a, model, obs, t_s);
        }
        ScanOutcome {
            hyps,
            used,
            explained,
        }
    }

    /// A single-scan associator keeps nothing across scans.
    fn retain(&mut self, _live: &[Track<N>]) {}
}

/// The associator over `hyps`, with live fold hypotheses
/// (`tracker.fold_hypotheses`) kept out of each other's way: siblings are
/// alternatives for one target, not targets competing for its detection,
/// so each track of a fold group with more than one live member is
/// associated alone (as if its siblings and the other tracks were not
/// there), and the rest together as always. With no such group this is the
/// associator's call unchanged.
pub fn associate_with_folds<const N: usize, const M: usize>(
    associator: &dyn DataAssociator<N, M>,
    tracks: &[Track<N>],
    hyps: &[TrackHypotheses<N, M>],
    detections: usize,
) -> Vec<crate::associate::Association> {
    let live_siblings = |g: u64| tracks.iter().filter(|t| t.fold_group == Some(g)).count() > 1;
    let alone: Vec<bool> = tracks
        .iter()
        .map(|t| t.fold_group.is_some_and(live_siblings))
        .collect();
    if !alone.contains(&true) {
        return associator.associate(hyps, detections);
    }
    let rest: Vec<usize> = (0..hyps.len()).filter(|&i| !alone[i]).collect();
    let subset: Vec<TrackHypotheses<N, M>> = rest.iter().map(|&i| hyps[i].clone()).collect();
    let mut out: Vec<Option<crate::associate::Association>> = vec![None; hyps.len()];
    for (&i, a) in rest.iter().zip(associator.associate(&subset, detections)) {
        out[i] = Some(a);
    }
    for (i, th) in hyps.iter().enumerate().filter(|(i, _)| alone[*i]) {
        out[i] = associator
            .associate(std::slice::from_ref(th), detections)
            .into_iter()
            .next();
    }
    out.into_iter()
        .map(|a| a.expect("every track associated"))
        .collect()
}

//! `association = { kind = "mht" }`: [`MhtTracker`], the track-oriented
//! MHT of [`crate::associate::mht`] composed with the shared parts of
//! [`Lifecycle`], beside the single-scan tracker behind the same
//! [`MultiTargetTracker`] trait. Each track keeps
//! its branches (one Gaussian per open assignment sequence); the track's own
//! state, status, existence and echo strength follow the branch of the best
//! global hypothesis of each scan, so publication, birth and deletion are
//! the same parts every associator uses.

use crate::associate::mht::{Decision, Expansion, MhtConfig, TrackTree};
use crate::associate::Association;
use crate::hypothesis::Observations;
use crate::hypothesis::{Hypothesis, TrackHypotheses};
use crate::lifecycle::{absorb, FoldParts, Lifecycle};
use crate::measurement::BistaticModel;
use crate::multi::{MultiTargetTracker, TrackerStats};
use crate::state::GaussianState;
use isac_types::{DetectionReport, TrackRecord, TrackStatus};
use std::collections::HashMap;

/// Smallest weight whose logarithm a branch score takes (a zero weight is
/// allowed, never preferred).
const MIN_WEIGHT: f64 = 1e-300;

/// The MHT's state across scans.
#[derive(Debug, Clone, PartialEq)]
pub struct MhtTracks<const N: usize> {
    /// Window and budgets.
    pub config: MhtConfig,
    /// Scans processed.
    pub scan: u64,
    /// Branches per track identifier.
    pub trees: HashMap<u64, TrackTree<GaussianState<N>>>,
}

impl<const N: usize> MhtTracks<N> {
    /// No track yet.
    pub fn new(config: MhtConfig) -> Self {
        MhtTracks {
            config,
            scan: 0,
            trees: HashMap::new(),
        }
    }
}

/// What one MHT scan hands to the common birth and death step.
pub(crate) struct MhtScan<const N: usize, const M: usize> {
    /// Hypotheses of each track's chosen parent branch (birth inhibition).
    pub hyps: Vec<TrackHypotheses<N, M>>,
    /// Detections some surviving branch uses.
    pub used: Vec<bool>,
    /// Per detection, the sum over tracks of the probability of its
    /// surviving branches that use it (softmax of their scores).
    pub explained: Vec<f64>,
}

/// The MHT tracker: the shared parts with the MHT's branches in place of a
/// single-scan associator.
pub struct MhtTracker<const N: usize, const M: usize, O: BistaticModel<N, M>> {
    /// Every other part, and the tracks.
    pub life: Lifecycle<N, M, O>,
    /// The branches and the N-scan window.
    pub mht: MhtTracks<N>,
}

impl<const N: usize, const M: usize, O: BistaticModel<N, M> + Send + 'static> MultiTargetTracker
    for MhtTracker<N, M, O>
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

impl<const N: usize, const M: usize, O: BistaticModel<N, M>> MhtTracker<N, M, O> {
    /// One report's observations under `model`: the MHT scan, then births
    /// and deletions; deleted tracks' branches go with them.
    pub fn scan(&mut self, model: &O, obs: &Observations<M>, t_s: f64) {
        let scan = self.associate(model, obs, t_s);
        self.life
            .birth_and_death(model, obs, &scan.used, &scan.explained, &scan.hyps, t_s);
        let live: std::collections::HashSet<u64> = self.life.tracks.iter().map(|t| t.id).collect();
        self.mht.trees.retain(|id, _| live.contains(id));
    }

    /// One MHT scan: expand every branch, decide, prune, and fold the
    /// chosen branch into each track.
    fn associate(&mut self, model: &O, obs: &Observations<M>, t_s: f64) -> MhtScan<N, M> {
        let config = self.mht.config;
        let mut mht = std::mem::replace(&mut self.mht, MhtTracks::new(config));
        let scan = mht.scan;
        let trees: Vec<TrackTree<GaussianState<N>>> = self
            .life
            .tracks
            .iter()
            .map(|t| {
                mht.trees
                    .remove(&t.id)
                    .unwrap_or_else(|| TrackTree::root(t.state.clone(), scan))
            })
            .collect();
        // Hypotheses of every branch, predicted from the branch's own state.
        let mut hyps: Vec<Vec<TrackHypotheses<N, M>>> = Vec::with_capacity(trees.len());
        for (track, tree) in self.life.tracks.iter_mut().zip(&trees) {
            let own = track.state.clone();
            let per_branch = tree
                .branches
                .iter()
                .map(|b| {
                    track.state = b.payload.clone();
                    self.life.hypothesiser.hypothesise(track, model, obs, t_s)
                })
                .collect();
            track.state = own;
            hyps.push(per_branch);
        }
        if let Some(u) = &self.life.unresolved {
            // Each track's resolution from its own best (first) branch and
            // the others' first branches, folded into all its branches.
            let firsts: Vec<TrackHypotheses<N, M>> =
                hyps.iter().filter_map(|b| b.first().cloned()).collect();
            if firsts.len() == hyps.len() {
                let resolved = u.resolved_probabilities(&self.life.tracks, &firsts, obs);
                for (per_branch, p) in hyps.iter_mut().zip(resolved) {
                    for th in per_branch.iter_mut() {
                        u.fold(th, p);
                    }
                }
            }
        }
        if self.life.management.incumbent_priority {
            self.yield_all_branches(&mut hyps, obs.len());
        }
        let expansions: Vec<Vec<Expansion>> = hyps
            .iter()
            .map(|per_branch| {
                per_branch
                    .iter()
                    .enumerate()
                    .flat_map(|(parent, th)| expand(parent, th))
                    .collect()
            })
            .collect();
        let decision = mht.config.decide(&trees, expansions, scan);
        self.life.counts.mht_branch_limited += decision.counts.branch_limited_tracks;
        self.life.counts.mht_search_limited += decision.counts.search_limited_clusters;
        let mut out = MhtScan {
            hyps: Vec::with_capacity(trees.len()),
            used: vec![false; obs.len()],
            explained: vec![0.0; obs.len()],
        };
        for (i, tree) in trees.iter().enumerate() {
            let payloads = decision.survivors[i]
                .iter()
                .map(|&k| self.child_state(&hyps[i], tree, &decision.children[i][k], model))
                .collect();
            let mut next = mht.config.rebuild(tree, &decision, i, payloads);
            self.fold_chosen(i, &hyps[i], tree, &decision, model, obs);
            let slot = decision.survivors[i]
                .iter()
                .position(|&k| k == decision.chosen[i])
                .expect("the chosen child survives its own pruning");
            next.branches[slot].payload = self.life.tracks[i].state.clone();
            mark_detections(&decision, i, &mut out.used, &mut out.explained);
            let chosen = decision.children[i][decision.chosen[i]];
            out.hyps.push(hyps[i][chosen.parent].clone());
            mht.trees.insert(self.life.tracks[i].id, next);
        }
        let inexact = decision.counts.search_limited_tracks + decision.counts.conflicted_tracks;
        self.life.counts.inexact_associations += inexact;
        mht.scan += 1;
        self.mht = mht;
        out
    }

    /// Incumbent priority over every branch: a tentative track's branches
    /// drop detections any branch of a confirmed track gates.
    fn yield_all_branches(&self, hyps: &mut [Vec<TrackHypotheses<N, M>>], detections: usize) {
        let mut claimed = vec![false; detections];
        for (t, per_branch) in self.life.tracks.iter().zip(hyps.iter()) {
            if t.status == TrackStatus::Confirmed {
                for th in per_branch {
                    for j in th.hypotheses.iter().filter_map(|h| h.detection()) {
                        claimed[j] = true;
                    }
                }
            }
        }
        for (t, per_branch) in self.life.tracks.iter().zip(hyps.iter_mut()) {
            if t.status == TrackStatus::Tentative {
                for th in per_branch.iter_mut() {
                    th.drop_claimed(&claimed);
                }
            }
        }
    }

    /// The state of one child: the parent's own state when missed (never
    /// advanced, as every associator leaves a missed track), its EKF update
    /// with the altitude floor otherwise.
    fn child_state(
        &self,
        hyps: &[TrackHypotheses<N, M>],
        tree: &TrackTree<GaussianState<N>>,
        e: &Expansion,
        model: &O,
    ) -> GaussianState<N> {
        let th = &hyps[e.parent];
        let parent = &tree.branches[e.parent].payload;
        let (Some(_), Hypothesis::Detection { residual, .. }) =
            (&th.measurement_prediction, &th.hypotheses[e.tag])
        else {
            return parent.clone();
        };
        let Some(mp) = th.prediction_for(e.tag) else {
            return parent.clone();
        };
        let mut post = self
            .life
            .updater
            .update(&th.prediction, mp, residual, model);
        if let Some(direction) = self.life.management.altitude_floor {
            crate::initiator::floor_altitude(model, &mut post, direction);
        }
        post
    }

    /// Track `i` takes the chosen child: the same fold every associator
    /// uses, with all weight on the chosen hypothesis of the chosen parent.
    fn fold_chosen(
        &mut self,
        i: usize,
        hyps: &[TrackHypotheses<N, M>],
        tree: &TrackTree<GaussianState<N>>,
        decision: &Decision,
        model: &O,
        obs: &Observations<M>,
    ) {
        let chosen = decision.children[i][decision.chosen[i]];
        let th = &hyps[chosen.parent];
        let mut weights = vec![0.0; th.hypotheses.len()];
        weights[chosen.tag] = 1.0;
        let a = Association {
            weights,
            exact: true,
        };
        let life = &mut self.life;
        let track = &mut life.tracks[i];
        track.state = tree.branches[chosen.parent].payload.clone();
        let was = track.status;
        absorb(
            track,
            th,
            &a,
            model,
            obs,
            FoldParts {
                updater: life.updater.as_ref(),
                management: &life.management,
                confirmer: life.confirmer.as_ref(),
            },
        );
        life.counts.confirmed += u64::from(was != track.status);
        life.counts.not_positive_definite += u64::from(th.measurement_prediction.is_none());
        life.counts.blind_misses += u64::from(track.blind_last_step);
    }
}

/// The children of one branch: one per hypothesis (missed first).
fn expand<const N: usize, const M: usize>(
    parent: usize,
    th: &TrackHypotheses<N, M>,
) -> Vec<Expansion> {
    th.hypotheses
        .iter()
        .enumerate()
        .filter(|(k, h)| *k == 0 || (h.weight() > 0.0 && th.measurement_prediction.is_some()))
        .map(|(tag, h)| Expansion {
            parent,
            detection: h.detection(),
            log_weight: h.weight().max(MIN_WEIGHT).ln(),
            tag,
        })
        .collect()
}

/// Detections of the current scan track `i`'s surviving branches use, and
/// their probability within the track.
fn mark_detections(decision: &Decision, i: usize, used: &mut [bool], explained: &mut [f64]) {
    let s = &decision.survivors[i];
    let sc = &decision.scores[i];
    let top = s.iter().map(|&k| sc[k]).fold(f64::NEG_INFINITY, f64::max);
    let w: Vec<f64> = s.iter().map(|&k| (sc[k] - top).exp()).collect();
    let total: f64 = w.iter().sum();
    for (&k, wk) in s.iter().zip(&w) {
        if let Some(j) = decision.children[i][k].detection {
            used[j] = true;
            if total > 0.0 && total.is_finite() {
                explained[j] += wk / total;
            }
        }
    }
}

//! `association = { kind = "mht" }`: the track-oriented MHT of
//! [`crate::associate::mht`] as a [`ScanStep`] ([`MhtTracks`]), so the
//! [`MhtTracker`] is the same [`ScanTracker`] the single-scan associators
//! use. Each track keeps its branches (one Gaussian per open assignment
//! sequence); the track's own state, status, existence and echo strength
//! follow the branch of the best global hypothesis of each scan, so
//! publication, birth and deletion are the same parts every associator uses.

use crate::associate::mht::{Decision, Expansion, MhtConfig, TrackTree};
use crate::associate::Association;
use crate::hypothesis::{Hypothesis, Observations, TrackHypotheses};
use crate::lifecycle::Lifecycle;
use crate::measurement::BistaticModel;
use crate::multi::{ScanOutcome, ScanStep, ScanTracker};
use crate::state::GaussianState;
use crate::track::Track;
use isac_types::TrackStatus;
use std::collections::{HashMap, HashSet};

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

/// The MHT tracker: the shared parts with the MHT's branches as its scan step.
pub type MhtTracker<const N: usize, const M: usize, O> = ScanTracker<N, M, O, MhtTracks<N>>;

impl<const N: usize, const M: usize, O: BistaticModel<N, M>> ScanStep<N, M, O> for MhtTracks<N> {
    /// One MHT scan: expand every branch, decide, prune, and fold the
    /// chosen branch into each track.
    fn associate(
        &mut self,
        life: &mut Lifecycle<N, M, O>,
        model: &O,
        obs: &Observations<M>,
        t_s: f64,
    ) -> ScanOutcome<N, M> {
        let scan = self.scan;
        let trees: Vec<TrackTree<GaussianState<N>>> = life
            .tracks
            .iter()
            .map(|t| {
                self.trees
                    .remove(&t.id)
                    .unwrap_or_else(|| TrackTree::root(t.state.clone(), scan))
            })
            .collect();
        let hyps = branch_hypotheses(life, &trees, model, obs, t_s);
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
        let decision = self.config.decide(&trees, expansions, scan);
        life.counts.mht_branch_limited += decision.counts.branch_limited_tracks;
        life.counts.mht_search_limited += decision.counts.search_limited_clusters;
        let mut out = ScanOutcome {
            hyps: Vec::with_capacity(trees.len()),
            used: vec![false; obs.len()],
            explained: vec![0.0; obs.len()],
        };
        for (i, tree) in trees.iter().enumerate() {
            let payloads = decision.survivors[i]
                .iter()
                .map(|&k| {
                    let e = &decision.children[i][k];
                    child_state(life, &hyps[i], tree, e, model, obs)
                })
                .collect();
            let mut next = self.config.rebuild(tree, &decision, i, payloads);
            let chosen = decision.children[i][decision.chosen[i]];
            let th = &hyps[i][chosen.parent];
            life.tracks[i].state = tree.branches[chosen.parent].payload.clone();
            fold_chosen(life, i, th, chosen.tag, model, obs, t_s);
            let slot = decision.survivors[i]
                .iter()
                .position(|&k| k == decision.chosen[i])
                .expect("the chosen child survives its own pruning");
            next.branches[slot].payload = life.tracks[i].state.clone();
            mark_detections(&decision, i, &mut out.used, &mut out.explained);
            out.hyps.push(th.clone());
            self.trees.insert(life.tracks[i].id, next);
        }
        let inexact = decision.counts.search_limited_tracks + decision.counts.conflicted_tracks;
        life.counts.inexact_associations += inexact;
        self.scan += 1;
        out
    }

    /// Deleted tracks' branches go with them.
    fn retain(&mut self, live: &[Track<N>]) {
        let live: HashSet<u64> = live.iter().map(|t| t.id).collect();
        self.trees.retain(|id, _| live.contains(id));
    }
}

/// Hypotheses of every branch of every track, each predicted from the
/// branch's own state, with the unresolved-target model and incumbent
/// priority applied.
fn branch_hypotheses<const N: usize, const M: usize, O: BistaticModel<N, M>>(
    life: &mut Lifecycle<N, M, O>,
    trees: &[TrackTree<GaussianState<N>>],
    model: &O,
    obs: &Observations<M>,
    t_s: f64,
) -> Vec<Vec<TrackHypotheses<N, M>>> {
    let mut hyps: Vec<Vec<TrackHypotheses<N, M>>> = Vec::with_capacity(trees.len());
    for (track, tree) in life.tracks.iter_mut().zip(trees) {
        let own = track.state.clone();
        let per_branch = tree
            .branches
            .iter()
            .map(|b| {
                track.state = b.payload.clone();
                life.hypothesiser.hypothesise(track, model, obs, t_s)
            })
            .collect();
        track.state = own;
        hyps.push(per_branch);
    }
    if let Some(u) = &life.unresolved {
        // Each track's resolution from its own best (first) branch and
        // the others' first branches, folded into all its branches.
        let firsts: Vec<TrackHypotheses<N, M>> =
            hyps.iter().filter_map(|b| b.first().cloned()).collect();
        if firsts.len() == hyps.len() {
            let resolved = u.resolved_probabilities(&life.tracks, &firsts, obs);
            for (per_branch, p) in hyps.iter_mut().zip(resolved) {
                for th in per_branch.iter_mut() {
                    u.fold(th, p);
                }
            }
        }
    }
    if life.management.incumbent_priority {
        yield_all_branches(&life.tracks, &mut hyps, obs.len());
    }
    hyps
}

/// Incumbent priority over every branch: a tentative track's branches
/// drop detections any branch of a confirmed track gates.
fn yield_all_branches<const N: usize, const M: usize>(
    tracks: &[Track<N>],
    hyps: &mut [Vec<TrackHypotheses<N, M>>],
    detections: usize,
) {
    let mut claimed = vec![false; detections];
    for (t, per_branch) in tracks.iter().zip(hyps.iter()) {
        if t.status == TrackStatus::Confirmed {
            for th in per_branch {
                for j in th.hypotheses.iter().filter_map(|h| h.detection()) {
                    claimed[j] = true;
                }
            }
        }
    }
    for (t, per_branch) in tracks.iter().zip(hyps.iter_mut()) {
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
fn child_state<const N: usize, const M: usize, O: BistaticModel<N, M>>(
    life: &Lifecycle<N, M, O>,
    hyps: &[TrackHypotheses<N, M>],
    tree: &TrackTree<GaussianState<N>>,
    e: &Expansion,
    model: &O,
    obs: &Observations<M>,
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
    let mut post = life.updater.update(&th.prediction, mp, residual, model);
    if let Some(direction) = life.management.altitude_floor {
        let resolved = obs.array_widths.is_some();
        crate::initiator::floor_altitude(model, &mut post, direction, resolved);
    }
    post
}

/// Track `i` (already holding the chosen parent's state) takes the chosen
/// child: the same fold every associator uses, with all weight on
/// hypothesis `tag` of the parent's hypotheses `th`.
fn fold_chosen<const N: usize, const M: usize, O: BistaticModel<N, M>>(
    life: &mut Lifecycle<N, M, O>,
    i: usize,
    th: &TrackHypotheses<N, M>,
    tag: usize,
    model: &O,
    obs: &Observations<M>,
    t_s: f64,
) {
    let mut weights = vec![0.0; th.hypotheses.len()];
    weights[tag] = 1.0;
    let a = Association {
        weights,
        exact: true,
    };
    life.fold(i, th, &a, model, obs, t_s);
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

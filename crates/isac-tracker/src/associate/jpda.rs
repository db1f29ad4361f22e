//! Joint probabilistic data association over clusters of tracks that share
//! gated detections. Within a cluster every feasible joint event (each
//! detection explains at most one track; any track may be missed) is
//! enumerated, weighted by the product of its hypotheses' weights, and the
//! marginal probability of each track-hypothesis pair is its share of the
//! total. A cluster whose event count exceeds the budget falls back to
//! per-track PDA or to loopy belief propagation ([`super::lbp`], which keeps
//! the one-to-one constraint) and is flagged inexact (counted).

use super::lbp::lbp_marginals;
use super::{normalized, Association, DataAssociator};
use crate::config::JpdaFallback;
use crate::hypothesis::TrackHypotheses;

/// JPDA with an event budget per cluster.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jpda {
    /// Maximum joint events enumerated per cluster before the fallback.
    pub max_events: usize,
    /// What a cluster over the budget uses.
    pub fallback: JpdaFallback,
}

/// Upper bound on a cluster's joint events: `prod_i (1 + gated_i)`,
/// saturating (the one-to-one constraint only removes events).
fn event_bound<const N: usize, const M: usize>(
    tracks: &[TrackHypotheses<N, M>],
    members: &[usize],
) -> usize {
    members.iter().fold(1usize, |acc, &i| {
        acc.saturating_mul(tracks[i].hypotheses.len().max(1))
    })
}

/// Union-find root with path halving.
fn root(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// Clusters of track indices linked through shared gated detections.
pub(crate) fn clusters<const N: usize, const M: usize>(
    tracks: &[TrackHypotheses<N, M>],
    detections: usize,
) -> Vec<Vec<usize>> {
    let mut parent: Vec<usize> = (0..tracks.len()).collect();
    let mut owner = vec![usize::MAX; detections];
    for (i, t) in tracks.iter().enumerate() {
        for j in t.hypotheses.iter().filter_map(|h| h.detection()) {
            if owner[j] == usize::MAX {
                owner[j] = i;
            } else {
                let (a, b) = (root(&mut parent, owner[j]), root(&mut parent, i));
                parent[a] = b;
            }
        }
    }
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut slot = vec![usize::MAX; tracks.len()];
    for i in 0..tracks.len() {
        let r = root(&mut parent, i);
        if slot[r] == usize::MAX {
            slot[r] = groups.len();
            groups.push(Vec::new());
        }
        groups[slot[r]].push(i);
    }
    groups
}

struct Enumeration<'a, const N: usize, const M: usize> {
    tracks: &'a [TrackHypotheses<N, M>],
    members: &'a [usize],
    used: Vec<bool>,
    marginals: Vec<Vec<f64>>,
    choice: Vec<usize>,
    total: f64,
    events: usize,
    budget: usize,
}

impl<const N: usize, const M: usize> Enumeration<'_, N, M> {
    /// Depth-first over cluster members; false when the budget ran out.
    fn run(&mut self, depth: usize, weight: f64) -> bool {
        if depth == self.members.len() {
            self.events += 1;
            if self.events > self.budget {
                return false;
            }
            self.total += weight;
            for (k, &h) in self.choice.iter().enumerate() {
                self.marginals[k][h] += weight;
            }
            return true;
        }
        let t = &self.tracks[self.members[depth]];
        for (h, hyp) in t.hypotheses.iter().enumerate() {
            let w = hyp.weight();
            if w <= 0.0 && h != 0 {
                continue;
            }
            if let Some(j) = hyp.detection() {
                if self.used[j] {
                    continue;
                }
                self.used[j] = true;
            }
            self.choice[depth] = h;
            let ok = self.run(depth + 1, weight * w);
            if let Some(j) = hyp.detection() {
                self.used[j] = false;
            }
            if !ok {
                return false;
            }
        }
        true
    }
}

impl<const N: usize, const M: usize> DataAssociator<N, M> for Jpda {
    fn associate(&self, tracks: &[TrackHypotheses<N, M>], detections: usize) -> Vec<Association> {
        let mut out: Vec<Option<Association>> = vec![None; tracks.len()];
        for members in clusters(tracks, detections) {
            // Possibly over the budget: go straight to belief propagation
            // rather than enumerate up to the budget first, so a step costs
            // at most `max_events` events per cluster.
            let hopeless = event_bound(tracks, &members) > self.max_events;
            if hopeless && self.fallback == JpdaFallback::Lbp {
                for (a, &i) in lbp_marginals(tracks, &members).into_iter().zip(&members) {
                    out[i] = Some(a);
                }
                continue;
            }
            let mut e = Enumeration {
                tracks,
                members: &members,
                used: vec![false; detections],
                marginals: members
                    .iter()
                    .map(|&i| vec![0.0; tracks[i].hypotheses.len()])
                    .collect(),
                choice: vec![0; members.len()],
                total: 0.0,
                events: 0,
                budget: self.max_events,
            };
            let complete = e.run(0, 1.0);
            if !complete && self.fallback == JpdaFallback::Lbp {
                for (a, &i) in lbp_marginals(tracks, &members).into_iter().zip(&members) {
                    out[i] = Some(a);
                }
                continue;
            }
            for (k, &i) in members.iter().enumerate() {
                let a = if complete && e.total > 0.0 && e.total.is_finite() {
                    Association {
                        weights: normalized(&e.marginals[k]),
                        exact: true,
                    }
                } else {
                    let raw: Vec<f64> = tracks[i].hypotheses.iter().map(|h| h.weight()).collect();
                    Association {
                        weights: normalized(&raw),
                        exact: complete,
                    }
                };
                out[i] = Some(a);
            }
        }
        out.into_iter()
            .map(|a| a.expect("every track belongs to one cluster"))
            .collect()
    }
}

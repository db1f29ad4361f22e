//! Joint probabilistic data association over clusters of tracks that share
//! gated detections. Within a cluster the feasible joint events (each
//! detection explains at most one track; any track may be missed) are
//! weighted by the product of their hypotheses' weights, and the marginal
//! probability of each track-hypothesis pair is its share of the total.
//!
//! The sum over events is computed exactly on the hypothesis net of
//! Maskell's efficient hypothesis management (EHM): tracks are taken in
//! order and the events that agree on which *still relevant* detections
//! (gated by a later track) are used merge into one node, so the work is
//! the net's edges, not the events (a chain of `k` tracks sharing
//! neighbours costs `O(k)` nodes where enumeration costs `O(2^k)` events).
//! A forward and a backward pass give every marginal. A cluster whose net
//! bound `sum_k 2^{|frontier_k|} |hyps_k|` exceeds
//! the budget falls back to per-track PDA or to loopy belief propagation
//! ([`super::lbp`], which keeps the one-to-one constraint) and is flagged
//! inexact (counted).

use super::lbp::lbp_marginals;
use super::{normalized, Association, DataAssociator};
use crate::config::JpdaFallback;
use crate::hypothesis::TrackHypotheses;

/// JPDA with a work budget per cluster.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jpda {
    /// Maximum hypothesis-net edges per cluster before the fallback (an
    /// enumeration of `E` events has at least as many edges, so every
    /// cluster the former event budget admitted is still exact).
    pub max_events: usize,
    /// What a cluster over the budget uses.
    pub fallback: JpdaFallback,
}

/// Upper bound on a cluster's joint events: `prod_i (1 + gated_i)`,
/// saturating (the one-to-one constraint only removes events).
#[cfg(test)]
fn event_bound<const N: usize, const M: usize>(
    tracks: &[TrackHypotheses<N, M>],
    members: &[usize],
) -> usize {
    members.iter().fold(1usize, |acc, &i| {
        acc.saturating_mul(tracks[i].hypotheses.len().max(1))
    })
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
                let (a, b) = (
                    super::root(&mut parent, owner[j]),
                    super::root(&mut parent, i),
                );
                parent[a] = b;
            }
        }
    }
    super::groups(&mut parent)
}

/// Exact marginals by enumerating every joint event: the reference the
/// hypothesis net is tested against.
#[cfg(test)]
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

#[cfg(test)]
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
            let exact = super::ehm::net_marginals(tracks, &members, self.max_events);
            match exact {
                Some(marginals) => {
                    for (row, &i) in marginals.iter().zip(&members) {
                        out[i] = Some(Association {
                            weights: normalized(row),
                            exact: true,
                        });
                    }
                }
                None if self.fallback == JpdaFallback::Lbp => {
                    for (a, &i) in lbp_marginals(tracks, &members).into_iter().zip(&members) {
                        out[i] = Some(a);
                    }
                }
                None => {
                    for &i in &members {
                        let raw: Vec<f64> =
                            tracks[i].hypotheses.iter().map(|h| h.weight()).collect();
                        out[i] = Some(Association {
                            weights: normalized(&raw),
                            exact: false,
                        });
                    }
                }
            }
        }
        out.into_iter()
            .map(|a| a.expect("every track belongs to one cluster"))
            .collect()
    }
}

/// Exact marginals by enumeration (test reference; `None` past `budget` events).
#[cfg(test)]
pub(crate) fn enumerated_marginals<const N: usize, const M: usize>(
    tracks: &[TrackHypotheses<N, M>],
    members: &[usize],
    detections: usize,
    budget: usize,
) -> Option<Vec<Vec<f64>>> {
    if event_bound(tracks, members) > budget {
        return None;
    }
    let mut e = Enumeration {
        tracks,
        members,
        used: vec![false; detections],
        marginals: members
            .iter()
            .map(|&i| vec![0.0; tracks[i].hypotheses.len()])
            .collect(),
        choice: vec![0; members.len()],
        total: 0.0,
        events: 0,
        budget,
    };
    e.run(0, 1.0).then_some(e.marginals)
}

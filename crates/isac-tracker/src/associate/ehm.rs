//! Exact JPDA marginals on the hypothesis net of efficient hypothesis
//! management (Maskell, Briers and Wright, "Fast mutual exclusion", SPIE
//! 2004). Tracks of a cluster are layers; a node of layer `k` is the set of
//! detections used by tracks `0..k` that a track `k..` still gates (the
//! *frontier*); events that agree there merge. The forward pass sums the
//! weight reaching every node, the backward pass the weight from every node
//! to the end, and the marginal of track `k` taking hypothesis `h` is
//! `sum_node fwd(node) w_kh bwd(child)`. Exact: the same sums as
//! enumeration, in another order (tested to 1e-12 against it).

use crate::hypothesis::TrackHypotheses;
use std::collections::{BTreeMap, HashMap};

/// Detections of one cluster as bits (a cluster gating more than 128
/// distinct detections is left to the fallback).
type Key = u128;
const MAX_DETECTIONS: usize = 128;

/// Unnormalized marginals of the cluster `members` (per member, aligned
/// with its hypotheses), or `None` when the net bound or the net exceeds
/// `budget` edges.
pub(crate) fn net_marginals<const N: usize, const M: usize>(
    tracks: &[TrackHypotheses<N, M>],
    members: &[usize],
    budget: usize,
) -> Option<Vec<Vec<f64>>> {
    // Layers in order of each track's lowest gated detection (neighbours in
    // the report are neighbours in the net), ties by member order.
    let mut order: Vec<usize> = (0..members.len()).collect();
    let lowest = |k: usize| {
        tracks[members[k]]
            .hypotheses
            .iter()
            .filter_map(|h| h.detection())
            .min()
            .unwrap_or(usize::MAX)
    };
    order.sort_by_key(|&k| (lowest(k), k));
    // Local bit per detection, and each detection's last layer.
    let mut bit: HashMap<usize, usize> = HashMap::new();
    let mut last: Vec<usize> = Vec::new();
    let mut edges: Vec<Vec<(usize, Option<usize>, f64)>> = Vec::with_capacity(order.len());
    for (layer, &k) in order.iter().enumerate() {
        let mut row = Vec::new();
        for (h, hyp) in tracks[members[k]].hypotheses.iter().enumerate() {
            let w = hyp.weight();
            if w <= 0.0 && h != 0 {
                continue;
            }
            let b = match hyp.detection() {
                None => None,
                Some(j) => {
                    let next = bit.len();
                    let b = *bit.entry(j).or_insert(next);
                    if b == last.len() {
                        last.push(layer);
                    }
                    last[b] = layer;
                    Some(b)
                }
            };
            row.push((h, b, w));
        }
        edges.push(row);
    }
    if bit.len() > MAX_DETECTIONS {
        return None;
    }
    // keep[l]: bits still gated by a layer >= l.
    let layers = order.len();
    let keep: Vec<Key> = (0..=layers)
        .map(|l| {
            last.iter()
                .enumerate()
                .filter(|(_, &lb)| lb >= l)
                .fold(0, |k, (b, _)| k | (1 << b))
        })
        .collect();
    // Bound on the net's edges: a layer's nodes are subsets of its frontier
    // (bits seen before it and still gated).
    let mut seen: Key = 0;
    let mut bound: usize = 0;
    for (l, row) in edges.iter().enumerate() {
        let frontier = (seen & keep[l]).count_ones();
        let nodes = 1usize.checked_shl(frontier).unwrap_or(usize::MAX);
        bound = bound.saturating_add(nodes.saturating_mul(row.len()));
        for (_, b, _) in row {
            if let Some(b) = b {
                seen |= 1 << b;
            }
        }
    }
    if bound > budget {
        return None;
    }
    let child = |key: Key, b: Option<usize>, l: usize| -> Option<Key> {
        match b {
            None => Some(key & keep[l + 1]),
            Some(b) if key & (1 << b) != 0 => None,
            Some(b) => Some((key | (1 << b)) & keep[l + 1]),
        }
    };
    let mut fwd: Vec<BTreeMap<Key, f64>> = vec![BTreeMap::new(); layers + 1];
    fwd[0].insert(0, 1.0);
    for l in 0..layers {
        let (now, next) = fwd.split_at_mut(l + 1);
        for (&key, &f) in &now[l] {
            for &(_, b, w) in &edges[l] {
                if let Some(c) = child(key, b, l) {
                    *next[0].entry(c).or_insert(0.0) += f * w;
                }
            }
        }
    }
    let mut bwd: Vec<BTreeMap<Key, f64>> = vec![BTreeMap::new(); layers + 1];
    bwd[layers].insert(0, 1.0);
    for l in (0..layers).rev() {
        let (now, next) = bwd.split_at_mut(l + 1);
        for &key in fwd[l].keys() {
            let mut total = 0.0;
            for &(_, b, w) in &edges[l] {
                if let Some(c) = child(key, b, l) {
                    total += w * next[0].get(&c).copied().unwrap_or(0.0);
                }
            }
            now[l].insert(key, total);
        }
    }
    let mut out: Vec<Vec<f64>> = members
        .iter()
        .map(|&i| vec![0.0; tracks[i].hypotheses.len()])
        .collect();
    for (l, &k) in order.iter().enumerate() {
        for (&key, &f) in &fwd[l] {
            for &(h, b, w) in &edges[l] {
                if let Some(c) = child(key, b, l) {
                    out[k][h] += f * w * bwd[l + 1].get(&c).copied().unwrap_or(0.0);
                }
            }
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::associate::jpda::enumerated_marginals;
    use crate::hypothesis::Hypothesis;
    use crate::state::{GaussianState, Matrix, Vector};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn track(weights: &[(Option<usize>, f64)]) -> TrackHypotheses<2, 1> {
        let hypotheses: Vec<Hypothesis<1>> = weights
            .iter()
            .map(|&(d, w)| match d {
                None => Hypothesis::Missed { weight: w },
                Some(j) => Hypothesis::Detection {
                    detection: j,
                    residual: Vector::<1>::zeros(),
                    distance2: 0.0,
                    weight: w,
                },
            })
            .collect();
        TrackHypotheses {
            prediction: GaussianState::new(Vector::<2>::zeros(), Matrix::<2, 2>::identity(), 0.0),
            measurement_prediction: None,
            detection_predictions: vec![None; hypotheses.len()],
            hypotheses,
            blind: false,
            unresolved_blind: false,
            existence_prior: 1.0,
            pd_expected: None,
            visibility: 1.0,
            pd_effective: 0.0,
            modes: Vec::new(),
        }
    }

    fn share(row: &[f64]) -> Vec<f64> {
        let t: f64 = row.iter().sum();
        row.iter().map(|v| v / t).collect()
    }

    /// Random clusters (1-8 tracks, 1-9 detections, each track gating a
    /// random subset; some zero weights): the net's marginals equal
    /// enumeration's to 1e-12.
    #[test]
    fn net_equals_enumeration() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut worst = 0.0f64;
        for _ in 0..300 {
            let (nt, nd) = (rng.gen_range(1..9), rng.gen_range(1..10));
            let tracks: Vec<TrackHypotheses<2, 1>> = (0..nt)
                .map(|_| {
                    let mut w = vec![(None, rng.gen_range(0.05..1.0))];
                    for j in 0..nd {
                        if rng.gen_bool(0.4) {
                            let v = if rng.gen_bool(0.1) {
                                0.0
                            } else {
                                rng.gen_range(0.0..5.0)
                            };
                            w.push((Some(j), v));
                        }
                    }
                    track(&w)
                })
                .collect();
            let members: Vec<usize> = (0..nt).collect();
            let a = enumerated_marginals(&tracks, &members, nd, usize::MAX).unwrap();
            let b = net_marginals(&tracks, &members, usize::MAX).unwrap();
            for (x, y) in a.iter().zip(&b) {
                for (p, q) in share(x).iter().zip(share(y)) {
                    worst = worst.max((p - q).abs());
                }
            }
        }
        assert!(worst < 1e-12, "max marginal difference {worst}");
    }

    #[test]
    fn a_chain_costs_linear_edges_and_the_budget_refuses_more() {
        // Track i gates detections i and i+1: 12 tracks, 3^12 = 531441
        // events, but every frontier after the first holds one detection: 3 + 11 x 2 x 3 = 69 edges.
        let tracks: Vec<TrackHypotheses<2, 1>> = (0..12)
            .map(|i| track(&[(None, 0.5), (Some(i), 1.0), (Some(i + 1), 2.0)]))
            .collect();
        let members: Vec<usize> = (0..12).collect();
        assert!(net_marginals(&tracks, &members, 69).is_some());
        assert!(net_marginals(&tracks, &members, 68).is_none());
    }
}

//! Global nearest neighbour: one globally optimal one-to-one assignment of
//! detections to tracks, minimizing `sum -ln w` (Hungarian). Each track also
//! has a private "missed" column, so a missed detection is always an option.

use super::{Association, DataAssociator};
use crate::hypothesis::TrackHypotheses;
use isac_types::assign::min_cost;

/// Cost of a weight of zero (allowed but never preferred).
const ZERO_WEIGHT_COST: f64 = 1e6;
/// Cost of a pairing outside the gate (never chosen: the missed column is cheaper).
const FORBIDDEN_COST: f64 = 1e9;

/// GNN via the Hungarian algorithm.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Gnn;

fn cost(w: f64) -> f64 {
    if w > 0.0 {
        (-w.ln()).min(ZERO_WEIGHT_COST)
    } else {
        ZERO_WEIGHT_COST
    }
}

impl<const N: usize, const M: usize> DataAssociator<N, M> for Gnn {
    fn associate(&self, tracks: &[TrackHypotheses<N, M>], detections: usize) -> Vec<Association> {
        let n = tracks.len();
        let m = detections + n;
        let mut costs = vec![FORBIDDEN_COST; n * m];
        for (i, t) in tracks.iter().enumerate() {
            for h in &t.hypotheses {
                match h.detection() {
                    Some(j) => costs[i * m + j] = cost(h.weight()),
                    None => costs[i * m + detections + i] = cost(h.weight()),
                }
            }
        }
        // n <= m (every track has its own miss column), so every row is assigned.
        let assignment = min_cost(&costs, n, m)
            .into_iter()
            .map(|c| c.unwrap_or(detections));
        tracks
            .iter()
            .zip(assignment)
            .map(|(t, col)| {
                let mut weights = vec![0.0; t.hypotheses.len()];
                let k = t
                    .hypotheses
                    .iter()
                    .position(|h| h.detection() == Some(col))
                    .unwrap_or(0);
                weights[k] = 1.0;
                Association {
                    weights,
                    exact: true,
                }
            })
            .collect()
    }
}

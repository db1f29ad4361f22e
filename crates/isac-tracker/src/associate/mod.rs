//! The [`DataAssociator`] role: turn every track's hypotheses into
//! association weights. GNN, PDA and JPDA are interchangeable parts (the
//! MHT of [`mht`] keeps branches across scans instead, see `crate::mht`); the
//! tracker turns weights into a posterior the same way for all three
//! (a Gaussian mixture over hypotheses, reduced to one Gaussian).

mod ehm;
mod gnn;
pub(crate) mod jpda;
pub mod lbp;
pub mod mht;
mod pda;

pub use gnn::Gnn;
pub use jpda::Jpda;
pub use pda::Pda;

use crate::hypothesis::TrackHypotheses;

/// Association weights of one track, one per hypothesis in the same order
/// (`weights[0]` is the missed detection), summing to one.
#[derive(Debug, Clone, PartialEq)]
pub struct Association {
    /// Posterior probability of each hypothesis.
    pub weights: Vec<f64>,
    /// False when an approximation replaced the exact computation
    /// (JPDA over a cluster larger than its event budget).
    pub exact: bool,
}

impl Association {
    /// Probability that the track was detected this CPI.
    pub fn detection_probability(&self) -> f64 {
        1.0 - self.weights.first().copied().unwrap_or(1.0)
    }
}

/// Role: association weights for all tracks of one report.
pub trait DataAssociator<const N: usize, const M: usize>: Send + Sync {
    /// One [`Association`] per entry of `tracks`, in order. `detections` is
    /// the number of detections in the report.
    fn associate(&self, tracks: &[TrackHypotheses<N, M>], detections: usize) -> Vec<Association>;
}

/// Normalize raw weights; all-zero (no clutter, nothing gated) means missed.
pub(crate) fn normalized(raw: &[f64]) -> Vec<f64> {
    let total: f64 = raw.iter().sum();
    if total > 0.0 && total.is_finite() {
        raw.iter().map(|w| w / total).collect()
    } else {
        let mut w = vec![0.0; raw.len()];
        w[0] = 1.0;
        w
    }
}

/// Union-find root with path halving (the clustering of JPDA and the MHT).
pub(crate) fn root(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// The groups of a union-find forest over `0..parent.len()`, each in
/// increasing index order, groups ordered by their first member.
pub(crate) fn groups(parent: &mut [usize]) -> Vec<Vec<usize>> {
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut slot = vec![usize::MAX; parent.len()];
    for i in 0..parent.len() {
        let r = root(parent, i);
        if slot[r] == usize::MAX {
            slot[r] = groups.len();
            groups.push(Vec::new());
        }
        groups[slot[r]].push(i);
    }
    groups
}

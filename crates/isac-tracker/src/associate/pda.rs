//! Probabilistic data association (the paper's default): each track weighs
//! its own gated detections independently, `beta_i = w_i / sum_k w_k` with
//! the missed hypothesis among them.

use super::{normalized, Association, DataAssociator};
use crate::hypothesis::TrackHypotheses;

/// Per-track PDA.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Pda;

impl<const N: usize, const M: usize> DataAssociator<N, M> for Pda {
    fn associate(&self, tracks: &[TrackHypotheses<N, M>], _detections: usize) -> Vec<Association> {
        tracks
            .iter()
            .map(|t| {
                let raw: Vec<f64> = t.hypotheses.iter().map(|h| h.weight()).collect();
                Association {
                    weights: normalized(&raw),
                    exact: true,
                }
            })
            .collect()
    }
}

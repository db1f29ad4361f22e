//! Loopy belief propagation for the JPDA marginals (Williams and Lau,
//! "Approximate evaluation of marginal association probabilities with
//! belief propagation", IEEE T-AES 2014).
//!
//! The joint-event distribution JPDA enumerates is
//! `P(a) ~ prod_i w_{i, a_i}` over one-to-one assignments `a` (a track's
//! `a_i` is a detection or missed; no detection used twice). With the
//! likelihood ratios `psi_ij = w_ij / w_i0`, the two-sided messages are
//!
//! ```text
//! mu_ij = psi_ij / (1 + sum_{k != j} psi_ik nu_ki)     (track i -> detection j)
//! nu_ji = 1 / (1 + sum_{l != i} mu_lj)                  (detection j -> track i)
//! ```
//!
//! and the marginals `p_ij ~ psi_ij nu_ji`, `p_i0 ~ 1`. The iteration
//! converges on this graph (the paper's proof), costs `O(edges)` per sweep
//! whatever the cluster size, and keeps the one-to-one constraint PDA drops.
//! Its error against exact enumeration is measured in the tests below.

use super::Association;
use crate::hypothesis::TrackHypotheses;

/// Sweeps at most, and the message change that ends them early.
const MAX_SWEEPS: usize = 500;
const TOLERANCE: f64 = 1e-10;

/// Approximate JPDA marginals of the cluster `members` (indices into
/// `tracks`) by belief propagation. `exact` is false on every result.
pub fn lbp_marginals<const N: usize, const M: usize>(
    tracks: &[TrackHypotheses<N, M>],
    members: &[usize],
) -> Vec<Association> {
    // Edges: (member k, hypothesis index h, detection j, psi).
    let mut psi: Vec<Vec<(usize, usize, f64)>> = Vec::with_capacity(members.len());
    for &i in members {
        let t = &tracks[i];
        let w0 = t.hypotheses[0].weight();
        let mut row = Vec::new();
        for (h, hyp) in t.hypotheses.iter().enumerate().skip(1) {
            if let Some(j) = hyp.detection() {
                let w = hyp.weight();
                if w > 0.0 && w.is_finite() {
                    // A zero missed weight makes the detection certain; a
                    // large finite ratio keeps the algebra finite.
                    let r = if w0 > 0.0 { w / w0 } else { 1e300 };
                    row.push((h, j, r.min(1e300)));
                }
            }
        }
        psi.push(row);
    }
    // Messages nu (detection -> track), one per edge, and mu (track -> detection).
    let mut nu: Vec<Vec<f64>> = psi.iter().map(|r| vec![1.0; r.len()]).collect();
    let mut mu: Vec<Vec<f64>> = psi.iter().map(|r| vec![0.0; r.len()]).collect();
    let detections = psi
        .iter()
        .flat_map(|r| r.iter().map(|e| e.1 + 1))
        .max()
        .unwrap_or(0);
    let mut mu_sum = vec![0.0; detections];
    for _ in 0..MAX_SWEEPS {
        for (k, row) in psi.iter().enumerate() {
            let total: f64 = row.iter().zip(&nu[k]).map(|(e, n)| e.2 * n).sum();
            for (e, (edge, m)) in row.iter().zip(mu[k].iter_mut()).enumerate() {
                let others = total - edge.2 * nu[k][e];
                *m = edge.2 / (1.0 + others.max(0.0));
            }
        }
        mu_sum.iter_mut().for_each(|s| *s = 0.0);
        for (row, m) in psi.iter().zip(&mu) {
            for (edge, v) in row.iter().zip(m) {
                mu_sum[edge.1] += v;
            }
        }
        let mut change: f64 = 0.0;
        for (k, row) in psi.iter().enumerate() {
            for (e, edge) in row.iter().enumerate() {
                let next = 1.0 / (1.0 + (mu_sum[edge.1] - mu[k][e]).max(0.0));
                change = change.max((next - nu[k][e]).abs());
                nu[k][e] = next;
            }
        }
        if change < TOLERANCE {
            break;
        }
    }
    members
        .iter()
        .enumerate()
        .map(|(k, &i)| {
            let mut weights = vec![0.0; tracks[i].hypotheses.len()];
            weights[0] = 1.0;
            for (edge, n) in psi[k].iter().zip(&nu[k]) {
                weights[edge.0] = edge.2 * n;
            }
            let total: f64 = weights.iter().sum();
            if total.is_finite() && total > 0.0 {
                weights.iter_mut().for_each(|w| *w /= total);
            } else {
                weights.iter_mut().for_each(|w| *w = 0.0);
                weights[0] = 1.0;
            }
            Association {
                weights,
                exact: false,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::associate::{DataAssociator, Jpda};
    use crate::config::JpdaFallback;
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

    /// Random dense clusters (4-7 tracks, 4-7 detections, each track gating
    /// a random half of them): the belief-propagation marginals against
    /// exact enumeration. Measured: max |dp| 0.150, mean |dp| 0.0068 over
    /// 4104 marginals (printed); the bounds below hold that with margin.
    #[test]
    fn lbp_marginals_are_close_to_exact_jpda() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let exact = Jpda {
            max_events: usize::MAX,
            fallback: JpdaFallback::Pda,
        };
        let (mut worst, mut sum, mut n) = (0.0f64, 0.0, 0usize);
        for _ in 0..200 {
            let (nt, nd) = (rng.gen_range(4..8), rng.gen_range(4..8));
            let tracks: Vec<TrackHypotheses<2, 1>> = (0..nt)
                .map(|_| {
                    let mut w = vec![(None, rng.gen_range(0.05..1.0))];
                    for j in 0..nd {
                        if rng.gen_bool(0.5) {
                            w.push((Some(j), rng.gen_range(0.0..3.0f64).powi(2)));
                        }
                    }
                    track(&w)
                })
                .collect();
            let truth = DataAssociator::<2, 1>::associate(&exact, &tracks, nd);
            let members: Vec<usize> = (0..nt).collect();
            let approx = lbp_marginals(&tracks, &members);
            for (a, b) in truth.iter().zip(&approx) {
                assert!(a.exact && !b.exact);
                let s: f64 = b.weights.iter().sum();
                assert!((s - 1.0).abs() < 1e-9);
                for (x, y) in a.weights.iter().zip(&b.weights) {
                    worst = worst.max((x - y).abs());
                    sum += (x - y).abs();
                    n += 1;
                }
            }
        }
        println!(
            "LBP vs exact JPDA: max |dp| {worst:.4}, mean |dp| {:.5} over {n} marginals",
            sum / n as f64
        );
        assert!(worst < 0.2, "max marginal error {worst}");
        assert!(sum / (n as f64) < 0.01);
    }

    #[test]
    fn lbp_is_exact_on_a_tree() {
        // One track, two detections: no loop, BP is exact (PDA's weights).
        let t = vec![track(&[(None, 1.0), (Some(0), 2.0), (Some(1), 1.0)])];
        let a = lbp_marginals(&t, &[0]);
        for (w, e) in a[0].weights.iter().zip([0.25, 0.5, 0.25]) {
            assert!((w - e).abs() < 1e-12);
        }
        // Two tracks sharing one detection (a tree): the exact JPDA marginals.
        let t = vec![
            track(&[(None, 1.0), (Some(0), 2.0)]),
            track(&[(None, 1.0), (Some(0), 1.0)]),
        ];
        let exact = DataAssociator::<2, 1>::associate(
            &Jpda {
                max_events: 100,
                fallback: JpdaFallback::Pda,
            },
            &t,
            1,
        );
        let a = lbp_marginals(&t, &[0, 1]);
        for (x, y) in exact.iter().zip(&a) {
            for (p, q) in x.weights.iter().zip(&y.weights) {
                assert!((p - q).abs() < 1e-9, "{p} vs {q}");
            }
        }
    }
}

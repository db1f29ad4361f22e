//! Interacting multiple models (`tracker.motion = "imm"`): a
//! [`Predictor`] over a set of motion modes that share one state space (the
//! constant-velocity state; a turning mode's rate is its parameter), with a
//! continuous-time Markov chain between them. docs/tracker.md, "Motion
//! models (IMM)".
//!
//! * Prediction to `t`: the transition matrix `P(dt) = exp(G dt)` of the
//!   chain's generator `G` (mode `i` is left at rate `1 / sojourn_i`, to
//!   each other mode alike), the predicted mode probabilities
//!   `c_j = sum_i P_ij mu_i`, the mixing weights `mu_ij = P_ij mu_i / c_j`,
//!   each mode's mixed initial state (moment-matched), then its own model.
//! * Update ([`mode_update`]): the mode likelihoods relative to the combined
//!   prediction the associator weighed, `mu_j ∝ c_j Lambda_j`.

use crate::motion::{ModeSet, Predictor};
use crate::state::{reduce_mixture, GaussianState};

/// The IMM predictor: modes, their sojourn times and the birth mode
/// probabilities, in one order.
pub struct Imm<const N: usize> {
    /// Each mode's motion model.
    pub modes: Vec<Box<dyn Predictor<N>>>,
    /// Mean time in each mode, s (> 0).
    pub sojourn_s: Vec<f64>,
    /// Mode probabilities of a newborn track (sum 1).
    pub birth_probabilities: Vec<f64>,
}

impl<const N: usize> Imm<N> {
    /// Transition matrix over `dt_s`, row `i` the distribution of the mode
    /// after `dt_s` given mode `i` now: `exp(G dt)` by scaling and squaring.
    pub fn transition(&self, dt_s: f64) -> Vec<Vec<f64>> {
        transition_matrix(&self.sojourn_s, dt_s)
    }
}

/// `exp(G dt)` for the generator of a chain that leaves mode `i` at rate
/// `1 / sojourn_s[i]`, to every other mode with equal rate. One mode: `[[1]]`.
pub fn transition_matrix(sojourn_s: &[f64], dt_s: f64) -> Vec<Vec<f64>> {
    let k = sojourn_s.len();
    let mut g = vec![vec![0.0; k]; k];
    if k > 1 {
        for (i, row) in g.iter_mut().enumerate() {
            let rate = dt_s.abs() / sojourn_s[i];
            for (j, v) in row.iter_mut().enumerate() {
                *v = if i == j { -rate } else { rate / (k - 1) as f64 };
            }
        }
    }
    // Scale so the norm is below 1/2, Taylor to 16 terms, square back.
    let norm = g
        .iter()
        .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let mut squarings = 0;
    let mut scale = 1.0;
    while norm * scale > 0.5 {
        scale *= 0.5;
        squarings += 1;
    }
    let a: Vec<Vec<f64>> = g
        .iter()
        .map(|r| r.iter().map(|v| v * scale).collect())
        .collect();
    let identity = |i: usize, j: usize| if i == j { 1.0 } else { 0.0 };
    let mut out: Vec<Vec<f64>> = (0..k)
        .map(|i| (0..k).map(|j| identity(i, j)).collect())
        .collect();
    let mut term = out.clone();
    for n in 1..=16 {
        term = matmul(&term, &a)
            .into_iter()
            .map(|r| r.into_iter().map(|v| v / n as f64).collect())
            .collect();
        for (o, t) in out.iter_mut().zip(&term) {
            for (ov, tv) in o.iter_mut().zip(t) {
                *ov += tv;
            }
        }
    }
    for _ in 0..squarings {
        out = matmul(&out, &out);
    }
    out
}

fn matmul(a: &[Vec<f64>], b: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let k = b.len();
    a.iter()
        .map(|r| {
            (0..b.first().map_or(0, Vec::len))
                .map(|j| (0..k).map(|m| r[m] * b[m][j]).sum())
                .collect()
        })
        .collect()
}

impl<const N: usize> Predictor<N> for Imm<N> {
    /// A state without modes: the combined prediction of the birth modes.
    fn predict(&self, prior: &GaussianState<N>, t_s: f64) -> GaussianState<N> {
        reduce_mixture(&self.predict_modes(&self.initial_modes(prior), t_s))
    }

    fn predict_modes(&self, modes: &[(f64, GaussianState<N>)], t_s: f64) -> ModeSet<N> {
        if modes.len() != self.modes.len() {
            return Vec::new();
        }
        let dt = t_s - modes[0].1.t_s;
        let p = self.transition(dt);
        let k = modes.len();
        (0..k)
            .map(|j| {
                let c: f64 = (0..k).map(|i| p[i][j] * modes[i].0).sum();
                let mixed = if c > 0.0 {
                    let parts: Vec<(f64, GaussianState<N>)> = (0..k)
                        .map(|i| (p[i][j] * modes[i].0 / c, modes[i].1.clone()))
                        .collect();
                    reduce_mixture(&parts)
                } else {
                    modes[j].1.clone()
                };
                (c, self.modes[j].predict(&mixed, t_s.max(mixed.t_s)))
            })
            .collect()
    }

    fn initial_modes(&self, state: &GaussianState<N>) -> ModeSet<N> {
        self.birth_probabilities
            .iter()
            .map(|&w| (w, state.clone()))
            .collect()
    }
}

/// The IMM's mode update of one track: predicted mode probabilities `c_j`
/// and each mode's likelihood relative to the combined prediction's,
/// `Lambda_j = sum_k beta_k L_jk / L_k` over the association's hypotheses
/// (`beta_k` the associator's weight of hypothesis `k`, the missed one's
/// ratio 1). For one detection certainly the target's this is the textbook
/// `mu_j ∝ c_j N(z; z_j, S_j)`. A total that is not positive and finite
/// keeps the predicted probabilities.
pub fn mode_update(predicted: &[f64], likelihoods: &[f64]) -> Vec<f64> {
    let raw: Vec<f64> = predicted
        .iter()
        .zip(likelihoods)
        .map(|(c, l)| c * l)
        .collect();
    let total: f64 = raw.iter().sum();
    if total > 0.0 && total.is_finite() {
        raw.iter().map(|v| v / total).collect()
    } else {
        let t: f64 = predicted.iter().sum();
        predicted.iter().map(|c| c / t).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::ConstantVelocity;
    use crate::state::{Matrix, Vector};
    use crate::turn::CoordinatedTurn;

    #[test]
    fn equal_sojourns_give_the_closed_form_chain() {
        // K modes left at rate r, to each other at r / (K - 1):
        // P_ii = 1/K + (1 - 1/K) exp(-K r dt / (K - 1)).
        let (tau, dt) = (4.0, 0.64);
        let p = transition_matrix(&[tau; 3], dt);
        let stay = 1.0 / 3.0 + (2.0 / 3.0) * (-1.5 * dt / tau).exp();
        for (i, row) in p.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                let want = if i == j { stay } else { (1.0 - stay) / 2.0 };
                assert!((v - want).abs() < 1e-12, "{i}{j}: {v} vs {want}");
            }
        }
        // Two modes, unequal sojourns a, b: P_12 = a' / (a' + b') (1 - e^-(a'+b') dt)
        // with a' = 1/a, b' = 1/b.
        let (a, b) = (10.0, 2.0);
        let p = transition_matrix(&[a, b], 3.0);
        let s = 1.0 / a + 1.0 / b;
        let p12 = (1.0 / a) / s * (1.0 - (-s * 3.0).exp());
        assert!((p[0][1] - p12).abs() < 1e-12 && (p[0][0] + p[0][1] - 1.0).abs() < 1e-12);
        assert_eq!(transition_matrix(&[5.0], 1.0), vec![vec![1.0]]);
    }

    #[test]
    fn mode_probabilities_after_a_known_likelihood_ratio() {
        // Priors 0.8 / 0.2, likelihoods 1 : 3: posteriors 0.8 / 1.4, 0.6 / 1.4.
        let mu = mode_update(&[0.8, 0.2], &[1.0, 3.0]);
        assert!((mu[0] - 0.8 / 1.4).abs() < 1e-15 && (mu[1] - 0.6 / 1.4).abs() < 1e-15);
        // No information (all zero): the predicted probabilities.
        assert_eq!(mode_update(&[0.5, 0.5], &[0.0, 0.0]), vec![0.5, 0.5]);
    }

    fn state() -> GaussianState<6> {
        let mut p = Matrix::<6, 6>::identity() * 4.0;
        p[(0, 3)] = 0.5;
        p[(3, 0)] = 0.5;
        GaussianState::new(
            Vector::<6>::from_column_slice(&[1.0, 2.0, 50.0, 3.0, -1.0, 0.1]),
            p,
            0.0,
        )
    }

    #[test]
    fn one_mode_is_the_plain_filter() {
        let cv = ConstantVelocity {
            sigma_accel_mps2: 0.15,
        };
        let imm = Imm::<6> {
            modes: vec![Box::new(cv)],
            sojourn_s: vec![10.0],
            birth_probabilities: vec![1.0],
        };
        let s = state();
        let modes = imm.initial_modes(&s);
        let p = imm.predict_modes(&modes, 1.92);
        let plain = cv.predict(&s, 1.92);
        assert_eq!(p.len(), 1);
        assert_eq!(p[0].0, 1.0);
        assert!((p[0].1.mean - plain.mean).amax() < 1e-12);
        assert!((p[0].1.covariance - plain.covariance).amax() < 1e-12);
        assert!((imm.predict(&s, 1.92).mean - plain.mean).amax() < 1e-12);
    }

    #[test]
    fn mixing_moves_probability_and_spreads_the_prediction() {
        let omega = 20f64.to_radians();
        let imm = Imm::<6> {
            modes: vec![
                Box::new(ConstantVelocity {
                    sigma_accel_mps2: 0.15,
                }),
                Box::new(CoordinatedTurn {
                    turn_rate_rad_s: omega,
                    sigma_accel_mps2: 0.15,
                }),
            ],
            sojourn_s: vec![8.0, 8.0],
            birth_probabilities: vec![1.0, 0.0],
        };
        let s = state();
        let p = imm.predict_modes(&imm.initial_modes(&s), 0.64);
        // c = P(dt) row 0: stay e^-... of the two-mode chain.
        let stay = 0.5 + 0.5 * (-2.0 * 0.64 / 8.0f64).exp();
        assert!((p[0].0 - stay).abs() < 1e-12 && (p[1].0 - (1.0 - stay)).abs() < 1e-12);
        // All mass came from the one state: the turning mode's mixed initial
        // state is it, predicted by the turn.
        let turn = CoordinatedTurn {
            turn_rate_rad_s: omega,
            sigma_accel_mps2: 0.15,
        }
        .predict(&s, 0.64);
        assert!((p[1].1.mean - turn.mean).amax() < 1e-12);
        // The combined covariance holds the spread between the modes.
        let combined = imm.predict(&s, 0.64);
        assert!(combined.covariance[(1, 1)] > p[0].1.covariance[(1, 1)]);
    }
}

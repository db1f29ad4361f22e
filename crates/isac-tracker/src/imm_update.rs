//! The IMM's measurement step for one track ([`crate::imm`]): the
//! associator weighed the hypotheses with the combined (moment-matched)
//! prediction; each mode is updated with those weights re-weighted by its
//! own likelihood of each detection, and the mode probabilities by the
//! modes' likelihoods relative to the combined one.
//!
//! For mode `j` with prediction `x_j`, hypothesis `k` of association
//! weight `beta_k` and likelihood ratio `r_jk = N(z_k; h(x_j), S_j) /
//! N(z_k; h(x), S)` (1 for the missed hypothesis):
//! `Lambda_j = sum_k beta_k r_jk`, the mode's posterior the mixture of its
//! per-hypothesis updates with weights `beta_k r_jk`, and
//! `mu_j ∝ c_j Lambda_j`. With a single-target PDA this is exact
//! (`beta_k ∝ P(theta_k) L_k`, so `beta_k r_jk ∝ P(theta_k) L_jk`); with
//! JPDA the association marginals stand in for `P(theta_k)`.

use crate::associate::Association;
use crate::hypothesis::{Hypothesis, Observations, TrackHypotheses};
use crate::imm::mode_update;
use crate::measurement::MeasurementModel;
use crate::motion::ModeSet;
use crate::state::reduce_mixture;
use crate::updater::{MeasurementPrediction, Updater};

/// Mode-conditioned posteriors and mode probabilities of a track after
/// association `a` over `th`, whose `modes` hold the predicted modes.
/// `None` when `th` has no modes.
pub fn update_modes<const N: usize, const M: usize>(
    th: &TrackHypotheses<N, M>,
    a: &Association,
    updater: &dyn Updater<N, M>,
    model: &dyn MeasurementModel<N, M>,
    obs: &Observations<M>,
) -> Option<ModeSet<N>> {
    if th.modes.is_empty() {
        return None;
    }
    let r0 = model.noise_covariance();
    let mut likelihoods = Vec::with_capacity(th.modes.len());
    let mut posteriors = Vec::with_capacity(th.modes.len());
    for (_, pred) in &th.modes {
        let shared = updater.predict_measurement(pred, model).ok();
        let mut components = Vec::with_capacity(th.hypotheses.len());
        let mut lambda = 0.0;
        for (k, (h, &w)) in th.hypotheses.iter().zip(&a.weights).enumerate() {
            if w <= 0.0 {
                continue;
            }
            match h {
                Hypothesis::Missed { .. } => {
                    components.push((w, pred.clone()));
                    lambda += w;
                }
                Hypothesis::Detection {
                    detection,
                    distance2,
                    ..
                } => {
                    let (Some(shared), Some(combined)) = (&shared, th.prediction_for(k)) else {
                        continue;
                    };
                    let own: Option<MeasurementPrediction<N, M>> = match obs.sigmas.get(*detection)
                    {
                        Some(s) => {
                            let rj = model.noise_covariance_with(s);
                            match shared.with_measurement_noise(&r0, &rj) {
                                Ok(p) => Some(p),
                                Err(_) => continue,
                            }
                        }
                        None => None,
                    };
                    let mp = own.as_ref().unwrap_or(shared);
                    let nu = model.residual(&obs.measurements[*detection], &mp.mean);
                    let d2 = mp.distance2(&nu);
                    let log_ratio =
                        -0.5 * d2 - mp.log_normalizer + 0.5 * distance2 + combined.log_normalizer;
                    // Each mode updates with its own residual, not the
                    // combined prediction's the associator gated.
                    let ratio = log_ratio.exp();
                    if !(ratio.is_finite() && ratio > 0.0) {
                        continue;
                    }
                    components.push((w * ratio, updater.update(pred, mp, &nu, model)));
                    lambda += w * ratio;
                }
            }
        }
        likelihoods.push(lambda);
        posteriors.push(if components.is_empty() {
            pred.clone()
        } else {
            reduce_mixture(&components)
        });
    }
    let predicted: Vec<f64> = th.modes.iter().map(|(c, _)| *c).collect();
    let mu = mode_update(&predicted, &likelihoods);
    Some(mu.into_iter().zip(posteriors).collect())
}

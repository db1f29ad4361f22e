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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::{GaussianState, Matrix, Vector};
    use crate::updater::ExtendedKalmanUpdater;

    /// `z = x` (position of a 1-D constant-velocity state), `R = 1`.
    struct Position;

    impl MeasurementModel<2, 1> for Position {
        fn function(&self, x: &Vector<2>) -> Vector<1> {
            Vector::<1>::new(x[0])
        }
        fn jacobian(&self, _x: &Vector<2>) -> Matrix<1, 2> {
            Matrix::<1, 2>::new(1.0, 0.0)
        }
        fn residual(&self, z: &Vector<1>, p: &Vector<1>) -> Vector<1> {
            z - p
        }
        fn noise_covariance(&self) -> Matrix<1, 1> {
            Matrix::<1, 1>::new(1.0)
        }
    }

    #[test]
    fn one_certain_detection_gives_the_textbook_mode_posterior() {
        // Modes predicted at x = 0 and x = 2 (variance 1 each, so S = 2),
        // probabilities 0.7 / 0.3; a detection at z = 1.5 with weight 1.
        // mu_j ∝ c_j N(1.5; x_j, 2): 0.7 e^{-2.25/4} vs 0.3 e^{-0.25/4}.
        let state = |x: f64| GaussianState::new(Vector::<2>::new(x, 0.0), Matrix::identity(), 0.0);
        let modes = vec![(0.7, state(0.0)), (0.3, state(2.0))];
        let combined = reduce_mixture(&modes);
        let updater = ExtendedKalmanUpdater {
            joseph: true,
            iterations: 0,
            second_order: false,
        };
        let mp = updater.predict_measurement(&combined, &Position).unwrap();
        let z = Vector::<1>::new(1.5);
        let residual = z - mp.mean;
        let th = TrackHypotheses {
            prediction: combined,
            hypotheses: vec![
                Hypothesis::Missed { weight: 0.0 },
                Hypothesis::Detection {
                    detection: 0,
                    residual,
                    distance2: mp.distance2(&residual),
                    weight: 1.0,
                },
            ],
            measurement_prediction: Some(mp),
            blind: false,
            unresolved_blind: false,
            detection_predictions: vec![None, None],
            existence_prior: 1.0,
            pd_effective: 0.6,
            pd_expected: None,
            visibility: 1.0,
            modes,
        };
        let obs = Observations {
            measurements: vec![z],
            snr_db: vec![20.0],
            elevation_rad: vec![0.0],
            ..Observations::default()
        };
        let a = Association {
            weights: vec![0.0, 1.0],
            exact: true,
        };
        let out = update_modes(&th, &a, &updater, &Position, &obs).unwrap();
        let (l0, l1) = (0.7 * (-2.25f64 / 4.0).exp(), 0.3 * (-0.25f64 / 4.0).exp());
        assert!((out[0].0 - l0 / (l0 + l1)).abs() < 1e-12, "{}", out[0].0);
        assert!((out[1].0 - l1 / (l0 + l1)).abs() < 1e-12);
        // Each mode's own Kalman update: gain 1/2, so x = x_j + (z - x_j)/2.
        assert!((out[0].1.mean[0] - 0.75).abs() < 1e-12);
        assert!((out[1].1.mean[0] - 1.75).abs() < 1e-12);
        assert!((out[0].1.covariance[(0, 0)] - 0.5).abs() < 1e-12);
    }
}

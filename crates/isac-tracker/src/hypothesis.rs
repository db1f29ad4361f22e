//! The [`Hypothesiser`] role: for one track, predict to the report time and
//! enumerate every association hypothesis inside the Mahalanobis gate, with
//! the missed detection always present as the first hypothesis.
//!
//! Each hypothesis carries an unnormalized weight that every associator
//! shares: missed `lambda (1 - P_D P_G)`, detection
//! `P_D N(nu; 0, S) f_snr`, where `f_snr = exp(-(snr - snr_track)^2 / (2 s^2))`
//! is the echo-strength fingerprint. PDA normalizes them per track, JPDA
//! multiplies them over joint events, GNN minimizes `-ln w`.

use crate::measurement::MeasurementModel;
use crate::motion::Predictor;
use crate::state::{GaussianState, Vector};
use crate::track::Track;
use crate::updater::{MeasurementPrediction, Updater};
use std::sync::Arc;

/// The measurements of one report in the tracker's convention.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Observations<const M: usize> {
    /// Measurement vectors (total range, rate, angles in rad).
    pub measurements: Vec<Vector<M>>,
    /// Cell SNR of each detection, dB.
    pub snr_db: Vec<f64>,
    /// Measured elevation of each detection, rad (used by the altitude gate
    /// and the birth escape even in 2-D, where it is not filtered).
    pub elevation_rad: Vec<f64>,
}

impl<const M: usize> Observations<M> {
    /// Number of detections.
    pub fn len(&self) -> usize {
        self.measurements.len()
    }

    /// True when the report carries no detections.
    pub fn is_empty(&self) -> bool {
        self.measurements.is_empty()
    }
}

/// One way a track can explain (or not) the current report.
#[derive(Debug, Clone, PartialEq)]
pub enum Hypothesis<const M: usize> {
    /// The track's target was not detected.
    Missed {
        /// `lambda (1 - P_D P_G)`.
        weight: f64,
    },
    /// Detection `detection` is the track's target.
    Detection {
        /// Index into the report's detections.
        detection: usize,
        /// Wrapped residual `z - h(x_pred)`.
        residual: Vector<M>,
        /// Squared Mahalanobis distance.
        distance2: f64,
        /// `P_D N(nu; 0, S) f_snr`.
        weight: f64,
    },
}

impl<const M: usize> Hypothesis<M> {
    /// Unnormalized weight.
    pub fn weight(&self) -> f64 {
        match self {
            Hypothesis::Missed { weight } | Hypothesis::Detection { weight, .. } => *weight,
        }
    }

    /// Detection index, `None` for the missed hypothesis.
    pub fn detection(&self) -> Option<usize> {
        match self {
            Hypothesis::Missed { .. } => None,
            Hypothesis::Detection { detection, .. } => Some(*detection),
        }
    }
}

/// All hypotheses of one track for one report.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackHypotheses<const N: usize, const M: usize> {
    /// The track's state predicted to the report time.
    pub prediction: GaussianState<N>,
    /// Its predicted measurement, `None` when `S` was not positive definite
    /// (the track then has only the missed hypothesis).
    pub measurement_prediction: Option<MeasurementPrediction<N, M>>,
    /// `hypotheses[0]` is always [`Hypothesis::Missed`].
    pub hypotheses: Vec<Hypothesis<M>>,
}

/// Role: enumerate a track's hypotheses for one report.
pub trait Hypothesiser<const N: usize, const M: usize>: Send + Sync {
    /// Hypotheses of `track` for `observations` at `t_s` under `model`.
    fn hypothesise(
        &self,
        track: &Track<N>,
        model: &dyn MeasurementModel<N, M>,
        observations: &Observations<M>,
        t_s: f64,
    ) -> TrackHypotheses<N, M>;
}

/// Gating on the squared Mahalanobis distance `d^2 < gate`, weights as in the
/// module docs.
pub struct DistanceHypothesiser<const N: usize, const M: usize> {
    /// Motion model used for the prediction.
    pub predictor: Arc<dyn Predictor<N>>,
    /// Updater used for the measurement prediction.
    pub updater: Arc<dyn Updater<N, M>>,
    /// Gate on `d^2`.
    pub gate: f64,
    /// Detection probability `P_D`.
    pub pd: f64,
    /// Clutter density `lambda` per unit measurement volume.
    pub clutter_density: f64,
    /// Gate probability `P_G = P(chi2_M < gate)`.
    pub gate_probability: f64,
    /// Fingerprint SNR sigma, dB (`None` = fingerprint off).
    pub fingerprint_sigma_db: Option<f64>,
}

impl<const N: usize, const M: usize> Hypothesiser<N, M> for DistanceHypothesiser<N, M> {
    fn hypothesise(
        &self,
        track: &Track<N>,
        model: &dyn MeasurementModel<N, M>,
        observations: &Observations<M>,
        t_s: f64,
    ) -> TrackHypotheses<N, M> {
        let prediction = self.predictor.predict(&track.state, t_s);
        let missed = self.clutter_density * (1.0 - self.pd * self.gate_probability);
        let mut hypotheses = vec![Hypothesis::Missed { weight: missed }];
        let mp = self.updater.predict_measurement(&prediction, model).ok();
        if let Some(mp) = &mp {
            for (j, z) in observations.measurements.iter().enumerate() {
                let residual = model.residual(z, &mp.mean);
                let distance2 = mp.distance2(&residual);
                if distance2.is_nan() || distance2 >= self.gate {
                    continue;
                }
                let mut weight = self.pd * (-0.5 * distance2 - mp.log_normalizer).exp();
                if let Some(s) = self.fingerprint_sigma_db {
                    let d = observations.snr_db[j] - track.snr_db;
                    weight *= (-0.5 * (d / s).powi(2)).exp();
                }
                hypotheses.push(Hypothesis::Detection {
                    detection: j,
                    residual,
                    distance2,
                    weight,
                });
            }
        }
        TrackHypotheses {
            prediction,
            measurement_prediction: mp,
            hypotheses,
        }
    }
}

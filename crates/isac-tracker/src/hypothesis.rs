//! The [`Hypothesiser`] role: for one track, predict to the report time and
//! enumerate every association hypothesis inside the Mahalanobis gate, with
//! the missed detection always present as the first hypothesis.
//!
//! Each hypothesis carries an unnormalized weight that every associator
//! shares: missed `lambda (1 - P_D P_G)`, detection
//! `P_D N(nu; 0, S) f_snr`, where `f_snr = exp(-(snr - snr_track)^2 / (2 s^2))`
//! is the echo-strength fingerprint. PDA normalizes them per track, JPDA
//! multiplies them over joint events, GNN minimizes `-ln w`.
//!
//! With a [`DopplerNotch`] the detection probability of a track is
//! `P_D P(|v| >= w)`, where `v` is the target's true range rate, because the
//! detector blanks the Doppler bins `|v| < w` and its own Doppler error is far
//! below `w` (median |dv| 0.003 m/s on the emulated chain). With the state's
//! predicted range rate `v ~ N(v_pred, sigma^2)`, `sigma^2 = (H P H^T)_vv`:
//! * missed: `lambda (1 - P_D P_G P_out)`, `P_out = 1 - P(|v| < w)`;
//! * detection: `P_D P_out(z) N(nu; 0, S) f_snr`, with `P_out(z)` taken over
//!   `v` given the detection (`v_pred + c S^-1 nu`, variance
//!   `sigma^2 - c S^-1 c^T`, `c` the range-rate row of `H P H^T`).
//!
//! A converged track predicted inside the notch therefore has `P_D,eff ~ 0`
//! (no pull onto clutter) while a detection that moves its range rate out of
//! the notch (the target leaving it, or a young track with a wrong velocity)
//! keeps its weight. `blind` (the deletion excuse) is the hard test
//! `|v_pred| < w + k sigma`.

use crate::measurement::{MeasurementModel, Sigmas, RANGE_RATE_ROW};
use crate::motion::{ModeSet, Predictor};
use crate::state::{reduce_mixture, GaussianState, Vector};
use crate::track::Track;
use crate::updater::{MeasurementPrediction, Updater};
use isac_types::special::normal_cdf;
use isac_types::{PdCurve, PdCurvePoint};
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
    /// The detector's zero-Doppler notch half-width for this report, m/s
    /// (`DetectionReport::operating`); when set it replaces the half-width of
    /// the hypothesiser's [`DopplerNotch`].
    pub notch_halfwidth_mps: Option<f64>,
    /// The report's range bin and range-rate bin, `(m, m/s)`
    /// (`DetectionReport::operating`), which scale the unresolved-target
    /// window ([`crate::unresolved`]); `None` = no such model this report.
    pub bins: Option<(f64, f64)>,
    /// The detector's NMS half-window in (range, range-rate) bins as the
    /// report states it (`DetectorOperatingData::nms`); when set it replaces
    /// the configured window of [`crate::unresolved`].
    pub nms_window_bins: Option<(f64, f64)>,
    /// The report's resolution in range and range rate, `(m, m/s)`
    /// (`DetectionReport::operating`): the unit of the main-lobe reach in
    /// [`crate::unresolved`]; `None` = no reach.
    pub resolution: Option<(f64, f64)>,
    /// The array's Rayleigh widths in sine space, `(azimuth, elevation)` =
    /// `lambda / (columns d)`, `lambda / (rows d)`, when the report's
    /// detections were resolved by the array (they carry `resolution`);
    /// `None` for a one-detection-per-peak report ([`crate::unresolved`]).
    pub array_widths: Option<(f64, f64)>,
    /// Per-detection sigmas (the sensor noise model), aligned with
    /// `measurements`; empty = the model's constant `R` for every detection.
    pub sigmas: Vec<Sigmas>,
    /// The detector's excess-range gate `[min, max]`, m (`None` = unknown).
    pub range_gate_m: Option<[f64; 2]>,
    /// The report's unambiguous range-rate interval `lambda / T_SRS`, m/s
    /// (`DetectorOperatingData::range_rate_interval_mps`; `None` = range
    /// rate not folded): the notch repeats at every multiple of it.
    pub range_rate_interval_mps: Option<f64>,
    /// Per-detection hover flags (`Detection::hover`), aligned with
    /// `measurements`; empty = none. A hover detection was found inside the
    /// zero-Doppler notch, so the notch's miss factor does not apply to it.
    pub hover: Vec<bool>,
    /// Per-detection fold the detector resolved (`Detection::unfolded` with
    /// a resolved margin, staggered periodicity), aligned with
    /// `measurements`; empty = none stated.
    pub resolved_folds: Vec<Option<i32>>,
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
        /// `P_D,eff N(nu; 0, S) f_snr`.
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
    /// The predicted range rate lies in the detector's Doppler blind zone
    /// (always false without a [`DopplerNotch`]).
    pub blind: bool,
    /// Of `blind`: the unresolved model's part (more likely merged with a
    /// stronger track than not), which excuses a tentative track's miss
    /// too; the notch's excuses only a confirmed track's.
    pub unresolved_blind: bool,
    /// Per hypothesis, aligned with `hypotheses`: the measurement prediction
    /// with that detection's own noise (`None` = `measurement_prediction`).
    pub detection_predictions: Vec<Option<MeasurementPrediction<N, M>>>,
    /// Predicted existence `p_S r` the weights carry (1 without the
    /// existence model).
    pub existence_prior: f64,
    /// Effective detection probability `P_D P_G P_out` of the missed weight.
    pub pd_effective: f64,
    /// The track's own expected detection probability
    /// `P_D(snr_track) P_G P_out` (times `P_res` once the unresolved model
    /// folds in) that a miss lowers existence with instead of
    /// `pd_effective` (`confirmer.expected_pd = "curve"`; `None` = off).
    /// [`TrackHypotheses::miss_pd`] makes it 0 while `blind`.
    pub pd_expected: Option<f64>,
    /// Probability the track's target is visible to the detector this CPI:
    /// `P_out` (1 without the notch model) times `P_res` once the
    /// unresolved model folds in.
    pub visibility: f64,
    /// The IMM's mode-conditioned predictions with their predicted mode
    /// probabilities, whose mixture is `prediction` (empty for the
    /// single-model predictor).
    pub modes: ModeSet<N>,
}

impl<const N: usize, const M: usize> TrackHypotheses<N, M> {
    /// Drop the detection hypotheses whose detection is `claimed` (by a
    /// confirmed track: incumbent priority), keeping `detection_predictions`
    /// aligned with `hypotheses`.
    pub(crate) fn drop_claimed(&mut self, claimed: &[bool]) {
        let keep: Vec<bool> = self
            .hypotheses
            .iter()
            .map(|h| h.detection().is_none_or(|j| !claimed[j]))
            .collect();
        let mut k = keep.iter();
        self.hypotheses.retain(|_| *k.next().unwrap_or(&true));
        let mut k = keep.iter();
        self.detection_predictions
            .retain(|_| *k.next().unwrap_or(&true));
    }

    /// The measurement prediction hypothesis `k` was weighed with.
    pub fn prediction_for(&self, k: usize) -> Option<&MeasurementPrediction<N, M>> {
        match self.detection_predictions.get(k) {
            Some(Some(mp)) => Some(mp),
            _ => self.measurement_prediction.as_ref(),
        }
    }

    /// Posterior existence after an association whose missed weight is
    /// `beta_missed` (JIPDA): `beta_0 r(1 - P_D')/(1 - r P_D') + (1 - beta_0)`,
    /// `r` the predicted existence. The notch-aware `P_D'` enters here: a
    /// track predicted in the blind zone keeps its existence through a miss.
    pub fn posterior_existence(&self, beta_missed: f64) -> f64 {
        self.posterior_existence_given(beta_missed, self.blind)
    }

    /// [`TrackHypotheses::posterior_existence`] with the miss judged
    /// `blind` or not (the blind-coast cap may end a blind excuse).
    pub fn posterior_existence_given(&self, beta_missed: f64, blind: bool) -> f64 {
        let r = self.existence_prior;
        let pd = self.miss_pd_given(blind);
        let missed = r * (1.0 - pd) / (1.0 - r * pd).max(1e-300);
        (beta_missed * missed + (1.0 - beta_missed)).clamp(0.0, 1.0)
    }
}

impl<const N: usize, const M: usize> TrackHypotheses<N, M> {
    /// The detection probability a miss is weighed with in the existence
    /// update: `pd_expected`, 0 while the track is blind (the notch or an
    /// unresolved neighbour: no detection was due), else `pd_effective`.
    pub fn miss_pd(&self) -> f64 {
        self.miss_pd_given(self.blind)
    }

    /// [`TrackHypotheses::miss_pd`] with the miss judged `blind` or not.
    pub fn miss_pd_given(&self, blind: bool) -> f64 {
        match self.pd_expected {
            Some(_) if blind => 0.0,
            Some(p) => p.clamp(0.0, 1.0),
            None => self.pd_effective.clamp(0.0, 1.0),
        }
    }

    /// True when this CPI's miss is one the detector should not have had:
    /// the expected detection probability ([`TrackHypotheses::miss_pd`]
    /// under `expected_pd`) is at least 1/2. Always false without
    /// `pd_expected`.
    pub fn detection_expected(&self) -> bool {
        self.detection_expected_given(self.blind)
    }

    /// [`TrackHypotheses::detection_expected`] with the miss judged `blind`
    /// or not.
    pub fn detection_expected_given(&self, blind: bool) -> bool {
        self.pd_expected.is_some() && self.miss_pd_given(blind) >= 0.5
    }
}

/// The detector's Pd(S/N) curve as `isac characterize` measured it on the
/// paper profile (`crates/isac-eval/data/characterization-paper.json`:
/// median cell S/N of the matched detections, dB, and the fraction of
/// observable CPIs detected, 10 seeds per RCS). The tracker's
/// echo-strength estimate is a running average of the same detected cell
/// S/N, so it reads the curve directly; it is flat past the ends. A test
/// holds it equal to `isac_eval::detector::default_pd_curve`.
pub fn paper_pd_curve() -> PdCurve {
    PdCurve::new(
        [
            (9.564593855027391, 0.7607843137254902),
            (18.42579780915019, 0.9313725490196079),
            (28.32422088684242, 0.9490196078431372),
            (38.159495395362455, 0.9509803921568627),
            (47.71583575785478, 0.9509803921568627),
        ]
        .into_iter()
        .map(|(snr_db, pd)| PdCurvePoint { snr_db, pd })
        .collect(),
    )
}

/// The highest detection probability of `curve` (1 for an empty curve): the
/// ceiling of a learned detection rate.
pub fn pd_ceiling(curve: &PdCurve) -> f64 {
    curve
        .points
        .iter()
        .map(|p| p.pd)
        .fold(None, |m: Option<f64>, p| Some(m.map_or(p, |m| m.max(p))))
        .unwrap_or(1.0)
}

/// A track's expected detection probability before the notch and the
/// resolution: the curve at its echo-strength estimate `snr_db` times the
/// gate probability (the curve's own value when the estimate is not finite).
pub fn expected_pd(curve: &PdCurve, snr_db: f64, gate_probability: f64) -> f64 {
    let pd = curve
        .pd_at(snr_db)
        .or_else(|| curve.points.first().map(|p| p.pd))
        .unwrap_or(0.0);
    pd * gate_probability
}

/// The detector's zero-Doppler notch as the tracker models it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DopplerNotch {
    /// Notch half-width, m/s: the detector's, replaced per report by
    /// [`Observations::notch_halfwidth_mps`] when that is set.
    pub halfwidth_mps: f64,
    /// Margin in predicted range-rate sigmas.
    pub margin_sigmas: f64,
}

impl DopplerNotch {
    /// True when a predicted range rate `rate_mps` with predicted sigma
    /// `sigma_mps` (state uncertainty only) falls in the blind zone
    /// `|rate| < halfwidth + margin x sigma`.
    pub fn blind(&self, rate_mps: f64, sigma_mps: f64) -> bool {
        rate_mps.abs() < self.halfwidth_mps + self.margin_sigmas * sigma_mps.max(0.0)
    }

    /// `P(|v| < halfwidth)` for `v ~ N(rate_mps, sigma_mps^2)`; a step at
    /// zero sigma.
    pub fn probability_inside(&self, rate_mps: f64, sigma_mps: f64) -> f64 {
        let w = self.halfwidth_mps;
        if sigma_mps.is_nan() || sigma_mps <= 1e-12 {
            return if rate_mps.abs() < w { 1.0 } else { 0.0 };
        }
        let p = normal_cdf((w - rate_mps) / sigma_mps) - normal_cdf((-w - rate_mps) / sigma_mps);
        p.clamp(0.0, 1.0)
    }
}

/// The notch seen from one measurement prediction: predicted range rate,
/// its state-only variance and its cross covariance with the measurement.
struct NotchView<const M: usize> {
    rate_mps: f64,
    var: f64,
    /// `c S^-1`, the regression of the range rate on the innovation.
    regression: nalgebra::SMatrix<f64, 1, M>,
    /// `c S^-1 c^T`.
    explained: f64,
}

impl<const M: usize> NotchView<M> {
    /// The view of `mp`; with an unambiguous interval `I` the predicted rate
    /// is folded into `[-I/2, I/2)` (the notch at the nearest multiple of
    /// `I`; unchanged, bit for bit, inside the interval).
    fn new<const N: usize>(mp: &MeasurementPrediction<N, M>, interval_mps: Option<f64>) -> Self {
        let k = RANGE_RATE_ROW;
        let c = (mp.covariance - mp.noise).row(k).into_owned();
        let regression = c * mp.inverse;
        let rate = mp.mean[k];
        NotchView {
            rate_mps: interval_mps.map_or(rate, |i| isac_types::wrap_into_interval(rate, i)),
            var: (mp.covariance[(k, k)] - mp.noise[(k, k)]).max(0.0),
            regression,
            explained: (regression * c.transpose())[(0, 0)],
        }
    }

    fn sigma_mps(&self) -> f64 {
        self.var.sqrt()
    }

    /// `P(|v| >= w | nu)`.
    fn outside_given(&self, notch: &DopplerNotch, residual: &Vector<M>) -> f64 {
        let m = self.rate_mps + (self.regression * residual)[(0, 0)];
        let s = (self.var - self.explained).max(0.0).sqrt();
        1.0 - notch.probability_inside(m, s)
    }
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
    /// Doppler blind zone (`None` = the paper's constant `P_D`).
    pub notch: Option<DopplerNotch>,
    /// Existence model: survival probability per CPI (`None` = every track
    /// exists, the paper's weights).
    pub survival_probability: Option<f64>,
    /// Where each track's expected detection probability comes from
    /// (`confirmer.expected_pd`; `None` = off).
    pub expected_pd: Option<ExpectedPdSource>,
}

/// The source of a track's expected detection probability.
#[derive(Debug, Clone, PartialEq)]
pub enum ExpectedPdSource {
    /// The detector's Pd(S/N) curve at the track's echo-strength estimate,
    /// times the gate probability.
    Curve(PdCurve),
    /// The track's own running estimate, `Track::pd_estimate`, at most
    /// `ceiling`: the detector's characterized detection probability of its
    /// strongest targets (the curve's highest point), which counts the
    /// whole-CPI dropouts a few dozen CPIs of hits cannot show.
    Learned {
        /// Highest expected detection probability, in (0, 1].
        ceiling: f64,
    },
}

impl<const N: usize, const M: usize> Hypothesiser<N, M> for DistanceHypothesiser<N, M> {
    fn hypothesise(
        &self,
        track: &Track<N>,
        model: &dyn MeasurementModel<N, M>,
        observations: &Observations<M>,
        t_s: f64,
    ) -> TrackHypotheses<N, M> {
        let modes = self.predictor.predict_modes(&track.modes, t_s);
        let prediction = if modes.is_empty() {
            self.predictor.predict(&track.state, t_s)
        } else {
            reduce_mixture(&modes)
        };
        let mp = self.updater.predict_measurement(&prediction, model).ok();
        let notch = self.notch.map(|n| DopplerNotch {
            halfwidth_mps: observations.notch_halfwidth_mps.unwrap_or(n.halfwidth_mps),
            ..n
        });
        let view = match (&notch, &mp) {
            (Some(n), Some(mp)) => {
                Some((n, NotchView::new(mp, observations.range_rate_interval_mps)))
            }
            _ => None,
        };
        let (blind, p_out) = match &view {
            Some((n, v)) => (
                n.blind(v.rate_mps, v.sigma_mps()),
                1.0 - n.probability_inside(v.rate_mps, v.sigma_mps()),
            ),
            None => (false, 1.0),
        };
        // Survival over the time since the track was last judged: none for
        // another pair's report at the same time (sequential update).
        let existence_prior = match self.survival_probability {
            Some(ps) if t_s > track.scanned_t_s => ps * track.existence,
            Some(_) => track.existence,
            None => 1.0,
        };
        let pd_effective = self.pd * self.gate_probability * p_out;
        let pd_expected = self.expected_pd.as_ref().map(|e| {
            p_out
                * match e {
                    ExpectedPdSource::Curve(c) => {
                        expected_pd(c, track.snr_db, self.gate_probability)
                    }
                    ExpectedPdSource::Learned { ceiling } => track.pd_estimate.min(*ceiling),
                }
        });
        let missed = self.clutter_density * (1.0 - existence_prior * pd_effective);
        let mut hypotheses = vec![Hypothesis::Missed { weight: missed }];
        let mut detection_predictions = vec![None];
        let r0 = model.noise_covariance();
        if let Some(shared) = &mp {
            for (j, z) in observations.measurements.iter().enumerate() {
                let own = match observations.sigmas.get(j) {
                    Some(sj) => {
                        let rj = model.noise_covariance_with(sj);
                        // d^2 >= nu_i^2 / S_ii for every component i: reject
                        // far detections before factoring their own S.
                        let nu = model.residual(z, &shared.mean);
                        let far = (0..M).any(|i| {
                            let sii = shared.covariance[(i, i)] - r0[(i, i)] + rj[(i, i)];
                            nu[i] * nu[i] >= self.gate * sii
                        });
                        if far {
                            continue;
                        }
                        match shared.with_measurement_noise(&r0, &rj) {
                            Ok(p) => Some(p),
                            Err(_) => continue,
                        }
                    }
                    None => None,
                };
                let mp = own.as_ref().unwrap_or(shared);
                let residual = model.residual(z, &mp.mean);
                let distance2 = mp.distance2(&residual);
                if distance2.is_nan() || distance2 >= self.gate {
                    continue;
                }
                let hover = observations.hover.get(j).copied().unwrap_or(false);
                let pd_eff = match &notch {
                    Some(_) if hover => self.pd,
                    Some(n) => {
                        self.pd
                            * NotchView::new(mp, observations.range_rate_interval_mps)
                                .outside_given(n, &residual)
                    }
                    None => self.pd,
                };
                let mut weight =
                    existence_prior * pd_eff * (-0.5 * distance2 - mp.log_normalizer).exp();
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
                detection_predictions.push(own);
            }
        }
        TrackHypotheses {
            prediction,
            measurement_prediction: mp,
            hypotheses,
            blind,
            unresolved_blind: false,
            detection_predictions,
            existence_prior,
            pd_effective,
            pd_expected,
            visibility: p_out,
            modes,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::Matrix;

    /// Hypotheses of one track with predicted existence `r`, only the
    /// missed hypothesis, `pd_effective` 0.6 and the given expected P_D.
    fn missed_only(r: f64, pd_expected: Option<f64>, blind: bool) -> TrackHypotheses<4, 2> {
        TrackHypotheses {
            prediction: GaussianState::new(Vector::<4>::zeros(), Matrix::<4, 4>::identity(), 0.0),
            measurement_prediction: None,
            hypotheses: vec![Hypothesis::Missed { weight: 1e-4 }],
            blind,
            unresolved_blind: false,
            detection_predictions: vec![None],
            existence_prior: r,
            pd_effective: 0.6,
            pd_expected,
            visibility: 1.0,
            modes: Vec::new(),
        }
    }

    #[test]
    fn a_miss_with_expected_pd_zero_keeps_the_existence() {
        // Expected P_D 0: r (1 - 0) / (1 - 0) = r.
        assert_eq!(
            missed_only(0.9, Some(0.0), false).posterior_existence(1.0),
            0.9
        );
        // Blind (notch or unresolved): 0 whatever the estimate.
        let blind = missed_only(0.9, Some(0.95), true);
        assert_eq!(blind.miss_pd(), 0.0);
        assert_eq!(blind.posterior_existence(1.0), 0.9);
        assert!(!blind.detection_expected());
        // Off: the hypothesis weights' 0.6, 0.9 x 0.4 / 0.46 = 0.782609.
        let off = missed_only(0.9, None, true);
        assert!((off.posterior_existence(1.0) - 0.36 / 0.46).abs() < 1e-12);
        assert!(!off.detection_expected());
    }

    #[test]
    fn misses_at_expected_pd_point_nine_fall_as_the_closed_form() {
        // Without survival loss the odds r / (1 - r) fall by (1 - P_D) per
        // miss: from r = 0.99 (odds 99) at P_D = 0.9 they are 9.9, 0.99,
        // 0.099 after 1, 2, 3 misses: r = 9.9/10.9, 0.99/1.99, 0.099/1.099.
        let want = [
            0.908_256_880_733_945,
            0.497_487_437_185_929,
            0.090_081_892_629_663,
        ];
        let mut r = 0.99;
        for (k, w) in want.iter().enumerate() {
            let th = missed_only(r, Some(0.9), false);
            assert!(th.detection_expected());
            r = th.posterior_existence(1.0);
            assert!((r - w).abs() < 1e-12, "miss {}: {r} vs {w}", k + 1);
            let odds = 99.0 * 0.1f64.powi(k as i32 + 1);
            assert!((r - odds / (1.0 + odds)).abs() < 1e-12);
        }
        // A hit (beta_0 = 0) restores it to 1.
        assert_eq!(
            missed_only(r, Some(0.9), false).posterior_existence(0.0),
            1.0
        );
    }

    #[test]
    fn expected_pd_reads_the_curve_at_the_echo_strength() {
        let c = paper_pd_curve();
        // At a measured point, times the gate probability.
        assert!(
            (expected_pd(&c, 18.42579780915019, 0.5) - 0.931_372_549_019_607_9 / 2.0).abs() < 1e-12
        );
        // Flat below the first point and past the last.
        assert!((expected_pd(&c, 0.0, 1.0) - 0.760_784_313_725_490_2).abs() < 1e-12);
        assert!((expected_pd(&c, 60.0, 1.0) - 0.950_980_392_156_862_7).abs() < 1e-12);
        // Halfway between 9.56 and 18.43 dB: (0.7608 + 0.9314) / 2.
        let mid = (9.564593855027391 + 18.42579780915019) / 2.0;
        let want = (0.760_784_313_725_490_2 + 0.931_372_549_019_607_9) / 2.0;
        assert!((expected_pd(&c, mid, 1.0) - want).abs() < 1e-12);
        // A non-finite estimate reads the first point.
        assert!((expected_pd(&c, f64::NAN, 1.0) - 0.760_784_313_725_490_2).abs() < 1e-12);
    }
}

//! The [`Initiator`] role: birth of tentative tracks from detections no track
//! explains, by inverting the measurement (position on the bistatic
//! ellipsoid along the measured direction).
//!
//! Two vetoes keep one target from minting a second identifier:
//! * **birth inhibition**: no birth from a detection within `k x gate`
//!   (squared Mahalanobis distance `d^2 < k gate`) of a live track;
//! * **ground-plane veto**: no birth whose inverted position lies within
//!   `ground_veto_m` horizontally of a live track.
//!
//! Both are blind to altitude. The optional **elevation escape** lets a
//! detection whose measured elevation differs from the incumbent's predicted
//! elevation by more than a separation angle ignore that incumbent's vetoes.
//! Births of the same CPI inhibit one another the same way, strongest first.

use crate::config::AltitudeFloorDirection;
use crate::hypothesis::{Observations, TrackHypotheses};
use crate::measurement::BistaticModel;
use crate::state::{GaussianState, Vector};
use crate::updater::{MeasurementPrediction, Updater};
use std::sync::Arc;

/// A new track's initial state and the detection it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Birth<const N: usize> {
    /// Initial state at the report time.
    pub state: GaussianState<N>,
    /// Index of the detection in the report.
    pub detection: usize,
    /// Initial existence probability (1 without the existence model).
    pub existence: f64,
}

/// Existence-weighted birth: a detection's birth existence is
/// `birth_existence x (1 - sum_i beta_ij)`, the prior times the probability
/// that no live track explains it (its association marginals).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExistenceBirth {
    /// Prior existence of a birth from a detection nothing explains.
    pub birth_existence: f64,
    /// No birth below this weighted existence.
    pub min_existence: f64,
}

/// Role: births for one report.
pub trait Initiator<const N: usize, const M: usize, O: BistaticModel<N, M>>: Send + Sync {
    /// Births from the detections of `observations` not marked `used` by the
    /// associator (or, with the existence model, weighted by `explained`, the
    /// sum of each detection's association weights over the live tracks),
    /// given the live tracks' hypotheses of this report.
    fn initiate(
        &self,
        model: &O,
        observations: &Observations<M>,
        used: &[bool],
        explained: &[f64],
        live: &[TrackHypotheses<N, M>],
        t_s: f64,
    ) -> Vec<Birth<N>>;
}

/// Measurement inversion with birth inhibition, ground veto and elevation escape.
pub struct InhibitingInitiator<const N: usize, const M: usize> {
    /// Updater (for the newborns' measurement predictions).
    pub updater: Arc<dyn Updater<N, M>>,
    /// Association gate on `d^2`.
    pub gate: f64,
    /// Inhibition multiple `k` of the gate.
    pub inhibition_gates: f64,
    /// Ground-plane veto radius, m (0 = off).
    pub ground_veto_m: f64,
    /// Elevation escape separation, rad (`None` = off).
    pub escape_separation_rad: Option<f64>,
    /// Sigma of the velocity components the range rate does not fix, m/s.
    pub velocity_sigma_mps: f64,
    /// Floor the newborn's altitude variance at one elevation look, in this
    /// direction (`None` = off).
    pub altitude_floor: Option<AltitudeFloorDirection>,
    /// Existence-weighted birth (`None` = every unused detection may be born).
    pub existence: Option<ExistenceBirth>,
    /// Inhibition multiple of the gate around a birth of the same CPI (the
    /// paper: `inhibition_gates`; the existence model has no inhibition of
    /// live tracks but keeps one target's detections of one CPI to one birth).
    pub newborn_gates: f64,
}

struct Incumbent<const N: usize, const M: usize> {
    gates: f64,
    x: f64,
    y: f64,
    elevation_rad: Option<f64>,
    prediction: Option<MeasurementPrediction<N, M>>,
}

impl<const N: usize, const M: usize> InhibitingInitiator<N, M> {
    fn vetoed<O: BistaticModel<N, M>>(
        &self,
        model: &O,
        z: &Vector<M>,
        measured_el: f64,
        birth_xy: (f64, f64),
        incumbents: &[Incumbent<N, M>],
    ) -> bool {
        incumbents.iter().any(|inc| {
            if let (Some(sep), Some(el)) = (self.escape_separation_rad, inc.elevation_rad) {
                if (measured_el - el).abs() > sep {
                    return false;
                }
            }
            let near_in_measurement = inc.gates > 0.0
                && inc.prediction.as_ref().is_some_and(|mp| {
                    mp.distance2(&model.residual(z, &mp.mean)) < inc.gates * self.gate
                });
            let near_on_ground = self.ground_veto_m > 0.0
                && (birth_xy.0 - inc.x).hypot(birth_xy.1 - inc.y) < self.ground_veto_m;
            near_in_measurement || near_on_ground
        })
    }
}

/// The altitude variance floor of `model` at `s` in `direction`, for a
/// report whose detections the array resolved or not (`array_resolved`,
/// which `auto` reads); nothing where the model has no altitude or the
/// state names no direction.
pub(crate) fn floor_altitude<const N: usize, const M: usize, O: BistaticModel<N, M>>(
    model: &O,
    s: &mut GaussianState<N>,
    direction: AltitudeFloorDirection,
    array_resolved: bool,
) {
    if direction.along_elevation(array_resolved) {
        if let Some((dir, var_m2)) = model.elevation_look(&s.mean) {
            apply_direction_floor(s, dir, var_m2);
        }
    } else if let Some(f) = model.altitude_variance_floor_m2(&s.mean) {
        apply_altitude_floor(s, f);
    }
}

/// Raise the position variance along the unit vector `dir` (ENU, state
/// indices 0-2) to `floor_m2` by adding `(floor - d^T P d) d d^T`: PSD is
/// kept and the variance of every direction orthogonal to `dir` is unchanged.
pub fn apply_direction_floor<const N: usize>(
    s: &mut GaussianState<N>,
    dir: [f64; 3],
    floor_m2: f64,
) {
    if N < 3 || !floor_m2.is_finite() {
        return;
    }
    let mut v = 0.0;
    for i in 0..3 {
        for k in 0..3 {
            v += dir[i] * s.covariance[(i, k)] * dir[k];
        }
    }
    if v.is_nan() || v >= floor_m2 {
        return;
    }
    let add = floor_m2 - v;
    for i in 0..3 {
        for k in 0..3 {
            s.covariance[(i, k)] += add * dir[i] * dir[k];
        }
    }
}

/// Raise the altitude (index 2) variance to `floor_m2`, scaling its row and
/// column so correlations are kept and the matrix stays PSD.
pub fn apply_altitude_floor<const N: usize>(s: &mut GaussianState<N>, floor_m2: f64) {
    let pzz = s.covariance[(2, 2)];
    if pzz.is_nan() || pzz >= floor_m2 || !floor_m2.is_finite() {
        return;
    }
    let k = if pzz > 0.0 {
        (floor_m2 / pzz).sqrt()
    } else {
        0.0
    };
    if k == 0.0 {
        for i in 0..N {
            s.covariance[(2, i)] = 0.0;
            s.covariance[(i, 2)] = 0.0;
        }
        s.covariance[(2, 2)] = floor_m2;
        return;
    }
    for i in 0..N {
        s.covariance[(2, i)] *= k;
        s.covariance[(i, 2)] *= k;
    }
}

impl<const N: usize, const M: usize, O: BistaticModel<N, M>> Initiator<N, M, O>
    for InhibitingInitiator<N, M>
{
    fn initiate(
        &self,
        model: &O,
        observations: &Observations<M>,
        used: &[bool],
        explained: &[f64],
        live: &[TrackHypotheses<N, M>],
        t_s: f64,
    ) -> Vec<Birth<N>> {
        let mut incumbents: Vec<Incumbent<N, M>> = live
            .iter()
            .map(|th| {
                let p = model.position(&th.prediction.mean);
                Incumbent {
                    gates: self.inhibition_gates,
                    x: p.x,
                    y: p.y,
                    elevation_rad: model.elevation_rad(&th.prediction.mean),
                    prediction: th.measurement_prediction.clone(),
                }
            })
            .collect();
        let existence = |j: usize| match &self.existence {
            None => (!used[j]).then_some(1.0),
            Some(e) => {
                let unexplained = (1.0 - explained.get(j).copied().unwrap_or(0.0)).max(0.0);
                let r = e.birth_existence * unexplained;
                (r >= e.min_existence && r > 0.0).then_some(r)
            }
        };
        let mut order: Vec<(usize, f64)> = (0..observations.len())
            .filter_map(|j| existence(j).map(|r| (j, r)))
            .collect();
        order.sort_by(|&(a, _), &(b, _)| observations.snr_db[b].total_cmp(&observations.snr_db[a]));
        let mut births = Vec::new();
        for (j, r) in order {
            let z = &observations.measurements[j];
            let own;
            let born_model = match observations.sigmas.get(j) {
                Some(s) => {
                    own = model.with_sigmas(*s);
                    &own
                }
                None => model,
            };
            let Some((mean, cov)) = born_model.invert(z, self.velocity_sigma_mps) else {
                continue;
            };
            let p = model.position(&mean);
            if self.vetoed(
                model,
                z,
                observations.elevation_rad[j],
                (p.x, p.y),
                &incumbents,
            ) {
                continue;
            }
            let mut state = GaussianState::new(mean, cov, t_s);
            if let Some(direction) = self.altitude_floor {
                floor_altitude(
                    model,
                    &mut state,
                    direction,
                    observations.array_widths.is_some(),
                );
            }
            incumbents.push(Incumbent {
                gates: self.newborn_gates,
                x: p.x,
                y: p.y,
                elevation_rad: model.elevation_rad(&state.mean),
                prediction: self.updater.predict_measurement(&state, born_model).ok(),
            });
            births.push(Birth {
                state,
                detection: j,
                existence: r,
            });
        }
        births
    }
}

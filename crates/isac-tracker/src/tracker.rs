//! [`Tracker`]: the push API. Built once from a [`TrackerConfig`], fed one
//! [`DetectionReport`] per CPI (live or recorded alike), it publishes
//! [`TrackRecord`]s. The report carries its own bistatic geometry, so the
//! tracker knows nothing of the scene. Behind it is the
//! [`MultiTargetTracker`] the configuration composes: a [`ScanTracker`]
//! whose scan step is the configured single-scan associator or the MHT.

use crate::associate::mht::MhtConfig;
use crate::associate::{DataAssociator, Gnn, Jpda, Pda};
use crate::config::{
    AssociationConfig, ConfirmerConfig, ExpectedPd, NoiseConfig, TrackerConfig, TrackerMode,
    UpdaterKind,
};
use crate::confirmer::{Confirmer, Existence, MOfN};
use crate::cubature::CubatureKalmanUpdater;
use crate::deleter::{CoastLimits, MissDeleter};
use crate::error::TrackerError;
use crate::hypothesis::{
    paper_pd_curve, pd_ceiling, DistanceHypothesiser, DopplerNotch, ExpectedPdSource,
};
use crate::imm::Imm;
use crate::imm_config::MotionKind;
use crate::initiator::{ExistenceBirth, InhibitingInitiator};
use crate::lifecycle::{Lifecycle, ReportReader};
use crate::measurement::{Bistatic2d, Bistatic3d, BistaticModel};
use crate::mht::MhtTracks;
use crate::motion::{ConstantVelocity, Predictor};
use crate::multi::{
    Management, MultiTargetTracker, ScanTracker, SingleScan, StepCounts, TrackerStats,
};
use crate::noise::SensorNoise;
use crate::turn::CoordinatedTurn;
use crate::unresolved::UnresolvedModel;
use crate::updater::{ExtendedKalmanUpdater, Updater};
use isac_types::special::chi2_cdf;
use isac_types::{DetectionReport, TrackRecord};
use std::sync::Arc;

/// The multi-target tracker behind the push API.
pub struct Tracker {
    config: TrackerConfig,
    engine: Box<dyn MultiTargetTracker>,
    last_t_s: Option<f64>,
}

/// The parts every tracker shares, from the config.
#[cfg(test)]
pub(crate) fn lifecycle<const N: usize, const M: usize, O: BistaticModel<N, M> + 'static>(
    cfg: &TrackerConfig,
    escape_allowed: bool,
) -> Lifecycle<N, M, O>
where
    ExtendedKalmanUpdater: crate::updater::Updater<N, M>,
{
    lifecycle_with(cfg, escape_allowed, predictor::<N>(cfg))
}

/// [`lifecycle`] with the motion model given.
fn lifecycle_with<const N: usize, const M: usize, O: BistaticModel<N, M> + 'static>(
    cfg: &TrackerConfig,
    escape_allowed: bool,
    predictor: Arc<dyn Predictor<N>>,
) -> Lifecycle<N, M, O>
where
    ExtendedKalmanUpdater: crate::updater::Updater<N, M>,
{
    let updater: Arc<dyn Updater<N, M>> = match cfg.updater {
        UpdaterKind::Ekf => Arc::new(ExtendedKalmanUpdater {
            joseph: cfg.joseph,
            iterations: cfg.iterated_updates,
            second_order: cfg.second_order_update,
        }),
        UpdaterKind::Cubature => Arc::new(CubatureKalmanUpdater),
    };
    let existence = cfg.confirmer.existence().copied();
    let confirmer: Box<dyn Confirmer<N>> = match cfg.confirmer {
        ConfirmerConfig::MOfN(c) => Box::new(MOfN { m: c.m, n: c.n }),
        // No rule reads the hit history under the existence model.
        ConfirmerConfig::Existence(e) => Box::new(Existence {
            confirm_existence: e.confirm_existence,
            window_cpis: 1,
        }),
    };
    // The half-width is the detector's, taken from each report (see
    // `ReportReader::observations`); 0 until the first report arrives.
    let notch = cfg.notch_aware.then_some(DopplerNotch {
        halfwidth_mps: 0.0,
        margin_sigmas: cfg.notch_margin_sigmas,
    });
    Lifecycle {
        reader: ReportReader {
            config: cfg.clone(),
            noise: match &cfg.noise {
                NoiseConfig::Sensor(s) => Some(SensorNoise::from_settings(s)),
                NoiseConfig::Constant(_) => None,
            },
        },
        predictor: predictor.clone(),
        updater: updater.clone(),
        hypothesiser: Box::new(DistanceHypothesiser {
            predictor,
            updater: updater.clone(),
            gate: cfg.gate,
            pd: cfg.pd,
            clutter_density: cfg.clutter_density,
            gate_probability: chi2_cdf(M, cfg.gate),
            fingerprint_sigma_db: cfg.snr_fingerprint.then_some(cfg.snr_fingerprint_sigma_db),
            notch,
            survival_probability: existence.map(|e| e.survival_probability),
            expected_pd: existence.and_then(|e| match e.expected_pd {
                ExpectedPd::Off => None,
                ExpectedPd::Curve => Some(ExpectedPdSource::Curve(paper_pd_curve())),
                ExpectedPd::Learned => Some(ExpectedPdSource::Learned {
                    ceiling: pd_ceiling(&paper_pd_curve()),
                }),
            }),
        }),
        unresolved: cfg.unresolved_aware.then_some(UnresolvedModel {
            range_bins: cfg.unresolved_range_bins,
            range_rate_bins: cfg.unresolved_range_rate_bins,
            mainlobe_reach: cfg.unresolved_mainlobe_reach,
            array_window: cfg.unresolved_array,
            clutter_density: cfg.clutter_density,
        }),
        initiator: Box::new(InhibitingInitiator {
            updater,
            gate: cfg.gate,
            inhibition_gates: cfg.birth_inhibition_gates,
            ground_veto_m: cfg.ground_veto_m,
            escape_separation_rad: (escape_allowed && cfg.elevation_birth_escape)
                .then_some(cfg.elevation_birth_separation_deg.to_radians()),
            velocity_sigma_mps: cfg.birth_velocity_sigma_mps,
            altitude_floor: cfg.altitude_floor(),
            existence: existence.map(|e| ExistenceBirth {
                birth_existence: e.birth_existence,
                min_existence: e.birth_min_existence,
            }),
            newborn_gates: if existence.is_some() {
                1.0
            } else {
                cfg.birth_inhibition_gates
            },
        }),
        confirmer,
        deleter: Box::new(MissDeleter {
            delete_after_misses: cfg.delete_after_misses,
            coast: CoastLimits {
                bridge_max_s: cfg.coast_bridging.then_some(cfg.coast_bridge_max_s),
                blind_coast_max_s: cfg.notch_aware.then_some(cfg.blind_coast_max_s),
            },
            duplicate_distance2: cfg.duplicate_distance2,
            existence_delete: existence.map(|e| e.delete_existence),
            expected_misses_delete: existence
                .map(|e| e.delete_after_expected_misses)
                .filter(|k| *k > 0),
        }),
        management: Management {
            snr_alpha: cfg.snr_average_weight,
            altitude_floor: cfg.altitude_floor(),
            altitude_gate_rad: cfg
                .altitude_gate
                .then_some(cfg.altitude_gate_sigmas * cfg.sigma_elevation_deg.to_radians()),
            incumbent_priority: cfg.incumbent_priority,
            pd_learning_weight: existence
                .filter(|e| e.expected_pd == ExpectedPd::Learned)
                .map(|e| e.expected_pd_weight),
            fold_hypotheses: cfg.fold_hypotheses,
            fold_max_range_rate_mps: cfg.fold_max_range_rate_mps,
        },
        birth_pd: existence
            .filter(|e| e.expected_pd == ExpectedPd::Learned)
            .map(|_| paper_pd_curve()),
        volume: cfg.volume,
        publish_existence: existence.map_or(0.0, |e| e.publish_existence),
        last_geometry: None,
        tracks: Vec::new(),
        last_id: 0,
        counts: StepCounts::default(),
        report_stats: TrackerStats::default(),
        last_model: None,
    }
}

/// The motion model the configuration names: constant velocity, or the
/// IMM of constant velocity and the left and right coordinated turns.
fn predictor<const N: usize>(cfg: &TrackerConfig) -> Arc<dyn Predictor<N>> {
    let cv = ConstantVelocity {
        sigma_accel_mps2: cfg.sigma_accel_mps2,
    };
    match cfg.motion {
        MotionKind::Cv => Arc::new(cv),
        MotionKind::Imm => {
            let s = &cfg.imm;
            let turn = |sign: f64| CoordinatedTurn {
                turn_rate_rad_s: sign * s.turn_rate_deg_s.to_radians(),
                sigma_accel_mps2: s.turn_sigma_accel_mps2,
            };
            Arc::new(Imm::<N> {
                modes: vec![Box::new(cv), Box::new(turn(1.0)), Box::new(turn(-1.0))],
                sojourn_s: vec![s.cv_sojourn_s, s.turn_sojourn_s, s.turn_sojourn_s],
                birth_probabilities: s.birth_probabilities(),
            })
        }
    }
}

/// The tracker the association names: the shared parts with the
/// single-scan step and its associator, or with the MHT's branches.
fn compose<const N: usize, const M: usize, O: BistaticModel<N, M> + Send + 'static>(
    cfg: &TrackerConfig,
    escape_allowed: bool,
) -> Box<dyn MultiTargetTracker>
where
    ExtendedKalmanUpdater: crate::updater::Updater<N, M>,
{
    compose_with::<N, M, O>(cfg, escape_allowed, predictor::<N>(cfg))
}

/// [`compose`] with the motion model given.
fn compose_with<const N: usize, const M: usize, O: BistaticModel<N, M> + Send + 'static>(
    cfg: &TrackerConfig,
    escape_allowed: bool,
    predictor: Arc<dyn Predictor<N>>,
) -> Box<dyn MultiTargetTracker>
where
    ExtendedKalmanUpdater: crate::updater::Updater<N, M>,
{
    let life = lifecycle_with::<N, M, O>(cfg, escape_allowed, predictor);
    let associator: Box<dyn DataAssociator<N, M>> = match cfg.association {
        AssociationConfig::Gnn(_) => Box::new(Gnn),
        AssociationConfig::Jpda(j) => Box::new(Jpda {
            max_events: j.max_events,
            fallback: j.fallback,
        }),
        AssociationConfig::Pda(_) => Box::new(Pda),
        AssociationConfig::Mht(m) => {
            let step = MhtTracks::new(MhtConfig {
                scans: m.scans,
                max_branches: m.max_branches,
                max_search_nodes: m.max_search_nodes,
            });
            return Box::new(ScanTracker { life, step });
        }
    };
    Box::new(ScanTracker {
        life,
        step: SingleScan { associator },
    })
}

impl Tracker {
    /// Build the tracker described by `cfg` (the association kind picks the
    /// tracker and its associator).
    ///
    /// # Errors
    /// [`TrackerError::Config`] naming the first unusable field.
    pub fn new(cfg: &TrackerConfig) -> Result<Tracker, TrackerError> {
        cfg.validate().map_err(|e| TrackerError::Config {
            field: e.key,
            message: e.message,
        })?;
        let engine = match cfg.mode {
            TrackerMode::ThreeD => compose::<6, 4, Bistatic3d>(cfg, true),
            TrackerMode::TwoD => compose::<4, 3, Bistatic2d>(cfg, false),
        };
        Ok(Tracker {
            config: cfg.clone(),
            engine,
            last_t_s: None,
        })
    }

    /// The configuration in force (for the run manifest).
    pub fn config(&self) -> &TrackerConfig {
        &self.config
    }

    /// Counters so far.
    pub fn stats(&self) -> TrackerStats {
        self.engine.stats()
    }

    /// Number of live tracks (tentative and confirmed).
    pub fn live_tracks(&self) -> usize {
        self.engine.live_tracks()
    }

    fn advance_clock(&mut self, t_s: f64) -> Result<(), TrackerError> {
        if !t_s.is_finite() {
            return Err(TrackerError::NonFiniteTime { t_s });
        }
        if let Some(last) = self.last_t_s {
            if t_s < last {
                return Err(TrackerError::TimeWentBackwards { t_s, last_s: last });
            }
        }
        self.last_t_s = Some(t_s);
        Ok(())
    }

    /// Process one CPI's report at sensor time `t_s` and publish every live
    /// track (tentative and confirmed; `coasted` when it had no hit this CPI).
    ///
    /// # Errors
    /// A non-finite `t_s`, or one earlier than the previous step.
    pub fn step(
        &mut self,
        t_s: f64,
        report: &DetectionReport,
    ) -> Result<Vec<TrackRecord>, TrackerError> {
        self.advance_clock(t_s)?;
        let records = self.engine.step(t_s, report);
        tracing::debug!(
            t_s,
            cpi = report.cpi,
            pair = report.pair,
            detections = report.detections.len(),
            live = records.len(),
            confirmed = records
                .iter()
                .filter(|r| r.status == isac_types::TrackStatus::Confirmed)
                .count(),
            "tracker step"
        );
        Ok(records)
    }

    /// Time-driven coast-bridging at `t_s` (between reports, e.g. on a wall
    /// clock): the predictions of confirmed tracks whose last hit is within
    /// `coast_bridge_max_s`, flagged coasted. Reads the filters, never
    /// advances them. Empty when coast-bridging is off.
    ///
    /// # Errors
    /// A non-finite `t_s`, or one earlier than the previous step.
    pub fn step_time(&mut self, t_s: f64) -> Result<Vec<TrackRecord>, TrackerError> {
        self.advance_clock(t_s)?;
        Ok(self.engine.publish_bridged(t_s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::{generate, paper_three_uav, SynthConfig};

    /// The IMM with the constant-velocity mode alone publishes what the
    /// plain filter does, to 1e-12, through JPDA, births, misses and the
    /// notch on three synthetic transits with clutter.
    #[test]
    fn imm_with_one_mode_is_the_plain_filter() {
        let cfg = TrackerConfig {
            motion: MotionKind::Cv,
            ..TrackerConfig::default()
        };
        let cv = ConstantVelocity {
            sigma_accel_mps2: cfg.sigma_accel_mps2,
        };
        let one = Arc::new(Imm::<6> {
            modes: vec![Box::new(cv)],
            sojourn_s: vec![cfg.imm.cv_sojourn_s],
            birth_probabilities: vec![1.0],
        });
        let data = generate(&SynthConfig::paper(0.8, 2.0, 3), &paper_three_uav());
        let mut plain = compose::<6, 4, Bistatic3d>(&cfg, true);
        let mut imm = compose_with::<6, 4, Bistatic3d>(&cfg, true, one);
        let mut compared = 0;
        for (t, r) in data.times_s.iter().zip(&data.reports) {
            let (a, b) = (plain.step(*t, r), imm.step(*t, r));
            assert_eq!(a.len(), b.len(), "t = {t}");
            for (x, y) in a.iter().zip(&b) {
                assert_eq!((x.id, x.status, x.coasted), (y.id, y.status, y.coasted));
                for i in 0..6 {
                    assert!((x.state[i] - y.state[i]).abs() < 1e-12, "t = {t}");
                    for j in 0..6 {
                        let d = (x.covariance[i][j] - y.covariance[i][j]).abs();
                        assert!(d < 1e-12 * x.covariance[i][j].abs().max(1.0), "t = {t}");
                    }
                }
                compared += 1;
            }
        }
        assert!(compared > 100, "{compared} records compared");
    }

    /// Sequential update of several bistatic pairs: a second report at the
    /// time the track was last judged predicts over dt = 0 (the posterior
    /// itself, through the IMM too) and applies no survival; a later one
    /// applies it once.
    #[test]
    fn a_second_pair_at_the_same_time_predicts_nothing_and_survives_whole() {
        use crate::state::{GaussianState, Matrix, Vector};
        use crate::track::Track;
        let cfg = TrackerConfig::default();
        let ps = cfg
            .confirmer
            .existence()
            .expect("existence")
            .survival_probability;
        assert!(ps < 1.0);
        let life = lifecycle::<6, 4, Bistatic3d>(&cfg, true);
        let model = Bistatic3d::new(crate::synth::paper_geometry(), &cfg);
        let mut mean = Vector::<6>::zeros();
        mean[0] = 20.0;
        mean[1] = -30.0;
        mean[2] = 50.0;
        mean[4] = 2.0;
        let state = GaussianState {
            mean,
            covariance: Matrix::<6, 6>::identity(),
            t_s: 1.0,
        };
        let mut t = Track::born(1, state.clone(), 20.0, 0.5);
        t.modes = life.predictor.initial_modes(&t.state);
        assert_eq!(t.modes.len(), 3, "the default preset's IMM");
        t.existence = 0.8;
        let obs = crate::hypothesis::Observations::<4>::default();
        let same = life.hypothesiser.hypothesise(&t, &model, &obs, 1.0);
        assert_eq!(same.existence_prior, 0.8);
        for i in 0..6 {
            assert!((same.prediction.mean[i] - state.mean[i]).abs() < 1e-12);
            for j in 0..6 {
                let d = same.prediction.covariance[(i, j)] - state.covariance[(i, j)];
                assert!(d.abs() < 1e-12, "({i}, {j}): {d}");
            }
        }
        let later = life.hypothesiser.hypothesise(&t, &model, &obs, 1.64);
        assert!((later.existence_prior - ps * 0.8).abs() < 1e-15);
        assert!(later.prediction.covariance[(0, 0)] > 1.0);
    }

    #[test]
    fn imm_with_mht_is_refused_naming_the_field() {
        let cfg = TrackerConfig {
            motion: MotionKind::Imm,
            association: AssociationConfig::Mht(Default::default()),
            ..TrackerConfig::default()
        };
        match Tracker::new(&cfg) {
            Err(TrackerError::Config { field, .. }) => assert_eq!(field, "motion"),
            _ => panic!("IMM with MHT must be refused"),
        }
    }
}

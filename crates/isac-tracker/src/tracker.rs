//! [`Tracker`]: the push API. Built once from a [`TrackerConfig`], fed one
//! [`DetectionReport`] per CPI (live or recorded alike), it publishes
//! [`TrackRecord`]s. The report carries its own bistatic geometry, so the
//! tracker knows nothing of the scene.

use crate::associate::mht::MhtConfig;
use crate::associate::{DataAssociator, Gnn, Jpda, Pda};
use crate::config::{
    AssociationKind, BirthModel, NoiseModel, TrackerConfig, TrackerMode, UpdaterKind,
};
use crate::cubature::CubatureKalmanUpdater;
use crate::deleter::MissDeleter;
use crate::error::TrackerError;
use crate::hypothesis::{DistanceHypothesiser, DopplerNotch, Observations};
use crate::initiator::{ExistenceBirth, InhibitingInitiator};
use crate::measurement::{Bistatic2d, Bistatic3d, BistaticModel, Sigmas};
use crate::mht::MhtTracks;
use crate::motion::ConstantVelocity;
use crate::multi::{Management, MultiTargetTracker, StepCounts};
use crate::noise::SensorNoise;
use crate::unresolved::UnresolvedModel;
use crate::updater::{ExtendedKalmanUpdater, Updater};
use isac_types::special::chi2_cdf;
use isac_types::{DetectionReport, TrackRecord};
use serde::Serialize;
use std::sync::Arc;

/// Run counters, for the manifest and the summary.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct TrackerStats {
    /// Reports processed.
    pub reports: u64,
    /// Detections received.
    pub detections: u64,
    /// Detections dropped for a non-finite field.
    pub detections_dropped: u64,
    /// Track counters.
    pub tracks: StepCounts,
}

enum Engine {
    ThreeD(
        Box<MultiTargetTracker<6, 4, Bistatic3d>>,
        Option<Bistatic3d>,
    ),
    TwoD(
        Box<MultiTargetTracker<4, 3, Bistatic2d>>,
        Option<Bistatic2d>,
    ),
}

/// The multi-target tracker behind the push API.
pub struct Tracker {
    config: TrackerConfig,
    engine: Engine,
    last_t_s: Option<f64>,
    stats: TrackerStats,
}

fn compose<const N: usize, const M: usize, O: BistaticModel<N, M> + 'static>(
    cfg: &TrackerConfig,
    escape_allowed: bool,
) -> MultiTargetTracker<N, M, O>
where
    ExtendedKalmanUpdater: crate::updater::Updater<N, M>,
{
    let predictor = Arc::new(ConstantVelocity {
        sigma_accel_mps2: cfg.sigma_accel_mps2,
    });
    let updater: Arc<dyn Updater<N, M>> = match cfg.updater {
        UpdaterKind::Ekf => Arc::new(ExtendedKalmanUpdater {
            joseph: cfg.joseph,
            iterations: cfg.iterated_updates,
            second_order: cfg.second_order_update,
        }),
        UpdaterKind::Cubature => Arc::new(CubatureKalmanUpdater),
    };
    let associator: Box<dyn DataAssociator<N, M>> = match cfg.association {
        AssociationKind::Gnn => Box::new(Gnn),
        AssociationKind::Jpda => Box::new(Jpda {
            max_events: cfg.jpda_max_events,
            fallback: cfg.jpda_fallback,
        }),
        AssociationKind::Pda => Box::new(Pda),
        // Not consulted: the MHT below replaces it.
        AssociationKind::Mht => Box::new(Gnn),
    };
    let mht = (cfg.association == AssociationKind::Mht).then(|| {
        MhtTracks::new(MhtConfig {
            scans: cfg.mht_scans,
            max_branches: cfg.mht_max_branches,
            max_search_nodes: cfg.mht_max_search_nodes,
        })
    });
    let bridge = cfg.coast_bridging.then_some(cfg.coast_bridge_max_s);
    let existence = cfg.birth_model == BirthModel::Existence;
    // The half-width is the detector's, taken from each report (see
    // `observations`); 0 until the first report arrives.
    let notch = cfg.notch_aware.then_some(DopplerNotch {
        halfwidth_mps: 0.0,
        margin_sigmas: cfg.notch_margin_sigmas,
    });
    let blind_cap = cfg.notch_aware.then_some(cfg.blind_coast_max_s);
    MultiTargetTracker {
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
            survival_probability: existence.then_some(cfg.survival_probability),
        }),
        associator,
        mht,
        unresolved: cfg.unresolved_aware.then_some(UnresolvedModel {
            range_bins: cfg.unresolved_range_bins,
            range_rate_bins: cfg.unresolved_range_rate_bins,
            mainlobe_reach: cfg.unresolved_mainlobe_reach,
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
            existence: existence.then_some(ExistenceBirth {
                birth_existence: cfg.birth_existence,
                min_existence: cfg.birth_min_existence,
            }),
            newborn_gates: if existence {
                1.0
            } else {
                cfg.birth_inhibition_gates
            },
        }),
        deleter: Box::new(MissDeleter {
            delete_after_misses: cfg.delete_after_misses,
            confirm_m: cfg.confirm_m,
            confirm_n: cfg.confirm_n,
            bridge_max_s: bridge,
            duplicate_distance2: cfg.duplicate_distance2,
            blind_coast_max_s: blind_cap,
            existence_delete: existence.then_some(cfg.delete_existence),
        }),
        management: Management {
            confirm_m: cfg.confirm_m,
            confirm_n: cfg.confirm_n,
            snr_alpha: cfg.snr_average_weight,
            altitude_floor: cfg.altitude_floor(),
            altitude_gate_rad: cfg
                .altitude_gate
                .then_some(cfg.altitude_gate_sigmas * cfg.sigma_elevation_deg.to_radians()),
            bridge_max_s: bridge,
            incumbent_priority: cfg.incumbent_priority,
            blind_coast_max_s: blind_cap,
            confirm_existence: existence.then_some(cfg.confirm_existence),
        },
        tracks: Vec::new(),
        last_id: 0,
        counts: StepCounts::default(),
    }
}

/// Convert a report's detections with `model`, dropping non-finite ones.
fn observations<const N: usize, const M: usize, O: BistaticModel<N, M>>(
    model: &O,
    report: &DetectionReport,
    range_bias_m: f64,
    noise: Option<&SensorNoise>,
    stats: &mut TrackerStats,
) -> Observations<M> {
    let mut obs = Observations {
        notch_halfwidth_mps: Some(report.operating.notch_halfwidth_mps),
        bins: Some((
            report.operating.range_bin_m,
            report.operating.range_rate_bin_mps,
        )),
        resolution: Some((
            report.operating.range_resolution_m,
            report.operating.range_rate_resolution_mps,
        )),
        nms_window_bins: report
            .operating
            .nms
            .map(|n| (f64::from(n.range_bins), f64::from(n.doppler_bins))),
        ..Observations::default()
    };
    for d in &report.detections {
        stats.detections += 1;
        let finite = [
            d.excess_range_m,
            d.range_rate_mps,
            d.azimuth_deg,
            d.elevation_deg,
            d.snr_db,
        ]
        .iter()
        .all(|v| v.is_finite());
        if !finite {
            stats.detections_dropped += 1;
            continue;
        }
        let m = d.to_measurement(&report.geometry, range_bias_m);
        obs.measurements.push(model.measurement(&m));
        obs.snr_db.push(d.snr_db);
        obs.elevation_rad.push(m.elevation_rad);
        if let Some(n) = noise {
            obs.sigmas
                .push(n.sigmas(&report.operating, d.snr_db, d.azimuth_deg, d.elevation_deg));
        }
    }
    obs
}

/// The measurement model of one report: the config's constant sigmas, or
/// with the sensor noise model the detector's characterized floor (used by
/// the altitude floor and any detection without sigmas of its own).
fn report_model<const N: usize, const M: usize, O: BistaticModel<N, M>>(
    cfg: &TrackerConfig,
    noise: Option<&SensorNoise>,
    report: &DetectionReport,
) -> O {
    let model = O::new(report.geometry, cfg);
    match noise {
        Some(n) => model.with_sigmas(Sigmas::from(n.floor(&report.operating))),
        None => model,
    }
}

impl Tracker {
    /// Build the tracker described by `cfg` (the association kind picks the
    /// one swappable part).
    ///
    /// # Errors
    /// [`TrackerError::Config`] naming the first unusable field.
    pub fn new(cfg: &TrackerConfig) -> Result<Tracker, TrackerError> {
        cfg.validate().map_err(|e| TrackerError::Config {
            field: e.key,
            message: e.message,
        })?;
        let engine = match cfg.mode {
            TrackerMode::ThreeD => Engine::ThreeD(Box::new(compose(cfg, true)), None),
            TrackerMode::TwoD => Engine::TwoD(Box::new(compose(cfg, false)), None),
        };
        Ok(Tracker {
            config: cfg.clone(),
            engine,
            last_t_s: None,
            stats: TrackerStats::default(),
        })
    }

    /// The configuration in force (for the run manifest).
    pub fn config(&self) -> &TrackerConfig {
        &self.config
    }

    /// Counters so far.
    pub fn stats(&self) -> TrackerStats {
        let tracks = match &self.engine {
            Engine::ThreeD(t, _) => t.counts,
            Engine::TwoD(t, _) => t.counts,
        };
        TrackerStats {
            tracks,
            ..self.stats
        }
    }

    /// Number of live tracks (tentative and confirmed).
    pub fn live_tracks(&self) -> usize {
        match &self.engine {
            Engine::ThreeD(t, _) => t.tracks.len(),
            Engine::TwoD(t, _) => t.tracks.len(),
        }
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
        self.stats.reports += 1;
        let bias = self.config.range_bias_m;
        let noise = (self.config.noise_model == NoiseModel::Sensor)
            .then(|| SensorNoise::from_config(&self.config));
        let noise = noise.as_ref();
        let records = match &mut self.engine {
            Engine::ThreeD(t, last) => {
                let model: Bistatic3d = report_model(&self.config, noise, report);
                let obs = observations(&model, report, bias, noise, &mut self.stats);
                t.step(&model, &obs, t_s);
                *last = Some(model);
                t.publish(&model, t_s, false)
            }
            Engine::TwoD(t, last) => {
                let model: Bistatic2d = report_model(&self.config, noise, report);
                let obs = observations(&model, report, bias, noise, &mut self.stats);
                t.step(&model, &obs, t_s);
                *last = Some(model);
                t.publish(&model, t_s, false)
            }
        };
        tracing::debug!(
            t_s,
            cpi = report.cpi,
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
        Ok(match &self.engine {
            Engine::ThreeD(t, Some(m)) => t.publish(m, t_s, true),
            Engine::TwoD(t, Some(m)) => t.publish(m, t_s, true),
            _ => Vec::new(),
        })
    }
}

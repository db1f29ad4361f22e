//! Multi-target tracker for isac-uav (paper secs. xapp, association,
//! measmodel and appendix app:obs).
//!
//! The architecture follows Stone Soup: small role traits with one verb each,
//! composed into a [`MultiTargetTracker`] (the one verb: a report in, the
//! published tracks out). Its one implementation, [`ScanTracker`], holds the
//! shared parts of [`Lifecycle`] and a pluggable [`ScanStep`]:
//! [`SingleScan`] (GNN, PDA, JPDA: [`SingleScanTracker`]) or the MHT's
//! branches ([`MhtTracks`]: [`MhtTracker`]).
//!
//! | role | trait | implementation here |
//! |---|---|---|
//! | motion | [`Predictor`] | [`ConstantVelocity`] (white acceleration); [`Imm`] over it and two [`CoordinatedTurn`]s (`tracker.motion = "imm"`) |
//! | measurement | [`MeasurementModel`] | [`Bistatic3d`], [`Bistatic2d`] (own Jacobian + wrapping residual) |
//! | update | [`Updater`] | [`ExtendedKalmanUpdater`] (Joseph form optional), [`CubatureKalmanUpdater`] |
//! | noise | [`MeasurementModel::noise_covariance_with`] | constant `R`, or [`SensorNoise`] per detection |
//! | gating | [`Hypothesiser`] | [`DistanceHypothesiser`] (`d^2 < gate`, missed always enumerated) |
//! | association | [`DataAssociator`] | [`Pda`], [`Jpda`] (exact, or belief propagation past its budget), [`Gnn`]; track-oriented MHT with N-scan pruning ([`MhtTracker`]) |
//! | birth | [`Initiator`] | [`InhibitingInitiator`] (inversion, inhibition, ground veto, elevation escape; or existence-weighted) |
//! | confirmation | [`Confirmer`] | [`MOfN`], [`Existence`] (JIPDA) |
//! | death | [`Deleter`] | [`MissDeleter`] (misses, a tentative track the confirmer gives up on, coast-bridging horizon; or existence; a prediction outside the [`VolumeSettings`] surveillance volume) |
//!
//! [`preset`] holds the two named configurations (`tracker.preset`): the
//! paper's and the default.
//!
//! [`Tracker`] is the push API built from a `TrackerConfig`:
//! `step(t_s, &report)` per CPI and `step_time(t_s)` for time-driven
//! coast-bridging. [`synth`] generates deterministic synthetic detections from
//! the measurement model itself; [`bench`] times a step per association mode.
#![deny(missing_docs)]

pub mod associate;
pub mod bench;
pub mod config;
pub mod confirmer;
pub mod cubature;
pub mod deleter;
mod error;
pub mod groups;
pub mod hypothesis;
pub mod imm;
pub mod imm_config;
pub mod imm_update;
pub mod initiator;
pub mod kinds;
pub mod legacy;
pub mod lifecycle;
pub mod measurement;
pub mod mht;
pub mod motion;
pub mod multi;
pub mod noise;
pub mod preset;
pub mod state;
pub mod synth;
pub mod track;
mod tracker;
pub mod turn;
pub mod unresolved;
pub mod updater;
pub mod volume;

pub use associate::{Association, DataAssociator, Gnn, Jpda, Pda};
pub use bench::{bench, BenchConfig, BenchReport, StepCase};
pub use config::{
    AltitudeFloorDirection, AssociationConfig, AssociationKind, BirthModel, ConfirmerConfig,
    ExistenceSettings, ExpectedPd, JpdaFallback, JpdaSettings, MOfNSettings, MhtSettings,
    NoSettings, NoiseConfig, NoiseModel, SensorSettings, TrackerConfig, TrackerMode, TrackerPreset,
    UpdaterKind,
};
pub use confirmer::{Confirmer, Existence, MOfN};
pub use cubature::CubatureKalmanUpdater;
pub use deleter::{CoastLimits, Deleter, MissDeleter};
pub use error::TrackerError;
pub use hypothesis::{
    expected_pd, paper_pd_curve, pd_ceiling, DistanceHypothesiser, DopplerNotch, ExpectedPdSource,
    Hypothesis, Hypothesiser, Observations, TrackHypotheses,
};
pub use imm::Imm;
pub use imm_config::{ImmSettings, MotionKind};
pub use initiator::{Birth, ExistenceBirth, InhibitingInitiator, Initiator};
pub use legacy::{Deprecation, LegacyKey, LEGACY_KEYS};
pub use lifecycle::{Lifecycle, ReportReader};
pub use measurement::{
    Bistatic2d, Bistatic3d, BistaticModel, MeasurementModel, Sigmas, RANGE_RATE_ROW,
};
pub use mht::{MhtTracker, MhtTracks};
pub use motion::{ConstantVelocity, ModeSet, Predictor};
pub use multi::{
    Management, MultiTargetTracker, ScanOutcome, ScanStep, ScanTracker, SingleScan,
    SingleScanTracker, StepCounts, TrackerStats,
};
pub use noise::SensorNoise;
pub use state::{GaussianState, Matrix, Vector};
pub use track::Track;
pub use tracker::Tracker;
pub use turn::CoordinatedTurn;
pub use unresolved::UnresolvedModel;
pub use updater::{ExtendedKalmanUpdater, MeasurementPrediction, Updater};
pub use volume::{Exit, VolumeBox, VolumeSettings};

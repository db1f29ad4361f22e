//! Scenario files: the one place every configuration value of a run comes from.
//!
//! A scenario is read in two stages. [`raw`] holds the serde structs exactly as a
//! user writes the TOML (unknown keys are errors, every field carries its unit in
//! its name). [`Scenario::from_toml_str`] applies `--set key=value` overrides to
//! the TOML tree, deserializes, and validates into a [`Scenario`] with derived
//! quantities (wavelength, tone spacing, range and Doppler bins, CPI count, ...).
//! Each stage owns its settings (`isac_channel::ChannelConfig`,
//! `isac_phy::DetectorConfig`, `isac_tracker::TrackerConfig`); this crate
//! composes them into the file format, applies overrides, validates every
//! section before anything runs (the `[channel]` checks are still made here,
//! the other stages' by their own validators), and builds the stages' inputs
//! ([`Scenario::channel_settings`], [`Scenario::phy_settings`]). Where
//! one stage models another's setting the scenario ties them: the tracker's
//! unresolved-target window is taken from the detector's NMS radii unless
//! the file writes it, and then it must equal them (`nms_window`). The
//! reference scenes are embedded ([`catalog`]); [`catalog::load`] takes a
//! file or an embedded name.
#![deny(missing_docs)]

pub mod budget;
pub mod catalog;
pub mod channel;
pub mod design;
pub mod design_crlb;
mod design_look;
pub mod design_mc;
pub mod design_pairs;
pub mod design_waveform;
pub mod detsummary;
pub mod draw;
mod error;
mod nms_window;
pub mod overrides;
pub mod ranges;
pub mod raw;
pub mod realism;
mod record;
pub mod scoring;
pub mod srs_resource;
pub mod stagger;
mod suggest;
pub mod tracker_preset;
pub mod trajectory;
pub mod ue_list;
mod ues;
mod validate;

pub use channel::{ChannelConfig, ImpairmentConfig, ScattererConfig};
pub use error::ScenarioError;
pub use isac_channel::{BudgetDetector, ChannelSettings};
pub use isac_phy::{CapacityMode, DetectorConfig, NmsMode, PhySettings, WindowKind};
pub use isac_tracker::{AssociationKind, TrackerConfig, TrackerMode};
pub use overrides::{Override, Overrides};
pub use realism::{ChannelProfile, Fluctuation, PowerReference, RealismConfig, ResolvedRealism};
pub use trajectory::Trajectory;
pub use ues::PairUe;
pub use validate::{
    Gnb, Scenario, Scene, Target, Ue, Waveform, MAX_CARRIER_PRBS, MAX_CPIS, MAX_FFT_SIZE,
};

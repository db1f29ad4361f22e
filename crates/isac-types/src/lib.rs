//! Shared plain data for every stage of isac-uav.
//!
//! Everything here is a value type with no behaviour beyond geometry: the ENU
//! vector, the bistatic geometry conventions the paper learned the hard way
//! (excess vs. total range, cone-angle azimuth, elevation), the per-CPI frame of
//! channel estimates, the per-CPI detection report, published track records,
//! target trajectories and ground-truth samples, and the one numeric toolbox ([`special`]). Each stage depends on this crate and on nothing else of
//! the others' internals, so any arrow of the chain can be fed from a recording.
#![deny(missing_docs)]

pub mod assign;
pub mod config;
pub mod consts;
pub mod curve;
pub mod detection;
pub mod frame;
pub mod geometry;
pub mod special;
pub mod track;
pub mod trajectory;
pub mod truth;
pub mod vec3;

pub use config::FieldError;
pub use curve::{PdCurve, PdCurvePoint};
pub use detection::{
    wrap_into_interval, ArrayGeometry, CellResolution, Detection, DetectionReport,
    DetectorOperatingData, MeasurementSigmas, NmsMode, NmsWindow, UnfoldedRate,
    DETECTION_SCHEMA_VERSION,
};
pub use frame::CpiFrame;
pub use geometry::{ArrayFrame, BistaticGeometry, Measurement};
pub use track::{AltitudeSource, TrackRecord, TrackSet, TrackStatus};
pub use trajectory::{PathPiece, SpeedPiece, Trajectory};
pub use truth::TruthSample;
pub use vec3::Vec3;

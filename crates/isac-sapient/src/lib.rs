//! SAPIENT (BSI Flex 335 v2.0) export of isac-uav.
//!
//! * [`SapientExporter`]: the sensor as an autonomous sensor module (ASM), a
//!   [`isac_runtime::TrackSink`] that registers with a fusion node and
//!   streams one DetectionReport per confirmed track per CPI.
//! * [`FusionNode`]: a validating mock fusion node that records the exact
//!   bytes it receives; [`check_capture`] re-validates such a capture.
//!
//! The message types are the prost bindings of the DSTL v2.0 protos from the
//! `sapient-rs` crate (types only); framing, mapping and validation are ours.
//!
//! `detection_confidence` is the **detector-cell** confidence: Pd of the
//! characterized detector at the track's last associated cell S/N (the
//! `isac characterize` curve). It is not a track or identity confidence and
//! must not be integrated over a track's life as one.
#![deny(missing_docs)]

pub mod asm;
pub mod capture;
pub mod frame;
pub mod fusion;
pub mod geo;
pub mod ids;
pub mod mapping;
pub mod report;
mod summary;
pub mod validate;

/// The BSI Flex 335 v2.0 message types.
pub use sapient_rs::bsi_flex_335_v2_0 as proto;

pub use asm::{AsmOutcome, SapientExporter, SapientLive, SapientStats};
pub use fusion::{
    check_capture, run_until_signal, FusionConfig, FusionNode, FusionSummary, RejectWith,
    RunningFusion, StopSignal, SummaryHandle, ValidationError,
};
pub use geo::Geodetic;
pub use mapping::{AsmConfig, Mapper, TimestampClock, ICD_VERSION};
pub use report::{SapientBlock, SapientReport};
pub use validate::content_name;

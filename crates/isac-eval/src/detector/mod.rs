//! Detector-side evaluation, from the truth and the reports alone: which
//! targets the detector can report at all ([`resolvable`]: in the gate,
//! outside the notch, not suppressed by its NMS rule) and, per target, how
//! often it did and how well ([`DetectionSummary`]); when the detector
//! resolves with the array, which echoes the array separates
//! ([`separable`]); the Cramer-Rao bounds of one echo's estimates ([`crlb`]);
//! and the measured Pd(S/N) curve of a characterization ([`characterization`]).

pub mod characterization;
pub mod crlb;
pub mod resolvable;
pub mod separable;
mod summary;

pub use resolvable::{bistatic_strength, Echo, LobeLimits, MapLimits};
pub use separable::{ArrayResolution, ARRAY_FLOOR_DB};
pub use summary::{
    DetectionSummary, DetectorFacts, NmsRule, PairDetections, SummaryTarget, TargetDetections,
};

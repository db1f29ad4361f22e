//! Detector-side evaluation, from the truth and the reports alone: which
//! targets the detector can report at all ([`resolvable`]: in the gate,
//! outside the notch, not suppressed by its NMS rule) and, per target, how
//! often it did and how well ([`DetectionSummary`]).

pub mod crlb;
pub mod resolvable;
mod summary;

pub use resolvable::{bistatic_strength, Echo, LobeLimits, MapLimits};
pub use summary::{DetectionSummary, DetectorFacts, NmsRule, SummaryTarget, TargetDetections};

//! Experiments on the chain that `isac-pipeline` runs: paired campaigns over
//! seeds, replays of a recorded run (sensor or wall timeline, optionally with
//! the truth-fed oracle), the detector's Pd/Pfa characterization and the
//! range/angle calibration from recorded runs.
#![deny(missing_docs)]

pub mod calibrate;
pub mod campaign;
pub mod characterize;
pub mod error;
pub mod oracle;
pub mod replay;
pub mod wall;

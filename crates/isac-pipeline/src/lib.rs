//! In-process glue for the whole chain: scenario -> channel -> PHY -> tracker
//! -> evaluation, plus the run directory it writes (the experiments on it are
//! `isac-experiment`'s). A library, so integration
//! tests drive exactly what the `isac` binary runs without a subprocess.
#![deny(missing_docs)]

pub mod budget;
pub mod detsummary;
pub mod engine;
pub mod export;
pub mod live;
pub mod manifest;
pub mod observe;
pub mod pd_curve;
pub mod rdmap;
pub mod recorder;
pub mod report;
pub mod run;
pub mod scoring;
pub mod timing;

//! In-process glue for the whole chain: scenario -> channel -> PHY -> tracker
//! -> evaluation. The run directory's files and recorder are isac-record's
//! ([`record`] puts them on the engine's seams); scenario lookup, the budget
//! check and the scenario's projections for scoring are isac-scenario's; the
//! experiments on runs (replay, campaign, characterize, calibrate) are
//! `isac-experiment`'s. A library, so integration tests drive exactly what
//! the `isac` binary runs without a subprocess.
#![deny(missing_docs)]

pub mod engine;
pub mod export;
pub mod live;
pub mod observe;
pub mod options;
pub mod record;
pub mod report;
pub mod run;

//! What `isac run` tells an outside observer (a dashboard) beyond the
//! engine's per-CPI [`Observer`](crate::engine::Observer) calls: the run's
//! scene, the SAPIENT exporter's live counters, and the end of the run. The
//! traits live in isac-observe, below the engine; the paths through here stay.

pub use isac_observe::{Both, CpisOnly, NoRunObserver, RunObserver, RunStart};

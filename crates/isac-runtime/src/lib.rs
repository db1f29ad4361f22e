//! The runtime seams of isac-uav: the traits every service plugs into.
//!
//! The chain is scenario -> channel -> PHY -> (E2) -> tracker -> store ->
//! (SAPIENT) -> C2, with the recorder tapping each arrow. Each arrow here is a
//! trait over a plain value of `isac-types`, so an E2 node is a
//! [`DetectionSink`] fed by the PHY stage, an xApp a [`DetectionSource`]
//! feeding the tracker, a SAPIENT exporter a [`TrackSink`] that reads the
//! [`TrackStore`], and the recorder one more sink of each kind. Nothing here is
//! async: a service that needs a socket runs its tasks on the application's
//! one runtime ([`rt::AppRuntime`]) behind the trait.
#![deny(missing_docs)]

pub mod clock;
pub mod error;
pub mod rt;
pub mod store;

pub use clock::{Clock, DilatedClock, SensorClock, WallClock};
pub use error::RuntimeError;
pub use store::{MemoryTrackStore, StoreStats, TrackStore};

use isac_types::{DetectionReport, TrackSet};

/// Where per-CPI detection reports come from: the PHY stage, a recording,
/// or an xApp's E2 subscription.
pub trait DetectionSource {
    /// The next report, `Ok(None)` at the end of the stream.
    fn next_report(&mut self) -> Result<Option<DetectionReport>, RuntimeError>;
    /// The stream epoch of the report `next_report` returned last: 0 for
    /// its node's first stream, one more each time that node's stream
    /// started over (a restarted node: its sequence or clock went back). A
    /// consumer re-bases what it keeps per node (clock, tracks) when the
    /// epoch of a node changes. Sources that never restart keep 0.
    fn stream_epoch(&self) -> u64 {
        0
    }
}

/// What the sensing chain measured while it made one report, handed beside
/// the report rather than in it: wall-clock figures in the report would make
/// recorded runs differ from run to run.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CpiFacts {
    /// Wall-clock time the PHY spent on the CPI, s (0 when the report was
    /// not made here: recorded or received).
    pub phy_s: f64,
    /// CFAR cells under test in the CPI (0 when unknown).
    pub cells_tested: usize,
}

/// Where per-CPI detection reports go: the tracker's input, the recorder,
/// an E2 node's indications.
pub trait DetectionSink {
    /// Take one report. A sink that cannot keep it returns an error or counts
    /// it as dropped; it never loses it silently.
    fn send_report(&mut self, report: &DetectionReport) -> Result<(), RuntimeError>;
    /// Take one report with what the chain measured making it. Sinks that
    /// report processing figures (the E2 node's KPM) override this; the
    /// default ignores the facts.
    fn send_report_with(
        &mut self,
        report: &DetectionReport,
        facts: CpiFacts,
    ) -> Result<(), RuntimeError> {
        let _ = facts;
        self.send_report(report)
    }
    /// The stream has ended: flush and release what the sink holds.
    fn finish(&mut self) -> Result<(), RuntimeError> {
        Ok(())
    }
}

/// Where the tracks published after each CPI go: the track store, the
/// recorder, a SAPIENT exporter, a dashboard.
pub trait TrackSink {
    /// Take the tracks of one CPI.
    fn publish(&mut self, tracks: &TrackSet) -> Result<(), RuntimeError>;
    /// The stream has ended: flush and release what the sink holds.
    fn finish(&mut self) -> Result<(), RuntimeError> {
        Ok(())
    }
}

impl<T: DetectionSink + ?Sized> DetectionSink for &mut T {
    fn send_report(&mut self, report: &DetectionReport) -> Result<(), RuntimeError> {
        (**self).send_report(report)
    }
    fn send_report_with(
        &mut self,
        report: &DetectionReport,
        facts: CpiFacts,
    ) -> Result<(), RuntimeError> {
        (**self).send_report_with(report, facts)
    }
    fn finish(&mut self) -> Result<(), RuntimeError> {
        (**self).finish()
    }
}

impl<T: TrackSink + ?Sized> TrackSink for &mut T {
    fn publish(&mut self, tracks: &TrackSet) -> Result<(), RuntimeError> {
        (**self).publish(tracks)
    }
    fn finish(&mut self) -> Result<(), RuntimeError> {
        (**self).finish()
    }
}

/// A detection source over reports already in memory (a recording).
pub struct VecSource {
    reports: std::vec::IntoIter<DetectionReport>,
}

impl VecSource {
    /// Serve `reports` in order.
    pub fn new(reports: Vec<DetectionReport>) -> VecSource {
        VecSource {
            reports: reports.into_iter(),
        }
    }
}

impl DetectionSource for VecSource {
    fn next_report(&mut self) -> Result<Option<DetectionReport>, RuntimeError> {
        Ok(self.reports.next())
    }
}

/// A sink that keeps everything it is given, for tests and in-process glue.
#[derive(Debug)]
pub struct Collect<T> {
    /// What was received, in order.
    pub items: Vec<T>,
    /// Whether `finish` was called.
    pub finished: bool,
}

impl<T> Default for Collect<T> {
    fn default() -> Self {
        Collect {
            items: Vec::new(),
            finished: false,
        }
    }
}

impl DetectionSink for Collect<DetectionReport> {
    fn send_report(&mut self, report: &DetectionReport) -> Result<(), RuntimeError> {
        self.items.push(report.clone());
        Ok(())
    }
    fn finish(&mut self) -> Result<(), RuntimeError> {
        self.finished = true;
        Ok(())
    }
}

impl TrackSink for Collect<TrackSet> {
    fn publish(&mut self, tracks: &TrackSet) -> Result<(), RuntimeError> {
        self.items.push(tracks.clone());
        Ok(())
    }
    fn finish(&mut self) -> Result<(), RuntimeError> {
        self.finished = true;
        Ok(())
    }
}

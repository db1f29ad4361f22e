//! The one chain engine. Every command that moves CPIs (`isac run` in each
//! mode, `isac gnb`, `isac xapp`, replay, characterize) builds a [`Chain`]
//! from its parts and runs it; no other loop over CPIs exists.
//!
//! A chain is a source of detection reports (the channel + PHY of a
//! scenario, a recorded run, or the far end of an E2 link), an optional E2
//! link, an optional tracking stage, track sinks (files, the track store,
//! SAPIENT) and a [`CpiSink`] on the calling thread that sees each CPI's
//! report and tracks together (the run directory's recorder). It runs with a
//! [`Pacing`] (unpaced, or to the sensor clock times a speed) and a
//! [`Threading`]: everything on the calling thread, or the gNB side and the
//! xApp side each on a thread of their own, joined by bounded queues (and
//! by the E2 link when there is one), the sink on the calling thread.

mod parts;
mod pump;

pub use parts::{
    queue, unix_now_s, OracleCounts, QueueLink, QueueSource, RestartingCounters, Sensing,
    StageSeconds, TrackStage, TrackerCounters, Tracking,
};

use isac_channel::ChannelError;
use isac_phy::PhyError;
use isac_runtime::{DetectionSink, DetectionSource, RuntimeError, TrackSink};
use isac_scenario::Scenario;
use isac_tracker::TrackerError;
use isac_types::{DetectionReport, TrackSet};
use serde::Serialize;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use thiserror::Error;

/// What can stop a run of the chain.
#[derive(Debug, Error)]
pub enum ChainError {
    /// The channel emulator could not be built or failed on a CPI.
    #[error("channel: {0}")]
    Channel(#[from] ChannelError),
    /// The PHY stage could not be built.
    #[error("phy: {0}")]
    Phy(#[from] PhyError),
    /// The tracker could not be built or refused a step.
    #[error("tracker: {0}")]
    Tracker(#[from] TrackerError),
    /// A sink or source failed.
    #[error("{0}")]
    Runtime(#[from] RuntimeError),
    /// The scenario asks for something the chain does not build.
    #[error("scenario: {0}")]
    Scene(String),
    /// The chain's parts do not fit together (a programming error of the caller).
    #[error("chain: {0}")]
    Plan(String),
}

/// When each CPI starts.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Pacing {
    /// As fast as the stages go.
    #[default]
    Unpaced,
    /// CPI time `t` is due `(t - t0) / speed` wall seconds after the first CPI
    /// (1 = real time).
    Sensor {
        /// Speed-up over real time.
        speed: f64,
    },
}

/// Where the stages run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Threading {
    /// Every stage on the calling thread, one CPI at a time.
    #[default]
    OneThread,
    /// The gNB side (source, pacing, E2 node) and the xApp side (E2 source,
    /// tracker, track sinks) on threads of their own, the [`CpiSink`] on the
    /// calling thread, joined by bounded queues of `queue_cpis`.
    StagePerThread {
        /// Depth of each queue between stages, CPIs.
        queue_cpis: usize,
    },
}

/// Where the reports come from.
pub enum Source<'s> {
    /// The channel + PHY of a scenario, CPI by CPI.
    Sensing(Box<Sensing<'s>>),
    /// A recorded run's reports, in order.
    Recorded(Vec<DetectionReport>),
    /// The far end of an E2 link (an xApp's subscription), until its stream ends.
    Remote(Box<dyn DetectionSource + Send + 's>),
}

impl Source<'_> {
    /// CPIs planned (`None`: as many as the far end sends).
    fn planned(&self) -> Option<u64> {
        match self {
            Source::Sensing(s) => Some(s.scenario().cpi_count),
            Source::Recorded(r) => Some(r.len() as u64),
            Source::Remote(_) => None,
        }
    }
}

/// The E2 arrow between the source and the tracking stage.
pub enum Link<'s> {
    /// The report is handed over in process.
    InProcess,
    /// An E2 node's sink and the xApp's source of the same link (both ends in this process).
    E2 {
        /// The E2 node: reports leave here.
        node: Box<dyn DetectionSink + Send + 's>,
        /// The xApp: reports arrive here.
        xapp: Box<dyn DetectionSource + Send + 's>,
    },
    /// An E2 node only: reports leave the process (`isac gnb`); no tracking here.
    Node(Box<dyn DetectionSink + Send + 's>),
}

// The observer seam sits below the engine (isac-observe), so watchers need
// neither the engine nor the scenario format; the paths through here stay.
pub use isac_observe::{CpiScores, CpiView, Observer, Quiet};

/// The consumer of each CPI's report and tracks together, on the calling
/// thread (the run directory's recorder and scorer).
pub trait CpiSink {
    /// One CPI: the report as the source made it, and the tracks the
    /// tracking stage published for it (`None` without a tracking stage;
    /// an empty set when the E2 link lost the report).
    fn cpi(
        &mut self,
        report: &DetectionReport,
        tracks: Option<&TrackSet>,
    ) -> Result<(), ChainError>;
    /// One CPI of a scene of several UEs: pair 1's report, the other
    /// pairs' reports in pair order, and the CPI's one fused track set. The
    /// default hands `first` and the tracks to [`CpiSink::cpi`] and keeps
    /// nothing of the others; a sink that keeps or scores reports takes
    /// them all (the recorder writes each to `detections.jsonl` and scores
    /// the CPI with every pair's).
    fn cpi_pairs(
        &mut self,
        first: &DetectionReport,
        others: &[DetectionReport],
        tracks: Option<&TrackSet>,
    ) -> Result<(), ChainError> {
        let _ = others;
        self.cpi(first, tracks)
    }
    /// The scores of the CPI last taken, if this sink scores (observers get
    /// them in [`CpiView::scores`] rather than scoring a second time).
    fn scores(&self) -> Option<CpiScores<'_>> {
        None
    }
    /// The run is over (also after an error, best effort).
    fn finish(&mut self) -> Result<(), ChainError> {
        Ok(())
    }
}

/// A [`CpiSink`] that keeps nothing.
pub struct Discard;

impl CpiSink for Discard {
    fn cpi(&mut self, _: &DetectionReport, _: Option<&TrackSet>) -> Result<(), ChainError> {
        Ok(())
    }
}

/// Counters of one run of the chain.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ChainStats {
    /// CPIs that reached the [`CpiSink`].
    pub cpis: u64,
    /// Sensor time covered by those CPIs, s.
    pub sensor_s: f64,
    /// Detections the detector dropped to a capacity cap, summed over CPIs.
    pub dropped: u64,
    /// Reports that reached the sink without tracks because the link lost them.
    pub lost_on_link: u64,
    /// Per-stage wall time.
    pub stages: StageSeconds,
    /// The tracking stage's counters at the end of the run.
    pub tracker: Option<TrackerCounters>,
    /// The run was stopped (the stop flag) before its source ended.
    pub stopped: bool,
}

/// A chain ready to run: build it from its parts, then [`Chain::run`].
pub struct Chain<'s> {
    /// The reports' source.
    pub source: Source<'s>,
    /// The scenario, for the truth of each CPI in views and its CPI duration.
    pub scenario: Option<&'s Scenario>,
    /// When each CPI starts.
    pub pacing: Pacing,
    /// Raise to end the source early (Ctrl-C); the stages then drain.
    pub stop: Option<Arc<AtomicBool>>,
    /// The E2 arrow.
    pub link: Link<'s>,
    /// The tracker (none: a gNB, or a detector-only run).
    pub tracking: Option<Box<dyn TrackStage + 's>>,
    /// Consumers of each CPI's tracks after the tracker, in order.
    pub track_sinks: Vec<Box<dyn TrackSink + Send + 's>>,
    /// Where the stages run.
    pub threading: Threading,
}

impl<'s> Chain<'s> {
    /// A chain over `source`, unpaced, on one thread, in process, with no
    /// tracking and no sinks.
    pub fn new(source: Source<'s>) -> Chain<'s> {
        Chain {
            source,
            scenario: None,
            pacing: Pacing::Unpaced,
            stop: None,
            link: Link::InProcess,
            tracking: None,
            track_sinks: Vec::new(),
            threading: Threading::OneThread,
        }
    }

    /// Run to the end of the source (or the stop flag), handing each CPI to
    /// `sink` and `observer` on the calling thread. Every sink is finished
    /// at the end, also after an error (best effort, so files flush).
    pub fn run(
        self,
        sink: &mut dyn CpiSink,
        observer: &mut dyn Observer,
    ) -> Result<ChainStats, ChainError> {
        match self.threading {
            Threading::OneThread => pump::one_thread(self, sink, observer),
            Threading::StagePerThread { queue_cpis } => {
                pump::stage_per_thread(self, queue_cpis, sink, observer)
            }
        }
    }
}

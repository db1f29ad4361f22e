//! The chain's stage objects: the sensing source (channel + PHY), a
//! recorded source, the tracking stage and the in-process E2 queue. Each is
//! plain: no thread, no file, no socket; [`crate::engine::Chain`] decides
//! where each runs.

use crate::engine::ChainError;
use isac_channel::ChannelEmulator;
use isac_phy::PhyStage;
use isac_runtime::{DetectionSink, DetectionSource, RuntimeError};
use isac_scenario::Scenario;
use isac_tracker::{Tracker, TrackerStats};
use isac_types::{CpiFrame, DetectionReport, TrackSet};
use serde::{Deserialize, Serialize};
use std::sync::mpsc::{Receiver, SyncSender};
use std::time::{Instant, SystemTime, UNIX_EPOCH};

/// Wall-clock now, Unix seconds (0 if the clock is before 1970).
pub fn unix_now_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

pub use isac_record::StageSeconds;

/// The gNB side: channel emulator and PHY sensing stage of a scenario.
pub struct Sensing<'a> {
    scenario: &'a Scenario,
    channel: ChannelEmulator,
    phy: PhyStage,
    frame: CpiFrame,
}

impl<'a> Sensing<'a> {
    /// Build both stages for `scenario` with every random stream seeded by `seed`.
    pub fn new(scenario: &'a Scenario, seed: u64) -> Result<Sensing<'a>, ChainError> {
        let channel = ChannelEmulator::new(&scenario.channel_settings(), seed)?;
        let phy = PhyStage::new(&scenario.phy_settings())?;
        let frame = channel.new_frame(0);
        Ok(Sensing {
            scenario,
            channel,
            phy,
            frame,
        })
    }

    /// The emulator (for its manifest).
    pub fn channel(&self) -> &ChannelEmulator {
        &self.channel
    }

    /// The PHY stage (its last power map, its operating data and counters).
    pub fn phy(&self) -> &PhyStage {
        &self.phy
    }

    /// The scenario sensed.
    pub fn scenario(&self) -> &'a Scenario {
        self.scenario
    }

    /// Synthesize and detect CPI `cpi`, adding the time of each to `times`.
    /// The report is stamped with the CPI's sensor time and the wall clock.
    pub fn step(
        &mut self,
        cpi: u64,
        times: &mut StageSeconds,
    ) -> Result<DetectionReport, ChainError> {
        let c0 = Instant::now();
        // The configured path: frequency-domain synthesis, or the OFDM
        // time-domain path with `channel.ofdm_time_domain`.
        self.channel.synthesize_configured(cpi, &mut self.frame)?;
        let c1 = Instant::now();
        let mut report = self.phy.process(&self.frame, self.scenario.cpi_time_s(cpi));
        report.wall_s = Some(unix_now_s());
        times.channel_s += (c1 - c0).as_secs_f64();
        times.phy_s += c1.elapsed().as_secs_f64();
        Ok(report)
    }

    /// The range-Doppler map ([`isac_phy::RdMap`], the PHY's display
    /// product) of CPI `cpi` of `scenario` run with `seed`, from that CPI's
    /// channel and PHY alone: exact, as neither keeps state between CPIs
    /// (each CPI's noise is keyed by seed, CPI and port). For a figure of a
    /// run directory, which keeps no maps.
    pub fn map_of_cpi(
        scenario: &Scenario,
        seed: u64,
        cpi: u64,
    ) -> Result<isac_phy::RdMap, ChainError> {
        if cpi >= scenario.cpi_count {
            return Err(isac_runtime::RuntimeError::stage(
                "rdmap",
                format!("cpi {cpi} is past the run's {} CPIs", scenario.cpi_count),
            )
            .into());
        }
        let mut sensing = Sensing::new(scenario, seed)?;
        let report = sensing.step(cpi, &mut StageSeconds::default())?;
        Ok(isac_phy::RdMap::from_phy(sensing.phy(), &report))
    }
}

/// What the oracle fed its trackers: the `tracker` block of a replay with
/// an oracle (fields in the order `summary.json` writes them: by name).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct OracleCounts {
    /// Of `target_cpis`, CPIs on which the target's tracker was fed a detection.
    pub fed: u64,
    /// Which detections each target's tracker was fed.
    pub oracle: isac_eval::Oracle,
    /// Detections fed to two or more targets' trackers at once (`nearest` only).
    pub shared: u64,
    /// Target-CPIs with the target live.
    pub target_cpis: u64,
    /// Recorded detections no target was fed (clutter, sidelobes, unassigned).
    pub unused: u64,
}

/// What the tracking stage counted over the run: the `tracker` block of
/// `summary.json`, in the shape of the stage that counted it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum TrackerCounters {
    /// A tracker over a stream that may restart (the xApp's).
    Restarting(RestartingCounters),
    /// The multi-target tracker's counters.
    Tracker(TrackerStats),
    /// An oracle's feed counts (a replay with `oracle`).
    Oracle(OracleCounts),
}

impl TrackerCounters {
    /// The multi-target tracker's counters, when a tracker (not an oracle) counted.
    pub fn tracker(&self) -> Option<&TrackerStats> {
        match self {
            TrackerCounters::Restarting(r) => Some(&r.tracker),
            TrackerCounters::Tracker(t) => Some(t),
            TrackerCounters::Oracle(_) => None,
        }
    }

    /// The oracle's feed counts, when an oracle counted.
    pub fn oracle(&self) -> Option<&OracleCounts> {
        match self {
            TrackerCounters::Oracle(o) => Some(o),
            _ => None,
        }
    }
}

/// The counters of a tracker that starts afresh on each new stream: the
/// current stream's tracker and how many streams restarted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RestartingCounters {
    /// The current stream's tracker counters.
    #[serde(flatten)]
    pub tracker: TrackerStats,
    /// Streams that started over (each tracked by a fresh tracker).
    pub streams_restarted: u64,
}

/// The tracking stage: one report in, the CPI's published records out.
pub trait TrackStage: Send {
    /// Track one report.
    fn step(&mut self, report: &DetectionReport) -> Result<TrackSet, ChainError>;
    /// The counters so far (births, confirmations, ... or an oracle's feed counts).
    fn counters(&self) -> TrackerCounters;
}

/// The multi-target tracker as a tracking stage.
pub struct Tracking {
    tracker: Tracker,
}

impl Tracking {
    /// Build the tracker of `scenario`.
    pub fn new(scenario: &Scenario) -> Result<Tracking, ChainError> {
        Ok(Tracking {
            tracker: Tracker::new(&scenario.tracker)?,
        })
    }

    /// A tracker from its own settings (an xApp without a scenario).
    pub fn from_config(cfg: &isac_tracker::TrackerConfig) -> Result<Tracking, ChainError> {
        Ok(Tracking {
            tracker: Tracker::new(cfg)?,
        })
    }

    /// The tracker's counters.
    pub fn stats(&self) -> TrackerStats {
        self.tracker.stats()
    }

    /// The tracker itself, for a stage that also steps it between CPIs
    /// (the wall-clock replay's polls).
    pub fn tracker_mut(&mut self) -> &mut Tracker {
        &mut self.tracker
    }
}

impl TrackStage for Tracking {
    fn step(&mut self, report: &DetectionReport) -> Result<TrackSet, ChainError> {
        let records = self.tracker.step(report.t, report)?;
        Ok(TrackSet {
            cpi: report.cpi,
            t: report.t,
            records,
        })
    }

    fn counters(&self) -> TrackerCounters {
        TrackerCounters::Tracker(self.tracker.stats())
    }
}

/// The in-process E2 arrow across threads: a bounded queue to the tracking side.
pub struct QueueLink(pub SyncSender<DetectionReport>);

impl DetectionSink for QueueLink {
    fn send_report(&mut self, report: &DetectionReport) -> Result<(), RuntimeError> {
        self.0
            .send(report.clone())
            .map_err(|_| RuntimeError::Disconnected {
                what: "tracking stage".into(),
            })
    }
}

/// The in-process E2 arrow, tracking side.
pub struct QueueSource(pub Receiver<DetectionReport>);

impl DetectionSource for QueueSource {
    fn next_report(&mut self) -> Result<Option<DetectionReport>, RuntimeError> {
        Ok(self.0.recv().ok())
    }
}

/// A bounded queue of `depth` (at least 1) between two stages.
pub fn queue<T>(depth: usize) -> (SyncSender<T>, Receiver<T>) {
    std::sync::mpsc::sync_channel(depth.max(1))
}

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

/// One channel emulator and PHY stage with their frame: what a sensing
/// thread owns.
struct Worker {
    channel: ChannelEmulator,
    phy: PhyStage,
    frame: CpiFrame,
}

impl Worker {
    fn new(scenario: &Scenario, seed: u64) -> Result<Worker, ChainError> {
        let channel = ChannelEmulator::new(&scenario.channel_settings(), seed)?;
        let phy = PhyStage::new(&scenario.phy_settings())?;
        let frame = channel.new_frame(0);
        Ok(Worker {
            channel,
            phy,
            frame,
        })
    }

    /// Synthesize and detect CPI `cpi`, adding the time of each to `times`.
    fn step(
        &mut self,
        scenario: &Scenario,
        cpi: u64,
        times: &mut StageSeconds,
    ) -> Result<DetectionReport, ChainError> {
        let c0 = Instant::now();
        // The configured path: frequency-domain synthesis, or the OFDM
        // time-domain path with `channel.ofdm_time_domain`.
        self.channel.synthesize_configured(cpi, &mut self.frame)?;
        let c1 = Instant::now();
        let mut report = self.phy.process(&self.frame, scenario.cpi_time_s(cpi));
        report.wall_s = Some(unix_now_s());
        times.channel_s += (c1 - c0).as_secs_f64();
        times.phy_s += c1.elapsed().as_secs_f64();
        Ok(report)
    }
}

/// The gNB side: channel emulator and PHY sensing stage of a scenario.
///
/// With `threads > 1` ([`Sensing::with_threads`]) it holds that many
/// emulator + PHY pairs and makes consecutive CPIs side by side, one per
/// thread, handing them out in order. Neither stage keeps state from one CPI
/// to the next (each CPI's noise and realism draws are keyed by seed, CPI and
/// port), and each report's sequence number is set to what one thread would
/// have given it, so the reports are the one-thread reports bit for bit.
pub struct Sensing<'a> {
    scenario: &'a Scenario,
    workers: Vec<Worker>,
    /// Reports made ahead, in CPI order, with the worker that made each.
    ready: std::collections::VecDeque<(u64, usize, DetectionReport, StageSeconds)>,
    /// The worker whose PHY made the report handed out last.
    current: usize,
    /// Reports handed out so far (the next report's sequence number).
    handed: u64,
}

impl<'a> Sensing<'a> {
    /// Build both stages for `scenario` with every random stream seeded by `seed`.
    pub fn new(scenario: &'a Scenario, seed: u64) -> Result<Sensing<'a>, ChainError> {
        Self::with_threads(scenario, seed, 1)
    }

    /// As [`Sensing::new`], making `threads` CPIs at a time on as many
    /// threads (1, or 0, is the calling thread alone).
    pub fn with_threads(
        scenario: &'a Scenario,
        seed: u64,
        threads: usize,
    ) -> Result<Sensing<'a>, ChainError> {
        let workers = (0..threads.max(1))
            .map(|_| Worker::new(scenario, seed))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Sensing {
            scenario,
            workers,
            ready: std::collections::VecDeque::new(),
            current: 0,
            handed: 0,
        })
    }

    /// The emulator (for its manifest).
    pub fn channel(&self) -> &ChannelEmulator {
        &self.workers[0].channel
    }

    /// The PHY stage that made the last report (its last power map, its
    /// operating data and counters).
    pub fn phy(&self) -> &PhyStage {
        &self.workers[self.current].phy
    }

    /// The scenario sensed.
    pub fn scenario(&self) -> &'a Scenario {
        self.scenario
    }

    /// Sensing threads (emulator + PHY pairs).
    pub fn threads(&self) -> usize {
        self.workers.len()
    }

    /// Synthesize and detect CPI `cpi`, adding the time of each to `times`.
    /// The report is stamped with the CPI's sensor time and the wall clock.
    /// With several threads the stage seconds are summed over them.
    pub fn step(
        &mut self,
        cpi: u64,
        times: &mut StageSeconds,
    ) -> Result<DetectionReport, ChainError> {
        if self.workers.len() == 1 {
            let report = self.workers[0].step(self.scenario, cpi, times)?;
            self.handed += 1;
            return Ok(report);
        }
        if self.ready.front().map(|r| r.0) != Some(cpi) {
            self.ready.clear();
            self.make_ahead(cpi)?;
        }
        let (_, w, mut report, t) = self.ready.pop_front().expect("made just above");
        // Each CPI's own stage seconds (summed over threads over the run).
        times.channel_s += t.channel_s;
        times.phy_s += t.phy_s;
        report.sequence = self.handed;
        self.handed += 1;
        self.current = w;
        Ok(report)
    }

    /// Make CPIs `cpi ..` (as many as there are workers, not past the run
    /// unless `cpi` itself is) on one thread each, into `ready`.
    fn make_ahead(&mut self, cpi: u64) -> Result<(), ChainError> {
        let last = self.scenario.cpi_count.max(cpi + 1);
        let n = (self.workers.len() as u64).min(last - cpi) as usize;
        let scenario = self.scenario;
        let mut outs: Vec<Result<(DetectionReport, StageSeconds), ChainError>> =
            std::thread::scope(|scope| {
                let mut rest = self.workers[..n].iter_mut().enumerate();
                let (_, first) = rest.next().expect("at least one worker");
                let handles: Vec<_> = rest
                    .map(|(j, w)| {
                        scope.spawn(move || {
                            let mut t = StageSeconds::default();
                            w.step(scenario, cpi + j as u64, &mut t).map(|r| (r, t))
                        })
                    })
                    .collect();
                let mut t = StageSeconds::default();
                let mut outs = vec![first.step(scenario, cpi, &mut t).map(|r| (r, t))];
                for h in handles {
                    outs.push(h.join().unwrap_or_else(|_| {
                        Err(RuntimeError::stage("sensing", "thread panicked").into())
                    }));
                }
                outs
            });
        for (j, out) in outs.drain(..).enumerate() {
            let (report, t) = out?;
            self.ready.push_back((cpi + j as u64, j, report, t));
        }
        Ok(())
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

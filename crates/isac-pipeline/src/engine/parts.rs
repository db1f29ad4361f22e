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

/// One channel emulator and PHY stage with their frame for each bistatic
/// pair (UE) of the scene: what a sensing thread owns. Pair 1 is
/// `channel`, `phy` and `frame`; the scene's other UEs are `others`, each
/// built from its pair's single-pair scenario (its own UE, power and SRS
/// resource) with its streams keyed by [`isac_channel::noise::pair_seed`].
struct Worker {
    channel: ChannelEmulator,
    phy: PhyStage,
    frame: CpiFrame,
    /// Pairs 2.. (empty in a one-UE scene).
    others: Vec<(ChannelEmulator, PhyStage, CpiFrame)>,
    /// The other pairs' reports of the CPI made last, in pair order.
    pending: Vec<DetectionReport>,
}

impl Worker {
    fn new(scenario: &Scenario, seed: u64) -> Result<Worker, ChainError> {
        scenario
            .chain_pairs("the chain")
            .map_err(|e| ChainError::Scene(e.to_string()))?;
        let channel = ChannelEmulator::new(&scenario.channel_settings(), seed)?;
        let phy = PhyStage::new(&scenario.phy_settings())?;
        let frame = channel.new_frame(0);
        let others = (1..scenario.pair_count())
            .map(|k| {
                let pair = scenario
                    .pair(k)
                    .ok_or_else(|| ChainError::Scene(format!("pair {} has no scenario", k + 1)))?;
                let seed = isac_channel::noise::pair_seed(seed, k);
                let channel = ChannelEmulator::new(&pair.channel_settings(), seed)?;
                let phy = PhyStage::new(&pair.phy_settings())?;
                let frame = channel.new_frame(0);
                Ok((channel, phy, frame))
            })
            .collect::<Result<Vec<_>, ChainError>>()?;
        Ok(Worker {
            channel,
            phy,
            frame,
            others,
            pending: Vec::new(),
        })
    }

    /// Synthesize and detect CPI `cpi` for every pair, adding the time of
    /// each to `times`: pair 1's report, the others' kept in `pending`.
    /// In a scene of several UEs each report is stamped with its pair
    /// (1-based) and carries its pair's geometry.
    fn step(
        &mut self,
        scenario: &Scenario,
        cpi: u64,
        times: &mut StageSeconds,
    ) -> Result<DetectionReport, ChainError> {
        let t_s = scenario.cpi_time_s(cpi);
        let c0 = Instant::now();
        // The configured path: frequency-domain synthesis, or the OFDM
        // time-domain path with `channel.ofdm_time_domain`.
        self.channel.synthesize_configured(cpi, &mut self.frame)?;
        let c1 = Instant::now();
        let mut report = self.phy.process(&self.frame, t_s);
        report.wall_s = Some(unix_now_s());
        times.channel_s += (c1 - c0).as_secs_f64();
        times.phy_s += c1.elapsed().as_secs_f64();
        self.pending.clear();
        if self.others.is_empty() {
            return Ok(report);
        }
        report.pair = Some(1);
        for (k, (channel, phy, frame)) in self.others.iter_mut().enumerate() {
            let c0 = Instant::now();
            channel.synthesize_configured(cpi, frame)?;
            let c1 = Instant::now();
            let mut r = phy.process(frame, t_s);
            r.wall_s = Some(unix_now_s());
            r.pair = Some(k as u16 + 2);
            r.sequence = report.sequence;
            times.channel_s += (c1 - c0).as_secs_f64();
            times.phy_s += c1.elapsed().as_secs_f64();
            self.pending.push(r);
        }
        Ok(report)
    }
}

/// A CPI for a sensing thread: the worker to make it with, and which.
type Job = (Box<Worker>, u64);
/// A sensing thread's answer: the worker back, and the CPI's report.
type Done = (
    Box<Worker>,
    Result<(DetectionReport, StageSeconds), ChainError>,
);

/// One sensing thread: makes the CPIs it is sent with the worker sent along,
/// and sends both back, until its job queue closes.
struct SensingThread {
    jobs: Option<std::sync::mpsc::Sender<Job>>,
    done: std::sync::mpsc::Receiver<Done>,
    handle: Option<std::thread::JoinHandle<()>>,
}

impl SensingThread {
    fn spawn(index: usize, scenario: std::sync::Arc<Scenario>) -> Result<Self, ChainError> {
        let (jobs, job_rx) = std::sync::mpsc::channel::<Job>();
        let (done_tx, done) = std::sync::mpsc::channel::<Done>();
        let handle = std::thread::Builder::new()
            .name(format!("isac-sensing-{index}"))
            .spawn(move || {
                while let Ok((mut w, cpi)) = job_rx.recv() {
                    let mut t = StageSeconds::default();
                    let out = w.step(&scenario, cpi, &mut t).map(|r| (r, t));
                    if done_tx.send((w, out)).is_err() {
                        break;
                    }
                }
            })
            .map_err(|e| RuntimeError::io("sensing thread", e))?;
        Ok(SensingThread {
            jobs: Some(jobs),
            done,
            handle: Some(handle),
        })
    }
}

impl Drop for SensingThread {
    fn drop(&mut self) {
        // Closing the job queue ends the thread once its CPI in hand is made.
        self.jobs = None;
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

/// The gNB side: channel emulator and PHY sensing stage of a scenario.
///
/// With `threads > 1` ([`Sensing::with_threads`]) it holds that many
/// emulator + PHY pairs, each with a thread of its own, and keeps the next
/// CPIs in the making while the caller tracks and records the current one;
/// reports are handed out in CPI order. Neither stage keeps state from one
/// CPI to the next (each CPI's noise and realism draws are keyed by seed, CPI
/// and port), and each report's sequence number is set to what one thread
/// would have given it, so the reports are the one-thread reports bit for bit.
pub struct Sensing<'a> {
    scenario: &'a Scenario,
    /// Workers not out on a thread (all of them with one thread).
    idle: Vec<(usize, Box<Worker>)>,
    /// The worker whose report was handed out last (several threads).
    held: Option<(usize, Box<Worker>)>,
    /// CPIs out on the threads, in CPI order, with the thread making each.
    in_flight: std::collections::VecDeque<(u64, usize)>,
    /// The next CPI to send out.
    next: u64,
    threads: Vec<SensingThread>,
    /// Reports handed out so far (the next report's sequence number).
    handed: u64,
}

impl<'a> Sensing<'a> {
    /// Build both stages for `scenario` with every random stream seeded by `seed`.
    pub fn new(scenario: &'a Scenario, seed: u64) -> Result<Sensing<'a>, ChainError> {
        Self::with_threads(scenario, seed, 1)
    }

    /// As [`Sensing::new`], making up to `threads` CPIs at a time, each on a
    /// thread of its own (1, or 0: on the calling thread, no thread started).
    pub fn with_threads(
        scenario: &'a Scenario,
        seed: u64,
        threads: usize,
    ) -> Result<Sensing<'a>, ChainError> {
        let n = threads.max(1);
        // Each worker is built on a thread of its own (its emulator's path
        // model and its PHY's plans and buffers): with several threads the
        // run's serial start is one worker's build, not `n`.
        let built: Vec<Result<Worker, ChainError>> = std::thread::scope(|sc| {
            let others: Vec<_> = (1..n)
                .map(|_| sc.spawn(move || Worker::new(scenario, seed)))
                .collect();
            std::iter::once(Worker::new(scenario, seed))
                .chain(others.into_iter().map(|h| {
                    h.join().unwrap_or_else(|_| {
                        Err(RuntimeError::stage("sensing", "worker build panicked").into())
                    })
                }))
                .collect()
        });
        let idle = built
            .into_iter()
            .enumerate()
            .map(|(j, w)| Ok((j, Box::new(w?))))
            .collect::<Result<Vec<_>, ChainError>>()?;
        let threads = if n > 1 {
            let shared = std::sync::Arc::new(scenario.clone());
            (0..n)
                .map(|j| SensingThread::spawn(j, shared.clone()))
                .collect::<Result<Vec<_>, _>>()?
        } else {
            Vec::new()
        };
        let mut sensing = Sensing {
            scenario,
            idle,
            held: None,
            in_flight: std::collections::VecDeque::new(),
            next: 0,
            threads,
            handed: 0,
        };
        if n > 1 {
            // The first CPIs are made while the caller sets up the rest of
            // the run (manifest, sinks, tracker), on every worker but one,
            // which stays at hand for the caller; a first step at another
            // CPI collects them and starts over there.
            sensing.send_out(scenario.cpi_count.min(n as u64 - 1))?;
        }
        Ok(sensing)
    }

    /// Send idle workers out on the CPIs from `next`, up to (not including) `last`.
    fn send_out(&mut self, last: u64) -> Result<(), ChainError> {
        self.idle.sort_by_key(|(j, _)| std::cmp::Reverse(*j));
        while self.next < last {
            let Some((j, w)) = self.idle.pop() else { break };
            let sent = self.threads[j]
                .jobs
                .as_ref()
                .is_some_and(|q| q.send((w, self.next)).is_ok());
            if !sent {
                return Err(RuntimeError::stage("sensing", "thread gone").into());
            }
            self.in_flight.push_back((self.next, j));
            self.next += 1;
        }
        Ok(())
    }

    /// A worker at hand (between steps there always is one).
    fn at_hand(&self) -> &Worker {
        match (&self.held, self.idle.first()) {
            (Some((_, w)), _) | (None, Some((_, w))) => w,
            (None, None) => unreachable!("a worker is at hand between steps"),
        }
    }

    /// The emulator (for its manifest).
    pub fn channel(&self) -> &ChannelEmulator {
        &self.at_hand().channel
    }

    /// The PHY stage that made the last report (its last power map, its
    /// operating data and counters).
    pub fn phy(&self) -> &PhyStage {
        &self.at_hand().phy
    }

    /// The scenario sensed.
    pub fn scenario(&self) -> &'a Scenario {
        self.scenario
    }

    /// Sensing threads (emulator + PHY pairs).
    pub fn threads(&self) -> usize {
        self.threads.len().max(1)
    }

    /// Synthesize and detect CPI `cpi`, adding the time of each to `times`.
    /// The report is stamped with the CPI's sensor time and the wall clock.
    /// With several threads the stage seconds are each CPI's own, so over a
    /// run they are summed over the threads. In a scene of several UEs this
    /// is pair 1's report and the times are every pair's; the other pairs'
    /// reports of the CPI are [`Sensing::take_pair_reports`].
    pub fn step(
        &mut self,
        cpi: u64,
        times: &mut StageSeconds,
    ) -> Result<DetectionReport, ChainError> {
        if self.threads.is_empty() {
            let report = self.idle[0].1.step(self.scenario, cpi, times)?;
            self.handed += 1;
            return Ok(report);
        }
        if let Some(w) = self.held.take() {
            self.idle.push(w);
        }
        if self.in_flight.front().map(|f| f.0) != Some(cpi) {
            // Not the CPI expected next: collect what is out, start at `cpi`.
            while let Some((_, j)) = self.in_flight.pop_front() {
                let (w, _) = self.receive(j)?;
                self.idle.push((j, w));
            }
            self.next = cpi;
        }
        // Keep every worker busy on the CPIs that follow (not past the run,
        // unless asked for one past it).
        self.send_out(self.scenario.cpi_count.max(cpi + 1))?;
        let (_, j) = self
            .in_flight
            .pop_front()
            .expect("the CPI asked for was just sent out");
        let (mut w, out) = self.receive(j)?;
        let (mut report, t) = out?;
        times.channel_s += t.channel_s;
        times.phy_s += t.phy_s;
        report.sequence = self.handed;
        for r in &mut w.pending {
            r.sequence = self.handed;
        }
        self.held = Some((j, w));
        self.handed += 1;
        Ok(report)
    }

    /// Bistatic pairs (UEs) sensed: each CPI makes one report per pair.
    pub fn pair_count(&self) -> usize {
        1 + self.at_hand().others.len()
    }

    /// The reports of pairs 2.. of the CPI [`Sensing::step`] returned last
    /// (that call returned pair 1's), in pair order; empty in a one-UE
    /// scene and once taken.
    pub fn take_pair_reports(&mut self) -> Vec<DetectionReport> {
        let w = match (&mut self.held, self.idle.first_mut()) {
            (Some((_, w)), _) | (None, Some((_, w))) => w,
            (None, None) => return Vec::new(),
        };
        std::mem::take(&mut w.pending)
    }

    /// The worker and result thread `j` sends back next.
    fn receive(&mut self, j: usize) -> Result<Done, ChainError> {
        self.threads[j]
            .done
            .recv()
            .map_err(|_| RuntimeError::stage("sensing", "thread panicked").into())
    }

    /// The range-Doppler map ([`isac_phy::RdMap`], the PHY's display
    /// product) of CPI `cpi` of `scenario` run with `seed`, from that CPI's
    /// channel and PHY alone: exact, as neither keeps state between CPIs
    /// (each CPI's noise is keyed by seed, CPI and port). For a figure of a
    /// run directory, which keeps no maps. Pair 1's map in a scene of
    /// several UEs ([`Sensing::map_of_pair_cpi`] for another pair's).
    pub fn map_of_cpi(
        scenario: &Scenario,
        seed: u64,
        cpi: u64,
    ) -> Result<isac_phy::RdMap, ChainError> {
        Self::map_of_pair_cpi(scenario, seed, cpi, 1)
    }

    /// As [`Sensing::map_of_cpi`], for the bistatic pair `pair` (1-based:
    /// the UE's index in the scene), built as the run builds that pair: its
    /// single-pair scenario, its own noise seed (`noise::pair_seed`).
    pub fn map_of_pair_cpi(
        scenario: &Scenario,
        seed: u64,
        cpi: u64,
        pair: usize,
    ) -> Result<isac_phy::RdMap, ChainError> {
        if cpi >= scenario.cpi_count {
            return Err(RuntimeError::stage(
                "rdmap",
                format!("cpi {cpi} is past the run's {} CPIs", scenario.cpi_count),
            )
            .into());
        }
        scenario
            .chain_pairs("the chain")
            .map_err(|e| ChainError::Scene(e.to_string()))?;
        let k = pair.wrapping_sub(1);
        let one = scenario.pair(k).ok_or_else(|| {
            RuntimeError::stage(
                "rdmap",
                format!(
                    "pair {pair} is not one of the scene's {} (1-based)",
                    scenario.pair_count()
                ),
            )
        })?;
        let mut channel = ChannelEmulator::new(
            &one.channel_settings(),
            isac_channel::noise::pair_seed(seed, k),
        )?;
        let mut phy = PhyStage::new(&one.phy_settings())?;
        let mut frame = channel.new_frame(cpi);
        channel.synthesize_configured(cpi, &mut frame)?;
        let report = phy.process(&frame, scenario.cpi_time_s(cpi));
        Ok(isac_phy::RdMap::from_phy(&phy, &report))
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

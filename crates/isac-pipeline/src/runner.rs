//! The in-process runner: one validated scenario through channel -> PHY ->
//! tracker, CPI by CPI on the sensor timeline, handing each arrow's value to
//! sinks on the runtime seams. It knows no file, no progress bar and no
//! socket: the recorder, a progress observer, an E2 node or a SAPIENT
//! exporter are all sinks the caller passes in.
//!
//! The chain splits at the E2 arrow into [`Sensing`] (channel + PHY, the
//! gNB side) and [`Tracking`] (the xApp side), so that the two halves can
//! run in one loop ([`run_chain`]) or on either side of a link.

use isac_channel::{ChannelEmulator, ChannelError};
use isac_phy::{PhyError, PhyStage};
use isac_runtime::{DetectionSink, RuntimeError, TrackSink};
use isac_scenario::Scenario;
use isac_tracker::{Tracker, TrackerError};
use isac_types::{CpiFrame, DetectionReport, TrackSet, TruthSample};
use serde::Serialize;
use std::time::{Instant, SystemTime, UNIX_EPOCH};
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
}

/// Told after every CPI; the default does nothing.
pub trait Observer {
    /// CPI `cpi` (0-based) of `total` is done.
    fn cpi_done(&mut self, _cpi: u64, _total: u64) {}
    /// Whether [`Observer::cpi_view`] should be called (the runner then
    /// gathers the CPI's truth; off by default so plain runs pay nothing).
    fn wants_views(&self) -> bool {
        false
    }
    /// Whether the view should carry the CPI's range-Doppler map (in-process
    /// chain only: over a link the map stays on the gNB side).
    fn wants_rd_map(&self) -> bool {
        false
    }
    /// Everything the chain saw in one CPI, before [`Observer::cpi_done`].
    fn cpi_view(&mut self, _view: &CpiView<'_>) {}
}

/// One CPI as an observer sees it (a dashboard, a live plot).
#[derive(Debug, Clone, Copy)]
pub struct CpiView<'a> {
    /// CPI index, 0-based.
    pub cpi: u64,
    /// CPIs in the run.
    pub total: u64,
    /// The detection report the tracker took.
    pub report: &'a DetectionReport,
    /// The tracks published for this CPI.
    pub tracks: &'a TrackSet,
    /// Truth of every target at this CPI.
    pub truth: &'a [TruthSample],
    /// The PHY's range-Doppler map, when asked for and available.
    pub rd_map: Option<&'a crate::rdmap::RdMap>,
}

/// Call `observer` with one CPI's view if it wants views.
fn tell(
    observer: &mut dyn Observer,
    scenario: &Scenario,
    report: &DetectionReport,
    tracks: &TrackSet,
    rd_map: Option<&crate::rdmap::RdMap>,
) {
    if !observer.wants_views() {
        return;
    }
    let truth = scenario.truth_at_cpi(tracks.cpi);
    observer.cpi_view(&CpiView {
        cpi: tracks.cpi,
        total: scenario.cpi_count,
        report,
        tracks,
        truth: &truth,
        rd_map,
    });
}

/// An observer that ignores everything.
pub struct Quiet;

impl Observer for Quiet {}

/// Wall time spent in each stage, summed over the run, s.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StageSeconds {
    /// Channel synthesis.
    pub channel_s: f64,
    /// PHY sensing.
    pub phy_s: f64,
    /// Tracker.
    pub tracker_s: f64,
    /// Every sink (recorder, links, exporters).
    pub sinks_s: f64,
}

/// Counters of one run of the chain.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct ChainStats {
    /// CPIs processed.
    pub cpis: u64,
    /// Sensor time covered, s.
    pub sensor_s: f64,
    /// Detections the detector dropped to a capacity cap, summed over CPIs.
    pub dropped: u64,
    /// Per-stage wall time.
    pub stages: StageSeconds,
    /// The tracker's counters at the end of the run (births, confirmations,
    /// inexact associations, MHT budget hits).
    pub tracker: isac_tracker::TrackerStats,
}

/// Wall-clock now, Unix seconds (0 if the clock is before 1970).
pub fn unix_now_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

/// The gNB side: channel emulator and PHY sensing stage.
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

    /// The PHY stage (its last power map, its operating data).
    pub fn phy(&self) -> &PhyStage {
        &self.phy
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
}

/// The xApp side: the tracker behind its push API.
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

    /// The tracker (for its counters).
    pub fn tracker(&self) -> &Tracker {
        &self.tracker
    }

    /// Track one report, adding the time to `times`.
    pub fn step(
        &mut self,
        report: &DetectionReport,
        times: &mut StageSeconds,
    ) -> Result<TrackSet, ChainError> {
        let c0 = Instant::now();
        let records = self.tracker.step(report.t, report)?;
        times.tracker_s += c0.elapsed().as_secs_f64();
        Ok(TrackSet {
            cpi: report.cpi,
            t: report.t,
            records,
        })
    }
}

/// Run the whole scenario of `sensing` in one loop: every report to each detection sink,
/// every CPI's tracks to each track sink, `observer` told after each CPI.
/// Sinks are finished at the end (also after an error, best effort, so a
/// file sink flushes what it has).
pub fn run_chain(
    mut sensing: Sensing<'_>,
    mut tracking: Tracking,
    detection_sinks: &mut [&mut dyn DetectionSink],
    track_sinks: &mut [&mut dyn TrackSink],
    observer: &mut dyn Observer,
) -> Result<ChainStats, ChainError> {
    let scenario = sensing.scenario;
    let mut stats = ChainStats {
        cpis: scenario.cpi_count,
        sensor_s: scenario.cpi_count as f64 * scenario.waveform.cpi_duration_s,
        ..ChainStats::default()
    };
    let result = (|| -> Result<(), ChainError> {
        for k in 0..scenario.cpi_count {
            let report = sensing.step(k, &mut stats.stages)?;
            stats.dropped += report.dropped as u64;
            let s0 = Instant::now();
            for sink in detection_sinks.iter_mut() {
                sink.send_report(&report)?;
            }
            stats.stages.sinks_s += s0.elapsed().as_secs_f64();
            let set = tracking.step(&report, &mut stats.stages)?;
            let s0 = Instant::now();
            for sink in track_sinks.iter_mut() {
                sink.publish(&set)?;
            }
            stats.stages.sinks_s += s0.elapsed().as_secs_f64();
            tracing::debug!(
                cpi = k,
                detections = report.detections.len(),
                tracks = set.records.len(),
                "cpi"
            );
            let map = (observer.wants_views() && observer.wants_rd_map())
                .then(|| crate::rdmap::RdMap::from_phy(sensing.phy(), &report));
            tell(observer, scenario, &report, &set, map.as_ref());
            observer.cpi_done(k, scenario.cpi_count);
        }
        Ok(())
    })();
    let mut finished: Result<(), ChainError> = Ok(());
    for sink in detection_sinks.iter_mut() {
        if let Err(e) = sink.finish() {
            finished = finished.and(Err(e.into()));
        }
    }
    for sink in track_sinks.iter_mut() {
        if let Err(e) = sink.finish() {
            finished = finished.and(Err(e.into()));
        }
    }
    result.and(finished)?;
    stats.tracker = tracking.tracker().stats();
    Ok(stats)
}

/// Run the whole scenario with the E2 arrow on a real link: sensing on a
/// thread of its own hands each report to `node` (an E2 node's sink), the
/// tracker reads them back from `xapp` (the xApp's source) on this thread.
/// Returns the stats and every report as the sensing side produced it (for
/// the recorder and the detector-side scores), in CPI order.
pub fn run_chain_over_link<N, X>(
    sensing: Sensing<'_>,
    mut tracking: Tracking,
    mut node: N,
    xapp: &mut X,
    track_sinks: &mut [&mut dyn TrackSink],
    observer: &mut dyn Observer,
) -> Result<(ChainStats, Vec<DetectionReport>), ChainError>
where
    N: DetectionSink + Send,
    X: isac_runtime::DetectionSource,
{
    let scenario = sensing.scenario;
    let mut stats = ChainStats {
        cpis: scenario.cpi_count,
        sensor_s: scenario.cpi_count as f64 * scenario.waveform.cpi_duration_s,
        ..ChainStats::default()
    };
    let mut sensing = sensing;
    let (sensed, tracked) = std::thread::scope(|scope| {
        let gnb = scope.spawn(
            move || -> Result<(StageSeconds, Vec<DetectionReport>), ChainError> {
                let mut times = StageSeconds::default();
                let mut out = Vec::with_capacity(scenario.cpi_count as usize);
                let result = (|| -> Result<(), ChainError> {
                    for k in 0..scenario.cpi_count {
                        let report = sensing.step(k, &mut times)?;
                        node.send_report(&report)?;
                        out.push(report);
                    }
                    Ok(())
                })();
                // End of stream either way, so the xApp side stops waiting.
                let finished = node.finish().map_err(ChainError::from);
                result.and(finished)?;
                Ok((times, out))
            },
        );
        let tracked = (|| -> Result<StageSeconds, ChainError> {
            let mut times = StageSeconds::default();
            let mut n = 0u64;
            while let Some(report) = xapp.next_report()? {
                let set = tracking.step(&report, &mut times)?;
                let s0 = Instant::now();
                for sink in track_sinks.iter_mut() {
                    sink.publish(&set)?;
                }
                times.sinks_s += s0.elapsed().as_secs_f64();
                tell(observer, scenario, &report, &set, None);
                observer.cpi_done(n, scenario.cpi_count);
                n += 1;
            }
            Ok(times)
        })();
        let sensed = gnb
            .join()
            .unwrap_or_else(|_| Err(RuntimeError::stage("gnb", "sensing thread panicked").into()));
        (sensed, tracked)
    });
    let mut finished: Result<(), ChainError> = Ok(());
    for sink in track_sinks.iter_mut() {
        if let Err(e) = sink.finish() {
            finished = finished.and(Err(e.into()));
        }
    }
    let (s_times, reports) = sensed?;
    let t_times = tracked?;
    finished?;
    stats.stages = StageSeconds {
        channel_s: s_times.channel_s,
        phy_s: s_times.phy_s,
        tracker_s: t_times.tracker_s,
        sinks_s: t_times.sinks_s,
    };
    stats.dropped = reports.iter().map(|r| r.dropped as u64).sum();
    stats.tracker = tracking.tracker().stats();
    Ok((stats, reports))
}

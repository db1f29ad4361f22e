//! The two ways a [`Chain`] moves CPIs: all on the calling thread, or the
//! gNB side and the xApp side on threads of their own with the sink on the
//! calling thread.

use super::{
    queue, Chain, ChainError, ChainStats, CpiScores, CpiSink, CpiView, Link, Observer, Pacing,
    QueueLink, QueueSource, Sensing, Source, StageSeconds,
};
use isac_runtime::{CpiFacts, DetectionSink, DetectionSource, RuntimeError, TrackSink};
use isac_scenario::Scenario;
use isac_types::{DetectionReport, TrackSet};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The source as the pump reads it.
enum Feed<'s> {
    Sensing(Box<Sensing<'s>>),
    Recorded(Box<std::iter::Peekable<std::vec::IntoIter<DetectionReport>>>),
    Remote(Box<dyn DetectionSource + Send + 's>),
}

impl<'s> Feed<'s> {
    fn of(source: Source<'s>) -> Feed<'s> {
        match source {
            Source::Sensing(s) => Feed::Sensing(s),
            Source::Recorded(r) => Feed::Recorded(Box::new(r.into_iter().peekable())),
            Source::Remote(r) => Feed::Remote(r),
        }
    }

    /// Sensor time of CPI `k` before it is made (a scenario's clock), if known.
    fn due_time_s(&self, k: u64) -> Option<f64> {
        match self {
            Feed::Sensing(s) => Some(s.scenario().cpi_time_s(k)),
            _ => None,
        }
    }

    /// The next report (`None`: the source has ended).
    fn next(
        &mut self,
        k: u64,
        times: &mut StageSeconds,
    ) -> Result<Option<DetectionReport>, ChainError> {
        match self {
            Feed::Sensing(s) => {
                if k >= s.scenario().cpi_count {
                    return Ok(None);
                }
                s.step(k, times).map(Some)
            }
            Feed::Recorded(r) => Ok(r.next()),
            Feed::Remote(r) => Ok(r.next_report()?),
        }
    }

    /// The next report at its pace, or why there is none: the stop flag
    /// (checked first) or the end of the source. A scenario's CPI is held
    /// before it is made; any other report once it has arrived.
    fn pull(
        &mut self,
        k: u64,
        pacer: &mut Pacer,
        stop: Option<&AtomicBool>,
        times: &mut StageSeconds,
    ) -> Result<Pull, ChainError> {
        if stopped(stop) {
            return Ok(Pull::Stopped);
        }
        let due = self.due_time_s(k);
        if let Some(t) = due {
            pacer.wait(t, stop, times);
        }
        let Some(report) = self.next(k, times)? else {
            return Ok(Pull::Ended);
        };
        if due.is_none() {
            pacer.wait(report.t, stop, times);
        }
        Ok(Pull::Report(Box::new(report)))
    }

    /// The other pairs' reports of the CPI just pulled (its pair 1's), in
    /// pair order: a scenario's pairs 2.., or a recorded run's reports that
    /// follow with the same CPI and a pair past 1. Empty for a one-UE
    /// scene and for a remote source (one report per step).
    fn pair_reports(&mut self, first: &DetectionReport) -> Vec<DetectionReport> {
        match self {
            Feed::Sensing(s) => s.take_pair_reports(),
            Feed::Recorded(r) => {
                let mut out = Vec::new();
                while let Some(next) =
                    r.next_if(|n| n.cpi == first.cpi && n.pair.is_some_and(|p| p > 1))
                {
                    out.push(next);
                }
                out
            }
            Feed::Remote(_) => Vec::new(),
        }
    }

    /// Bistatic pairs a scenario's source senses (1 otherwise).
    fn sensed_pairs(&self) -> usize {
        match self {
            Feed::Sensing(s) => s.pair_count(),
            _ => 1,
        }
    }

    /// What the chain measured making the report just pulled, given the
    /// PHY seconds that pull added.
    fn facts(&self, phy_s: f64) -> CpiFacts {
        CpiFacts {
            phy_s,
            cells_tested: self.phy().map_or(0, |p| p.last_stats().cells_tested),
        }
    }

    fn phy(&self) -> Option<&isac_phy::PhyStage> {
        match self {
            Feed::Sensing(s) => Some(s.phy()),
            _ => None,
        }
    }
}

/// What [`Feed::pull`] got.
enum Pull {
    Report(Box<DetectionReport>),
    Stopped,
    Ended,
}

/// Sensor-clock pacing: holds each CPI until its due wall time.
struct Pacer {
    speed: Option<f64>,
    start: Option<(Instant, f64)>,
}

impl Pacer {
    fn new(p: Pacing) -> Pacer {
        Pacer {
            speed: match p {
                Pacing::Unpaced => None,
                Pacing::Sensor { speed } => Some(speed),
            },
            start: None,
        }
    }

    /// Wait until sensor time `t_s` is due (the first call sets the origin),
    /// returning early when `stop` is raised.
    fn wait(&mut self, t_s: f64, stop: Option<&AtomicBool>, times: &mut StageSeconds) {
        let Some(speed) = self.speed else { return };
        let (start, t0) = *self.start.get_or_insert((Instant::now(), t_s));
        let due = start + Duration::from_secs_f64(((t_s - t0) / speed).max(0.0));
        let w0 = Instant::now();
        loop {
            let now = Instant::now();
            if now >= due || stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
                break;
            }
            std::thread::sleep((due - now).min(Duration::from_millis(20)));
        }
        times.paced_s += w0.elapsed().as_secs_f64();
    }
}

/// The refusal of a multi-UE stream where `what` carries one pair's reports.
fn several_pairs(what: &str) -> ChainError {
    ChainError::Scene(format!(
        "the scene has several UEs (bistatic pairs); {what} carries one pair's reports \
         per CPI and would drop the others: run it unpaced in process (`isac run` \
         without --live or --e2 tcp), where one tracker fuses every pair"
    ))
}

/// Refuse a scenario source of several pairs where `what` carries one.
fn one_pair(feed: &Feed<'_>, what: &str) -> Result<(), ChainError> {
    if feed.sensed_pairs() > 1 {
        return Err(several_pairs(what));
    }
    Ok(())
}

fn stopped(stop: Option<&AtomicBool>) -> bool {
    stop.is_some_and(|s| s.load(Ordering::Relaxed))
}

/// Call `observer` with one CPI's view if it wants views.
fn tell(
    observer: &mut dyn Observer,
    scenario: Option<&Scenario>,
    total: u64,
    (report, other_pairs): (&DetectionReport, &[DetectionReport]),
    tracks: &TrackSet,
    phy: Option<&isac_phy::PhyStage>,
    scores: Option<CpiScores<'_>>,
) {
    if !observer.wants_views() {
        return;
    }
    let truth = scenario
        .map(|s| s.truth_at_cpi(report.cpi))
        .unwrap_or_default();
    observer.cpi_view(&CpiView {
        cpi: report.cpi,
        total,
        report,
        other_pairs,
        tracks,
        truth: &truth,
        phy,
        scores,
    });
}

fn sensor_s(scenario: Option<&Scenario>, cpis: u64) -> f64 {
    scenario.map_or(0.0, |s| cpis as f64 * s.waveform.cpi_duration_s)
}

/// Finish every track sink, keeping the first error.
fn finish_sinks(sinks: &mut [Box<dyn TrackSink + Send + '_>]) -> Result<(), ChainError> {
    let mut out = Ok(());
    for s in sinks.iter_mut() {
        if let Err(e) = s.finish() {
            out = out.and(Err(e.into()));
        }
    }
    out
}

/// Every stage on the calling thread.
pub(super) fn one_thread(
    chain: Chain<'_>,
    sink: &mut dyn CpiSink,
    observer: &mut dyn Observer,
) -> Result<ChainStats, ChainError> {
    let Chain {
        source,
        scenario,
        pacing,
        stop,
        link,
        mut tracking,
        mut track_sinks,
        ..
    } = chain;
    let mut node = match link {
        Link::InProcess => None,
        Link::Node(n) => Some(n),
        Link::E2 { .. } => {
            return Err(ChainError::Plan(
                "an E2 link with both ends in this process needs Threading::StagePerThread".into(),
            ))
        }
    };
    let total = source.planned().unwrap_or(0);
    let mut feed = Feed::of(source);
    if node.is_some() {
        one_pair(&feed, "an E2 node (`isac gnb`)")?;
    }
    let mut pacer = Pacer::new(pacing);
    let stop = stop.as_deref();
    let mut st = ChainStats::default();
    let result = (|| -> Result<(), ChainError> {
        let mut k = 0u64;
        loop {
            let phy_before = st.stages.phy_s;
            let report = match feed.pull(k, &mut pacer, stop, &mut st.stages)? {
                Pull::Report(r) => *r,
                Pull::Stopped => {
                    st.stopped = true;
                    break;
                }
                Pull::Ended => break,
            };
            // Several UEs: every pair's report of this CPI, pair 1 first.
            let others = feed.pair_reports(&report);
            st.dropped += report.dropped as u64;
            st.dropped += others.iter().map(|r| r.dropped as u64).sum::<u64>();
            if let Some(n) = node.as_mut() {
                let facts = feed.facts(st.stages.phy_s - phy_before);
                let s0 = Instant::now();
                n.send_report_with(&report, facts)?;
                st.stages.e2_s += s0.elapsed().as_secs_f64();
            }
            let set = match tracking.as_mut() {
                Some(t) => {
                    let t0 = Instant::now();
                    // One tracker fuses every pair: each pair's report is a
                    // sequential update at the CPI's time, and the tracks
                    // are published once, after the last pair's.
                    let mut set = t.step(&report)?;
                    for r in &others {
                        set = t.step(r)?;
                    }
                    st.stages.tracker_s += t0.elapsed().as_secs_f64();
                    let s0 = Instant::now();
                    for s in track_sinks.iter_mut() {
                        s.publish(&set)?;
                    }
                    st.stages.export_s += s0.elapsed().as_secs_f64();
                    Some(set)
                }
                None => None,
            };
            let r0 = Instant::now();
            if others.is_empty() {
                sink.cpi(&report, set.as_ref())?;
            } else {
                sink.cpi_pairs(&report, &others, set.as_ref())?;
            }
            st.stages.record_s += r0.elapsed().as_secs_f64();
            tracing::debug!(
                cpi = k,
                detections = report.detections.len(),
                tracks = set.as_ref().map_or(0, |s| s.records.len()),
                "cpi"
            );
            let none = TrackSet {
                cpi: report.cpi,
                t: report.t,
                records: Vec::new(),
            };
            tell(
                observer,
                scenario,
                total,
                (&report, &others),
                set.as_ref().unwrap_or(&none),
                feed.phy(),
                sink.scores(),
            );
            observer.cpi_done(k, total);
            st.cpis += 1;
            k += 1;
        }
        Ok(())
    })();
    let mut finished: Result<(), ChainError> = Ok(());
    if let Some(n) = node.as_mut() {
        finished = finished.and(n.finish().map_err(ChainError::from));
    }
    finished = finished.and(finish_sinks(&mut track_sinks));
    finished = finished.and(sink.finish());
    result.and(finished)?;
    st.sensor_s = sensor_s(scenario, st.cpis);
    st.tracker = tracking.as_ref().map(|t| t.counters());
    Ok(st)
}

/// What the gNB thread did.
struct GnbOut {
    times: StageSeconds,
    dropped: u64,
    stopped: bool,
}

/// What the xApp thread did.
struct XappOut {
    tracker_s: f64,
    export_s: f64,
    counters: Option<super::TrackerCounters>,
}

/// Join a stage's thread, a panic or a failed spawn as the stage's error.
fn join<T>(
    what: &str,
    h: std::io::Result<std::thread::ScopedJoinHandle<'_, Result<T, ChainError>>>,
) -> Result<T, ChainError> {
    match h {
        Ok(h) => h
            .join()
            .unwrap_or_else(|_| Err(RuntimeError::stage(what, "thread panicked").into())),
        Err(e) => Err(RuntimeError::io(format!("{what} thread"), e).into()),
    }
}

/// The gNB side and the xApp side on threads of their own, the sink here.
pub(super) fn stage_per_thread(
    chain: Chain<'_>,
    queue_cpis: usize,
    sink: &mut dyn CpiSink,
    observer: &mut dyn Observer,
) -> Result<ChainStats, ChainError> {
    let Chain {
        source,
        scenario,
        pacing,
        stop,
        link,
        tracking,
        mut track_sinks,
        ..
    } = chain;
    if matches!(source, Source::Remote(_)) {
        return Err(ChainError::Plan(
            "a remote source runs on one thread (Threading::OneThread)".into(),
        ));
    }
    let Some(mut tracking) = tracking else {
        return Err(ChainError::Plan(
            "Threading::StagePerThread needs a tracking stage".into(),
        ));
    };
    let q = queue_cpis.max(1);
    let (mut node, mut far): (
        Box<dyn DetectionSink + Send + '_>,
        Box<dyn DetectionSource + Send + '_>,
    ) = match link {
        Link::InProcess => {
            let (tx, rx) = queue(q);
            (Box::new(QueueLink(tx)), Box::new(QueueSource(rx)))
        }
        Link::E2 { node, xapp } => (node, xapp),
        Link::Node(_) => {
            return Err(ChainError::Plan(
                "an E2 node without its far end has no tracking side to thread".into(),
            ))
        }
    };
    let total = source.planned().unwrap_or(0);
    let mut feed = Feed::of(source);
    one_pair(
        &feed,
        "a chain with its stages on threads (`--live`, `--e2 tcp`)",
    )?;
    let stop: Option<Arc<AtomicBool>> = stop;
    let (rec_det_tx, rec_det_rx) = queue::<DetectionReport>(q);
    let (rec_set_tx, rec_set_rx) = queue::<TrackSet>(q);
    let mut st = ChainStats::default();
    let mut record_s = 0.0;
    let (gnb, xapp, recorded) = std::thread::scope(|scope| {
        let gnb = std::thread::Builder::new()
            .name("isac-gnb".into())
            .spawn_scoped(scope, move || -> Result<GnbOut, ChainError> {
                let mut out = GnbOut {
                    times: StageSeconds::default(),
                    dropped: 0,
                    stopped: false,
                };
                let mut pacer = Pacer::new(pacing);
                let stop = stop.as_deref();
                let result = (|| -> Result<(), ChainError> {
                    let mut k = 0u64;
                    loop {
                        let phy_before = out.times.phy_s;
                        let report = match feed.pull(k, &mut pacer, stop, &mut out.times)? {
                            Pull::Report(r) => *r,
                            Pull::Stopped => {
                                tracing::info!(cpi = k, "gnb: stop requested, ending the stream");
                                out.stopped = true;
                                break;
                            }
                            Pull::Ended => break,
                        };
                        if !feed.pair_reports(&report).is_empty() {
                            return Err(several_pairs(
                                "a chain with its stages on threads (`--live`, `--e2 tcp`)",
                            ));
                        }
                        out.dropped += report.dropped as u64;
                        let facts = feed.facts(out.times.phy_s - phy_before);
                        let s0 = Instant::now();
                        node.send_report_with(&report, facts)?;
                        out.times.e2_s += s0.elapsed().as_secs_f64();
                        if rec_det_tx.send(report).is_err() {
                            break;
                        }
                        k += 1;
                    }
                    Ok(())
                })();
                // End of stream either way, so the xApp side stops waiting.
                let s0 = Instant::now();
                let finished = node.finish().map_err(ChainError::from);
                out.times.e2_s += s0.elapsed().as_secs_f64();
                drop(node);
                result.and(finished)?;
                Ok(out)
            });
        let xapp = std::thread::Builder::new()
            .name("isac-xapp".into())
            .spawn_scoped(scope, move || -> Result<XappOut, ChainError> {
                let mut out = XappOut {
                    tracker_s: 0.0,
                    export_s: 0.0,
                    counters: None,
                };
                let result = (|| -> Result<(), ChainError> {
                    while let Some(report) = far.next_report()? {
                        let t0 = Instant::now();
                        let set = tracking.step(&report)?;
                        out.tracker_s += t0.elapsed().as_secs_f64();
                        let s0 = Instant::now();
                        for s in track_sinks.iter_mut() {
                            s.publish(&set)?;
                        }
                        out.export_s += s0.elapsed().as_secs_f64();
                        if rec_set_tx.send(set).is_err() {
                            break;
                        }
                    }
                    Ok(())
                })();
                drop(rec_set_tx);
                let s0 = Instant::now();
                let finished = finish_sinks(&mut track_sinks);
                out.export_s += s0.elapsed().as_secs_f64();
                result.and(finished)?;
                out.counters = Some(tracking.counters());
                Ok(out)
            });
        // The sink pairs each report with its CPI's tracks on this thread.
        let recorded = (|| -> Result<(), ChainError> {
            let mut pending: Option<TrackSet> = None;
            let mut n = 0u64;
            while let Ok(report) = rec_det_rx.recv() {
                let k = report.cpi;
                if pending.is_none() {
                    pending = rec_set_rx.recv().ok();
                }
                let set = match pending.take() {
                    Some(p) if p.cpi == k => p,
                    other => {
                        // The link lost this report: no tracks for its CPI.
                        pending = other;
                        st.lost_on_link += 1;
                        TrackSet {
                            cpi: k,
                            t: report.t,
                            records: Vec::new(),
                        }
                    }
                };
                let r0 = Instant::now();
                sink.cpi(&report, Some(&set))?;
                record_s += r0.elapsed().as_secs_f64();
                tell(
                    observer,
                    scenario,
                    total,
                    (&report, &[]),
                    &set,
                    None,
                    sink.scores(),
                );
                observer.cpi_done(n, total);
                n += 1;
            }
            st.cpis = n;
            Ok(())
        })();
        // Closing the sink's queues unblocks any stage still sending (after
        // an error here), then both sides are joined.
        drop(rec_det_rx);
        drop(rec_set_rx);
        (join("gnb", gnb), join("xapp", xapp), recorded)
    });
    let finished = sink.finish();
    recorded?;
    let gnb = gnb?;
    let xapp = xapp?;
    finished?;
    st.stages = StageSeconds {
        tracker_s: xapp.tracker_s,
        export_s: xapp.export_s,
        record_s,
        ..gnb.times
    };
    st.dropped = gnb.dropped;
    st.stopped = gnb.stopped;
    st.sensor_s = sensor_s(scenario, st.cpis);
    st.tracker = xapp.counters;
    Ok(st)
}

//! The wall-clock timeline of a replay (paper sec. cadence).
//!
//! On the wall timeline the tracker still steps on sensor time (the detections
//! and their CPI times are what they are), but publication and scoring follow
//! a wall clock: each CPI is published at its wall instant (recorded `wall_s`,
//! or sensor time x a dilation), a track store keeps each track's latest record
//! for a TTL, and metric polls every `poll_s` of wall time score the records
//! still visible against the truth at the poll's sensor-equivalent time. With
//! a 17x dilation (0.64 s CPIs arriving 10.9 s apart) and a 5 s TTL no tracker
//! can score more than `sum(min(gap, TTL)) / sum(gap)` coverage: the paper's
//! ceiling. Coast-bridging, when on, republishes confirmed tracks' predictions
//! at the polls; its horizon (`coast_bridge_max_s`) then counts wall seconds,
//! as the paper's once-per-second maintenance pass did.

use crate::error::ReplayError;
use anyhow::Result;
use isac_eval::{score, visible_at_polls, EvalConfig, Poll, RunData, Summary};
use isac_pipeline::engine::{
    Chain, ChainError, Discard, Quiet, Source, TrackStage, TrackerCounters, Tracking,
};
use isac_scenario::Scenario;
use isac_types::{DetectionReport, TrackRecord, TrackSet, TruthSample};
use std::collections::BTreeMap;

/// Wall instant and sensor time of every CPI of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct WallTimeline {
    /// Wall clock of each CPI, seconds after the first CPI.
    pub cpi_wall_s: Vec<f64>,
    /// Sensor time of each CPI, seconds.
    pub cpi_t_s: Vec<f64>,
}

impl WallTimeline {
    /// The recorded wall clock: each report's `wall_s`, relative to the first.
    /// Errors name the report (1-based line of `detections.jsonl`) with no, a
    /// non-finite or a backwards `wall_s`.
    pub fn recorded(reports: &[DetectionReport]) -> Result<WallTimeline, ReplayError> {
        let mut wall = Vec::with_capacity(reports.len());
        for (i, r) in reports.iter().enumerate() {
            let w = r.wall_s.ok_or_else(|| ReplayError::NoWallClock {
                file: isac_record::RunFile::Detections.name().into(),
                line: i + 1,
            })?;
            if !w.is_finite() {
                return Err(ReplayError::Input {
                    file: isac_record::RunFile::Detections.name().into(),
                    line: i + 1,
                    message: format!("`wall_s` must be finite, got {w}"),
                });
            }
            if let Some(&prev) = wall.last() {
                if w < prev {
                    return Err(ReplayError::Input {
                        file: isac_record::RunFile::Detections.name().into(),
                        line: i + 1,
                        message: format!("`wall_s` {w} goes backwards (previous {prev})"),
                    });
                }
            }
            wall.push(w);
        }
        let w0 = wall.first().copied().unwrap_or(0.0);
        Ok(WallTimeline {
            cpi_wall_s: wall.iter().map(|w| w - w0).collect(),
            cpi_t_s: reports.iter().map(|r| r.t).collect(),
        })
    }

    /// A simulated wall clock: sensor time after the first CPI x `dilation`.
    pub fn dilated(
        reports: &[DetectionReport],
        dilation: f64,
    ) -> Result<WallTimeline, ReplayError> {
        if !(dilation.is_finite() && dilation > 0.0) {
            return Err(ReplayError::Setting {
                field: "dilation".into(),
                message: format!("must be a positive finite factor, got {dilation}"),
            });
        }
        let t0 = reports.first().map_or(0.0, |r| r.t);
        Ok(WallTimeline {
            cpi_wall_s: reports.iter().map(|r| (r.t - t0) * dilation).collect(),
            cpi_t_s: reports.iter().map(|r| r.t).collect(),
        })
    }

    /// Wall gaps between consecutive CPIs, seconds.
    pub fn gaps_s(&self) -> Vec<f64> {
        self.cpi_wall_s.windows(2).map(|w| w[1] - w[0]).collect()
    }

    /// Sensor-equivalent time of wall instant `wall_s`: linear between the
    /// two CPIs around it (the last CPI's time at or past the last CPI).
    pub fn sensor_at(&self, wall_s: f64) -> f64 {
        let n = self.cpi_wall_s.len();
        if n == 0 {
            return 0.0;
        }
        let k = self.cpi_wall_s.partition_point(|&w| w <= wall_s);
        if k == 0 {
            return self.cpi_t_s[0];
        }
        let k = k - 1;
        if k + 1 >= n {
            return self.cpi_t_s[n - 1];
        }
        let (w0, w1) = (self.cpi_wall_s[k], self.cpi_wall_s[k + 1]);
        let (t0, t1) = (self.cpi_t_s[k], self.cpi_t_s[k + 1]);
        if w1 > w0 {
            t0 + (wall_s - w0) / (w1 - w0) * (t1 - t0)
        } else {
            t0
        }
    }

    /// Polls every `poll_s` of wall time from the first CPI to the last.
    pub fn polls(&self, poll_s: f64) -> Vec<Poll> {
        let last = self.cpi_wall_s.last().copied().unwrap_or(0.0);
        let n = (last / poll_s).floor() as u64;
        (0..=n)
            .map(|j| {
                let clock_s = j as f64 * poll_s;
                Poll {
                    clock_s,
                    frame_t: self.sensor_at(clock_s),
                }
            })
            .collect()
    }
}

/// `sum(min(gap, ttl)) / sum(gap)` over the gaps; `None` without a positive gap.
pub fn ceiling_over_gaps(gaps_s: &[f64], ttl_s: f64) -> Option<f64> {
    let total: f64 = gaps_s.iter().sum();
    (total > 0.0).then(|| gaps_s.iter().map(|g| g.min(ttl_s)).sum::<f64>() / total)
}

/// What a wall-timeline replay produced.
#[derive(Debug, Clone)]
pub struct WallRun {
    /// Every record the tracker published, sensor-stamped, in publish order.
    pub tracks: Vec<TrackRecord>,
    /// The scored view: records visible at each poll, stamped at its frame time.
    pub visible: Vec<TrackRecord>,
    /// The polls.
    pub polls: Vec<Poll>,
    /// The scored summary (with `coverage_ceiling`).
    pub summary: Summary,
    /// The tracker's counters at the end of the replay.
    pub tracker: isac_tracker::TrackerStats,
    /// Coverage ceiling over the CPIs' wall gaps.
    pub coverage_ceiling: Option<f64>,
}

/// The tracker on the wall timeline, as the engine's tracking stage: each CPI
/// is stepped on sensor time and published at its wall instant; at every
/// poll before it, coast-bridging (when on) republishes the confirmed tracks'
/// predictions still inside the bridging horizon.
struct WallTracking<'a> {
    tracking: Tracking,
    cpi_wall_s: &'a [f64],
    polls: &'a [Poll],
    next_poll: usize,
    next_cpi: usize,
    bridge_s: Option<f64>,
    /// Every published record with its wall instant, in publish order.
    published: Vec<(f64, TrackRecord)>,
    last_hit_wall: BTreeMap<u64, f64>,
    last_pub_wall: BTreeMap<u64, f64>,
}

impl WallTracking<'_> {
    /// Run the polls whose wall clock is before `wall_s`: a CPI published at
    /// `wall_s` comes after every earlier poll and before any poll at or
    /// past it.
    fn polls_until(&mut self, wall_s: f64) -> Result<(), isac_tracker::TrackerError> {
        while let Some(poll) = self.polls.get(self.next_poll) {
            if poll.clock_s >= wall_s {
                break;
            }
            self.next_poll += 1;
            let Some(cap) = self.bridge_s else {
                continue;
            };
            for r in self.tracking.tracker_mut().step_time(poll.frame_t)? {
                let fresh = self.last_pub_wall.get(&r.id) == Some(&poll.clock_s);
                let inside = self
                    .last_hit_wall
                    .get(&r.id)
                    .is_some_and(|w| poll.clock_s - w <= cap);
                if inside && !fresh {
                    self.last_pub_wall.insert(r.id, poll.clock_s);
                    self.published.push((poll.clock_s, r));
                }
            }
        }
        Ok(())
    }
}

impl TrackStage for &mut WallTracking<'_> {
    fn step(&mut self, report: &DetectionReport) -> Result<TrackSet, ChainError> {
        let w = self.cpi_wall_s[self.next_cpi];
        self.next_cpi += 1;
        self.polls_until(w)?;
        let set = self.tracking.step(report)?;
        for r in &set.records {
            if !r.coasted {
                self.last_hit_wall.insert(r.id, w);
            }
            self.last_pub_wall.insert(r.id, w);
            self.published.push((w, r.clone()));
        }
        Ok(set)
    }

    fn counters(&self) -> TrackerCounters {
        self.tracking.counters()
    }
}

/// Truth of every live target at each poll's frame time.
fn truth_at_polls(s: &Scenario, polls: &[Poll]) -> Vec<TruthSample> {
    polls
        .iter()
        .flat_map(|p| {
            s.targets.iter().filter_map(move |tg| {
                tg.trajectory
                    .state_at(p.frame_t)
                    .map(|(pos, vel)| TruthSample {
                        t: p.frame_t,
                        target: tg.name.clone(),
                        position_m: pos,
                        velocity_mps: vel,
                    })
            })
        })
        .collect()
}

/// Replay `reports` through a fresh tracker on the wall timeline `clock` and
/// score the TTL-filtered view at the polls.
///
/// Detection-level metrics (availability with and without elevation, the
/// contested fractions) are properties of the detection stream, which the
/// clock cannot change: they are taken from the CPI frames, as in a sensor
/// replay. Everything else, served fraction included (covered at a poll while
/// the latest CPI's detection was available), comes from the polls.
pub fn replay_wall(
    s: &Scenario,
    reports: &[DetectionReport],
    clock: &WallTimeline,
    ttl_s: f64,
    poll_s: f64,
    eval: &EvalConfig,
) -> Result<WallRun> {
    for (field, v) in [("ttl_s", ttl_s), ("poll_s", poll_s)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(ReplayError::Setting {
                field: field.into(),
                message: format!("must be a positive finite number of seconds, got {v}"),
            }
            .into());
        }
    }
    let polls = clock.polls(poll_s);
    let mut tracking = WallTracking {
        tracking: Tracking::new(s)?,
        cpi_wall_s: &clock.cpi_wall_s,
        polls: &polls,
        next_poll: 0,
        next_cpi: 0,
        bridge_s: s
            .tracker
            .coast_bridging
            .then_some(s.tracker.coast_bridge_max_s),
        published: Vec::new(),
        last_hit_wall: BTreeMap::new(),
        last_pub_wall: BTreeMap::new(),
    };
    // The engine steps the CPIs; the polls between them ride on the
    // tracking stage, and the ones after the last CPI run once it is done.
    let mut chain = Chain::new(Source::Recorded(reports.to_vec()));
    chain.scenario = Some(s);
    chain.tracking = Some(Box::new(&mut tracking));
    chain.run(&mut Discard, &mut Quiet)?;
    tracking.polls_until(f64::INFINITY)?;
    let stats = tracking.tracking.stats();
    let published = tracking.published;

    let visible = visible_at_polls(&published, &polls, ttl_s);
    let truth = truth_at_polls(s, &polls);
    // The latest CPI report at or before each poll, re-stamped at its frame time.
    let view_reports: Vec<DetectionReport> = polls
        .iter()
        .filter_map(|p| {
            let n = clock.cpi_wall_s.partition_point(|&w| w <= p.clock_s);
            (n > 0).then(|| DetectionReport {
                t: p.frame_t,
                ..reports[n - 1].clone()
            })
        })
        .collect();
    let g = s.geometry();
    let mut summary = score(
        &RunData {
            truth: &truth,
            tracks: &visible,
            detections: &view_reports,
            geometry: &g,
            scoring: &isac_scenario::scoring::scoring_settings(&s.tracker),
        },
        eval,
    )?;
    let cpi_truth = s.all_truth();
    let cpi = score(
        &RunData {
            truth: &cpi_truth,
            tracks: &[],
            detections: reports,
            geometry: &g,
            scoring: &isac_scenario::scoring::scoring_settings(&s.tracker),
        },
        eval,
    )?;
    for (name, t) in summary.targets.iter_mut() {
        if let Some(c) = cpi.targets.get(name) {
            t.availability = c.availability;
            t.availability_no_elevation = c.availability_no_elevation;
        }
    }
    summary.contested_fraction = cpi.contested_fraction;
    summary.contested_fraction_no_elevation = cpi.contested_fraction_no_elevation;
    summary.counts.contention_frames = cpi.counts.contention_frames;
    summary.counts.detection_reports = cpi.counts.detection_reports;
    let coverage_ceiling = ceiling_over_gaps(&clock.gaps_s(), ttl_s);
    summary.coverage_ceiling = coverage_ceiling;
    Ok(WallRun {
        tracks: published.into_iter().map(|(_, r)| r).collect(),
        visible,
        polls,
        summary,
        tracker: stats,
        coverage_ceiling,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use isac_types::{BistaticGeometry, Vec3};

    fn reports(ts: &[f64], wall: &[Option<f64>]) -> Vec<DetectionReport> {
        let g = BistaticGeometry::new(Vec3::new(-75.0, 0.0, 10.0), Vec3::new(55.0, 0.0, 1.5));
        ts.iter()
            .zip(wall)
            .enumerate()
            .map(|(k, (&t, &w))| DetectionReport {
                schema_version: isac_types::DETECTION_SCHEMA_VERSION,
                node_id: "gnb-1".to_string(),
                sequence: k as u64,
                cpi: k as u64,
                t,
                detections: vec![],
                crossers: 0,
                dropped: 0,
                geometry: g,
                pair: None,
                operating: isac_types::DetectorOperatingData::paper_reference(),
                wall_s: w,
            })
            .collect()
    }

    #[test]
    fn dilated_clock_polls_and_ceiling_by_hand() {
        // CPIs at 0.32, 0.96, 1.60 s; 17x: wall 0, 10.88, 21.76 s.
        let r = reports(&[0.32, 0.96, 1.60], &[None; 3]);
        let c = WallTimeline::dilated(&r, 17.0).unwrap();
        assert!((c.cpi_wall_s[1] - 10.88).abs() < 1e-12);
        let polls = c.polls(1.0);
        assert_eq!(polls.len(), 22); // 0, 1, ..., 21
        assert!((polls[1].frame_t - (0.32 + 1.0 / 17.0)).abs() < 1e-12);
        assert!((polls[21].frame_t - (0.32 + 21.0 / 17.0)).abs() < 1e-12);
        // Two 10.88 s gaps, TTL 5: 10 / 21.76.
        let ceil = ceiling_over_gaps(&c.gaps_s(), 5.0).unwrap();
        assert!((ceil - 10.0 / 21.76).abs() < 1e-12);
        assert_eq!(ceiling_over_gaps(&[0.64, 0.64], 5.0), Some(1.0));
        assert_eq!(ceiling_over_gaps(&[], 5.0), None);
        assert!(WallTimeline::dilated(&r, 0.0).is_err());
    }

    #[test]
    fn recorded_clock_interpolates_and_names_bad_lines() {
        let r = reports(
            &[0.32, 0.96, 1.60],
            &[Some(100.0), Some(102.0), Some(112.0)],
        );
        let c = WallTimeline::recorded(&r).unwrap();
        assert_eq!(c.cpi_wall_s, vec![0.0, 2.0, 12.0]);
        assert_eq!(c.gaps_s(), vec![2.0, 10.0]);
        assert!((c.sensor_at(1.0) - 0.64).abs() < 1e-12);
        assert!((c.sensor_at(7.0) - 1.28).abs() < 1e-12);
        assert_eq!(c.sensor_at(12.0), 1.60);
        // Gaps 2 (under the TTL) and 10 (capped at 5): 7 / 12.
        assert!((ceiling_over_gaps(&c.gaps_s(), 5.0).unwrap() - 7.0 / 12.0).abs() < 1e-12);
        let bad = reports(&[0.32, 0.96], &[Some(1.0), None]);
        let e = WallTimeline::recorded(&bad).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("wall_s"), "{e}");
        let back = reports(&[0.32, 0.96], &[Some(2.0), Some(1.0)]);
        let e = WallTimeline::recorded(&back).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("backwards"), "{e}");
    }
}

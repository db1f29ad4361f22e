//! Grouping of truth, tracks and detection reports into frames (one per CPI
//! reference time). Every record of one CPI carries the same sensor time `t`;
//! times that round to the same multiple of `time_resolution_s` are one frame.
//! The frame set is the union over all three inputs, so a CPI with tracks but
//! no truth (a target-absent scene) still scores its false tracks.

use crate::config::EvalConfig;
use crate::error::{record_err, EvalError};
use isac_types::{DetectionReport, TrackRecord, TrackStatus, TruthSample};
use std::collections::{BTreeMap, BTreeSet};

/// One frame: the records that share one CPI time.
#[derive(Debug, Clone, Default)]
pub(crate) struct Frame {
    /// Time of the first record placed in the frame, seconds.
    pub t: f64,
    /// `(target index, truth index)`, sorted by target index.
    pub truth: Vec<(usize, usize)>,
    /// Indices of scored track records, sorted by track id.
    pub tracks: Vec<usize>,
    /// Indices of this frame's detection reports, one per bistatic pair,
    /// in pair order (none, or one in a single-pair run).
    pub reports: Vec<usize>,
    /// Tentative track records of this frame left out of scoring.
    pub tentative: usize,
}

/// All frames of a run, in time order.
#[derive(Debug, Clone)]
pub(crate) struct Frames {
    /// Frames in increasing time.
    pub frames: Vec<Frame>,
    /// Tentative records at a time no other record has (counted as ignored,
    /// in no frame).
    pub orphan_tentative: usize,
}

fn key(t: f64, res: f64) -> i64 {
    (t / res).round() as i64
}

fn finite_time(record: impl Fn() -> String, t: f64) -> Result<(), EvalError> {
    if t.is_finite() {
        Ok(())
    } else {
        Err(record_err(
            record(),
            "t",
            format!("must be finite, got {t}"),
        ))
    }
}

impl Frames {
    /// Group the inputs; errors name the first record that cannot be scored.
    pub fn build(
        truth: &[TruthSample],
        tracks: &[TrackRecord],
        reports: &[DetectionReport],
        config: &EvalConfig,
    ) -> Result<Frames, EvalError> {
        let res = config.time_resolution_s;
        let names: BTreeSet<&str> = truth.iter().map(|s| s.target.as_str()).collect();
        let index: BTreeMap<&str, usize> = names.iter().enumerate().map(|(i, s)| (*s, i)).collect();
        let mut by_key: BTreeMap<i64, Frame> = BTreeMap::new();
        fn slot(by_key: &mut BTreeMap<i64, Frame>, t: f64, res: f64) -> &mut Frame {
            by_key.entry(key(t, res)).or_insert_with(|| Frame {
                t,
                ..Frame::default()
            })
        }
        for (n, s) in truth.iter().enumerate() {
            finite_time(|| format!("truth[{n}]"), s.t)?;
            if !s.position_m.is_finite() || !s.velocity_mps.is_finite() {
                return Err(record_err(
                    format!("truth[{n}] ({})", s.target),
                    "position_m/velocity_mps",
                    "must be finite",
                ));
            }
            let ti = index[s.target.as_str()];
            let f = slot(&mut by_key, s.t, res);
            if f.truth.iter().any(|&(i, _)| i == ti) {
                return Err(EvalError::Duplicate {
                    record: format!("truth[{n}]"),
                    message: format!("target {} twice at t = {}", s.target, s.t),
                });
            }
            f.truth.push((ti, n));
        }
        let mut tentative_at: BTreeMap<i64, usize> = BTreeMap::new();
        for (n, r) in tracks.iter().enumerate() {
            finite_time(|| format!("tracks[{n}]"), r.t)?;
            if r.state.iter().any(|v| !v.is_finite()) {
                return Err(record_err(
                    format!("tracks[{n}] (id {})", r.id),
                    "state",
                    "must be finite",
                ));
            }
            if r.status == TrackStatus::Tentative && !config.include_tentative {
                *tentative_at.entry(key(r.t, res)).or_default() += 1;
                continue;
            }
            let f = slot(&mut by_key, r.t, res);
            if f.tracks.iter().any(|&k| tracks[k].id == r.id) {
                return Err(EvalError::Duplicate {
                    record: format!("tracks[{n}]"),
                    message: format!("track id {} twice at t = {}", r.id, r.t),
                });
            }
            f.tracks.push(n);
        }
        for (n, r) in reports.iter().enumerate() {
            finite_time(|| format!("detections[{n}]"), r.t)?;
            let f = slot(&mut by_key, r.t, res);
            let pair = crate::incremental::pair_of(r);
            if f.reports
                .iter()
                .any(|&k| crate::incremental::pair_of(&reports[k]) == pair)
            {
                return Err(EvalError::Duplicate {
                    record: format!("detections[{n}]"),
                    message: match r.pair {
                        None => format!("two detection reports at t = {}", r.t),
                        Some(_) => format!("two detection reports of pair {pair} at t = {}", r.t),
                    },
                });
            }
            f.reports.push(n);
        }
        // Tentative records never make a frame of their own (as before); they
        // are counted in the frame their CPI already has.
        let mut orphan_tentative = 0;
        for (k, n) in tentative_at {
            match by_key.get_mut(&k) {
                Some(f) => f.tentative = n,
                None => orphan_tentative += n,
            }
        }
        let mut frames: Vec<Frame> = by_key.into_values().collect();
        for f in &mut frames {
            f.truth.sort_unstable();
            f.tracks.sort_by_key(|&k| tracks[k].id);
            f.reports
                .sort_by_key(|&k| crate::incremental::pair_of(&reports[k]));
        }
        Ok(Frames {
            frames,
            orphan_tentative,
        })
    }
}

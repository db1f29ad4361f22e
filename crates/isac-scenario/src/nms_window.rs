//! The tracker's unresolved-target window is the detector's NMS window.
//!
//! `tracker.unresolved_range_bins` / `tracker.unresolved_range_rate_bins`
//! model the suppression window of the detector's non-maximum suppression
//! (`detector.nms_range_bins` / `detector.nms_doppler_bins`). Reports now
//! state the window themselves (`DetectorOperatingData::nms`), which the
//! tracker prefers; the keys serve reports that do not (recorded before),
//! and the scenario ties them so the two can never disagree. A tracker key
//! the scenario (file plus `--set`) does not write is taken from `[detector]`;
//! one it writes must equal the detector's, or loading fails naming both.
//!
//! An explicit mismatch is refused, never tolerated: the window only stands
//! for the detector's rule (under `local-max` and `greedy` NMS alike a weaker
//! cell within the radii of a stronger one is not reported), so any other
//! value is a tracker modelling a detector that did not run. A replay keeps
//! the recorded detector, so a replay `--set` of these keys is held to it too.

use crate::error::ScenarioError;
use crate::raw::RawScenario;
use isac_phy::DetectorConfig;
use isac_tracker::TrackerConfig;
use toml::{Table, Value};

/// One `[tracker]` key tied to a `[detector]` key.
struct Tie {
    /// Key under `[tracker]`.
    tracker_key: &'static str,
    /// Key under `[detector]`.
    detector_key: &'static str,
    /// The tracker's field, in bins.
    tracker_bins: fn(&TrackerConfig) -> f64,
    /// Write the tracker's field.
    set_tracker_bins: fn(&mut TrackerConfig, f64),
    /// The detector's field, in bins.
    detector_bins: fn(&DetectorConfig) -> usize,
}

const TIES: [Tie; 2] = [
    Tie {
        tracker_key: "unresolved_range_bins",
        detector_key: "nms_range_bins",
        tracker_bins: |t| t.unresolved_range_bins,
        set_tracker_bins: |t, v| t.unresolved_range_bins = v,
        detector_bins: |d| d.nms_range_bins,
    },
    Tie {
        tracker_key: "unresolved_range_rate_bins",
        detector_key: "nms_doppler_bins",
        tracker_bins: |t| t.unresolved_range_rate_bins,
        set_tracker_bins: |t, v| t.unresolved_range_rate_bins = v,
        detector_bins: |d| d.nms_doppler_bins,
    },
];

/// Which tied tracker keys the scenario writes itself, in [`TIES`] order.
/// Read from the TOML tree after the `--set` overrides and before the
/// tracker preset is laid under it (a preset's table holds every key).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct Written([bool; 2]);

/// The tied keys `root.tracker` holds.
pub(crate) fn written(root: &Table) -> Written {
    let tracker = match root.get("tracker") {
        Some(Value::Table(t)) => Some(t),
        _ => None,
    };
    Written(TIES.map(|tie| tracker.is_some_and(|t| t.contains_key(tie.tracker_key))))
}

/// Fill every tied tracker key the scenario does not write from the
/// detector's radius.
pub(crate) fn derive(raw: &mut RawScenario, written: Written) {
    for (tie, given) in TIES.iter().zip(written.0) {
        if !given {
            let bins = (tie.detector_bins)(&raw.detector) as f64;
            (tie.set_tracker_bins)(&mut raw.tracker, bins);
        }
    }
}

/// Every tied tracker key equals its detector key; the error names the
/// tracker key and both values.
pub(crate) fn check(
    tracker: &TrackerConfig,
    detector: &DetectorConfig,
    file: &str,
) -> Result<(), ScenarioError> {
    for tie in &TIES {
        let ours = (tie.tracker_bins)(tracker);
        let theirs = (tie.detector_bins)(detector);
        if ours != theirs as f64 {
            return Err(ScenarioError::Field {
                file: file.to_string(),
                field: format!("tracker.{}", tie.tracker_key),
                message: format!(
                    "is {ours} but detector.{} is {theirs}: the tracker's unresolved-target \
                     window must be the detector's NMS window (leave tracker.{} out to take it \
                     from [detector])",
                    tie.detector_key, tie.tracker_key
                ),
            });
        }
    }
    Ok(())
}

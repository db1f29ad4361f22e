//! The per-CPI table (`metrics_per_cpi.csv`): one row per CPI with GOSPA and
//! its parts, coverage and track counts, for a recorder or a live plot.

use crate::incremental::{CpiFrameView, MetricGenerator, TargetIndex};
use serde::{Deserialize, Serialize};

/// One row of `metrics_per_cpi.csv` (columns in field order).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PerCpiRow {
    /// Frame number, from 0.
    pub cpi: u64,
    /// CPI reference time, s (`t` in the file, as in truth.csv and
    /// tracks.csv; `t_s` still read).
    #[serde(rename = "t", alias = "t_s")]
    pub t_s: f64,
    /// Targets present.
    pub truths: usize,
    /// Published track records, tentative included.
    pub live_tracks: usize,
    /// Confirmed track records.
    pub confirmed_tracks: usize,
    /// GOSPA, m.
    pub gospa_m: f64,
    /// Localisation component, m.
    pub localisation_m: f64,
    /// Missed component, m.
    pub missed_m: f64,
    /// False component, m.
    pub false_m: f64,
    /// GOSPA assignment switches since the previous CPI (full 1, half 1/2).
    pub switches: f64,
    /// Switching component, m.
    pub switching_m: f64,
    /// GOSPA with the switching penalty, m.
    pub gospa_with_switching_m: f64,
    /// Covered targets over present targets (empty when none is present).
    pub coverage: Option<f64>,
}

/// The row of one CPI.
pub fn per_cpi_row(cpi: &CpiFrameView<'_>) -> PerCpiRow {
    let m = cpi.matching;
    let n = cpi.truth.len();
    let covered = m.covered.iter().filter(|c| **c).count();
    PerCpiRow {
        cpi: cpi.index,
        // To the nanosecond: the CPI grid's sum `t0 + k T` reads 0.955, not
        // 0.9550000000000001, in the file.
        t_s: (cpi.t * 1e9).round() / 1e9,
        truths: n,
        live_tracks: cpi.live_tracks,
        confirmed_tracks: cpi.confirmed_tracks,
        gospa_m: m.gospa.total_m,
        localisation_m: m.gospa.localisation_m,
        missed_m: m.gospa.missed_m,
        false_m: m.gospa.false_m,
        switches: m.gospa_switches,
        switching_m: m.gospa_switching_m,
        gospa_with_switching_m: m.gospa_with_switching_m,
        coverage: (n > 0).then(|| covered as f64 / n as f64),
    }
}

/// Collects the rows (the whole table is its buffer, one row per CPI).
#[derive(Debug, Clone, Default)]
pub struct PerCpiTable {
    rows: Vec<PerCpiRow>,
}

impl MetricGenerator for PerCpiTable {
    type Part = Vec<PerCpiRow>;

    fn observe(&mut self, cpi: &CpiFrameView<'_>) {
        self.rows.push(per_cpi_row(cpi));
    }

    fn snapshot(&self, _: &TargetIndex) -> Vec<PerCpiRow> {
        self.rows.clone()
    }

    fn finish(self, _: &TargetIndex) -> Vec<PerCpiRow> {
        self.rows
    }
}

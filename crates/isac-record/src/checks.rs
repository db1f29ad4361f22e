//! The one set of checks every reader of a run's records applies (replay,
//! `isac score`, calibration, plots): each value in its physical range, and,
//! against a scenario's CPI grid, every CPI present once, in order and at
//! its time. A record that fails is refused naming the file, line and
//! field, never dropped.

use crate::error::RecordError;
use isac_types::{DetectionReport, TrackRecord, TruthSample};

/// Largest magnitude of a position coordinate or excess range a record may
/// carry, m (far beyond any scene a scenario accepts).
pub const MAX_RECORD_RANGE_M: f64 = 1e6;
/// Largest magnitude of a velocity component or range rate, m/s.
pub const MAX_RECORD_SPEED_MPS: f64 = 1e4;
/// Time tolerance of a JSON record (full precision) against its CPI, s.
pub const JSON_TIME_TOLERANCE_S: f64 = 1e-6;
/// Time tolerance of a CSV record (written to the millisecond), s.
pub const CSV_TIME_TOLERANCE_S: f64 = 5e-4 + 1e-9;

/// The CPI reference times a run's records lie on: CPI `k` at
/// `first_s + k step_s`, `k < cpis`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CpiGrid {
    /// CPIs of the run.
    pub cpis: u64,
    /// Reference time of CPI 0, s.
    pub first_s: f64,
    /// CPI duration, s.
    pub step_s: f64,
}

impl CpiGrid {
    /// Reference time of CPI `k`, s.
    pub fn time_s(&self, k: u64) -> f64 {
        self.first_s + k as f64 * self.step_s
    }

    /// The CPI whose time is within `tol_s` of `t_s`, if any.
    pub fn index_of(&self, t_s: f64, tol_s: f64) -> Option<u64> {
        let k = ((t_s - self.first_s) / self.step_s).round();
        if !(k >= 0.0 && k < self.cpis as f64) {
            return None;
        }
        let k = k as u64;
        ((self.time_s(k) - t_s).abs() <= tol_s).then_some(k)
    }
}

fn within(
    file: &str,
    line: usize,
    field: &str,
    v: f64,
    lo: f64,
    hi: f64,
) -> Result<(), RecordError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(RecordError::malformed(
            file,
            line,
            format!("field `{field}` = {v} is outside {lo} .. {hi}"),
        ))
    }
}

/// Every value of one detection report in its physical range.
pub fn check_report(r: &DetectionReport, file: &str, line: usize) -> Result<(), RecordError> {
    within(file, line, "t", r.t, 0.0, f64::MAX)?;
    let (rm, vm) = (MAX_RECORD_RANGE_M, MAX_RECORD_SPEED_MPS);
    for (j, d) in r.detections.iter().enumerate() {
        let f = |n: &str| format!("detections[{j}].{n}");
        within(file, line, &f("excess_range_m"), d.excess_range_m, -rm, rm)?;
        within(file, line, &f("range_rate_mps"), d.range_rate_mps, -vm, vm)?;
        within(file, line, &f("azimuth_deg"), d.azimuth_deg, -180.0, 180.0)?;
        within(
            file,
            line,
            &f("elevation_deg"),
            d.elevation_deg,
            -90.0,
            90.0,
        )?;
        within(file, line, &f("snr_db"), d.snr_db, -1e3, 1e3)?;
        within(file, line, &f("power_db"), d.power_db, -1e3, 1e3)?;
    }
    Ok(())
}

/// Every value of one track record in its physical range; the covariance
/// has a positive, finite diagonal.
pub fn check_track(r: &TrackRecord, file: &str, line: usize) -> Result<(), RecordError> {
    within(file, line, "t", r.t, 0.0, f64::MAX)?;
    for (i, &v) in r.state.iter().enumerate() {
        let (lo, hi) = if i < 3 {
            (-MAX_RECORD_RANGE_M, MAX_RECORD_RANGE_M)
        } else {
            (-MAX_RECORD_SPEED_MPS, MAX_RECORD_SPEED_MPS)
        };
        within(file, line, &format!("state[{i}]"), v, lo, hi)?;
    }
    for (i, row) in r.covariance.iter().enumerate() {
        for (j, &v) in row.iter().enumerate() {
            if !v.is_finite() || (i == j && v <= 0.0) {
                return Err(RecordError::malformed(
                    file,
                    line,
                    format!(
                        "field `covariance[{i}][{j}]` = {v} is not {}",
                        if i == j {
                            "a positive variance"
                        } else {
                            "finite"
                        }
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The reports are the run's CPIs `0 .. cpis`, each at its CPI's time: one
/// per line (line `i + 1` is CPI `i`), or in a scene of several UEs one per
/// pair, each CPI's pair 1 (or unstamped) report followed by its pairs 2, 3,
/// ... in order.
pub fn check_reports_on_grid(
    reports: &[DetectionReport],
    file: &str,
    grid: &CpiGrid,
) -> Result<(), RecordError> {
    // CPIs begun so far, and the pair of the line before.
    let (mut cpis, mut last_pair) = (0u64, 0u16);
    for (line, r) in reports.iter().enumerate().map(|(i, r)| (i + 1, r)) {
        let pair = r.pair.unwrap_or(1);
        let first = pair <= 1;
        if !first && (cpis == 0 || pair != last_pair + 1) {
            return Err(RecordError::malformed(
                file,
                line,
                format!(
                    "report of pair {pair} (cpi {}) does not follow pair {} of its CPI",
                    r.cpi,
                    pair - 1
                ),
            ));
        }
        last_pair = pair.max(1);
        let i = if first { cpis } else { cpis - 1 };
        let t = grid.time_s(i);
        if r.cpi != i || (r.t - t).abs() > JSON_TIME_TOLERANCE_S {
            return Err(RecordError::malformed(
                file,
                line,
                format!(
                    "report (cpi {}, t {}) is not CPI {i} at t {t} of the scenario",
                    r.cpi, r.t
                ),
            ));
        }
        cpis += u64::from(first);
    }
    if cpis != grid.cpis {
        return Err(RecordError::malformed(
            file,
            reports.len() + 1,
            format!(
                "{cpis} reports, but the scenario has {} CPIs (truncated run?)",
                grid.cpis
            ),
        ));
    }
    Ok(())
}

/// Each record at a CPI time of the grid, times never going backwards;
/// `line_of(i)` is record `i`'s line.
fn times_on_grid(
    times: impl Iterator<Item = f64>,
    file: &str,
    grid: &CpiGrid,
    tol_s: f64,
    line_of: impl Fn(usize) -> usize,
) -> Result<(), RecordError> {
    let mut last: Option<f64> = None;
    for (i, t) in times.enumerate() {
        if grid.index_of(t, tol_s).is_none() {
            return Err(RecordError::malformed(
                file,
                line_of(i),
                format!(
                    "field `t` = {t} is not the time of any of the scenario's {} CPIs \
                     ({} + k x {} s)",
                    grid.cpis, grid.first_s, grid.step_s
                ),
            ));
        }
        if let Some(p) = last.filter(|&p| t < p - tol_s) {
            return Err(RecordError::malformed(
                file,
                line_of(i),
                format!("field `t` = {t} goes backwards (previous {p})"),
            ));
        }
        last = Some(t);
    }
    Ok(())
}

/// Track records (`tracks.jsonl`, line `i + 1`) on the grid, in time order.
pub fn check_tracks_on_grid(
    tracks: &[TrackRecord],
    file: &str,
    grid: &CpiGrid,
) -> Result<(), RecordError> {
    times_on_grid(
        tracks.iter().map(|r| r.t),
        file,
        grid,
        JSON_TIME_TOLERANCE_S,
        |i| i + 1,
    )
}

/// Truth rows (`truth.csv`, line `i + 2` after the header) on the grid, in
/// time order.
pub fn check_truth_on_grid(
    truth: &[TruthSample],
    file: &str,
    grid: &CpiGrid,
) -> Result<(), RecordError> {
    times_on_grid(
        truth.iter().map(|r| r.t),
        file,
        grid,
        CSV_TIME_TOLERANCE_S,
        |i| i + 2,
    )
}

#[cfg(test)]
#[path = "checks_tests.rs"]
mod tests;

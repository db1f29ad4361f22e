//! A small range-Doppler map for display: the stage's port-summed power map
//! of one CPI, reordered to increasing range rate, max-pooled to at most
//! [`RdMap::MAX_ROWS`] x [`RdMap::MAX_COLS`] cells and put in dB, with the
//! CPI's CFAR detections beside it.
//!
//! The stage keeps no state between CPIs that its outputs depend on, so a
//! map taken right after [`PhyStage::process`] is the map of that CPI alone,
//! whenever it is taken.

use crate::bins::signed_bin;
use crate::stage::PhyStage;
use isac_types::DetectionReport;
use serde::{Deserialize, Serialize};

/// One CPI's range-Doppler power map, downsampled, in dB.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RdMap {
    /// CPI index.
    pub cpi: u64,
    /// Rows (range-rate cells), increasing range rate.
    pub rows: usize,
    /// Columns (excess-range cells), increasing excess range.
    pub cols: usize,
    /// Excess range of column 0's centre, m.
    pub excess_range_m0: f64,
    /// Excess range per column, m.
    pub excess_range_step_m: f64,
    /// Range rate of row 0's centre, m/s.
    pub range_rate_mps0: f64,
    /// Range rate per row, m/s.
    pub range_rate_step_mps: f64,
    /// Power per cell, dB (arbitrary reference), row-major `rows x cols`.
    pub power_db: Vec<f32>,
    /// The CPI's CFAR detections as `[excess_range_m, range_rate_mps, snr_db]`.
    pub detections: Vec<[f64; 3]>,
}

impl RdMap {
    /// Most rows kept.
    pub const MAX_ROWS: usize = 128;
    /// Most columns kept.
    pub const MAX_COLS: usize = 160;

    /// The map of the CPI `phy` just processed (its report is `report`).
    pub fn from_phy(phy: &PhyStage, report: &DetectionReport) -> RdMap {
        let (power, nd, m, start) = phy.power_map();
        let op = phy.operating();
        let direct_bin = phy.last_stats().direct_bin;
        // Row order by increasing range rate: range rate = -signed_bin * bin,
        // so signed bins from +nd/2-ish down to -nd/2.
        let signed = |r: usize| signed_bin(r, nd);
        let mut order: Vec<usize> = (0..nd).collect();
        order.sort_by_key(|&r| -signed(r));
        let fr = nd.div_ceil(Self::MAX_ROWS).max(1);
        let fc = m.div_ceil(Self::MAX_COLS).max(1);
        let rows = nd.div_ceil(fr);
        let cols = m.div_ceil(fc);
        let mut power_db = vec![f32::NEG_INFINITY; rows * cols];
        for (i, &r) in order.iter().enumerate() {
            for c in 0..m {
                let v = power[r * m + c];
                let cell = &mut power_db[(i / fr) * cols + c / fc];
                let db = 10.0 * v.max(1e-30).log10();
                if db > *cell {
                    *cell = db;
                }
            }
        }
        let rr_bin = op.range_rate_bin_mps;
        let r_bin = op.range_bin_m;
        let first_rr = -(signed(order[0]) as f64) * rr_bin;
        RdMap {
            cpi: report.cpi,
            rows,
            cols,
            excess_range_m0: (start as f64 - direct_bin) * r_bin + 0.5 * (fc as f64 - 1.0) * r_bin,
            excess_range_step_m: fc as f64 * r_bin,
            range_rate_mps0: first_rr + 0.5 * (fr as f64 - 1.0) * rr_bin,
            range_rate_step_mps: fr as f64 * rr_bin,
            power_db,
            detections: report
                .detections
                .iter()
                .map(|d| [d.excess_range_m, d.range_rate_mps, d.snr_db])
                .collect(),
        }
    }

    /// Cell `(row, col)` in dB.
    pub fn at(&self, row: usize, col: usize) -> f32 {
        self.power_db[row * self.cols + col]
    }

    /// The finite minimum and maximum power, dB (`(0, 0)` for an empty map).
    pub fn db_range(&self) -> (f32, f32) {
        let mut lo = f32::INFINITY;
        let mut hi = f32::NEG_INFINITY;
        for &v in self.power_db.iter().filter(|v| v.is_finite()) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        if lo > hi {
            (0.0, 0.0)
        } else {
            (lo, hi)
        }
    }
}

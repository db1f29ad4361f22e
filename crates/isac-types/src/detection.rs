//! The per-CPI detection report: what the PHY sensing stage hands to the E2
//! link and the tracker. One line of `detections.jsonl` is one report.

use crate::geometry::{BistaticGeometry, Measurement};
use serde::{Deserialize, Serialize};

/// One detection in the detector's own convention (excess range, degrees).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    /// Excess bistatic range `|d_G| + |d_U| - L`, metres (sub-bin interpolated).
    pub excess_range_m: f64,
    /// Bistatic range rate, m/s (sub-bin interpolated).
    pub range_rate_mps: f64,
    /// Cone-angle azimuth, degrees.
    pub azimuth_deg: f64,
    /// Elevation, degrees.
    pub elevation_deg: f64,
    /// Cell SNR against the CFAR noise estimate, dB.
    pub snr_db: f64,
    /// Port-summed cell power, dB (arbitrary reference: the map's own scale).
    #[serde(default)]
    pub power_db: f64,
    /// Range bin of the peak cell.
    #[serde(default)]
    pub range_bin: u32,
    /// Doppler bin of the peak cell (0 .. N_dop, FFT order).
    #[serde(default)]
    pub doppler_bin: u32,
}

impl Detection {
    /// The detection in the tracker's convention: total range (the baseline
    /// added back, minus any range-bias correction already applied by the caller),
    /// radians.
    pub fn to_measurement(&self, geometry: &BistaticGeometry, range_bias_m: f64) -> Measurement {
        Measurement {
            total_range_m: self.excess_range_m + geometry.baseline_m() + range_bias_m,
            range_rate_mps: self.range_rate_mps,
            azimuth_rad: self.azimuth_deg.to_radians(),
            elevation_rad: self.elevation_deg.to_radians(),
        }
    }
}

/// Everything the sensing node reports for one CPI.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DetectionReport {
    /// CPI index on the sensor timeline.
    pub cpi: u64,
    /// Sensor-timeline reference time of the CPI, seconds: the mean of its
    /// occasion times (`Scenario::cpi_time_s`), shared with truth and tracks.
    pub t: f64,
    /// Reported detections, strongest first.
    pub detections: Vec<Detection>,
    /// Raw CFAR threshold crossings before non-maximum suppression.
    pub crossers: usize,
    /// Cells or detections lost to any capacity cap in this CPI.
    pub dropped: usize,
    /// The bistatic pair that produced the report.
    pub geometry: BistaticGeometry,
    /// Wall-clock time at which the report was produced (Unix seconds), where it exists.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_s: Option<f64>,
}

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
    /// How the array resolved this detection's cell; `None` for the
    /// one-detection-per-peak rule (and in files written before the field).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resolution: Option<CellResolution>,
    /// A hover (rotor) detection (`detector.hover`): a body inside the
    /// zero-Doppler notch found from its rotors' energy outside it. Its
    /// `range_rate_mps` is 0 (the body's rate is only known to lie inside
    /// the notch, `|rate| < notch_halfwidth_mps`) and `doppler_bin` is 0.
    /// Absent (false) for every other detection and in older files.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub hover: bool,
    /// The range rate unfolded by the staggered SRS pair
    /// (`waveform.stagger_offset_s`): the fold of `range_rate_mps` the two
    /// resources' phase picks. Absent with one resource (the default), for
    /// hover detections and in older files.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unfolded: Option<UnfoldedRate>,
}

/// A detection's range rate unfolded by a staggered SRS pair: the fine
/// (folded) `range_rate_mps` plus `fold` unambiguous intervals, the fold the
/// coarse rate from the two resources' phase difference points to.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnfoldedRate {
    /// Unfolded bistatic range rate `range_rate_mps + fold x I`, m/s (`I` the
    /// report's `range_rate_interval_mps`).
    pub range_rate_mps: f64,
    /// The fold `k`.
    pub fold: i32,
    /// How clearly the coarse rate picks the fold, 0..1: `1 - |coarse -
    /// unfolded| / (I / 2)` (1: on the fold; 0: halfway to the next).
    pub margin: f64,
}

impl UnfoldedRate {
    /// The margin from which a fold is stated resolved: the coarse rate
    /// within a quarter interval of the chosen fold.
    pub const RESOLVED_MARGIN: f64 = 0.5;

    /// The fold is resolved (margin at least [`UnfoldedRate::RESOLVED_MARGIN`]).
    pub fn is_resolved(&self) -> bool {
        self.margin >= Self::RESOLVED_MARGIN
    }
}

/// How a range-Doppler cell's snapshot was resolved into sources by the
/// array (`detector.resolve = "angle"` or `"clean"`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellResolution {
    /// Sources fitted in the cell: 1 = alone, N > 1 = one of N.
    pub sources: u32,
    /// The fit's residual energy over the cell's noise (ports x per-port noise), dB.
    pub residual_db: f64,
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

/// Version of the [`DetectionReport`] layout. A reader refuses a report whose
/// version it does not know rather than guessing at missing fields.
pub const DETECTION_SCHEMA_VERSION: u32 = 2;

/// One-sigma measurement errors of the four observables, in the detector's
/// units (metres, m/s, degrees). The one sigma type of the workspace: the
/// detector reports its characterized spread with it, the tracker's constant
/// noise model and the evaluation's gates read it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasurementSigmas {
    /// Range sigma, m (excess and total range share it).
    pub range_m: f64,
    /// Range-rate sigma, m/s.
    pub range_rate_mps: f64,
    /// Cone-angle azimuth sigma, degrees.
    pub azimuth_deg: f64,
    /// Elevation sigma, degrees.
    pub elevation_deg: f64,
}

impl MeasurementSigmas {
    /// The paper's Table params sigmas: 6.0 m, 0.89 m/s, 6.2 deg, 9.3 deg.
    pub const PAPER: MeasurementSigmas = MeasurementSigmas {
        range_m: 6.0,
        range_rate_mps: 0.89,
        azimuth_deg: 6.2,
        elevation_deg: 9.3,
    };
}

impl Default for MeasurementSigmas {
    fn default() -> Self {
        MeasurementSigmas::PAPER
    }
}

/// The receive array as the sensing node knows it: element counts and
/// spacing, so a consumer can reason about angular resolution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ArrayGeometry {
    /// Element rows (the elevation baseline), >= 1.
    pub rows: u32,
    /// Element columns (the azimuth baseline), >= 1.
    pub columns: u32,
    /// Element spacing, m.
    pub spacing_m: f64,
    /// Carrier wavelength, m.
    pub wavelength_m: f64,
}

/// How the detector's non-maximum suppression merges CFAR crossings
/// (`detector.nms_mode`, and what a report states of it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NmsMode {
    /// A crossing survives only if no cell of the map in its NMS window,
    /// crossing or not, is larger (the paper's "NMS-merged"; the default).
    LocalMax,
    /// Greedy over crossings only: the strongest crossing suppresses weaker
    /// crossings within the radius (the chain's behaviour before issue 11).
    Greedy,
    /// Local maxima of their 3 x 3 neighbourhood, kept unless a stronger
    /// echo's Hann response predicts them to within the lobe margin
    /// (`isac_dsp::localmax::is_lobe_resolved`): separates echoes closer
    /// than the window (diagonal neighbours in range and Doppler) without
    /// splitting one echo's flanks. Needs Hann windows on both axes.
    Lobe,
}

/// The detector's non-maximum suppression, as a consumer needs it to know
/// which of two close targets can be reported (a tracker's unresolved-target
/// model).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NmsWindow {
    /// Half-window in range bins of the map.
    pub range_bins: u32,
    /// Half-window in Doppler (range-rate) bins of the map.
    pub doppler_bins: u32,
    /// The rule.
    pub rule: NmsMode,
    /// The lobe rule's margin, dB (0 under the other rules).
    pub lobe_margin_db: f64,
}

/// What the detector tells its consumers about how it operates: what a
/// tracker or C2 adapter behind a real sensing node would learn from the
/// node, never from the scenario or the truth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DetectorOperatingData {
    /// Zero-Doppler notch half-width, m/s: nothing slower is ever reported.
    pub notch_halfwidth_mps: f64,
    /// Nominal CFAR probability of false alarm per cell.
    pub pfa_nominal: f64,
    /// Range resolution `c / B`, m.
    pub range_resolution_m: f64,
    /// Range bin of the (zero-padded) range transform, m.
    pub range_bin_m: f64,
    /// Range-rate resolution `lambda / T_CPI`, m/s.
    pub range_rate_resolution_mps: f64,
    /// Range-rate bin of the Doppler transform, m/s.
    pub range_rate_bin_mps: f64,
    /// Excess-range gate processed, `[min, max]` m.
    pub range_gate_m: [f64; 2],
    /// Characterized one-sigma measurement errors.
    pub sigmas: MeasurementSigmas,
    /// The receive array.
    pub array: ArrayGeometry,
    /// Its non-maximum suppression (absent in reports written before it was
    /// carried, and in synthetic reports no detector produced).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nms: Option<NmsWindow>,
    /// Unambiguous range-rate interval `lambda / T_SRS`, m/s: the span of the
    /// Doppler transform (`doppler_fft_size x range_rate_bin_mps`), the
    /// period at which a reported range rate folds (reported in
    /// `[-I/2, I/2)`, a true rate `v` as `v - k I`). Absent in reports
    /// written before it was carried; a tracker then treats range rate as
    /// unfolded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range_rate_interval_mps: Option<f64>,
}

impl DetectorOperatingData {
    /// Wrap a range-rate difference into the report's unambiguous interval
    /// `[-I/2, I/2)`; unchanged (bit for bit) when it is already inside or
    /// the report states no interval.
    pub fn wrap_range_rate_mps(&self, dv: f64) -> f64 {
        match self.range_rate_interval_mps {
            Some(i) => wrap_into_interval(dv, i),
            None => dv,
        }
    }
    /// The reference scenario's operating data (DESIGN.md section 2: 624 tones
    /// at 60 kHz, 4096-point range and 128-point Doppler transforms, 64
    /// occasions every 10 ms at 3319.68 MHz, a 2x4 half-wavelength array, the
    /// paper's sigmas), for synthetic reports that no detector produced.
    pub fn paper_reference() -> DetectorOperatingData {
        let wavelength_m = crate::consts::SPEED_OF_LIGHT_MPS / 3_319.68e6;
        let tone_spacing_hz = 60e3;
        DetectorOperatingData {
            notch_halfwidth_mps: 0.42,
            pfa_nominal: 1e-4,
            range_resolution_m: crate::consts::SPEED_OF_LIGHT_MPS / (624.0 * tone_spacing_hz),
            range_bin_m: crate::consts::SPEED_OF_LIGHT_MPS / (4096.0 * tone_spacing_hz),
            range_rate_resolution_mps: wavelength_m / 0.64,
            range_rate_bin_mps: wavelength_m / (128.0 * 0.01),
            range_gate_m: [2.0, 250.0],
            sigmas: MeasurementSigmas::PAPER,
            array: ArrayGeometry {
                rows: 2,
                columns: 4,
                spacing_m: 0.5 * wavelength_m,
                wavelength_m,
            },
            nms: None,
            range_rate_interval_mps: Some(wavelength_m / 0.01),
        }
    }
}

/// Wrap `x` into `[-i/2, i/2)`: unchanged (bit for bit) when already
/// inside, or when `i` is not a positive finite number.
pub fn wrap_into_interval(x: f64, i: f64) -> f64 {
    if !(i.is_finite() && i > 0.0) || (-0.5 * i..0.5 * i).contains(&x) {
        return x;
    }
    let w = (x + 0.5 * i).rem_euclid(i) - 0.5 * i;
    // rem_euclid can round up to i itself for x a hair below a boundary.
    if w >= 0.5 * i {
        w - i
    } else {
        w
    }
}

/// Everything the sensing node reports for one CPI.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DetectionReport {
    /// Layout version, [`DETECTION_SCHEMA_VERSION`] when written by this build.
    pub schema_version: u32,
    /// Identifier of the sensing node (gNB / receiver) that made the report.
    pub node_id: String,
    /// Per-node sequence number, +1 per report, so a consumer can count gaps.
    pub sequence: u64,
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
    /// Which of the scene's bistatic pairs made it: the 1-based index of
    /// its UE. Absent in a single-pair scene and in reports written before
    /// it was carried (read as pair 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pair: Option<u16>,
    /// How the detector operates (notch, Pfa, resolution, sigmas, array).
    pub operating: DetectorOperatingData,
    /// Wall-clock time at which the report was produced (Unix seconds), where it exists.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_s: Option<f64>,
}

impl DetectionReport {
    /// An empty report of the current schema for one CPI of one node.
    pub fn empty(
        node_id: &str,
        sequence: u64,
        cpi: u64,
        t: f64,
        geometry: BistaticGeometry,
        operating: DetectorOperatingData,
    ) -> DetectionReport {
        DetectionReport {
            schema_version: DETECTION_SCHEMA_VERSION,
            node_id: node_id.to_string(),
            sequence,
            cpi,
            t,
            detections: Vec::new(),
            crossers: 0,
            dropped: 0,
            geometry,
            pair: None,
            operating,
            wall_s: None,
        }
    }
}

#[cfg(test)]
mod wrap_tests {
    use super::wrap_into_interval;

    #[test]
    fn wrapping_into_the_interval_by_hand() {
        // I = 9 m/s: [-4.5, 4.5).
        assert_eq!(wrap_into_interval(3.0, 9.0), 3.0);
        assert_eq!(wrap_into_interval(-4.5, 9.0), -4.5);
        assert_eq!(wrap_into_interval(4.5, 9.0), -4.5);
        assert_eq!(wrap_into_interval(6.0, 9.0), -3.0);
        assert_eq!(wrap_into_interval(-6.0, 9.0), 3.0);
        assert_eq!(wrap_into_interval(20.0, 9.0), 2.0);
        assert_eq!(wrap_into_interval(-14.0, 9.0), 4.0);
        // Bit for bit inside; no interval, no wrapping.
        let x = 0.1 + 0.2;
        assert_eq!(wrap_into_interval(x, 9.0).to_bits(), x.to_bits());
        assert_eq!(wrap_into_interval(20.0, 0.0), 20.0);
        assert_eq!(wrap_into_interval(20.0, f64::NAN), 20.0);
    }
}

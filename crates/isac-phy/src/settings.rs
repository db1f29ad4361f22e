//! [`PhySettings`]: everything the sensing stage is built from — its own
//! `[detector]` settings plus the waveform and array facts a deployed
//! receiver is configured with. Nothing here comes from the channel
//! emulator's settings or from the targets: the scenario reader composes it
//! (`Scenario::phy_settings`), and a stage fed by a real radio would fill it
//! from the cell's configuration.

use crate::bins::signed_bin;
use crate::config::DetectorConfig;
use isac_dsp::cfar::CfarWindow;
use isac_types::{BistaticGeometry, FieldError};
use serde::Serialize;

/// The validated inputs of [`crate::PhyStage::new`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhySettings {
    /// The `[detector]` section.
    pub detector: DetectorConfig,
    /// The bistatic pair (gNB array phase centre and frame, UE).
    pub geometry: BistaticGeometry,
    /// Array rows (elevation baseline).
    pub rows: usize,
    /// Array columns (azimuth baseline).
    pub columns: usize,
    /// Element spacing, wavelengths.
    pub spacing_wavelengths: f64,
    /// Carrier frequency, Hz.
    pub carrier_hz: f64,
    /// Carrier wavelength, m.
    pub wavelength_m: f64,
    /// SRS occasions per CPI (slow time).
    pub occasions: usize,
    /// SRS period, s.
    pub srs_period_s: f64,
    /// Baseband offset of each SRS tone from the carrier, Hz (ascending).
    pub tone_offsets_hz: Vec<f64>,
    /// Range (inverse) DFT size.
    pub range_fft_size: usize,
    /// Doppler FFT size.
    pub doppler_fft_size: usize,
    /// Range bin, m.
    pub range_bin_m: f64,
    /// Range resolution `c / B`, m.
    pub range_resolution_m: f64,
    /// Range-rate bin, m/s.
    pub doppler_bin_mps: f64,
    /// Range-rate resolution `lambda / T_CPI`, m/s.
    pub doppler_resolution_mps: f64,
    /// Excess-range gate processed, `(min, max)` m, resolved.
    pub range_gate_m: (f64, f64),
    /// Staggered periodicity: the second SRS resource's offset after the
    /// first, s (`waveform.stagger_offset_s`; `None`: one resource). The
    /// stage forms the second resource's maps from `CpiFrame::second` and
    /// unfolds each detection's range rate (docs/phy.md, "Staggered periodicity").
    pub stagger_offset_s: Option<f64>,
}

impl PhySettings {
    /// Receive ports (`rows x columns`).
    pub fn ports(&self) -> usize {
        self.rows * self.columns
    }

    /// Number of SRS tones.
    pub fn tones(&self) -> usize {
        self.tone_offsets_hz.len()
    }

    /// The one validator of the stage's settings; errors name the dotted
    /// scenario key (`detector.*`, `waveform.*`, `gnb.*`).
    pub fn validate(&self) -> Result<(), FieldError> {
        let d = &self.detector;
        d.validate().map_err(|e| e.in_section("detector"))?;
        if let Some(s) = self.stagger_offset_s {
            if !(s.is_finite() && s > 0.0 && s < self.srs_period_s) {
                return Err(FieldError::new(
                    "waveform.stagger_offset_s",
                    format!(
                        "must lie strictly between 0 and the SRS period {} s, got {s}",
                        self.srs_period_s
                    ),
                ));
            }
        }
        let (occ, nd, nr) = (self.occasions, self.doppler_fft_size, self.range_fft_size);
        // Every detection carries a measured azimuth and elevation: with one
        // row (or column) the interferometer has no vertical (horizontal)
        // baseline, and a 0 deg placeholder would be reported as measured.
        if self.rows < 2 {
            return Err(FieldError::new(
                "gnb.rows",
                format!(
                    "the interferometric angle estimator needs at least 2 rows to measure elevation, got {}",
                    self.rows
                ),
            ));
        }
        if self.columns < 2 {
            return Err(FieldError::new(
                "gnb.columns",
                format!(
                    "the interferometric angle estimator needs at least 2 columns to measure azimuth, got {}",
                    self.columns
                ),
            ));
        }
        if self.tones() == 0 {
            return Err(FieldError::new("waveform.srs_prbs", "no SRS tones"));
        }
        if nd < occ {
            return Err(FieldError::new(
                "waveform.doppler_fft_size",
                format!("{nd} is below the {occ} occasions per CPI"),
            ));
        }
        if nr < self.tones() {
            return Err(FieldError::new(
                "waveform.range_fft_size",
                format!("must be at least the {} SRS tones", self.tones()),
            ));
        }
        if d.clutter_rank > occ {
            return Err(FieldError::new(
                "detector.clutter_rank",
                format!("{} exceeds the {occ} occasions", d.clutter_rank),
            ));
        }
        let cw = self.cfar_window();
        // Window sizes in u128: guard and train cells come from the file
        // unbounded, and their sum doubled must not wrap.
        let window_rows = 2 * cw.guard_doppler as u128 + 2 * cw.train_doppler as u128 + 1;
        if window_rows > nd as u128 {
            return Err(FieldError::new(
                "detector.cfar_train_doppler",
                format!("CFAR window of {window_rows} Doppler rows does not fit in {nd} bins"),
            ));
        }
        let (lo, hi) = self.range_gate_m;
        if !(lo.is_finite() && hi.is_finite() && hi > lo) {
            return Err(FieldError::new(
                "detector.range_gate_max_m",
                format!("gate {lo} .. {hi} m is empty"),
            ));
        }
        let gate_bins = ((hi - lo) / self.range_bin_m).ceil();
        if gate_bins >= nr as f64 {
            return Err(FieldError::new(
                "detector.range_gate_max_m",
                format!(
                    "gate {lo} .. {hi} m is {gate_bins:.4e} range bins of {} m, more than the \
                     {nr}-point range transform",
                    self.range_bin_m
                ),
            ));
        }
        let (gate_cols, _) = self.gate_columns();
        let map_cols = gate_cols as u128 + 2 * cw.guard_range as u128 + 2 * cw.train_range as u128;
        if map_cols > nr as u128 {
            // Name the key the user most likely set: the CFAR's range support
            // when the gate alone fits, the gate otherwise.
            let key = if gate_cols <= nr {
                "detector.cfar_train_range"
            } else {
                "detector.range_gate_max_m"
            };
            return Err(FieldError::new(
                key,
                format!(
                    "gate ({gate_cols} bins) plus CFAR support ({} bins each side) is {map_cols} bins, \
                     more than the {nr}-point range transform",
                    cw.guard_range as u128 + cw.train_range as u128
                ),
            ));
        }
        if !d.range_walk.is_off() {
            // The walk is read from the map's CFAR support either side of
            // the gate: the farthest shift (the outermost fold at an end
            // occasion, plus the interpolator's taps) must stay inside it.
            let bins = self.range_walk_max_shift_bins();
            let support = cw.half_range() as f64;
            if bins > support {
                return Err(FieldError::new(
                    "detector.range_walk_folds",
                    format!(
                        "{} folds walk {bins:.1} range bins from the CPI's reference time, more than \
                         the {support} bins of CFAR support beside the gate",
                        d.range_walk_folds
                    ),
                ));
            }
        }
        let notch = d.notch_halfwidth_mps;
        let any_row =
            (0..nd).any(|r| (signed_bin(r, nd) as f64 * self.doppler_bin_mps).abs() >= notch);
        if !any_row {
            return Err(FieldError::new(
                "detector.notch_halfwidth_mps",
                "the notch blanks every Doppler bin",
            ));
        }
        Ok(())
    }

    /// The farthest a keystone hypothesis reads from a map column, bins: the
    /// outermost fold's walk plus half the interval's, at an end occasion,
    /// plus the interpolator's and the derivative's taps.
    pub fn range_walk_max_shift_bins(&self) -> f64 {
        let half_cpi = 0.5 * (self.occasions as f64 - 1.0) * self.srs_period_s;
        let interval = self.doppler_fft_size as f64 * self.doppler_bin_mps;
        let rate = (self.detector.range_walk_folds as f64 + 0.5) * interval;
        rate * half_cpi / self.range_bin_m + 4.0
    }

    /// The OS-CFAR window of the `[detector]` section.
    pub fn cfar_window(&self) -> CfarWindow {
        let d = &self.detector;
        CfarWindow {
            guard_range: d.cfar_guard_range,
            guard_doppler: d.cfar_guard_doppler,
            train_range: d.cfar_train_range,
            train_doppler: d.cfar_train_doppler,
        }
    }

    /// Range bins tested (the gate) and held (gate plus CFAR support).
    pub fn gate_columns(&self) -> (usize, usize) {
        let (lo, hi) = self.range_gate_m;
        // Saturating: `validate` refuses any gate or window this would clip.
        let gate_cols = (((hi - lo) / self.range_bin_m).ceil() as usize).saturating_add(1);
        let half = self.cfar_window().half_range();
        (gate_cols, gate_cols.saturating_add(half.saturating_mul(2)))
    }

    /// Reference time of CPI `k`: the mean of its occasion times, s.
    pub fn cpi_time_s(&self, cpi: u64) -> f64 {
        self.occasion_time_s(cpi, 0) + 0.5 * (self.occasions as f64 - 1.0) * self.srs_period_s
    }

    /// CPI duration, s.
    pub fn cpi_duration_s(&self) -> f64 {
        self.occasions as f64 * self.srs_period_s
    }

    /// Sensor time of occasion `n` of CPI `k`, s.
    pub fn occasion_time_s(&self, cpi: u64, occasion: usize) -> f64 {
        (cpi as f64 * self.occasions as f64 + occasion as f64) * self.srs_period_s
    }
}

//! `[detector]`: the PHY sensing stage's settings (Table params of the
//! paper), owned by the PHY. Every field is a dotted key `detector.<name>`;
//! [`DetectorConfig::validate`] checks what needs nothing else, and
//! [`crate::PhySettings::validate`] what needs the waveform and array too.

use isac_types::{FieldError, MeasurementSigmas};
use serde::{Deserialize, Serialize};

/// How the detector sizes its raw crosser list and its report cap.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CapacityMode {
    /// The paper's instrumentation fix: both capacities derived from a declared
    /// target count (560 / 18 at N_T = 3). Keeps the strongest when full.
    Declared,
    /// Ours: no declared count, no fixed buffer; any cap that binds is counted.
    Adaptive,
}

/// How NMS merges CFAR crossings (`detector.nms_mode`); the reports state
/// it in their operating data, so the type is `isac_types`'.
pub use isac_types::NmsMode;

/// How the detector turns CFAR crossings into detections (`detector.resolve`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ResolveMode {
    /// One detection per NMS survivor, one interferometric angle each (the default).
    #[default]
    LocalMax,
    /// Per NMS survivor, an array fit of 1 to 3 sources (model order by a
    /// residual test against the cell's noise): one detection per source.
    Angle,
    /// Successive cancellation: the strongest remaining crossing is fitted
    /// as in `angle`, each source's full range x Doppler response is
    /// subtracted from the cube, and the crossings are looked at again.
    Clean,
}

impl ResolveMode {
    /// True for the default (kept out of serialized settings, so outputs of
    /// the default are unchanged).
    pub fn is_local_max(&self) -> bool {
        *self == ResolveMode::LocalMax
    }
}

/// Where the OS-CFAR tests (`detector.domain`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DetectionDomain {
    /// The ports' power sum per range-Doppler cell (non-coherent; the default).
    #[default]
    RangeDoppler,
    /// Range x Doppler x beam: each cell's best beam of a zero-padded 2-D
    /// spatial DFT of its port snapshot against the range-Doppler training
    /// cells, with `detector.pfa` per range-Doppler cell over all beams
    /// (docs/phy.md, "Detecting in the angle domain").
    Angle,
}

impl DetectionDomain {
    /// True for the default (kept out of serialized settings).
    pub fn is_range_doppler(&self) -> bool {
        *self == DetectionDomain::RangeDoppler
    }
}

/// Range-walk compensation in the range-Doppler formation (`detector.range_walk`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RangeWalkMode {
    /// The occasions are summed at fixed range bins (the default): an echo
    /// that moves across cells within the CPI smears.
    #[default]
    Off,
    /// Each Doppler row and fold hypothesis sums the occasions along its
    /// own walk (keystone plus the per-fold residual), the most focused
    /// hypothesis per cell kept (docs/phy.md, "Range walk").
    Keystone,
}

impl RangeWalkMode {
    /// True for the default (kept out of serialized settings).
    pub fn is_off(&self) -> bool {
        *self == RangeWalkMode::Off
    }
}

/// Most fold hypotheses each side of the reported fold `detector.range_walk_folds` takes.
pub const MAX_RANGE_WALK_FOLDS: usize = 10;

/// Taper applied before a transform.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WindowKind {
    /// No taper (best resolution, -13 dB sidelobes).
    Rect,
    /// Hann (-31 dB sidelobes, 1.5x main lobe).
    Hann,
    /// Blackman-Harris 4-term (-92 dB sidelobes).
    Blackman,
}

/// PHY sensing settings. Every field is a dotted key `detector.<name>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DetectorConfig {
    /// Clutter-deflation rank K_c (slow-time directions removed per port).
    pub clutter_rank: usize,
    /// Power-iteration steps per deflated direction.
    pub power_iterations: usize,
    /// Window over tones before the range transform.
    pub range_window: WindowKind,
    /// Window over occasions before the Doppler transform.
    pub doppler_window: WindowKind,
    /// Smallest excess range processed after the range transform, m.
    pub range_gate_min_m: f64,
    /// Largest excess range processed, m. Default (`None`): derived from the
    /// surveillance volume the scenario declares (the farthest corner of the
    /// scene boundary at min(scene ceiling, 150 m)); never from the targets.
    pub range_gate_max_m: Option<f64>,
    /// OS-CFAR order statistic as a fraction of the training cells (0.75 = 75th percentile).
    pub cfar_percentile: f64,
    /// OS-CFAR guard cells each side in range.
    pub cfar_guard_range: usize,
    /// OS-CFAR guard cells each side in Doppler.
    pub cfar_guard_doppler: usize,
    /// OS-CFAR training cells each side in range (outside the guard).
    pub cfar_train_range: usize,
    /// OS-CFAR training cells each side in Doppler (outside the guard).
    pub cfar_train_doppler: usize,
    /// Nominal probability of false alarm per cell.
    pub pfa: f64,
    /// Calibration offset added to the closed-form threshold, dB. The default
    /// 0.2 dB is calibrated on the target-absent scene (realized Pfa 9.7e-5 at
    /// nominal 1e-4 over 768 CPIs; see docs/phy.md): the closed form assumes
    /// independent training cells, the zero-padded map's are correlated.
    pub cfar_offset_db: f64,
    /// Zero-Doppler notch half-width, m/s: cells with |range rate| under it are never reported.
    pub notch_halfwidth_mps: f64,
    /// NMS radius in range bins: a local maximum suppresses weaker cells within it.
    pub nms_range_bins: usize,
    /// NMS radius in Doppler bins (the Doppler window).
    pub nms_doppler_bins: usize,
    /// NMS rule: `local-max` (default), `greedy` or `lobe`.
    pub nms_mode: NmsMode,
    /// Resolution rule: `local-max` (default), `angle` or `clean`.
    #[serde(skip_serializing_if = "ResolveMode::is_local_max")]
    pub resolve: ResolveMode,
    /// Detection domain: `range-doppler` (default) or `angle`.
    #[serde(skip_serializing_if = "DetectionDomain::is_range_doppler")]
    pub domain: DetectionDomain,
    /// `lobe` NMS: how far above a stronger echo's predicted response (dB) a
    /// peak must stand to be reported as a second echo.
    pub nms_lobe_margin_db: f64,
    /// Restrict the deflation's slow-time direction to the bins inside the
    /// zero-Doppler notch, so a moving echo cannot leak into the static estimate
    /// and leave a ghost at the direct path's range (default on; docs/phy.md).
    pub deflation_lowpass: bool,
    /// Capacity mode.
    pub capacity_mode: CapacityMode,
    /// Declared target count N_T (used only in `declared` mode).
    pub declared_targets: usize,
    /// Declared mode raw crosser list: `raw_list_base + raw_list_per_target * N_T`.
    pub raw_list_base: usize,
    /// See `raw_list_base`.
    pub raw_list_per_target: usize,
    /// Declared mode report cap: `detections_base + detections_per_target * N_T`.
    pub detections_base: usize,
    /// See `detections_base`.
    pub detections_per_target: usize,
    /// Declared mode: fixed raw list size instead of the derived one (the paper's old 64).
    pub raw_list_override: Option<usize>,
    /// Adaptive mode safety cap on reported detections per CPI (counted when it binds).
    pub adaptive_max_detections: usize,
    /// Per-occasion timing / common-phase synchronisation to the direct path
    /// before deflation. Off by default: a receiver configures its sync, it
    /// does not learn it from the emulator (turn it on with impairments).
    pub occasion_sync: bool,
    /// Identifier this sensing node puts in every report (`DetectionReport::node_id`).
    pub node_id: String,
    /// The detector's characterized one-sigma measurement errors, reported to
    /// consumers in every report's operating data (default: the paper's Table
    /// params; `isac calibrate` measures ours).
    pub measurement_sigmas: MeasurementSigmas,
    /// Hover detector: also test each range cell's energy outside the notch
    /// (summed over Doppler and ports) against a range CFAR, and report a
    /// body inside the notch found from its rotors (`Detection::hover`,
    /// docs/phy.md "Hover detector"). Off by default.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub hover: bool,
    /// Range-walk compensation: `off` (default) or `keystone` (docs/phy.md,
    /// "Range walk").
    #[serde(skip_serializing_if = "RangeWalkMode::is_off")]
    pub range_walk: RangeWalkMode,
    /// Fold hypotheses each side of the reported one the keystone also
    /// focuses (`0..=10`; range rates `v + k lambda / T`, `|k| <= N`): a
    /// target whose range rate folds `k` times walks `k lambda / T` more than
    /// its reported rate says. Needs `range_walk = "keystone"`.
    #[serde(skip_serializing_if = "is_zero")]
    pub range_walk_folds: usize,
}

fn is_zero(v: &usize) -> bool {
    *v == 0
}

impl Default for DetectorConfig {
    fn default() -> Self {
        DetectorConfig {
            clutter_rank: 1,
            power_iterations: 8,
            range_window: WindowKind::Hann,
            doppler_window: WindowKind::Hann,
            range_gate_min_m: 2.0,
            range_gate_max_m: None,
            cfar_percentile: 0.75,
            cfar_guard_range: 14,
            cfar_guard_doppler: 5,
            cfar_train_range: 28,
            cfar_train_doppler: 8,
            pfa: 1e-4,
            cfar_offset_db: 0.2,
            notch_halfwidth_mps: 0.42,
            nms_range_bins: 14,
            nms_doppler_bins: 5,
            nms_mode: NmsMode::LocalMax,
            resolve: ResolveMode::LocalMax,
            domain: DetectionDomain::RangeDoppler,
            nms_lobe_margin_db: 3.0,
            deflation_lowpass: true,
            capacity_mode: CapacityMode::Adaptive,
            declared_targets: 3,
            raw_list_base: 512,
            raw_list_per_target: 16,
            detections_base: 0,
            detections_per_target: 6,
            raw_list_override: None,
            adaptive_max_detections: 256,
            occasion_sync: false,
            node_id: "gnb-1".to_string(),
            measurement_sigmas: MeasurementSigmas::PAPER,
            hover: false,
            range_walk: RangeWalkMode::Off,
            range_walk_folds: 0,
        }
    }
}

impl DetectorConfig {
    /// Declared-mode raw crosser list size (560 at N_T = 3).
    pub fn declared_raw_list(&self) -> usize {
        self.raw_list_override
            .unwrap_or(self.raw_list_base + self.raw_list_per_target * self.declared_targets)
    }

    /// Declared-mode report cap (18 at N_T = 3).
    pub fn declared_max_detections(&self) -> usize {
        self.detections_base + self.detections_per_target * self.declared_targets
    }
}

impl DetectorConfig {
    /// Check the fields that need nothing else; the error names the key
    /// relative to `[detector]`.
    pub fn validate(&self) -> Result<(), FieldError> {
        let d = self;
        FieldError::positive("pfa", d.pfa)?;
        if d.pfa >= 1.0 {
            return Err(FieldError::new("pfa", "must be below 1"));
        }
        FieldError::finite("cfar_percentile", d.cfar_percentile)?;
        if !(d.cfar_percentile > 0.0 && d.cfar_percentile < 1.0) {
            return Err(FieldError::new(
                "cfar_percentile",
                "must be strictly between 0 and 1",
            ));
        }
        FieldError::finite("cfar_offset_db", d.cfar_offset_db)?;
        FieldError::non_negative("notch_halfwidth_mps", d.notch_halfwidth_mps)?;
        if d.cfar_train_doppler == 0 && d.cfar_train_range == 0 {
            return Err(FieldError::new(
                "cfar_train_range",
                "the CFAR needs training cells",
            ));
        }
        FieldError::nonzero("cfar_train_range", d.cfar_train_range)?;
        FieldError::nonzero("power_iterations", d.power_iterations)?;
        FieldError::finite("nms_lobe_margin_db", d.nms_lobe_margin_db)?;
        if d.nms_mode == NmsMode::Lobe {
            FieldError::positive("nms_lobe_margin_db", d.nms_lobe_margin_db)?;
            for (key, w) in [
                ("range_window", d.range_window),
                ("doppler_window", d.doppler_window),
            ] {
                if w != WindowKind::Hann {
                    return Err(FieldError::new(
                        key,
                        "nms_mode = \"lobe\" predicts a Hann window's response; set hann",
                    ));
                }
            }
        }
        // The NMS runs on u32 map coordinates: a wider radius must not wrap.
        for (key, r) in [
            ("nms_range_bins", d.nms_range_bins),
            ("nms_doppler_bins", d.nms_doppler_bins),
        ] {
            if u32::try_from(r).is_err() {
                return Err(FieldError::new(
                    key,
                    format!("{r} bins does not fit the map's 32-bit cell index"),
                ));
            }
        }
        FieldError::finite("range_gate_min_m", d.range_gate_min_m)?;
        if let Some(m) = d.range_gate_max_m {
            FieldError::positive("range_gate_max_m", m)?;
            if m <= d.range_gate_min_m {
                return Err(FieldError::new(
                    "range_gate_max_m",
                    "must exceed range_gate_min_m",
                ));
            }
        }
        match d.capacity_mode {
            CapacityMode::Declared => {
                FieldError::nonzero("declared_targets", d.declared_targets)?;
                if d.declared_raw_list() == 0 {
                    return Err(FieldError::new(
                        "raw_list_override",
                        "declared raw crosser list is 0 entries",
                    ));
                }
                if d.declared_max_detections() == 0 {
                    return Err(FieldError::new(
                        "detections_per_target",
                        "declared report cap is 0 detections",
                    ));
                }
            }
            CapacityMode::Adaptive => {
                FieldError::nonzero("adaptive_max_detections", d.adaptive_max_detections)?;
            }
        }
        if d.range_walk_folds > MAX_RANGE_WALK_FOLDS {
            return Err(FieldError::new(
                "range_walk_folds",
                format!(
                    "{} fold hypotheses each side; at most {MAX_RANGE_WALK_FOLDS}",
                    d.range_walk_folds
                ),
            ));
        }
        if d.range_walk.is_off() && d.range_walk_folds > 0 {
            return Err(FieldError::new(
                "range_walk_folds",
                "fold hypotheses are focused by the keystone: set range_walk = \"keystone\"",
            ));
        }
        if !d.range_walk.is_off() {
            if !d.resolve.is_local_max() {
                return Err(FieldError::new(
                    "range_walk",
                    "the array-resolving rules model the unfocused map: use resolve = \"local-max\"",
                ));
            }
            if !d.domain.is_range_doppler() {
                return Err(FieldError::new(
                    "range_walk",
                    "the angle domain tests the unfocused map: use domain = \"range-doppler\"",
                ));
            }
        }
        if d.node_id.trim().is_empty() {
            return Err(FieldError::new("node_id", "must not be empty"));
        }
        let s = &d.measurement_sigmas;
        for (f, v) in [
            ("measurement_sigmas.range_m", s.range_m),
            ("measurement_sigmas.range_rate_mps", s.range_rate_mps),
            ("measurement_sigmas.azimuth_deg", s.azimuth_deg),
            ("measurement_sigmas.elevation_deg", s.elevation_deg),
        ] {
            FieldError::positive(f, v)?;
        }
        Ok(())
    }
}

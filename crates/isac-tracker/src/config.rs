//! `[tracker]`: the tracking xApp's settings, owned by the tracker. Every
//! field is a dotted key `tracker.<name>` usable in a scenario file and with
//! `--set`; [`TrackerConfig::validate`] is the one validator, called by the
//! scenario reader and by [`crate::Tracker::new`].
//!
//! The notch half-width is not a tracker setting: the tracker reads the
//! detector's from each report (`DetectionReport::operating`).

pub use crate::imm_config::{ImmSettings, MotionKind};
use crate::volume::VolumeSettings;
use isac_types::FieldError;
use serde::{Deserialize, Serialize};

pub use crate::kinds::{
    AltitudeFloorDirection, AssociationKind, BirthModel, JpdaFallback, NoiseModel, TrackerMode,
    TrackerPreset, UpdaterKind, MAX_ITERATED_UPDATES, MAX_MHT_SCANS,
};

pub use crate::groups::{
    AssociationConfig, ConfirmerConfig, ExistenceSettings, ExpectedPd, JpdaSettings, MOfNSettings,
    MhtSettings, NoSettings, NoiseConfig, SensorSettings, MAX_EXPECTED_MISSES,
};

/// Tracker settings. `TrackerConfig::default()` is the `default` preset,
/// [`TrackerConfig::paper`] the paper's (Table params).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackerConfig {
    /// `default` or `paper`: the preset the other keys start from. Applied by
    /// the scenario reader before deserializing (see [`crate::preset`]);
    /// kept here so the manifest records it.
    pub preset: TrackerPreset,
    /// Noise model: `{ kind = "constant" }` (the `sigma_*` keys) or
    /// `{ kind = "sensor", crb_scale, floor_scale }` (per detection, from the report).
    pub noise: NoiseConfig,
    /// Confirmer: `{ kind = "m_of_n", m, n }` (the paper's, with birth
    /// inhibition and deletion on misses) or `{ kind = "existence", ... }`
    /// (JIPDA-style existence, which also weights births and decides deletion).
    pub confirmer: ConfirmerConfig,
    /// `3d` or `2d`.
    pub mode: TrackerMode,
    /// Height prior for the 2-D mode, m.
    pub height_prior_m: f64,
    /// White-acceleration process noise, m/s^2 (of the IMM's
    /// constant-velocity mode with `motion = "imm"`).
    pub sigma_accel_mps2: f64,
    /// Motion model: `cv` (constant velocity) or `imm` (constant velocity
    /// and two coordinated turns, `[tracker.imm]`; not with
    /// `association.kind = "mht"`).
    pub motion: MotionKind,
    /// The IMM's settings (read with `motion = "imm"`).
    pub imm: ImmSettings,
    /// Total-range measurement sigma, m.
    pub sigma_range_m: f64,
    /// Range-rate measurement sigma, m/s.
    pub sigma_range_rate_mps: f64,
    /// Azimuth (cone angle) measurement sigma, deg.
    pub sigma_azimuth_deg: f64,
    /// Elevation measurement sigma, deg.
    pub sigma_elevation_deg: f64,
    /// Range-bias correction added to every reported excess range, m. The paper
    /// characterized 7.5 m for its chain (not in force there); our emulated
    /// chain measures excess range against the direct path and has no such
    /// offset, so the default is 0 (see docs/scenario.md).
    pub range_bias_m: f64,
    /// Association: `{ kind = "pda" | "jpda" | "gnn" | "mht", ... }` with
    /// the kind's own settings ([`AssociationConfig`]).
    pub association: AssociationConfig,
    /// Mahalanobis gate (squared distance) for association.
    pub gate: f64,
    /// Detection probability assumed by PDA / JPDA.
    pub pd: f64,
    /// Clutter (false-detection) density assumed by PDA / JPDA, per unit measurement volume.
    pub clutter_density: f64,
    /// `ekf` (the paper's) or `cubature`.
    pub updater: UpdaterKind,
    /// Use the Joseph-form covariance update.
    pub joseph: bool,
    /// Iterated EKF: Gauss-Newton relinearizations of each measurement update
    /// after the first EKF step (0 = plain EKF). See docs/tracker.md.
    pub iterated_updates: usize,
    /// Gaussian second-order update: add the expected second-order
    /// linearization error of the measurement function to the predicted
    /// measurement and its covariance. See docs/tracker.md.
    pub second_order_update: bool,
    /// Delete a track after this many consecutive missed CPIs.
    pub delete_after_misses: usize,
    /// Birth inhibition: no birth from a detection within k x the gate of a live track.
    pub birth_inhibition_gates: f64,
    /// Ground-plane veto: no birth within this horizontal distance of a live track, m (0 = off).
    pub ground_veto_m: f64,
    /// Elevation birth-separation escape enabled.
    pub elevation_birth_escape: bool,
    /// Elevation separation that lets a birth escape inhibition, deg.
    pub elevation_birth_separation_deg: f64,
    /// Echo-strength fingerprint enabled.
    pub snr_fingerprint: bool,
    /// Fingerprint SNR scale, dB.
    pub snr_fingerprint_sigma_db: f64,
    /// Time-driven coast-bridging of confirmed tracks enabled.
    pub coast_bridging: bool,
    /// Coast-bridging cap, s.
    pub coast_bridge_max_s: f64,
    /// Publish altitude only when the measured elevation exceeds `altitude_gate_sigmas` x sigma_el.
    pub altitude_gate: bool,
    /// Sigmas of elevation the altitude gate requires.
    pub altitude_gate_sigmas: f64,
    /// Floor the altitude variance at what one elevation look supports.
    pub altitude_variance_floor: bool,
    /// `vertical` (the paper's) or `elevation` (at the track's range and
    /// azimuth): see [`AltitudeFloorDirection`].
    pub altitude_floor_direction: AltitudeFloorDirection,
    /// Initial velocity sigma for a born track, m/s.
    pub birth_velocity_sigma_mps: f64,
    /// Weight of each new associated detection's SNR in the track's running
    /// echo-strength average (exponential smoothing), in (0, 1].
    pub snr_average_weight: f64,
    /// Incumbent priority: a tentative track may not use a detection that lies
    /// inside a confirmed track's gate (stops clutter-born tracks from walking
    /// onto a confirmed target and duplicating it).
    pub incumbent_priority: bool,
    /// Duplicate deletion: two tracks updated in the same CPI whose state
    /// difference has squared Mahalanobis distance (under the sum of their
    /// covariances) below this are one target; the younger is deleted. 0 = off.
    pub duplicate_distance2: f64,
    /// Doppler-blind-zone-aware detection model: a track whose predicted
    /// `|range rate|` lies inside the detector's zero-Doppler notch has
    /// detection probability 0 in the missed-detection weight, and a
    /// confirmed track's misses there do not count towards deletion.
    /// `false` is the paper's behaviour.
    pub notch_aware: bool,
    /// Margin added to the notch half-width in units of the predicted
    /// range-rate sigma `sqrt(H P H^T)_vv` (0 = the predicted mean decides).
    pub notch_margin_sigmas: f64,
    /// Longest a confirmed track may coast on blind-zone misses since its
    /// last hit before they count like any other miss, s.
    pub blind_coast_max_s: f64,
    /// Unresolved-target-aware detection model: a track whose predicted
    /// excess range and range rate lie within the detector's suppression
    /// window of a stronger confirmed track's expects no detection of its
    /// own (the NMS keeps the stronger peak), in its missed weight, its
    /// existence update and the miss rules ([`crate::unresolved`]).
    /// `false` is the paper's behaviour.
    pub unresolved_aware: bool,
    /// Suppression half-window in range bins of the report, >= 0 (0: the
    /// detector suppresses no neighbour), for reports that do not state
    /// their own (`DetectorOperatingData::nms`, which replaces it). Must
    /// equal `detector.nms_range_bins`: a scenario that leaves the key out
    /// takes the detector's value, and one that writes another value is
    /// refused (`isac_scenario`). 14 here is the detector's default.
    pub unresolved_range_bins: f64,
    /// Suppression half-window in range-rate bins of the report, >= 0. Must
    /// equal `detector.nms_doppler_bins`, tied by the scenario as
    /// `unresolved_range_bins` is; 5 here is the detector's default.
    pub unresolved_range_rate_bins: f64,
    /// Widen the window by the stronger echo's main-lobe reach: the
    /// detector's local-maximum NMS compares every cell of the window, so a
    /// stronger echo just outside it still suppresses while its Hann main
    /// lobe there exceeds the weaker peak (the reach grows with the two
    /// tracks' SNR difference, up to two resolution cells). Off by default:
    /// paired on the 10 seeds of paper-3uav, its diagonal and swarm-20 it
    /// changed no identity count for the better (docs/tracker.md).
    pub unresolved_mainlobe_reach: bool,
    /// Unresolved window of an array-resolving detector: when a report's
    /// detections say how the array resolved them (`resolution`,
    /// `detector.resolve = "angle"` or `"clean"`), a weaker track counts as
    /// merged only within one resolution cell of the stronger in excess range
    /// and in range rate and within the array's Rayleigh width in azimuth and
    /// in elevation (sine space, `lambda / (n d)` over the report's columns
    /// and rows), instead of the NMS window, which such a detector does not
    /// apply ([`crate::unresolved`]). Reports without `resolution` keep the
    /// NMS window. Off by default (outputs unchanged).
    pub unresolved_array: bool,
    /// The surveillance volume: a track whose prediction leaves it is
    /// deleted (`[tracker.volume]`; the scenario sets its box).
    pub volume: VolumeSettings,
    /// Fold hypotheses at birth, each side: a birth from a detection whose
    /// report states an unambiguous range-rate interval `I` spawns
    /// `2 N + 1` tentative tracks with range rate `z + k I`, `k` in
    /// `-N..=N`, of which the range history confirms one (0 = one birth at
    /// the reported rate, the behaviour before). At most
    /// [`MAX_FOLD_HYPOTHESES`].
    pub fold_hypotheses: u32,
    /// Fold hypotheses sized by the report's interval instead of a fixed
    /// count: a birth whose report states the interval `I` spawns a
    /// tentative track for every fold `k` with `|z + k I| <=` this bound,
    /// m/s (at most [`MAX_FOLD_HYPOTHESES`] each side; 0 = off). Read only
    /// when `fold_hypotheses` is 0 (a fixed count, when set, wins).
    pub fold_max_range_rate_mps: f64,
}

/// Upper bound of `tracker.fold_hypotheses` (21 births per detection).
pub const MAX_FOLD_HYPOTHESES: u32 = 10;

impl TrackerConfig {
    /// The tracker before the presets' default: the paper's constant sigmas
    /// (azimuth at the text's 6.2 deg), PDA and birth inhibition, with our
    /// notch model, incumbent priority, duplicate deletion and altitude
    /// gate. The reference the existing tests and ablations start from.
    pub fn baseline() -> Self {
        base()
    }
}

/// The field values every preset shares unless it says otherwise (the
/// paper's values; the presets in [`crate::preset`] start from it).
pub(crate) fn base() -> TrackerConfig {
    TrackerConfig {
        preset: TrackerPreset::Default,
        noise: NoiseConfig::Constant(NoSettings {}),
        confirmer: ConfirmerConfig::MOfN(MOfNSettings::default()),
        mode: TrackerMode::ThreeD,
        height_prior_m: 55.0,
        sigma_accel_mps2: 0.5,
        motion: MotionKind::Cv,
        imm: ImmSettings::default(),
        sigma_range_m: 6.0,
        sigma_range_rate_mps: 0.89,
        sigma_azimuth_deg: 6.2,
        sigma_elevation_deg: 9.3,
        range_bias_m: 0.0,
        association: AssociationConfig::Pda(NoSettings {}),
        gate: 20.0,
        pd: 0.8,
        clutter_density: 1e-4,
        updater: UpdaterKind::Ekf,
        joseph: true,
        iterated_updates: 0,
        second_order_update: false,
        delete_after_misses: 5,
        birth_inhibition_gates: 2.0,
        ground_veto_m: 10.0,
        elevation_birth_escape: false,
        elevation_birth_separation_deg: 16.0,
        snr_fingerprint: true,
        snr_fingerprint_sigma_db: 6.0,
        coast_bridging: true,
        coast_bridge_max_s: 8.0,
        altitude_gate: true,
        altitude_gate_sigmas: 2.0,
        altitude_variance_floor: true,
        altitude_floor_direction: AltitudeFloorDirection::Vertical,
        birth_velocity_sigma_mps: 3.0,
        snr_average_weight: 0.25,
        incumbent_priority: true,
        duplicate_distance2: 4.0,
        notch_aware: true,
        notch_margin_sigmas: 0.0,
        blind_coast_max_s: 10.0,
        unresolved_aware: false,
        unresolved_range_bins: 14.0,
        unresolved_range_rate_bins: 5.0,
        unresolved_mainlobe_reach: false,
        unresolved_array: false,
        volume: VolumeSettings::default(),
        fold_hypotheses: 0,
        fold_max_range_rate_mps: 0.0,
    }
}

impl TrackerConfig {
    /// The constant-noise model's sigmas as the workspace's one sigma type.
    pub fn measurement_sigmas(&self) -> isac_types::MeasurementSigmas {
        isac_types::MeasurementSigmas {
            range_m: self.sigma_range_m,
            range_rate_mps: self.sigma_range_rate_mps,
            azimuth_deg: self.sigma_azimuth_deg,
            elevation_deg: self.sigma_elevation_deg,
        }
    }

    /// The altitude variance floor in force: its direction, or `None` when
    /// `altitude_variance_floor` is off.
    pub fn altitude_floor(&self) -> Option<AltitudeFloorDirection> {
        self.altitude_variance_floor
            .then_some(self.altitude_floor_direction)
    }

    /// Check every field; the error names the first unusable key (relative
    /// to `[tracker]`, a group's keys dotted: `association.max_events`).
    pub fn validate(&self) -> Result<(), FieldError> {
        let t = self;
        for (f, v) in [
            ("sigma_accel_mps2", t.sigma_accel_mps2),
            ("sigma_range_m", t.sigma_range_m),
            ("sigma_range_rate_mps", t.sigma_range_rate_mps),
            ("sigma_azimuth_deg", t.sigma_azimuth_deg),
            ("sigma_elevation_deg", t.sigma_elevation_deg),
            ("gate", t.gate),
            // The missed-detection weight is lambda (1 - Pd Pg): zero clutter
            // density leaves a CPI with no detection no hypothesis of weight.
            ("clutter_density", t.clutter_density),
            ("birth_velocity_sigma_mps", t.birth_velocity_sigma_mps),
            // A divisor of the fingerprint exponent.
            ("snr_fingerprint_sigma_db", t.snr_fingerprint_sigma_db),
            ("snr_average_weight", t.snr_average_weight),
            ("blind_coast_max_s", t.blind_coast_max_s),
        ] {
            FieldError::positive(f, v)?;
        }
        for (f, v) in [
            ("birth_inhibition_gates", t.birth_inhibition_gates),
            ("ground_veto_m", t.ground_veto_m),
            ("coast_bridge_max_s", t.coast_bridge_max_s),
            ("altitude_gate_sigmas", t.altitude_gate_sigmas),
            (
                "elevation_birth_separation_deg",
                t.elevation_birth_separation_deg,
            ),
            ("duplicate_distance2", t.duplicate_distance2),
            ("notch_margin_sigmas", t.notch_margin_sigmas),
            // The detector's NMS radii, which may be 0.
            ("unresolved_range_bins", t.unresolved_range_bins),
            ("unresolved_range_rate_bins", t.unresolved_range_rate_bins),
            ("fold_max_range_rate_mps", t.fold_max_range_rate_mps),
        ] {
            FieldError::non_negative(f, v)?;
        }
        FieldError::finite("height_prior_m", t.height_prior_m)?;
        FieldError::finite("range_bias_m", t.range_bias_m)?;
        if !(t.pd > 0.0 && t.pd <= 1.0) {
            return Err(FieldError::new(
                "pd",
                format!("must be in (0, 1], got {}", t.pd),
            ));
        }
        if t.snr_average_weight > 1.0 {
            return Err(FieldError::new(
                "snr_average_weight",
                format!("must be in (0, 1], got {}", t.snr_average_weight),
            ));
        }
        t.noise.validate()?;
        t.confirmer.validate()?;
        FieldError::nonzero("delete_after_misses", t.delete_after_misses)?;
        t.association.validate()?;
        t.volume.validate()?;
        t.imm.validate()?;
        if t.motion == MotionKind::Imm && matches!(t.association, AssociationConfig::Mht(_)) {
            return Err(FieldError::new(
                "motion",
                "\"imm\" is not available with association.kind = \"mht\" \
                 (the branches carry one state each); use \"cv\" or a single-scan associator",
            ));
        }
        if t.fold_hypotheses > MAX_FOLD_HYPOTHESES {
            return Err(FieldError::new(
                "fold_hypotheses",
                format!(
                    "must be at most {MAX_FOLD_HYPOTHESES}, got {}",
                    t.fold_hypotheses
                ),
            ));
        }
        if t.iterated_updates > MAX_ITERATED_UPDATES {
            return Err(FieldError::new(
                "iterated_updates",
                format!(
                    "must be at most {MAX_ITERATED_UPDATES}, got {}",
                    t.iterated_updates
                ),
            ));
        }
        Ok(())
    }
}

//! `tracker.preset`: the two named configurations.
//!
//! * [`paper`]: the paper's tracker, every value of its Table params
//!   (`tab:params`) and nothing of ours (no notch model, no incumbent
//!   priority, no duplicate deletion, altitude gate off as in its campaigns).
//! * [`best`]: the default, the best configuration measured on our chain
//!   (docs/tracker.md, "Presets").
//!
//! A scenario's `[tracker]` keys (and `--set tracker.*`) override the
//! preset's value key by key; the scenario reader applies the preset first
//! (`isac_scenario`), so `tracker.preset = "paper"` with
//! `tracker.association = { kind = "jpda" }` is the paper's tracker with JPDA.

use crate::config::{
    base, AltitudeFloorDirection, AssociationConfig, ConfirmerConfig, ExistenceSettings,
    ExpectedPd, JpdaFallback, JpdaSettings, MOfNSettings, NoSettings, NoiseConfig, SensorSettings,
    TrackerConfig, TrackerMode, TrackerPreset, UpdaterKind,
};

impl TrackerConfig {
    /// The paper's tracker (Table params; see [`crate::preset`] for the
    /// row each value comes from).
    pub fn paper() -> Self {
        paper()
    }

    /// The configuration a preset names.
    pub fn preset(p: TrackerPreset) -> Self {
        match p {
            TrackerPreset::Default => TrackerConfig::default(),
            TrackerPreset::Paper => TrackerConfig::paper(),
        }
    }
}

impl Default for TrackerConfig {
    fn default() -> Self {
        best()
    }
}

/// The paper's tracker. Each value names its Table params row; values the
/// table does not state are the paper's text (cited inline).
pub fn paper() -> TrackerConfig {
    TrackerConfig {
        preset: TrackerPreset::Paper,
        // "Height prior h_tgt (2-D EKF): 55 m", removed by the 3-D upgrades:
        // the 2x4 UPA row makes the paper's reported arm the 3-D filter.
        mode: TrackerMode::ThreeD,
        height_prior_m: 55.0,
        // "EKF sigma_a (process noise): 0.5 m/s^2".
        sigma_accel_mps2: 0.5,
        // "EKF sigma_R: 6.0 m".
        sigma_range_m: 6.0,
        // "EKF sigma_v: 0.89 m/s".
        sigma_range_rate_mps: 0.89,
        // "EKF sigma_theta_az: 6 deg" (the text's re-estimate reads 6.2).
        sigma_azimuth_deg: 6.0,
        // Not a table row: the measured elevation sigma of sec. measmodel:elcorr.
        sigma_elevation_deg: 9.3,
        // "EKF range bias correction: 7.5 m. Configured but not in force in
        // the reported campaign": the correction in force is 0.
        range_bias_m: 0.0,
        // "Association: probabilistic data association, with birth
        // inhibition and a 16 deg elevation birth separation"; the escape is
        // disabled "in the configuration all other results use" (sec.
        // assoc:birth), the separation kept at its value.
        association: AssociationConfig::Pda(NoSettings {}),
        birth_inhibition_gates: 2.0,
        elevation_birth_escape: false,
        elevation_birth_separation_deg: 16.0,
        // "Mahalanobis gate (gamma): 20".
        gate: 20.0,
        // "Coast limit: 5 CPIs".
        delete_after_misses: 5,
        // Constant R = diag(sigma^2) (app. Observation Model), EKF.
        noise: NoiseConfig::Constant(NoSettings {}),
        updater: UpdaterKind::Ekf,
        confirmer: ConfirmerConfig::MOfN(MOfNSettings { m: 4, n: 5 }),
        // Coast-bridging capped at 8 s (sec. frag); the altitude variance
        // floor in force (app. calib); the altitude gate "not enabled in
        // these campaigns"; the echo-strength fingerprint (sec. association).
        coast_bridging: true,
        coast_bridge_max_s: 8.0,
        altitude_variance_floor: true,
        altitude_floor_direction: AltitudeFloorDirection::Vertical,
        altitude_gate: false,
        snr_fingerprint: true,
        // None of ours.
        notch_aware: false,
        incumbent_priority: false,
        duplicate_distance2: 0.0,
        ..base()
    }
}

/// The default preset: noise from the sensor, JPDA with a one-to-one
/// approximation past its event budget, existence-based track management.
/// The numbers below were chosen by paired replays of the paper-3uav
/// campaign's detections (docs/tracker.md, "Presets"): the characterized
/// floor is outlier-inclusive (it already holds the range under-read and
/// the weak echoes' spread, which the bound term now carries), the bound
/// itself is over-stated by the cell S/N of a windowed map, and the UAVs
/// of these scenes cruise.
pub fn best() -> TrackerConfig {
    TrackerConfig {
        preset: TrackerPreset::Default,
        noise: NoiseConfig::Sensor(SensorSettings {
            floor_scale: 0.8,
            crb_scale: 0.25,
        }),
        sigma_accel_mps2: 0.15,
        // The scenes' availability (53-71 % per target), not the detector's
        // 0.95 plateau: a CPI without a detection is routine, and the bridge
        // keeps a confirmed identity through the notch and the A-B merges.
        pd: 0.6,
        coast_bridge_max_s: 15.0,
        association: AssociationConfig::Jpda(JpdaSettings {
            max_events: 50_000,
            fallback: JpdaFallback::Lbp,
        }),
        // A miss is judged at the track's own learned detection rate, and
        // a confirmed track whose existence falls below 0.6 is withheld
        // (not published) until a hit: an ended target leaves no phantom
        // track while the bridge keeps its identity (docs/tracker.md,
        // "Expected detection probability").
        confirmer: ConfirmerConfig::Existence(ExistenceSettings {
            expected_pd: ExpectedPd::Learned,
            publish_existence: 0.6,
            ..ExistenceSettings::default()
        }),
        // A target merged into a stronger one's detection (NMS) is an
        // expected miss, as in the notch; the stronger echo's main lobe
        // reaches past the window.
        unresolved_aware: true,
        unresolved_mainlobe_reach: true,
        // A track whose prediction lags a turn into the notch is still
        // blind within 3 predicted sigmas of it.
        notch_margin_sigmas: 3.0,
        // No live-track birth vetoes: the existence birth already weighs
        // what live tracks explain, and in a swarm the vetoes withheld most
        // missed births (docs/tracker.md, "Array-resolved detections in a
        // swarm"); the paper scenes are unchanged.
        birth_inhibition_gates: 0.0,
        ground_veto_m: 0.0,
        // A birth spawns a tentative track on every fold of its range rate
        // up to 40 m/s bistatic (a counter-UAS drone at 20-25 m/s on the
        // paper's geometry), of which the range history keeps one
        // (docs/tracker.md, "Folded range rate").
        fold_max_range_rate_mps: 40.0,
        // Drones turn, stop and hover: the IMM (constant velocity and two
        // coordinated turns) keeps one identity through a 20 deg/s turn or a
        // stop where the constant-velocity filter breaks; it costs swarm-50
        // about 1.5 coverage points (docs/tracker.md, "Motion models (IMM)").
        motion: crate::imm_config::MotionKind::Imm,
        // The vertical floor for one-detection-per-peak reports (it keeps
        // the paper scenes' position NEES), the elevation look for reports
        // the array resolved: there the vertical floor's wider range gate
        // takes neighbours' detections, and on paper-3uav the vertical floor
        // lifts the NEES instead (docs/tracker.md, "Altitude variance floor").
        altitude_floor_direction: AltitudeFloorDirection::Auto,
        ..base()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every tracker row of the paper's Table params (`tab:params`,
    /// /work/shared/seed LaTeX), value by value.
    #[test]
    fn paper_preset_is_table_params() {
        let p = TrackerConfig::preset(TrackerPreset::Paper);
        assert_eq!(p, paper());
        assert_eq!(p.preset, TrackerPreset::Paper);
        assert_eq!(p.sigma_range_m, 6.0, "EKF sigma_R 6.0 m");
        assert_eq!(p.range_bias_m, 0.0, "7.5 m configured, not in force");
        assert_eq!(p.sigma_range_rate_mps, 0.89, "EKF sigma_v 0.89 m/s");
        assert_eq!(p.sigma_azimuth_deg, 6.0, "EKF sigma_az 6 deg");
        assert_eq!(p.sigma_accel_mps2, 0.5, "EKF sigma_a 0.5 m/s^2");
        assert_eq!(p.gate, 20.0, "Mahalanobis gate 20");
        assert_eq!(p.association, AssociationConfig::Pda(NoSettings {}), "PDA");
        assert!(p.birth_inhibition_gates > 0.0, "with birth inhibition");
        assert_eq!(p.birth_inhibition_gates, 2.0, "k = 2 (sec. assoc:ablation)");
        assert_eq!(
            p.confirmer,
            ConfirmerConfig::MOfN(MOfNSettings { m: 4, n: 5 }),
            "M-of-N confirmation with birth inhibition"
        );
        assert_eq!(p.elevation_birth_separation_deg, 16.0, "16 deg separation");
        assert!(
            !p.elevation_birth_escape,
            "escape disabled (sec. assoc:birth)"
        );
        assert_eq!(p.delete_after_misses, 5, "coast limit 5 CPIs");
        assert_eq!(p.height_prior_m, 55.0, "height prior 55 m");
        assert_eq!(
            p.noise,
            NoiseConfig::Constant(NoSettings {}),
            "R = diag(sigma^2)"
        );
        assert!(
            p.altitude_variance_floor,
            "altitude floor (sec. measmodel:elcorr)"
        );
        assert_eq!(
            p.altitude_floor_direction,
            AltitudeFloorDirection::Vertical,
            "P_zz raised with the horizontal position held"
        );
        assert!(!p.notch_aware && !p.incumbent_priority && p.duplicate_distance2 == 0.0);
        assert!(!p.unresolved_aware, "no unresolved-target model");
        assert!(p.validate().is_ok());
    }

    #[test]
    fn default_preset_is_the_default_and_valid() {
        let d = TrackerConfig::preset(TrackerPreset::Default);
        assert_eq!(d, TrackerConfig::default());
        assert_eq!(d.preset, TrackerPreset::Default);
        assert_eq!(d.motion, crate::imm_config::MotionKind::Imm);
        assert_eq!(paper().motion, crate::imm_config::MotionKind::Cv);
        assert!(d.validate().is_ok());
        assert_ne!(d, paper());
        let existence = |f: fn(&mut ExistenceSettings)| {
            let mut e = ExistenceSettings::default();
            f(&mut e);
            TrackerConfig {
                confirmer: ConfirmerConfig::Existence(e),
                ..d.clone()
            }
        };
        let e = existence(|e| e.delete_existence = 0.2)
            .validate()
            .unwrap_err();
        assert_eq!(e.key, "confirmer.birth_existence");
        let bad = existence(|e| e.survival_probability = 1.5);
        assert_eq!(
            bad.validate().unwrap_err().key,
            "confirmer.survival_probability"
        );
    }
}

//! `design`'s waveform screens on targets whose range rate is known in
//! closed form: one flying away from both ends of the bistatic pair (rate
//! close to twice its speed), a hover, and the paper's slow transits.

use isac_scenario::design::design;
use isac_scenario::design_waveform::{nr_period_slots, NR_SRS_PERIODS_SLOTS};
use isac_scenario::Scenario;

const BASE: &str = include_str!("../../../scenarios/single-target-ideal.toml");
const PAPER: &str = include_str!("../../../scenarios/paper-3uav-ideal.toml");

fn with_targets(targets: &str) -> Scenario {
    let head = &BASE[..BASE.find("[[targets]]").unwrap()];
    Scenario::from_toml_str(
        &format!("{head}{targets}"),
        "screens.toml",
        &Default::default(),
    )
    .unwrap()
}

const FAST_AND_HOVER: &str = r#"
[[targets]]
name = "FAST"
rcs_dbsm = -10.0
speed_mps = 8.0
waypoints_m = [[62.0, 0.0, 5.0], [95.0, 0.0, 5.0]]

[[targets]]
name = "HOVER"
rcs_dbsm = -10.0
start_m = [0.0, 30.0, 40.0]

[[targets.segments]]
hold_s = 12.8
"#;

#[test]
fn a_target_receding_from_both_ends_folds_and_walks() {
    let s = with_targets(FAST_AND_HOVER);
    let r = design(&s, 60.0);
    let w = &r.waveform;
    // lambda / (2 T) at 3.31968 GHz and 10 ms.
    assert!((w.unambiguous_range_rate_mps - 4.515).abs() < 1e-3);
    assert_eq!(w.srs_period_slots, Some(20));
    assert!((w.cpi_s - 0.64).abs() < 1e-12);
    let fast = &w.targets[0];
    // Receding from the gNB and the UE at once: the rate is between
    // 1.89 v (near the UE, where its line of sight tilts) and 2 v.
    assert!(fast.max_abs_range_rate_mps > 1.89 * 8.0 && fast.max_abs_range_rate_mps <= 16.0);
    assert_eq!(fast.fold_fraction, 1.0);
    // Over 15 m/s for a 0.64 s CPI walks more than the 8.0 m cell.
    assert_eq!(fast.walk_fraction, 1.0);
    assert_eq!(fast.notch_fraction, 0.0);
    assert!(fast.warnings.iter().any(|m| m.starts_with("folds")));
    assert!(fast.warnings.iter().any(|m| m.starts_with("walks")));
    let hover = &w.targets[1];
    assert_eq!(hover.max_abs_range_rate_mps, 0.0);
    assert_eq!(hover.notch_fraction, 1.0);
    assert!(hover
        .warnings
        .iter()
        .any(|m| m.contains("always in the notch") && m.contains("hovers")));
    assert_eq!(r.targets[1].notch_fraction, 1.0);
}

#[test]
fn every_nr_periodicity_is_listed_with_its_cpi_and_interval() {
    let s = with_targets(FAST_AND_HOVER);
    let w = design(&s, 60.0).waveform;
    assert_eq!(w.choices.len(), NR_SRS_PERIODS_SLOTS.len());
    let lambda = s.waveform.wavelength_m;
    for c in &w.choices {
        assert!((c.period_s - c.slots as f64 * 0.5e-3).abs() < 1e-15);
        assert!((c.cpi_s - 64.0 * c.period_s).abs() < 1e-12);
        assert!((c.unambiguous_range_rate_mps * 2.0 * c.period_s - lambda).abs() < 1e-12);
        assert!((c.range_rate_resolution_mps * c.cpi_s - lambda).abs() < 1e-12);
        assert_eq!(nr_period_slots(c.period_s, 30e3), Some(c.slots));
    }
    // 1 slot: +-90 m/s, nothing folds; the scenario's 20 slots: FAST folds.
    assert_eq!(w.choices[0].targets_folding, 0);
    let twenty = w.choices.iter().find(|c| c.slots == 20).unwrap();
    assert_eq!(twenty.targets_folding, 1);
    assert!((twenty.unambiguous_range_rate_mps - w.unambiguous_range_rate_mps).abs() < 1e-12);
}

#[test]
fn the_paper_transits_neither_fold_nor_walk() {
    let s = Scenario::from_toml_str(PAPER, "paper-3uav-ideal.toml", &Default::default()).unwrap();
    for t in &design(&s, 60.0).waveform.targets {
        assert_eq!(t.fold_fraction, 0.0, "{}", t.name);
        assert_eq!(t.walk_fraction, 0.0, "{}", t.name);
        assert!(
            t.warnings.iter().all(|m| !m.starts_with("folds")),
            "{}",
            t.name
        );
    }
}

/// A hovering target with rotors, detector.hover off: the screen says only
/// the rotor lines are seen and names the setting; on, or without rotors,
/// it says nothing of the kind.
#[test]
fn a_rotor_target_in_the_notch_names_the_hover_detector_when_it_is_off() {
    let quad = FAST_AND_HOVER.replace(
        "start_m = [0.0, 30.0, 40.0]",
        "start_m = [0.0, 30.0, 40.0]\nrotors = \"quadcopter\"",
    );
    let hint = |s: &Scenario| {
        design(s, 60.0).waveform.targets[1]
            .warnings
            .iter()
            .any(|m| m.contains("`detector.hover` is off"))
    };
    let mut s = with_targets(&quad);
    assert!(!s.detector.hover);
    assert!(hint(&s));
    s.detector.hover = true;
    assert!(!hint(&s));
    assert!(!hint(&with_targets(FAST_AND_HOVER)));
    // The target flying outside the notch gets no such line.
    assert!(!design(&with_targets(&quad), 60.0).waveform.targets[0]
        .warnings
        .iter()
        .any(|m| m.contains("detector.hover")));
}

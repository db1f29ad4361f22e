//! Malformed scenarios: each one is an error naming the file and the field,
//! never a panic.

use isac_scenario::{Scenario, ScenarioError};

const BASE: &str = include_str!("../../../scenarios/paper-3uav-ideal.toml");

fn err_of(text: &str, overrides: &[&str]) -> String {
    match isac_scenario::Overrides::parse(overrides)
        .and_then(|o| Scenario::from_toml_str(text, "bad.toml", &o))
    {
        Ok(_) => panic!("accepted a bad scenario (overrides {overrides:?})"),
        Err(e) => {
            let s = e.to_string();
            assert!(!s.contains('\n'), "error is not one line: {s}");
            s
        }
    }
}

fn expect(overrides: &[&str], field: &str, what: &str) {
    let e = err_of(BASE, overrides);
    assert!(e.starts_with("bad.toml"), "{e}");
    assert!(e.contains(field), "expected field `{field}` in: {e}");
    assert!(e.contains(what), "expected `{what}` in: {e}");
}

#[test]
fn base_is_valid() {
    let s = Scenario::from_toml_str(
        BASE,
        "paper-3uav-ideal.toml",
        &isac_scenario::Overrides::default(),
    )
    .unwrap();
    assert_eq!(s.targets.len(), 3);
    assert_eq!(s.waveform.srs_tones, 624);
    assert_eq!(s.gnb.ports(), 8);
}

#[test]
fn unknown_key() {
    let text = BASE.replace("[gnb]\n", "[gnb]\nrowz = 2\n");
    let e = err_of(&text, &[]);
    assert!(e.contains("gnb") && e.contains("rowz"), "{e}");
}

#[test]
fn unknown_top_level_section() {
    let e = err_of(&format!("{BASE}\n[trakcer]\ngate = 3\n"), &[]);
    assert!(e.contains("trakcer"), "{e}");
}

#[test]
fn wrong_type() {
    expect(&["gnb.rows=\"two\""], "gnb.rows", "invalid type");
}

#[test]
fn nan_value() {
    expect(&["targets.0.rcs_dbsm=nan"], "targets[0].rcs_dbsm", "finite");
}

#[test]
fn negative_speed() {
    expect(
        &["targets.1.speed_mps=-2"],
        "targets[1].speed_mps",
        "must be positive",
    );
}

#[test]
fn target_outside_scene() {
    expect(
        &["targets.2.waypoints_m=[[60.0, -50.0, 30.0], [160.0, 55.0, 30.0]]"],
        "targets[2].waypoints_m[1]",
        "outside the scene boundary",
    );
}

#[test]
fn zero_occasions() {
    expect(
        &["waveform.occasions_per_cpi=0"],
        "waveform.occasions_per_cpi",
        "at least 1",
    );
}

#[test]
fn srs_wider_than_carrier() {
    expect(
        &["waveform.srs_prbs=120"],
        "waveform.srs_prbs",
        "do not fit",
    );
}

#[test]
fn bad_enum_value() {
    expect(
        &["tracker.association=hungarian"],
        "tracker.association",
        "unknown variant",
    );
}

#[test]
fn confirm_m_above_n() {
    // M-of-N is the confirmer of the paper preset (the default's is the
    // existence, which has no M), in the old spelling and the new.
    expect(
        &["tracker.preset=paper", "tracker.confirm_m=9"],
        "tracker.confirm_m",
        "must not exceed",
    );
    expect(
        &["tracker.preset=paper", "tracker.confirmer.m=9"],
        "tracker.confirmer.m",
        "must not exceed",
    );
}

#[test]
fn publish_existence_out_of_range() {
    expect(
        &["tracker.confirmer.publish_existence=1.5"],
        "tracker.confirmer.publish_existence",
        "must be in [0, 1)",
    );
    expect(
        &["tracker.confirmer.publish_existence=0.95"],
        "tracker.confirmer.publish_existence",
        "must not exceed confirmer.confirm_existence",
    );
}

#[test]
fn pfa_out_of_range() {
    expect(&["detector.pfa=1.5"], "detector.pfa", "below 1");
}

#[test]
fn duplicate_target_name() {
    expect(
        &["targets.1.name=\"UAV-A\""],
        "targets[1].name",
        "used twice",
    );
}

#[test]
fn level_target_that_climbs() {
    expect(
        &["targets.0.waypoints_m=[[27.0, -40.0, 55.0], [27.0, 42.0, 60.0]]"],
        "targets[0].waypoints_m",
        "level",
    );
}

#[test]
fn one_waypoint() {
    expect(
        &["targets.0.waypoints_m=[[27.0, -40.0, 55.0]]"],
        "targets[0].waypoints_m",
        "two",
    );
}

#[test]
fn missing_required_field() {
    let text = BASE.replace("position_m = [55.0, 0.0, 1.5]\n", "");
    let e = err_of(&text, &[]);
    assert!(e.contains("ue") && e.contains("position_m"), "{e}");
}

#[test]
fn fft_smaller_than_tones() {
    expect(
        &["waveform.range_fft_size=512"],
        "waveform.range_fft_size",
        "624",
    );
}

#[test]
fn not_toml_at_all() {
    let e = err_of("name = \"x\"\n[scene\n", &[]);
    assert!(e.contains("not valid TOML"), "{e}");
}

#[test]
fn empty_scene_needs_duration() {
    let text =
        include_str!("../../../scenarios/target-absent.toml").replace("duration_s = 163.84\n", "");
    let e = err_of(&text, &[]);
    assert!(e.contains("scene.duration_s"), "{e}");
}

#[test]
fn malformed_override() {
    let e = isac_scenario::Overrides::parse(&["tracker.gate"]).unwrap_err();
    assert!(matches!(e, ScenarioError::Override { .. }), "{e}");
}

#[test]
fn override_reaches_the_value_in_force() {
    let o = vec![
        "tracker.association=jpda".to_string(),
        "tracker.birth_inhibition_gates=4".to_string(),
        "tracker.range_bias_m=7.5".to_string(),
    ];
    let o = isac_scenario::Overrides::parse(&o).unwrap();
    let s = Scenario::from_toml_str(BASE, "x.toml", &o).unwrap();
    assert_eq!(s.tracker.association, isac_scenario::AssociationKind::Jpda);
    assert_eq!(s.tracker.birth_inhibition_gates, 4.0);
    assert_eq!(s.tracker.range_bias_m, 7.5);
}

#[test]
fn negative_impairment_sigma() {
    expect(
        &["channel.impairments.cfo_sigma_hz=-1.0"],
        "channel.impairments.cfo_sigma_hz",
        "must not be negative",
    );
}

#[test]
fn snr_weight_above_one() {
    expect(
        &["tracker.snr_average_weight=2.0"],
        "tracker.snr_average_weight",
        "(0, 1]",
    );
}

#[test]
fn notch_is_the_detectors_alone() {
    // The tracker reads the notch from each report; it has no copy to disagree.
    expect(
        &["tracker.notch_halfwidth_mps=0.42"],
        "tracker",
        "unknown field `notch_halfwidth_mps`",
    );
    expect(
        &["detector.notch_halfwidth_mps=-0.1"],
        "detector.notch_halfwidth_mps",
        "must not be negative",
    );
}

#[test]
fn stage_validators_are_the_ones_the_scenario_uses() {
    // issue 9: the two tracker validators disagreed on these.
    expect(
        &["tracker.clutter_density=0.0"],
        "tracker.clutter_density",
        "must be positive",
    );
    expect(
        &["tracker.snr_fingerprint_sigma_db=0.0"],
        "tracker.snr_fingerprint_sigma_db",
        "must be positive",
    );
    // Rejected at load, naming the key that does not fit, not another.
    expect(
        &["detector.cfar_train_range=100000"],
        "detector.cfar_train_range",
        "range transform",
    );
    expect(
        &["waveform.doppler_fft_size=32"],
        "waveform.doppler_fft_size",
        "occasions",
    );
}

#[test]
fn negative_notch_margin() {
    expect(
        &["tracker.notch_margin_sigmas=-1.0"],
        "tracker.notch_margin_sigmas",
        "must not be negative",
    );
}

#[test]
fn blind_coast_not_positive() {
    expect(
        &["tracker.blind_coast_max_s=-2.0"],
        "tracker.blind_coast_max_s",
        "must be positive",
    );
}

#[test]
fn iterated_updates_too_many() {
    expect(
        &["tracker.iterated_updates=1000"],
        "tracker.iterated_updates",
        "at most 100",
    );
}

#[test]
fn one_row_or_column_array_cannot_measure_both_angles() {
    // issue 9: a 1-row array used to report elevation 0 deg as if measured.
    expect(&["gnb.rows=1"], "gnb.rows", "at least 2 rows");
    expect(&["gnb.columns=1"], "gnb.columns", "at least 2 columns");
}

#[test]
fn lobe_nms_needs_hann_windows_and_a_positive_margin() {
    expect(
        &["detector.nms_mode=lobe", "detector.range_window=rect"],
        "range_window",
        "Hann",
    );
    expect(
        &["detector.nms_mode=lobe", "detector.nms_lobe_margin_db=0"],
        "nms_lobe_margin_db",
        "positive",
    );
    let o = isac_scenario::Overrides::parse(&["detector.nms_mode=lobe"]).unwrap();
    assert!(Scenario::from_toml_str(BASE, "ok.toml", &o).is_ok());
}

#[test]
fn the_surveillance_volume_defaults_to_the_scene_and_a_declared_one_is_checked() {
    let s = Scenario::from_toml_str(BASE, "paper-3uav-ideal.toml", &Default::default()).unwrap();
    let b = s.tracker.volume.bounds.expect("the scene's extent");
    assert_eq!(
        [b.x_min_m, b.x_max_m, b.y_min_m, b.y_max_m, b.z_max_m],
        [
            s.scene.x_min_m,
            s.scene.x_max_m,
            s.scene.y_min_m,
            s.scene.y_max_m,
            s.scene.z_max_m
        ]
    );
    let declared = [
        "scene.volume.x_min_m=-50",
        "scene.volume.x_max_m=50",
        "scene.volume.y_min_m=-40",
        "scene.volume.y_max_m=40",
        "scene.volume.z_max_m=90",
    ];
    let o = isac_scenario::Overrides::parse(&declared).unwrap();
    let s = Scenario::from_toml_str(BASE, "v.toml", &o).unwrap();
    assert_eq!(s.tracker.volume.bounds.map(|b| b.y_max_m), Some(40.0));
    let mut bad = declared;
    bad[3] = "scene.volume.y_max_m=-45";
    expect(&bad, "scene.volume.y_max_m", "must exceed");
    expect(&declared[..2], "scene.volume", "missing field");
}

#[test]
fn eval_section_and_eval_overrides_go_through_one_check() {
    let text = format!("{BASE}\n[eval]\nscoring_gate_m = 10.0\ngospa = {{ c_m = 30.0 }}\n");
    let o = isac_scenario::Overrides::parse(&["eval.oracle=own"]).unwrap();
    let s = Scenario::from_toml_str(&text, "x.toml", &o).unwrap();
    assert_eq!(s.eval.eval.scoring_gate_m, 10.0);
    assert_eq!(s.eval.eval.gospa.c_m, 30.0);
    assert_eq!(s.eval.oracle, isac_eval::Oracle::Own);
    let plain = Scenario::from_toml_str(BASE, "x.toml", &Default::default()).unwrap();
    assert_eq!(plain.eval, isac_eval::EvalSettings::default());
    let e = err_of(BASE, &["eval.oracle=truth"]);
    assert!(
        e.contains("eval.oracle") && e.contains("`truth`") && e.contains("from override"),
        "{e}"
    );
    let e = err_of(&format!("{BASE}\n[eval]\nradius = 1\n"), &[]);
    assert!(e.contains("eval.radius"), "{e}");
}

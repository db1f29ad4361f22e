//! `waveform.stagger_offset_s`: each refusal names the field.

use isac_scenario::Scenario;

const FAST: &str = include_str!("../../../scenarios/fast-2uav.toml");

fn load(overrides: &[&str]) -> Result<Scenario, String> {
    isac_scenario::Overrides::parse(overrides)
        .and_then(|o| Scenario::from_toml_str(FAST, "st.toml", &o))
        .map_err(|e| e.to_string())
}

fn err_of(overrides: &[&str]) -> String {
    match load(overrides) {
        Ok(_) => panic!("accepted {overrides:?}"),
        Err(e) => e,
    }
}

#[test]
fn off_by_default_and_three_slots_accepted() {
    let s = load(&[]).unwrap();
    assert_eq!(s.waveform.stagger_offset_s, None);
    assert_eq!(s.phy_settings().stagger_offset_s, None);
    assert_eq!(s.channel_settings().waveform.stagger_offset_s, None);
    let s = load(&["waveform.stagger_offset_s=0.0015"]).unwrap();
    assert_eq!(s.phy_settings().stagger_offset_s, Some(0.0015));
    assert_eq!(s.channel_settings().waveform.stagger_offset_s, Some(0.0015));
}

#[test]
fn refusals_name_the_field() {
    for (over, says) in [
        ("waveform.stagger_offset_s=0.0016", "whole number"),
        ("waveform.stagger_offset_s=0.0", "positive"),
        ("waveform.stagger_offset_s=-0.001", "positive"),
        (
            "waveform.stagger_offset_s=0.01",
            "below the 20-slot SRS period",
        ),
        (
            "waveform.stagger_offset_s=0.02",
            "below the 20-slot SRS period",
        ),
    ] {
        let e = err_of(&[over]);
        assert!(
            e.starts_with("st.toml") && e.contains("waveform.stagger_offset_s") && e.contains(says),
            "{over}: {e}"
        );
    }
    let e = err_of(&[
        "waveform.stagger_offset_s=0.0015",
        "channel.ofdm_time_domain=true",
    ]);
    assert!(
        e.contains("waveform.stagger_offset_s") && e.contains("OFDM"),
        "{e}"
    );
}

#[test]
fn the_design_screen_states_what_the_pair_resolves() {
    let s = load(&["waveform.stagger_offset_s=0.0015"]).unwrap();
    let st = isac_scenario::stagger::coarse_half_interval_mps(s.waveform.wavelength_m, 0.0015);
    // lambda / (2 d) at 3.32 GHz and 1.5 ms.
    assert!((st - 30.10).abs() < 0.01, "{st}");
}

/// The keystone refocuses each resource's map on its own; the fold estimate
/// is not characterized on refocused maps, so the two are not combined.
#[test]
fn stagger_with_range_walk_is_refused_naming_the_detector_key() {
    let e = err_of(&[
        "waveform.stagger_offset_s=0.0015",
        "detector.range_walk=keystone",
    ]);
    assert!(e.contains("detector.range_walk"), "{e}");
    assert!(load(&["detector.range_walk=keystone"]).is_ok());
}

//! `targets.rotors`: the embedded hover scene carries the quadcopter default,
//! the table form overrides it key by key, and every bad value is an error
//! naming its field.

use isac_channel::Rotors;
use isac_scenario::{catalog, Scenario};

const HOVER: &str = include_str!("../../../scenarios/hover-1uav.toml");

fn load(text: &str) -> Result<Scenario, String> {
    Scenario::from_toml_str(text, "t.toml", &Default::default()).map_err(|e| e.to_string())
}

fn expect(to: &str, field: &str, what: &str) {
    let from = "rotors = \"quadcopter\"";
    assert!(HOVER.contains(from));
    let e = load(&HOVER.replacen(from, to, 1)).expect_err(to);
    assert!(e.contains(field), "expected field `{field}` in: {e}");
    assert!(e.contains(what), "expected `{what}` in: {e}");
}

#[test]
fn the_hover_scene_has_the_quadcopter_and_hovers() {
    let (s, _) = catalog::load("hover-1uav", &Default::default()).expect("embedded scene loads");
    assert_eq!(s.targets[0].rotors, Some(Rotors::QUADCOPTER));
    assert_eq!(
        s.channel_settings().targets[0].rotors,
        Some(Rotors::QUADCOPTER)
    );
    let tr = &s.targets[0].trajectory;
    let still = (0..s.cpi_count)
        .filter_map(|k| tr.state_at(s.cpi_time_s(k)))
        .filter(|(_, v)| v.norm() == 0.0)
        .count();
    assert!(
        still as f64 >= 0.7 * s.cpi_count as f64,
        "{still} of {}",
        s.cpi_count
    );
}

#[test]
fn scenes_without_rotors_have_none() {
    for name in ["paper-3uav", "manoeuvre-1uav", "single-target"] {
        let (s, _) = catalog::load(name, &Default::default()).unwrap();
        assert!(s.targets.iter().all(|t| t.rotors.is_none()), "{name}");
        let json = serde_json::to_string(&s.channel_settings()).unwrap();
        assert!(!json.contains("rotors"), "{name}: settings mention rotors");
    }
}

#[test]
fn the_table_form_overrides_the_preset_key_by_key() {
    let s = load(&HOVER.replacen(
        "rotors = \"quadcopter\"",
        "rotors = { rpm = 6000, blades = 3, blade_rcs_dbsm = -31 }",
        1,
    ))
    .unwrap();
    let r = s.targets[0].rotors.unwrap();
    assert_eq!((r.rpm, r.blades, r.blade_rcs_dbsm), (6000.0, 3, -31.0));
    assert_eq!(r.count, Rotors::QUADCOPTER.count);
    assert_eq!(r.blade_length_m, Rotors::QUADCOPTER.blade_length_m);
}

#[test]
fn bad_rotors_name_their_field() {
    expect(
        "rotors = \"hexacopter\"",
        "targets[0].rotors",
        "unknown rotor preset",
    );
    expect("rotors = 4", "targets[0].rotors", "preset name");
    expect(
        "rotors = { rpm = -1.0 }",
        "targets[0].rotors.rpm",
        "positive",
    );
    expect(
        "rotors = { rpm = \"fast\" }",
        "targets[0].rotors.rpm",
        "number",
    );
    expect(
        "rotors = { count = 0 }",
        "targets[0].rotors.count",
        "integer from 1",
    );
    expect(
        "rotors = { blades = 2.5 }",
        "targets[0].rotors.blades",
        "integer",
    );
    expect(
        "rotors = { blade_length_m = 0 }",
        "targets[0].rotors.blade_length_m",
        "positive",
    );
    expect(
        "rotors = { hub_radius_m = -0.1 }",
        "targets[0].rotors.hub_radius_m",
        "negative",
    );
    expect(
        "rotors = { blade_rcs_dbsm = nan }",
        "targets[0].rotors.blade_rcs_dbsm",
        "finite",
    );
    expect(
        "rotors = { tip_speed = 3 }",
        "targets[0].rotors.tip_speed",
        "unknown key",
    );
    expect(
        "rotors = { preset = \"x\" }",
        "targets[0].rotors.preset",
        "unknown rotor preset",
    );
}

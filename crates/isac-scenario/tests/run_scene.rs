//! What a finished run's readers take from its manifest: the plain
//! [`RunScene`] (figures, the dashboard's view) and the whole scenario
//! again ([`Scenario::of_manifest`]) agree with the scenario that ran.

use isac_record::{Manifest, RunScene};
use isac_scenario::{Overrides, Scenario};

fn paper(overrides: &Overrides) -> (Scenario, Manifest) {
    let file = "paper-3uav.toml";
    let text = include_str!("../../../scenarios/paper-3uav.toml");
    let s = Scenario::from_toml_str(text, file, overrides).unwrap();
    let m = s.manifest(file, text, overrides, 7, serde_json::Value::Null, None);
    // As the file holds it: written, then read back.
    let m: Manifest = serde_json::from_str(&serde_json::to_string(&m).unwrap()).unwrap();
    (s, m)
}

#[test]
fn the_run_scene_of_a_manifest_is_the_scenario_that_ran() {
    let o = Overrides::parse(&["scene.duration_s=3.2", "tracker.range_bias_m=1.5"]).unwrap();
    let (s, m) = paper(&o);
    let r = RunScene::of_manifest(&m, "manifest.json").unwrap();
    assert_eq!(r.name, s.name);
    assert_eq!(r.cpi_count, s.cpi_count);
    assert_eq!(r.cpi_duration_s, s.waveform.cpi_duration_s);
    assert_eq!(r.geometry, s.geometry());
    assert_eq!(r.range_bias_m, 1.5);
    let names: Vec<String> = s.targets.iter().map(|t| t.name.clone()).collect();
    assert_eq!(r.targets, names);
    assert_eq!(
        r.bounds_m,
        [
            s.scene.x_min_m,
            s.scene.x_max_m,
            s.scene.y_min_m,
            s.scene.y_max_m,
            s.scene.z_max_m
        ]
    );
    // The same stamps as the run's files, bit for bit.
    for k in [0, 1, 17, s.cpi_count - 1] {
        assert_eq!(
            r.cpi_time_s(k).to_bits(),
            s.cpi_time_s(k).to_bits(),
            "cpi {k}"
        );
    }
    let again = Scenario::of_manifest(&m).unwrap();
    assert_eq!(
        serde_json::to_value(&again).unwrap(),
        serde_json::to_value(&s).unwrap()
    );
}

#[test]
fn a_manifest_without_the_scene_is_refused_naming_the_field() {
    let (_, mut m) = paper(&Overrides::default());
    m.scenario.as_object_mut().unwrap().remove("waveform");
    let e = RunScene::of_manifest(&m, "runs/x/manifest.json").unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("runs/x/manifest.json")
            && text.contains("`scenario`")
            && text.contains("waveform"),
        "{text}"
    );
}

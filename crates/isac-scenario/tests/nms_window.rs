//! The tracker's unresolved-target window is the detector's NMS window: a
//! scenario that does not write `tracker.unresolved_*_bins` takes them from
//! `[detector]`, and one that writes other values is refused.

use isac_scenario::{Scenario, TrackerConfig};

const BASE: &str = include_str!("../../../scenarios/paper-3uav.toml");

/// `BASE` with `lines` added to its `[detector]` table.
fn with_detector(lines: &str) -> String {
    let marker = "[detector.measurement_sigmas]";
    assert!(BASE.contains(marker), "the base scenario changed shape");
    BASE.replace(marker, &format!("[detector]\n{lines}\n\n{marker}"))
}

fn load(text: &str, overrides: &[&str]) -> Result<Scenario, String> {
    let o = isac_scenario::Overrides::parse(overrides).expect("overrides parse");
    Scenario::from_toml_str(text, "nms.toml", &o).map_err(|e| e.to_string())
}

fn window(s: &Scenario) -> (f64, f64) {
    (
        s.tracker.unresolved_range_bins,
        s.tracker.unresolved_range_rate_bins,
    )
}

#[test]
fn the_default_scene_keeps_14_and_5() {
    let s = load(BASE, &[]).unwrap();
    assert_eq!(window(&s), (14.0, 5.0));
    assert_eq!(
        (s.detector.nms_range_bins, s.detector.nms_doppler_bins),
        (14, 5)
    );
    // Nothing else of the default tracker moves but the volume the scene
    // declares.
    let mut t = s.tracker.clone();
    assert!(t.volume.bounds.take().is_some());
    assert_eq!(t, TrackerConfig::default());
}

#[test]
fn every_shipped_scenario_ties_the_window_to_its_detector() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let s = Scenario::load(path.to_str().unwrap(), &isac_scenario::Overrides::default())
                .unwrap();
            let d = &s.detector;
            assert_eq!(
                window(&s),
                (d.nms_range_bins as f64, d.nms_doppler_bins as f64),
                "{}",
                path.display()
            );
            n += 1;
        }
    }
    assert!(n >= 9, "found {n} scenarios");
}

#[test]
fn unwritten_keys_come_from_the_detector() {
    let s = load(&with_detector("nms_range_bins = 9"), &[]).unwrap();
    assert_eq!(window(&s), (9.0, 5.0));
    let s = load(
        &with_detector("nms_range_bins = 9\nnms_doppler_bins = 3"),
        &[],
    )
    .unwrap();
    assert_eq!(window(&s), (9.0, 3.0));
    // From a `--set` too, and under a preset (whose table holds 14 / 5).
    let s = load(BASE, &["detector.nms_doppler_bins=2"]).unwrap();
    assert_eq!(window(&s), (14.0, 2.0));
    let s = load(BASE, &["tracker.preset=paper", "detector.nms_range_bins=9"]).unwrap();
    assert_eq!(window(&s), (9.0, 5.0));
    assert_eq!(s.tracker.association, TrackerConfig::paper().association);
    // A radius of 0 (no neighbour suppressed) is handed on as it is.
    let s = load(BASE, &["detector.nms_range_bins=0"]).unwrap();
    assert_eq!(window(&s), (0.0, 5.0));
}

#[test]
fn written_keys_must_equal_the_detector() {
    // Equal: accepted.
    let text = format!("{BASE}\n[tracker]\nunresolved_range_bins = 14.0\n");
    assert_eq!(window(&load(&text, &[]).unwrap()), (14.0, 5.0));
    let s = load(
        &with_detector("nms_range_bins = 9"),
        &["tracker.unresolved_range_bins=9"],
    )
    .unwrap();
    assert_eq!(window(&s), (9.0, 5.0));

    // In the file: the error names the key and both values.
    let e = load(
        &format!(
            "{}\n[tracker]\nunresolved_range_bins = 14.0\n",
            with_detector("nms_range_bins = 9")
        ),
        &[],
    )
    .unwrap_err();
    assert!(
        e.starts_with("nms.toml: field `tracker.unresolved_range_bins`"),
        "{e}"
    );
    assert!(e.contains("is 14 but detector.nms_range_bins is 9"), "{e}");

    // From a `--set`: attributed to it.
    let e = load(BASE, &["tracker.unresolved_range_rate_bins=4"]).unwrap_err();
    assert!(e.contains("`tracker.unresolved_range_rate_bins`"), "{e}");
    assert!(e.contains("is 4 but detector.nms_doppler_bins is 5"), "{e}");
    assert!(
        e.contains("(from override tracker.unresolved_range_rate_bins=4)"),
        "{e}"
    );

    // A preset does not write the keys for the user; the user still can.
    let e = load(
        BASE,
        &["tracker.preset=paper", "tracker.unresolved_range_bins=13.5"],
    )
    .unwrap_err();
    assert!(
        e.contains("is 13.5 but detector.nms_range_bins is 14"),
        "{e}"
    );
}

#[test]
fn a_radius_past_the_map_index_is_refused_not_wrapped() {
    let e = load(BASE, &["detector.nms_doppler_bins=4294967296"]).unwrap_err();
    assert!(e.contains("`detector.nms_doppler_bins`"), "{e}");
    assert!(e.contains("32-bit"), "{e}");
}

//! The design screens against the paper's Table mt:targets and the heading
//! experiment (issue 2, "Done when"). The tolerances are the issue's.

use isac_scenario::design::design;
use isac_scenario::Scenario;

fn load(name: &str) -> Scenario {
    let path = format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"));
    Scenario::load(&path, &isac_scenario::Overrides::default()).unwrap()
}

#[test]
fn paper_3uav_reproduces_table_mt_targets() {
    let r = design(&load("paper-3uav-ideal.toml"), 30.0);
    // (elevation median deg, dR min m, dR max m, notch fraction)
    let paper = [
        ("UAV-A", 23.3, 42.0, 61.0, 0.21),
        ("UAV-B", 40.7, 30.0, 60.0, 0.10),
        ("UAV-C", 8.2, 35.0, 79.0, 0.08),
    ];
    for (t, (name, el, lo, hi, notch)) in r.targets.iter().zip(paper) {
        assert_eq!(t.name, name);
        assert!(
            (t.elevation_median_deg - el).abs() <= 1.5,
            "{name} el {}",
            t.elevation_median_deg
        );
        assert!(
            (t.excess_range_min_m - lo).abs() <= 3.0,
            "{name} dR min {}",
            t.excess_range_min_m
        );
        assert!(
            (t.excess_range_max_m - hi).abs() <= 3.0,
            "{name} dR max {}",
            t.excess_range_max_m
        );
        assert!(
            (t.notch_fraction - notch).abs() <= 0.04,
            "{name} notch {}",
            t.notch_fraction
        );
    }
    // Elevation-to-error ratios 2.5 / 4.4 / 0.9; only UAV-C is unobservable.
    let obs: Vec<bool> = r.targets.iter().map(|t| t.altitude_observable).collect();
    assert_eq!(obs, vec![true, true, false]);
    // Scene fractions: paper 95-96 % and 58-59 %, within 6 points.
    assert!(
        (r.resolvable_fraction - 0.955).abs() <= 0.065,
        "{}",
        r.resolvable_fraction
    );
    assert!(
        (r.elevation_only_fraction - 0.585).abs() <= 0.065,
        "{}",
        r.elevation_only_fraction
    );
    // Scene cells.
    assert!((r.range_bin_m - 1.22).abs() < 0.01);
    assert!((r.doppler_bin_mps - 0.0706).abs() < 1e-4);
    assert!((r.doppler_resolution_mps - 0.141).abs() < 1e-3);
}

#[test]
fn diagonal_collapses_the_a_b_angular_separation() {
    let base = design(&load("paper-3uav-ideal.toml"), 30.0);
    let diag = design(&load("paper-3uav-diagonal-ideal.toml"), 30.0);
    let ab = |r: &isac_scenario::design::DesignReport| {
        r.pairs
            .iter()
            .find(|p| p.a == "UAV-A" && p.b == "UAV-B")
            .unwrap()
            .clone()
    };
    let (b, d) = (ab(&base), ab(&diag));
    // Paper: 1.6 deg / 4.5 deg / 74.6 % neither-separated; NMS-merged 31.7 % vs 12.7 %.
    assert!(
        (d.azimuth_sep_median_deg - 1.6).abs() < 1.0,
        "{}",
        d.azimuth_sep_median_deg
    );
    assert!(
        (d.elevation_sep_median_deg - 4.5).abs() < 1.0,
        "{}",
        d.elevation_sep_median_deg
    );
    assert!(
        (d.neither_separated_fraction - 0.746).abs() < 0.06,
        "{}",
        d.neither_separated_fraction
    );
    assert!(
        (d.nms_merged_fraction - 0.317).abs() < 0.05,
        "{}",
        d.nms_merged_fraction
    );
    assert!(
        (b.nms_merged_fraction - 0.127).abs() < 0.05,
        "{}",
        b.nms_merged_fraction
    );
    assert_eq!(b.neither_separated_fraction, 0.0);
}

#[test]
fn monte_carlo_is_deterministic_and_in_the_papers_range() {
    use isac_scenario::design_mc::{monte_carlo, Envelope};
    let s = load("paper-3uav-ideal.toml");
    let a = monte_carlo(&s, &Envelope::default(), 60, 4, 7, &|| {});
    let b = monte_carlo(&s, &Envelope::default(), 60, 4, 7, &|| {});
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
    // Paper: about 30 % contested, elevation decisive in 5-8 %.
    assert!(a.contested_fraction_mean > 0.1 && a.contested_fraction_mean < 0.4);
    assert!(a.elevation_decisive_fraction_mean > 0.02 && a.elevation_decisive_fraction_mean < 0.15);
}

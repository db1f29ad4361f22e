//! The range-Doppler map of one CPI rebuilt from its scenario and seed
//! ([`Sensing::map_of_cpi`]) is the map the run's own PHY made of it.

use isac_phy::RdMap;
use isac_pipeline::engine::{Sensing, StageSeconds};
use isac_scenario::Scenario;

#[test]
fn recomputed_map_matches_the_run_and_holds_its_detections() {
    let text = include_str!("../../../scenarios/paper-3uav.toml");
    let s = Scenario::from_toml_str(
        text,
        "paper-3uav.toml",
        &isac_scenario::Overrides::default(),
    )
    .unwrap();
    let k = 20;
    let mut sensing = Sensing::new(&s, 1).unwrap();
    let mut times = StageSeconds::default();
    let mut live = None;
    for cpi in 0..=k {
        let r = sensing.step(cpi, &mut times).unwrap();
        if cpi == k {
            live = Some(RdMap::from_phy(sensing.phy(), &r));
        }
    }
    let live = live.unwrap();
    let again = Sensing::map_of_cpi(&s, 1, k).unwrap();
    assert_eq!(
        live, again,
        "the map of one CPI does not depend on the CPIs before it"
    );
    assert!(live.rows <= RdMap::MAX_ROWS && live.cols <= RdMap::MAX_COLS);
    assert_eq!(live.power_db.len(), live.rows * live.cols);
    let (lo, hi) = live.db_range();
    assert!(
        hi - lo > 10.0,
        "a map with echoes spans more than 10 dB: {lo}..{hi}"
    );
    assert!(live.range_rate_step_mps > 0.0 && live.excess_range_step_m > 0.0);
    // Every detection lies inside the map's axes.
    let r_end = live.excess_range_m0 + live.cols as f64 * live.excess_range_step_m;
    let v_end = live.range_rate_mps0 + live.rows as f64 * live.range_rate_step_mps;
    assert!(!live.detections.is_empty());
    for d in &live.detections {
        assert!(d[0] >= live.excess_range_m0 - live.excess_range_step_m && d[0] <= r_end);
        assert!(d[1] >= live.range_rate_mps0 - live.range_rate_step_mps && d[1] <= v_end);
    }
    assert!(Sensing::map_of_cpi(&s, 1, s.cpi_count).is_err());
}

/// In a scene of several UEs each pair's map is rebuilt as the run built
/// that pair: its detections are the run's report of that pair, bit for
/// bit, and pair 1's map is the one `map_of_cpi` gives.
#[test]
fn each_pairs_map_holds_that_pairs_detections() {
    let text = include_str!("../../../scenarios/paper-3uav-multistatic.toml");
    let s = Scenario::from_toml_str(
        text,
        "paper-3uav-multistatic.toml",
        &isac_scenario::Overrides::default(),
    )
    .unwrap();
    assert_eq!(s.pair_count(), 3);
    let k = 12;
    let mut sensing = Sensing::new(&s, 7).unwrap();
    let mut times = StageSeconds::default();
    let mut reports = Vec::new();
    for cpi in 0..=k {
        let first = sensing.step(cpi, &mut times).unwrap();
        let others = sensing.take_pair_reports();
        if cpi == k {
            reports = std::iter::once(first).chain(others).collect();
        }
    }
    assert_eq!(reports.len(), 3);
    let as_rows = |r: &isac_types::DetectionReport| -> Vec<[f64; 3]> {
        r.detections
            .iter()
            .map(|d| [d.excess_range_m, d.range_rate_mps, d.snr_db])
            .collect()
    };
    let mut distinct = std::collections::BTreeSet::new();
    for (i, r) in reports.iter().enumerate() {
        let map = Sensing::map_of_pair_cpi(&s, 7, k, i + 1).unwrap();
        assert_eq!(map.detections, as_rows(r), "pair {}", i + 1);
        assert!(!map.detections.is_empty(), "pair {} sees an echo", i + 1);
        distinct.insert(format!(
            "{:?}",
            map.power_db.iter().take(64).collect::<Vec<_>>()
        ));
    }
    assert_eq!(distinct.len(), 3, "three pairs, three different maps");
    assert_eq!(
        Sensing::map_of_cpi(&s, 7, k).unwrap(),
        Sensing::map_of_pair_cpi(&s, 7, k, 1).unwrap()
    );
    for bad in [0, 4] {
        let e = Sensing::map_of_pair_cpi(&s, 7, k, bad)
            .unwrap_err()
            .to_string();
        assert!(e.contains(&format!("pair {bad}")), "{e}");
    }
}

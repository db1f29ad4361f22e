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

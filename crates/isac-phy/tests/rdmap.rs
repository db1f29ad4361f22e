//! The range-Doppler display map ([`isac_phy::RdMap`]) of a synthetic CPI:
//! its axes place the target's echo where the detector reports it.

use isac_phy::testsignal::{TestPath, TestSignal};
use isac_phy::{PhyStage, RdMap};
use isac_scenario::Scenario;
use isac_types::CpiFrame;

fn scenario() -> Scenario {
    let path = format!(
        "{}/../../scenarios/single-target-ideal.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    Scenario::load(&path, &isac_scenario::Overrides::default()).expect("scenario")
}

#[test]
fn the_brightest_cell_off_the_notch_is_the_detection() {
    let s = scenario();
    let g = s.geometry();
    let path = |excess_m: f64, v: f64, az: f64, el: f64, amplitude: f64| TestPath {
        total_range_m: g.baseline_m() + excess_m,
        range_rate_mps: v,
        azimuth_rad: az,
        elevation_rad: el,
        amplitude,
        phase_rad: 0.5,
    };
    let sig = TestSignal {
        paths: vec![
            path(
                0.0,
                0.0,
                g.azimuth_rad(g.ue_m),
                g.elevation_rad(g.ue_m),
                30.0,
            ),
            path(47.3, 1.37, 0.21, 0.33, 0.05),
        ],
        noise_sigma: 1.0,
        seed: 11,
        impairments: vec![],
    };
    let mut frame = CpiFrame::zeros(0, 0.0, 0, 0, 0);
    sig.synthesize(&s.phy_settings(), 7, &mut frame);
    let mut phy = PhyStage::new(&s.phy_settings()).unwrap();
    let report = phy.process(&frame, 1.5);
    assert_eq!(report.detections.len(), 1, "{:?}", report.detections);
    let map = RdMap::from_phy(&phy, &report);

    assert_eq!(map.cpi, 7);
    assert!(map.rows <= RdMap::MAX_ROWS && map.cols <= RdMap::MAX_COLS);
    assert_eq!(map.power_db.len(), map.rows * map.cols);
    assert!(map.excess_range_step_m > 0.0 && map.range_rate_step_mps > 0.0);
    let d = report.detections[0];
    assert_eq!(
        map.detections,
        vec![[d.excess_range_m, d.range_rate_mps, d.snr_db]]
    );

    // The brightest cell among rows outside the zero-Doppler notch.
    let notch = report.operating.notch_halfwidth_mps;
    let mut best = (0, 0, f32::NEG_INFINITY);
    for r in 0..map.rows {
        let v = map.range_rate_mps0 + r as f64 * map.range_rate_step_mps;
        if v.abs() <= notch + map.range_rate_step_mps {
            continue;
        }
        for c in 0..map.cols {
            if map.at(r, c) > best.2 {
                best = (r, c, map.at(r, c));
            }
        }
    }
    let col = (d.excess_range_m - map.excess_range_m0) / map.excess_range_step_m;
    let row = (d.range_rate_mps - map.range_rate_mps0) / map.range_rate_step_mps;
    assert!(
        (best.0 as f64 - row).abs() <= 1.0 && (best.1 as f64 - col).abs() <= 1.0,
        "brightest cell {best:?}, detection at row {row:.2}, col {col:.2}"
    );
    let (lo, hi) = map.db_range();
    assert!(lo < hi && best.2 <= hi);
}

//! End-to-end PHY tests with the channel emulator: detector capacity modes
//! (the paper's raw-list failure), and the characterization module.

#[allow(dead_code)]
use isac_experiment::characterize;

use isac_channel::ChannelEmulator;
use isac_phy::PhyStage;
use isac_scenario::Scenario;

fn scenario(file: &str, overrides: &[&str]) -> Scenario {
    let path = format!("{}/../../scenarios/{file}", env!("CARGO_MANIFEST_DIR"));
    let o = isac_scenario::Overrides::parse(overrides).expect("overrides parse");
    Scenario::load(&path, &o).expect("scenario")
}

/// Per target: (observable CPIs, CPIs with a detection in the 5 m / 0.35 m/s gate, median SNR),
/// plus total crossers and drops.
fn per_target(s: &Scenario, seed: u64, every: u64) -> (Vec<(u64, u64, f64)>, usize, usize, usize) {
    let mut ch = ChannelEmulator::new(&s.channel_settings(), seed).unwrap();
    let mut phy = PhyStage::new(&s.phy_settings()).unwrap();
    let mut frame = ch.new_frame(0);
    let g = s.geometry();
    let mut out = vec![(0u64, 0u64, Vec::new()); s.targets.len()];
    let (mut crossers, mut dropped, mut max_dets) = (0, 0, 0);
    for cpi in (0..s.cpi_count).step_by(every as usize) {
        ch.synthesize(cpi, &mut frame);
        let tc = s.cpi_time_s(cpi);
        let rep = phy.process(&frame, tc);
        crossers += rep.crossers;
        dropped += rep.dropped;
        max_dets = max_dets.max(rep.detections.len());
        for (i, t) in s.targets.iter().enumerate() {
            let Some((p, v)) = t.trajectory.state_at(tc) else {
                continue;
            };
            let (dr, rr) = (g.excess_range_m(p), g.range_rate_mps(p, v));
            if rr.abs() < s.detector.notch_halfwidth_mps {
                continue;
            }
            out[i].0 += 1;
            if let Some(d) = rep.detections.iter().find(|d| {
                (d.excess_range_m - dr).abs() <= 5.0 && (d.range_rate_mps - rr).abs() <= 0.35
            }) {
                out[i].1 += 1;
                out[i].2.push(d.snr_db);
            }
        }
    }
    let rows = out
        .into_iter()
        .map(|(o, d, mut snr)| {
            snr.sort_by(f64::total_cmp);
            (o, d, snr.get(snr.len() / 2).copied().unwrap_or(f64::NAN))
        })
        .collect();
    (rows, crossers, dropped, max_dets)
}

/// The paper's defect (sec mt:rawcap): a 64-entry raw crosser list that keeps
/// the strongest crossings fills with the strong targets' main lobes, and the
/// weakest target (UAV-C, -20 dBsm) drops out; the adaptive detector has no
/// such buffer and keeps it.
#[test]
fn declared_raw_list_64_loses_the_weakest_target_adaptive_keeps_it() {
    // The capacity effect alone: the greedy NMS of the paper's chain, so that
    // two echoes merging in one NMS window (the local-maximum default) does
    // not mix into what the raw list does.
    let adaptive = scenario("paper-3uav-ideal.toml", &["detector.nms_mode=greedy"]);
    let (rows_a, crossers_a, dropped_a, _) = per_target(&adaptive, 1, 1);
    let declared = scenario(
        "paper-3uav-ideal.toml",
        &[
            "detector.nms_mode=greedy",
            "detector.capacity_mode=declared",
            "detector.raw_list_override=64",
        ],
    );
    let (rows_d, crossers_d, dropped_d, max_d) = per_target(&declared, 1, 1);
    let frac = |r: &(u64, u64, f64)| r.1 as f64 / r.0 as f64;
    // Same channel, same CFAR: identical crossers; only the cap differs.
    assert_eq!(crossers_a, crossers_d);
    assert_eq!(dropped_a, 0, "adaptive never drops");
    assert!(dropped_d > 0, "the 64-entry list binds");
    // All three targets are detected in adaptive mode.
    for (i, r) in rows_a.iter().enumerate() {
        assert!(r.0 > 30 && frac(r) > 0.85, "adaptive target {i}: {r:?}");
    }
    // Declared-64: the strongest is untouched, the weakest is lost in most CPIs.
    assert_eq!(rows_d[0].1, rows_a[0].1, "UAV-A unaffected: {rows_d:?}");
    assert!(
        frac(&rows_d[2]) < 0.4 && frac(&rows_d[2]) < 0.5 * frac(&rows_a[2]),
        "UAV-C declared {:?} vs adaptive {:?}",
        rows_d[2],
        rows_a[2]
    );
    assert!(max_d <= 18);
}

/// Target-absent realized Pfa within a factor 2 of nominal at the calibrated
/// default offset, a monotone Pd curve over 40 dB of RCS, and a JSON file the
/// SAPIENT exporter can read back.
#[test]
fn characterization_meets_nominal_pfa_and_round_trips() {
    let absent = scenario("target-absent.toml", &[]);
    let target = scenario("single-target-ideal.toml", &[]);
    // The ideal point scatterer's Pd transition lies below the paper's band,
    // so this exactness test sweeps -40 .. 0 dBsm.
    let opts = characterize::CharacterizeOptions {
        rcs_levels_dbsm: vec![-40.0, -30.0, -20.0, -10.0, 0.0],
        ..characterize::CharacterizeOptions::default()
    };
    let c = characterize::characterize_scenarios(&absent, &target, &opts).unwrap();
    assert!(c.absent_cpis >= 200);
    assert_eq!(c.pfa_nominal, 1e-4);
    let ratio = c.pfa_realized / c.pfa_nominal;
    assert!(
        ratio > 0.5 && ratio < 2.0,
        "realized Pfa {} ({} / {})",
        c.pfa_realized,
        c.false_crossers,
        c.cells_tested
    );
    assert_eq!(c.pd_curve.len(), 5);
    let span = c.pd_curve[4].rcs_dbsm - c.pd_curve[0].rcs_dbsm;
    assert_eq!(span, 40.0);
    for w in c.pd_curve.windows(2) {
        assert!(w[1].pd >= w[0].pd, "{:?}", c.pd_curve);
        // Below about 10 matched CPIs the median SNR is a handful of draws
        // selected by the threshold crossing (at -40 dBsm a single CPI near
        // the CFAR threshold), not a measure of the level.
        if w[0].detected_cpis >= 10 {
            assert!(
                w[1].snr_db_median.unwrap() > w[0].snr_db_median.unwrap(),
                "{:?}",
                c.pd_curve
            );
        }
    }
    assert!(
        c.pd_curve[0].pd < 0.2 && c.pd_curve[4].pd > 0.95,
        "{:?}",
        c.pd_curve
    );
    assert!(c.operating_point.pd > 0.95);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sub/characterize.json");
    isac_eval::detector::characterization::write_characterization(&path, &c).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for key in ["pfa_nominal", "pfa_realized", "pd_curve"] {
        assert!(v.get(key).is_some(), "{key}");
    }
    for key in ["rcs_dbsm", "snr_db_median", "pd"] {
        assert!(v["pd_curve"][0].get(key).is_some(), "{key}");
    }
    assert_eq!(
        isac_eval::detector::characterization::read_characterization(&path).unwrap(),
        c
    );
}

//! No ghosts of a strong echo (issue 11): on the single-target scene (the
//! 3 m sphere at +13.9 dBsm, ~42 dB cell S/N) the detections other than the
//! target's own that share its range rate (within 0.1 m/s) stay at or below
//! 0.1 per CPI on both profiles, with Pd unchanged. The old PHY options
//! (greedy NMS, no deflation low-pass) are the counter-check: there the same
//! count is above 2 per CPI (the range sidelobes at +-19-20 m and the
//! deflation's copy of the direct path at the echo's Doppler).

use isac_channel::ChannelEmulator;
use isac_phy::PhyStage;
use isac_scenario::Scenario;

fn scenario(file: &str, overrides: &[&str]) -> Scenario {
    let path = format!("{}/../../scenarios/{file}", env!("CARGO_MANIFEST_DIR"));
    let o = isac_scenario::Overrides::parse(overrides).expect("overrides parse");
    Scenario::load(&path, &o).expect("scenario")
}

/// (observable CPIs, CPIs with the target detected, ghost detections).
fn ghosts(s: &Scenario, seed: u64) -> (u64, u64, u64) {
    let mut ch = ChannelEmulator::new(&s.channel_settings(), seed).unwrap();
    let mut phy = PhyStage::new(&s.phy_settings()).unwrap();
    let mut frame = ch.new_frame(0);
    let g = s.geometry();
    let (mut observable, mut detected, mut ghost) = (0, 0, 0);
    for cpi in 0..s.cpi_count {
        ch.synthesize(cpi, &mut frame);
        let tc = s.cpi_time_s(cpi);
        let rep = phy.process(&frame, tc);
        let Some((p, v)) = s.targets[0].trajectory.state_at(tc) else {
            continue;
        };
        let (dr, rr) = (g.excess_range_m(p), g.range_rate_mps(p, v));
        if rr.abs() < s.detector.notch_halfwidth_mps {
            continue;
        }
        observable += 1;
        // The target's own detection: the nearest one inside the Pd gate.
        let own = rep
            .detections
            .iter()
            .enumerate()
            .filter(|(_, d)| {
                (d.excess_range_m - dr).abs() <= 10.0 && (d.range_rate_mps - rr).abs() <= 0.35
            })
            .min_by(|a, b| {
                let da = (a.1.excess_range_m - dr).abs();
                let db = (b.1.excess_range_m - dr).abs();
                da.total_cmp(&db)
            })
            .map(|(i, _)| i);
        if own.is_some() {
            detected += 1;
        }
        ghost += rep
            .detections
            .iter()
            .enumerate()
            .filter(|(i, d)| Some(*i) != own && (d.range_rate_mps - rr).abs() <= 0.1)
            .count() as u64;
    }
    (observable, detected, ghost)
}

#[test]
fn a_strong_echo_leaves_no_ghost_on_either_profile() {
    for file in ["single-target-ideal.toml", "single-target.toml"] {
        let s = scenario(file, &[]);
        let (obs, det, ghost) = ghosts(&s, 1);
        assert!(obs >= 40, "{file}: {obs} observable CPIs");
        let per_cpi = ghost as f64 / obs as f64;
        assert!(per_cpi <= 0.1, "{file}: {ghost} ghosts in {obs} CPIs");
        let pd = det as f64 / obs as f64;
        // Ideal: every CPI. Paper: Swerling I at ~42 dB and 5 % dropouts
        // (10-seed Pd 0.951 at this RCS).
        let floor = if file.contains("ideal") { 1.0 } else { 0.85 };
        assert!(pd >= floor, "{file}: Pd {pd:.3} ({det}/{obs})");
    }
}

#[test]
fn the_old_phy_options_show_the_ghosts_this_test_counts() {
    let s = scenario(
        "single-target-ideal.toml",
        &[
            "detector.nms_mode=greedy",
            "detector.deflation_lowpass=false",
        ],
    );
    let (obs, det, ghost) = ghosts(&s, 1);
    assert_eq!(det, obs, "Pd 1 on the ideal channel");
    assert!(
        ghost as f64 / obs as f64 > 2.0,
        "{ghost} ghosts in {obs} CPIs"
    );
}

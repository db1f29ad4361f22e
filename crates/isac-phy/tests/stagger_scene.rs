//! Staggered periodicity on the fast-2uav scene (paper channel profile):
//! the channel's two resources through the PHY, seeds 1 and 2; the fold each
//! detection of a UAV states is checked against the truth's.

use isac_phy::PhyStage;
use isac_scenario::Scenario;

fn scenario(overrides: &[&str]) -> Scenario {
    let path = format!(
        "{}/../../scenarios/fast-2uav.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let o = isac_scenario::Overrides::parse(overrides).expect("overrides parse");
    Scenario::load(&path, &o).expect("scenario")
}

/// Per target: (matched detections, with the true fold, folded in truth).
fn fold_counts(offset_s: f64) -> Vec<(String, usize, usize, usize)> {
    let set = format!("waveform.stagger_offset_s={offset_s}");
    let s = scenario(&[set.as_str()]);
    let g = s.geometry();
    let interval = s.waveform.wavelength_m / s.waveform.srs_period_s;
    let mut per_target = vec![(0usize, 0usize, 0usize); s.targets.len()];
    for seed in 1..=2u64 {
        let mut emu = isac_channel::ChannelEmulator::new(&s.channel_settings(), seed).unwrap();
        let mut phy = PhyStage::new(&s.phy_settings()).unwrap();
        let mut f = emu.new_frame(0);
        for cpi in 0..s.cpi_count {
            emu.synthesize_configured(cpi, &mut f).unwrap();
            let t = s.cpi_time_s(cpi);
            let rep = phy.process(&f, t);
            for (i, tg) in s.targets.iter().enumerate() {
                let Some((p, v)) = tg.trajectory.state_at(t) else {
                    continue;
                };
                let m = g.measure(p, v);
                let excess = m.total_range_m - g.baseline_m();
                // This UAV's detection: within two range cells, 10 deg and
                // on the truth's rate modulo the interval.
                let det = rep.detections.iter().filter(|d| !d.hover).find(|d| {
                    let k = (d.range_rate_mps - m.range_rate_mps) / interval;
                    (d.excess_range_m - excess).abs() < 16.0
                        && (d.azimuth_deg - m.azimuth_rad.to_degrees()).abs() < 10.0
                        && (k - k.round()).abs() < 0.1
                });
                let Some(d) = det else { continue };
                let e = &mut per_target[i];
                e.0 += 1;
                e.2 += usize::from(m.range_rate_mps.abs() > interval / 2.0);
                match d.unfolded {
                    Some(u) if (u.range_rate_mps - m.range_rate_mps).abs() < interval / 2.0 => {
                        e.1 += 1
                    }
                    u => eprintln!(
                        "{} seed {seed} cpi {cpi}: truth {:.2} m/s, {u:?}, S/N {:.1} dB",
                        tg.name, m.range_rate_mps, d.snr_db
                    ),
                }
            }
        }
    }
    s.targets
        .iter()
        .zip(per_target)
        .map(|(t, (n, right, folded))| {
            eprintln!(
                "d = {offset_s} s, {}: {right}/{n} detections with the true fold ({folded} folded)",
                t.name
            );
            assert!(
                n >= 20 && folded > 0,
                "{}: {n} matched, {folded} folded",
                t.name
            );
            (t.name.clone(), n, right, folded)
        })
        .collect()
}

/// 2 slots (1 ms): coarse interval +-45.2 m/s covers both UAVs' rates (up
/// to 31 m/s); >= 95 % of each UAV's detections state the true fold.
#[test]
fn fast_2uav_detections_state_the_true_fold_at_two_slots() {
    for (name, n, right, _) in fold_counts(0.001) {
        assert!(right as f64 >= 0.95 * n as f64, "{name}: {right}/{n}");
    }
}

/// 3 slots (1.5 ms): coarse interval +-30.1 m/s. UAV-F12 (up to 18 m/s)
/// states the true fold in >= 95 % of its detections; UAV-F20 reaches
/// 31 m/s at its path's ends, past the interval (`isac design` says its fold
/// is not resolved), and is held to 85 %.
#[test]
fn fast_2uav_detections_state_the_true_fold_at_three_slots() {
    let c = fold_counts(0.0015);
    assert!(c[0].2 as f64 >= 0.95 * c[0].1 as f64, "{c:?}");
    assert!(c[1].2 as f64 >= 0.85 * c[1].1 as f64, "{c:?}");
}

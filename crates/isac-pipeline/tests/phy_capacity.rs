//! End-to-end PHY tests with the channel emulator: detector capacity modes
//! (the paper's raw-list failure), and the characterization module.

#[allow(dead_code)]
#[path = "../src/characterize.rs"]
mod characterize;

use isac_channel::ChannelEmulator;
use isac_phy::PhyStage;
use isac_scenario::Scenario;

fn scenario(file: &str, overrides: &[&str]) -> Scenario {
    let path = format!("{}/../../scenarios/{file}", env!("CARGO_MANIFEST_DIR"));
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::load(&path, &o).expect("scenario")
}

/// Per target: (observable CPIs, CPIs with a detection in the 5 m / 0.35 m/s gate, median SNR),
/// plus total crossers and drops.
fn per_target(s: &Scenario, seed: u64, every: u64) -> (Vec<(u64, u64, f64)>, usize, usize, usize) {
    let mut ch = ChannelEmulator::new(s, seed).unwrap();
    let mut phy = PhyStage::new(s).unwrap();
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
            let Some((p, v)) = t.trajectory.state_at(tc) else { continue };
            let (dr, rr) = (g.excess_range_m(p), g.range_rate_mps(p, v));
            if rr.abs() < s.detector.notch_halfwidth_mps {
                continue;
            }
            out[i].0 += 1;
            if let Some(d) = rep.detections.iter().find(|d| (d.excess_range_m - dr).abs() <= 5.0 && (d.range_rate_mps - rr).abs() <= 0.35) {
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

#[test]
fn explore_capacity() {
    for o in [vec![], vec!["detector.capacity_mode=declared", "detector.raw_list_override=64"], vec!["detector.capacity_mode=declared"]] {
        let s = scenario("paper-3uav.toml", &o);
        let (rows, crossers, dropped, maxd) = per_target(&s, 1, 1);
        println!("{o:?}: {rows:?} crossers {crossers} dropped {dropped} max dets {maxd}");
    }
}

//! The hover detector (`detector.hover`): its closed-form threshold holds
//! the nominal per-cell Pfa on white noise (counted), it is off by default
//! and changes nothing then, and it finds a notch-bound body from energy
//! spread over Doppler, reporting range, angles and the hover flag.

use isac_phy::testsignal::{TestPath, TestSignal};
use isac_phy::PhyStage;
use isac_scenario::Scenario;
use isac_types::CpiFrame;

fn scenario(overrides: &[&str]) -> Scenario {
    let path = format!(
        "{}/../../scenarios/hover-1uav.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let o = isac_scenario::Overrides::parse(overrides).expect("overrides parse");
    Scenario::load(&path, &o).expect("scenario")
}

fn direct(s: &Scenario) -> TestPath {
    TestPath::direct(&s.geometry(), 1.0)
}

/// Amplitude giving roughly `snr_db` of port-summed cell SNR at noise sigma
/// `sigma` per real component (Hann x Hann over 624 x 64).
fn amp(snr_db: f64, sigma: f64) -> f64 {
    (10f64.powf(snr_db / 10.0) * 2.0 * sigma * sigma / 17750.0).sqrt()
}

#[test]
fn the_threshold_holds_the_nominal_pfa_on_white_noise() {
    for (pfa, cpis) in [(1e-2, 60u64), (1e-3, 1000)] {
        let s = scenario(&["detector.hover=true", &format!("detector.pfa={pfa}")]);
        let mut phy = PhyStage::new(&s.phy_settings()).unwrap();
        let ((alpha, k, m_e), _) = phy.hover_stats().unwrap();
        let sig = TestSignal {
            paths: vec![direct(&s)],
            noise_sigma: 1e-3,
            seed: 11,
            impairments: Vec::new(),
        };
        let mut f = CpiFrame::zeros(0, 0.0, 0, 0, 0);
        let (mut cells, mut crossers, mut reported) = (0usize, 0usize, 0usize);
        for cpi in 0..cpis {
            sig.synthesize(&s.phy_settings(), cpi, &mut f);
            let r = phy.process(&f, 0.0);
            let (_, (c, x)) = phy.hover_stats().unwrap();
            cells += c;
            crossers += x;
            reported += r.detections.iter().filter(|d| d.hover).count();
        }
        let realized = crossers as f64 / cells as f64;
        println!(
            "pfa {pfa}: alpha {alpha:.4}, K {k:.1}, M_e {m_e:.2}; {crossers} crossings / {cells} cells \
             = {realized:.3e} ({:.2} x nominal), {reported} reported",
            realized / pfa
        );
        assert!(
            (realized / pfa - 1.0).abs() < 0.3,
            "realized {realized:.3e} at nominal {pfa}"
        );
    }
}

#[test]
fn off_by_default_and_the_default_reports_are_unchanged() {
    let off = scenario(&[]);
    assert!(!off.phy_settings().detector.hover);
    let on = scenario(&["detector.hover=true"]);
    let (mut a, mut b) = (
        PhyStage::new(&off.phy_settings()).unwrap(),
        PhyStage::new(&on.phy_settings()).unwrap(),
    );
    assert!(a.hover_stats().is_none());
    let mut tgt = direct(&off);
    tgt.total_range_m += 40.0;
    tgt.range_rate_mps = 1.7;
    tgt.amplitude = amp(25.0, 1e-3);
    tgt.azimuth_rad = 0.2;
    tgt.elevation_rad = 0.3;
    let sig = TestSignal {
        paths: vec![direct(&off), tgt],
        noise_sigma: 1e-3,
        seed: 3,
        impairments: Vec::new(),
    };
    let mut f = CpiFrame::zeros(0, 0.0, 0, 0, 0);
    sig.synthesize(&off.phy_settings(), 0, &mut f);
    let (ra, rb) = (a.process(&f, 0.0), b.process(&f, 0.0));
    let ordinary: Vec<_> = rb.detections.iter().filter(|d| !d.hover).cloned().collect();
    assert_eq!(ra.detections, ordinary);
    assert!(!ra.detections.is_empty());
    // The moving echo's own energy outside the notch is not a second, hover, report.
    assert!(
        rb.detections.iter().all(|d| !d.hover),
        "{:?}",
        rb.detections
    );
    let json = serde_json::to_string(&ra).unwrap();
    assert!(!json.contains("hover"));
}

#[test]
fn a_body_in_the_notch_is_found_from_energy_spread_over_doppler() {
    let s = scenario(&["detector.hover=true"]);
    let mut phy = PhyStage::new(&s.phy_settings()).unwrap();
    let sigma = 1e-3;
    let (az, el, excess) = (-0.25, 0.35, 55.0);
    let at = |rate: f64, snr_db: f64, phase: f64| {
        let mut p = direct(&s);
        p.total_range_m += excess;
        p.range_rate_mps = rate;
        p.azimuth_rad = az;
        p.elevation_rad = el;
        p.amplitude = amp(snr_db, sigma);
        p.phase_rad = phase;
        p
    };
    // A body at rest plus twelve weak lines spread over the Doppler interval,
    // each below the 2-D CFAR's threshold.
    let mut paths = vec![direct(&s), at(0.0, 25.0, 0.0)];
    for i in 0..12 {
        let rate = -4.2 + 0.7 * i as f64 + 0.23;
        paths.push(at(rate, 9.0, 0.7 * i as f64));
    }
    let sig = TestSignal {
        paths,
        noise_sigma: sigma,
        seed: 5,
        impairments: Vec::new(),
    };
    let mut f = CpiFrame::zeros(0, 0.0, 0, 0, 0);
    let mut found = 0;
    for cpi in 0..5 {
        sig.synthesize(&s.phy_settings(), cpi, &mut f);
        let r = phy.process(&f, 0.0);
        let hover: Vec<_> = r.detections.iter().filter(|d| d.hover).collect();
        assert!(hover.len() <= 1, "{hover:?}");
        if let Some(d) = hover.first() {
            found += 1;
            assert!((d.excess_range_m - excess).abs() < 3.0, "{d:?}");
            assert_eq!(d.range_rate_mps, 0.0);
            assert!((d.azimuth_deg - az.to_degrees()).abs() < 3.0, "{d:?}");
            assert!((d.elevation_deg - el.to_degrees()).abs() < 5.0, "{d:?}");
            assert!(d.snr_db > 0.0);
        }
    }
    assert_eq!(found, 5);
}

/// The hover detector's realized per-cell Pfa on the target-absent scene
/// (channel emulator, `ISAC_HOVER_SEEDS` seeds x 256 CPIs, default 60):
/// crossings over cells tested, within 20 % of nominal. Crossings come in
/// clusters of adjacent range bins, so the interval printed is from the
/// spread of the per-seed rates (seeds are independent), not from a
/// Poisson count. Slow in a debug build: `cargo test --release -p isac-phy
/// --test hover -- --ignored --nocapture`.
#[test]
#[ignore]
fn target_absent_realized_pfa() {
    let path = format!(
        "{}/../../scenarios/target-absent.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let o = isac_scenario::Overrides::parse(&["detector.hover=true"]).unwrap();
    let s = Scenario::load(&path, &o).unwrap();
    let (mut reported, mut cfar_cells, mut cfar_crossers) = (0usize, 0usize, 0usize);
    let seeds: u64 = std::env::var("ISAC_HOVER_SEEDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(60);
    assert!(
        seeds >= 2,
        "ISAC_HOVER_SEEDS: at least 2 seeds for a spread"
    );
    // (crossings, cells) per seed.
    let mut per_seed: Vec<(usize, usize)> = Vec::new();
    for seed in 1..=seeds {
        let mut emu = isac_channel::ChannelEmulator::new(&s.channel_settings(), seed).unwrap();
        let mut phy = PhyStage::new(&s.phy_settings()).unwrap();
        let mut f = emu.new_frame(0);
        let (mut cells, mut crossers) = (0usize, 0usize);
        for cpi in 0..s.cpi_count {
            emu.synthesize_configured(cpi, &mut f).unwrap();
            let r = phy.process(&f, s.cpi_time_s(cpi));
            let (_, (c, x)) = phy.hover_stats().unwrap();
            cells += c;
            crossers += x;
            reported += r.detections.iter().filter(|d| d.hover).count();
            cfar_cells += phy.last_stats().cells_tested;
            cfar_crossers += phy.last_stats().crossers;
        }
        per_seed.push((crossers, cells));
    }
    let pfa = s.phy_settings().detector.pfa;
    let crossers: usize = per_seed.iter().map(|p| p.0).sum();
    let cells: usize = per_seed.iter().map(|p| p.1).sum();
    let realized = crossers as f64 / cells as f64;
    // Standard error of the pooled rate from the per-seed rates (every seed
    // tests the same number of cells, so the pooled rate is their mean).
    let n = per_seed.len() as f64;
    let rates: Vec<f64> = per_seed.iter().map(|&(x, c)| x as f64 / c as f64).collect();
    let var = rates.iter().map(|r| (r - realized).powi(2)).sum::<f64>() / (n - 1.0);
    let se = (var / n).sqrt();
    println!(
        "hover: {crossers} crossings / {cells} cells over {seeds} seeds = {realized:.3e} \
         ({:.2} x nominal {pfa:e}, 95 % interval {:.2}..{:.2} x from the per-seed spread), \
         {reported} hover reports; 2-D CFAR: {:.3e}",
        realized / pfa,
        (realized - 1.96 * se) / pfa,
        (realized + 1.96 * se) / pfa,
        cfar_crossers as f64 / cfar_cells as f64
    );
    assert!(
        (realized / pfa - 1.0).abs() <= 0.2,
        "hover realized Pfa {realized:.3e} is not within 20 % of nominal {pfa:e}"
    );
}

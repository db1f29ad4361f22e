//! Staggered periodicity (`waveform.stagger_offset_s`): synthetic
//! two-resource frames with known folded range rates; the stage's fold must
//! be exact at high S/N and its detections those of the one-resource stage.

use isac_phy::testsignal::{TestPath, TestSignal};
use isac_phy::PhyStage;
use isac_scenario::Scenario;
use isac_types::CpiFrame;

fn scenario(file: &str, overrides: &[&str]) -> Scenario {
    let path = format!("{}/../../scenarios/{file}", env!("CARGO_MANIFEST_DIR"));
    let o = isac_scenario::Overrides::parse(overrides).expect("overrides parse");
    Scenario::load(&path, &o).expect("scenario")
}

/// Amplitude for about `snr_db` of port-summed cell S/N at unit noise sigma
/// (Hann windows, 624 tones x 64 occasions; as in tests/phy.rs).
fn amp_for_snr(snr_db: f64) -> f64 {
    (10f64.powf(snr_db / 10.0) * 2.0 / 17750.0).sqrt()
}

const RATES: [(f64, f64); 4] = [(40.0, -22.6), (90.0, -13.7), (140.0, 13.9), (190.0, 22.4)];

fn signal(s: &Scenario, snr_db: f64, seed: u64) -> TestSignal {
    let g = s.geometry();
    let mut paths = vec![TestPath::direct(&g, 30.0)];
    for (i, &(excess, v)) in RATES.iter().enumerate() {
        paths.push(TestPath {
            total_range_m: g.baseline_m() + excess,
            range_rate_mps: v,
            azimuth_rad: 0.1 + 0.05 * i as f64,
            elevation_rad: 0.3,
            amplitude: amp_for_snr(snr_db),
            phase_rad: 0.4 * i as f64,
        });
    }
    TestSignal {
        paths,
        noise_sigma: 1.0,
        seed,
        impairments: vec![],
    }
}

#[test]
fn the_fold_of_every_folded_echo_is_exact_at_high_snr() {
    let s = scenario("fast-2uav.toml", &["waveform.stagger_offset_s=0.0015"]);
    let st = s.phy_settings();
    let interval = st.wavelength_m / st.srs_period_s;
    let mut f = CpiFrame::zeros(0, 0.0, 0, 0, 0);
    signal(&s, 30.0, 5).synthesize(&st, 0, &mut f);
    assert_eq!(f.second.len(), f.data.len());
    let mut phy = PhyStage::new(&st).unwrap();
    let rep = phy.process(&f, 0.0);
    // The echo walks over the CPI: its detection sits at the mid-CPI range.
    let half_cpi_s = 0.5 * st.occasions as f64 * st.srs_period_s;
    for &(excess, v) in &RATES {
        let excess = excess + v * half_cpi_s;
        let d = rep
            .detections
            .iter()
            .find(|d| (d.excess_range_m - excess).abs() < 5.0)
            .unwrap_or_else(|| panic!("no detection at {excess} m: {:?}", rep.detections));
        let u = d.unfolded.expect("unfolded");
        let want_k = ((v - d.range_rate_mps) / interval).round() as i32;
        assert_ne!(want_k, 0, "{v} m/s is folded");
        assert_eq!(u.fold, want_k, "{v} m/s: {d:?}");
        assert!((u.range_rate_mps - v).abs() < 0.1, "{v} m/s: {u:?}");
        assert!(u.is_resolved() && u.margin > 0.9, "{u:?}");
        // The fine estimate keeps its precision: unfolded = fine + k I exactly.
        assert_eq!(
            u.range_rate_mps,
            d.range_rate_mps + u.fold as f64 * interval
        );
    }

    // Detection runs on the first resource: the one-resource stage on the
    // same frame reports the same detections, bit for bit, without `unfolded`.
    let one = scenario("fast-2uav.toml", &[]);
    let mut plain = PhyStage::new(&one.phy_settings()).unwrap();
    let base = plain.process(&f, 0.0);
    assert_eq!(base.detections.len(), rep.detections.len());
    for (a, b) in base.detections.iter().zip(&rep.detections) {
        assert!(a.unfolded.is_none());
        assert_eq!(
            *a,
            isac_types::Detection {
                unfolded: None,
                ..*b
            }
        );
    }
}

#[test]
fn a_frame_without_the_second_resource_is_left_folded() {
    let s = scenario("fast-2uav.toml", &["waveform.stagger_offset_s=0.0015"]);
    let st = s.phy_settings();
    let mut f = CpiFrame::zeros(0, 0.0, 0, 0, 0);
    signal(&s, 30.0, 6).synthesize(&st, 0, &mut f);
    f.second.clear();
    let rep = PhyStage::new(&st).unwrap().process(&f, 0.0);
    assert!(!rep.detections.is_empty());
    assert!(rep.detections.iter().all(|d| d.unfolded.is_none()));
}

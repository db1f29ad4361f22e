//! PHY stage oracle tests on synthetic frames in the channel convention.

use isac_dsp::window::Window;
use isac_phy::testsignal::{TestPath, TestSignal};
use isac_phy::{PhyError, PhySettings, PhyStage};
use isac_scenario::Scenario;
use isac_types::consts::SPEED_OF_LIGHT_MPS;
use isac_types::CpiFrame;
use num_complex::Complex64;
use std::f64::consts::PI;

fn scenario(file: &str, overrides: &[&str]) -> Scenario {
    let path = format!("{}/../../scenarios/{file}", env!("CARGO_MANIFEST_DIR"));
    let o = isac_scenario::Overrides::parse(overrides).expect("overrides parse");
    Scenario::load(&path, &o).expect("scenario")
}

fn load_err(file: &str, over: &str) -> String {
    let path = format!("{}/../../scenarios/{file}", env!("CARGO_MANIFEST_DIR"));
    match isac_scenario::Overrides::parse(&[over]).and_then(|o| Scenario::load(&path, &o)) {
        Ok(_) => panic!("{over} was accepted"),
        Err(e) => e.to_string(),
    }
}

/// Amplitude giving roughly `snr_db` of port-summed cell SNR for unit noise
/// sigma with Hann windows on 624 tones x 64 occasions (processing gain
/// (312 * 32)^2 / (234 * 24) = 17750).
fn amp_for_snr(snr_db: f64) -> f64 {
    (10f64.powf(snr_db / 10.0) * 2.0 / 17750.0).sqrt()
}

fn direct(s: &Scenario, amplitude: f64) -> TestPath {
    TestPath::direct(&s.geometry(), amplitude)
}

fn target(
    s: &Scenario,
    excess_m: f64,
    v: f64,
    az: f64,
    el: f64,
    snr_db: f64,
    phase: f64,
) -> TestPath {
    TestPath {
        total_range_m: s.geometry().baseline_m() + excess_m,
        range_rate_mps: v,
        azimuth_rad: az,
        elevation_rad: el,
        amplitude: amp_for_snr(snr_db),
        phase_rad: phase,
    }
}

fn frame_of(s: &Scenario, sig: &TestSignal) -> CpiFrame {
    let mut f = CpiFrame::zeros(0, 0.0, 0, 0, 0);
    sig.synthesize(&s.phy_settings(), 0, &mut f);
    f
}

#[test]
#[allow(clippy::needless_range_loop)] // the oracle is written as the formula, index by index
fn range_doppler_map_equals_direct_dft_on_a_small_case() {
    let s = scenario(
        "single-target-ideal.toml",
        &[
            "waveform.srs_prbs=8",
            "waveform.range_fft_size=512",
            "waveform.occasions_per_cpi=8",
            "waveform.doppler_fft_size=16",
            "detector.cfar_guard_range=1",
            "detector.cfar_train_range=2",
            "detector.cfar_guard_doppler=1",
            "detector.cfar_train_doppler=2",
            "detector.clutter_rank=0",
        ],
    );
    let sig = TestSignal {
        paths: vec![
            direct(&s, 3.0),
            target(&s, 60.0, 1.3, 0.2, 0.3, 20.0, 0.4),
            target(&s, 130.0, -2.0, -0.4, 0.1, 20.0, 1.0),
        ],
        noise_sigma: 0.3,
        seed: 5,
        impairments: vec![],
    };
    let frame = frame_of(&s, &sig);
    let mut phy = PhyStage::new(&s.phy_settings()).unwrap();
    assert!(phy.range_is_chirp_z());
    phy.process(&frame, 0.0);
    let (map, rows, cols, start) = phy.power_map();
    let (occ, ports, tones) = (8usize, 8usize, 48usize);
    let (nr, nd) = (512i64, 16usize);
    let rw = Window::Hann.coefficients(tones);
    let dw = Window::Hann.coefficients(occ);
    let mut max_err = 0.0f64;
    let mut peak = 0.0f64;
    for d in 0..rows {
        for c in 0..cols {
            let bin = (start + c as i64).rem_euclid(nr) as f64;
            let mut pow = 0.0;
            for p in 0..ports {
                let mut acc = Complex64::new(0.0, 0.0);
                for n in 0..occ {
                    let mut r = Complex64::new(0.0, 0.0);
                    for k in 0..tones {
                        let h = frame.data[(n * ports + p) * tones + k];
                        let ph = 2.0 * PI * k as f64 * bin / nr as f64;
                        r += Complex64::new(h.re as f64, h.im as f64)
                            * rw[k] as f64
                            * Complex64::from_polar(1.0, ph);
                    }
                    let ph = -2.0 * PI * (n * d) as f64 / nd as f64;
                    acc += r * dw[n] as f64 * Complex64::from_polar(1.0, ph);
                }
                pow += acc.norm_sqr();
            }
            peak = peak.max(pow);
            max_err = max_err.max((pow - map[d * cols + c] as f64).abs());
        }
    }
    assert!(
        max_err < 1e-4 * peak,
        "max error {max_err:e} vs peak {peak:e}"
    );
}

#[test]
fn one_target_gives_one_detection_with_its_parameters() {
    let s = scenario("single-target-ideal.toml", &[]);
    let g = s.geometry();
    let (excess, v, az, el) = (47.3, 1.37, 0.21, 0.33);
    let sig = TestSignal {
        paths: vec![direct(&s, 30.0), target(&s, excess, v, az, el, 24.0, 0.7)],
        noise_sigma: 1.0,
        seed: 11,
        impairments: vec![],
    };
    let frame = frame_of(&s, &sig);
    let mut phy = PhyStage::new(&s.phy_settings()).unwrap();
    let rep = phy.process(&frame, 1.5);
    assert_eq!(rep.detections.len(), 1, "{:?}", rep.detections);
    let d = rep.detections[0];
    // Range rate is the CPI mean: the path moves over the CPI from occasion 0.
    let t_mid = 0.5 * 63.0 * s.waveform.srs_period_s;
    let want_excess = excess + v * t_mid;
    assert!(
        (d.excess_range_m - want_excess).abs() < 0.6,
        "excess {} vs {want_excess}",
        d.excess_range_m
    );
    assert!(
        (d.range_rate_mps - v).abs() < 0.03,
        "v {}",
        d.range_rate_mps
    );
    assert!(
        (d.azimuth_deg.to_radians() - az).abs() < 0.03,
        "az {}",
        d.azimuth_deg
    );
    assert!(
        (d.elevation_deg.to_radians() - el).abs() < 0.05,
        "el {}",
        d.elevation_deg
    );
    assert!((d.snr_db - 24.0).abs() < 3.0, "snr {}", d.snr_db);
    assert_eq!(rep.t, 1.5);
    assert_eq!(rep.geometry, g);
    assert!(rep.crossers >= 1 && rep.dropped == 0);
    // The direct path is the timing reference at the baseline.
    let direct_bin = g.baseline_m() / s.waveform.range_bin_m;
    assert!((phy.last_stats().direct_bin - direct_bin).abs() < 0.2);
}

#[test]
fn two_targets_in_one_cell_give_one_detection_with_a_blended_angle() {
    let s = scenario("single-target-ideal.toml", &[]);
    let (az1, az2) = (0.05, 0.35);
    let sig = TestSignal {
        paths: vec![
            direct(&s, 30.0),
            target(&s, 60.0, 1.2, az1, 0.3, 25.0, 0.0),
            target(&s, 60.0, 1.2, az2, 0.3, 25.0, 0.0),
        ],
        noise_sigma: 1.0,
        seed: 12,
        impairments: vec![],
    };
    let mut phy = PhyStage::new(&s.phy_settings()).unwrap();
    let rep = phy.process(&frame_of(&s, &sig), 0.0);
    assert_eq!(rep.detections.len(), 1, "{:?}", rep.detections);
    let az = rep.detections[0].azimuth_deg.to_radians();
    let mid = 0.5 * (az1 + az2);
    assert!(az > az1 && az < az2, "blended az {az}");
    assert!(
        (az - mid).abs() < 0.25 * (az2 - az1),
        "blended az {az} vs midpoint {mid}"
    );
}

#[test]
fn notch_cells_are_never_reported() {
    let s = scenario("single-target-ideal.toml", &[]);
    let sig = TestSignal {
        paths: vec![
            direct(&s, 30.0),
            target(&s, 50.0, 0.2, 0.1, 0.3, 18.0, 0.0),
            target(&s, 120.0, -0.3, 0.1, 0.3, 18.0, 0.0),
        ],
        noise_sigma: 1.0,
        seed: 13,
        impairments: vec![],
    };
    let mut phy = PhyStage::new(&s.phy_settings()).unwrap();
    let rep = phy.process(&frame_of(&s, &sig), 0.0);
    assert!(
        rep.detections
            .iter()
            .all(|d| d.range_rate_mps.abs() >= 0.42),
        "{:?}",
        rep.detections
    );
    // Noise false alarms (Pfa 1e-4 over ~35k cells) may appear anywhere, but
    // nothing is reported for either in-notch target.
    let near = |x: f64| {
        rep.detections
            .iter()
            .any(|d| (d.excess_range_m - x).abs() < 10.0)
    };
    assert!(!near(50.0) && !near(120.0), "{:?}", rep.detections);
    // The same targets outside the notch are found.
    let sig_out = TestSignal {
        paths: vec![
            direct(&s, 30.0),
            target(&s, 50.0, 0.9, 0.1, 0.3, 18.0, 0.0),
            target(&s, 120.0, -1.1, 0.1, 0.3, 18.0, 0.0),
        ],
        ..sig
    };
    let rep = phy.process(&frame_of(&s, &sig_out), 0.0);
    let near = |x: f64| {
        rep.detections
            .iter()
            .any(|d| (d.excess_range_m - x).abs() < 3.0)
    };
    assert!(
        near(50.0 + 0.9 * 0.315) && near(120.0 - 1.1 * 0.315),
        "{:?}",
        rep.detections
    );
}

#[test]
fn occasion_sync_removes_cfo_and_timing_impairments() {
    let s = scenario("single-target-ideal.toml", &["detector.occasion_sync=true"]);
    let mut imp = Vec::new();
    let mut phase = 0.4;
    for n in 0..64 {
        phase += 0.9 * ((n * 7919 % 13) as f64 / 13.0 - 0.5);
        let delta = 20e-9 * ((n * 104_729 % 17) as f64 / 17.0 - 0.5);
        imp.push((phase, delta));
    }
    let (excess, v) = (70.0, -1.8);
    let sig = TestSignal {
        paths: vec![
            direct(&s, 30.0),
            target(&s, excess, v, -0.2, 0.25, 25.0, 0.0),
        ],
        noise_sigma: 1.0,
        seed: 14,
        impairments: imp,
    };
    let mut phy = PhyStage::new(&s.phy_settings()).unwrap();
    assert!(phy.sync_enabled());
    let rep = phy.process(&frame_of(&s, &sig), 0.0);
    assert_eq!(rep.detections.len(), 1, "{:?}", rep.detections);
    let d = rep.detections[0];
    let want = excess + v * 0.5 * 63.0 * 0.01;
    assert!(
        (d.excess_range_m - want).abs() < 0.8,
        "excess {} vs {want}",
        d.excess_range_m
    );
    assert!(
        (d.range_rate_mps - v).abs() < 0.05,
        "v {}",
        d.range_rate_mps
    );
    // Without sync the per-occasion phase spreads the direct path over every
    // Doppler bin: the report fills with direct-path leakage. Counted under the
    // greedy NMS (the local-maximum NMS merges the smeared leak into fewer
    // reports; this test is about the sync, not the NMS).
    let s_off = scenario(
        "single-target-ideal.toml",
        &["detector.occasion_sync=false", "detector.nms_mode=greedy"],
    );
    let mut off = PhyStage::new(&s_off.phy_settings()).unwrap();
    let rep_off = off.process(&frame_of(&s_off, &sig), 0.0);
    let leak = rep_off
        .detections
        .iter()
        .filter(|x| x.excess_range_m < 16.0)
        .count();
    assert!(leak >= 5, "{:?}", rep_off.detections);
}

#[test]
fn declared_small_raw_list_loses_the_weak_target_adaptive_keeps_it() {
    let strong = |s: &Scenario| target(s, 45.0, 1.5, 0.0, 0.3, 34.0, 0.0);
    let weak = |s: &Scenario| target(s, 110.0, -2.2, 0.3, 0.2, 17.0, 0.0);
    let run = |o: &[&str]| {
        let s = scenario("single-target-ideal.toml", o);
        let sig = TestSignal {
            paths: vec![direct(&s, 30.0), strong(&s), weak(&s)],
            noise_sigma: 1.0,
            seed: 15,
            impairments: vec![],
        };
        let mut phy = PhyStage::new(&s.phy_settings()).unwrap();
        phy.process(&frame_of(&s, &sig), 0.0)
    };
    let has_weak = |r: &isac_types::DetectionReport| {
        r.detections
            .iter()
            .any(|d| (d.excess_range_m - 110.0).abs() < 3.0)
    };
    let adaptive = run(&[]);
    assert!(has_weak(&adaptive), "{:?}", adaptive.detections);
    assert_eq!(adaptive.dropped, 0);
    let declared = run(&[
        "detector.capacity_mode=declared",
        "detector.raw_list_override=20",
    ]);
    assert!(!has_weak(&declared), "{:?}", declared.detections);
    assert!(declared.dropped > 0 && declared.crossers > 20);
}

#[test]
fn bad_configuration_and_frames_are_errors_naming_the_field() {
    let s = scenario("single-target-ideal.toml", &[]);
    for (key, edit) in [
        (
            "detector.cfar_train_doppler",
            (|p: &mut PhySettings| p.detector.cfar_train_doppler = 70) as fn(&mut PhySettings),
        ),
        ("detector.range_gate_max_m", |p| p.range_gate_m.1 = 9000.0),
        // The CFAR's range support, not the gate, is what does not fit.
        ("detector.cfar_train_range", |p| {
            p.detector.cfar_train_range = 100_000
        }),
    ] {
        let mut settings = s.phy_settings();
        edit(&mut settings);
        match PhyStage::new(&settings) {
            Err(PhyError::Config { field, .. }) => assert_eq!(field, key),
            other => panic!("{key}: {:?}", other.err()),
        }
        // The scenario reader runs the same validator, before anything runs.
        let over = match key {
            "detector.cfar_train_doppler" => "detector.cfar_train_doppler=70",
            "detector.range_gate_max_m" => "detector.range_gate_max_m=9000",
            _ => "detector.cfar_train_range=100000",
        };
        let e = load_err("single-target-ideal.toml", over);
        assert!(e.contains(key), "{e}");
    }
    let phy = PhyStage::new(&s.phy_settings()).unwrap();
    assert!(matches!(
        phy.check_frame(&CpiFrame::zeros(0, 0.0, 64, 8, 600)),
        Err(PhyError::FrameShape { .. })
    ));
    let _ = SPEED_OF_LIGHT_MPS;
}

#[test]
fn benchmark_reports_consistent_numbers() {
    let s = scenario("paper-3uav-ideal.toml", &[]);
    let b = isac_phy::bench(&s.name, &s.phy_settings(), 20, &s.phy_test_targets(20), 3).unwrap();
    assert_eq!(b.iterations, 3);
    assert!(b.cpi_ms_median > 0.0 && b.fft_floor_ms_median > 0.0);
    assert!((b.realtime_factor - 640.0 / b.cpi_ms_median).abs() < 1e-9);
    assert!((b.speedup_vs_paper - 141.0 / b.cpi_ms_median).abs() < 1e-9);
    let json = serde_json::to_value(&b).unwrap();
    for key in [
        "cpi_ms_median",
        "fft_floor_ms_median",
        "realtime_factor",
        "speedup_vs_paper",
        "parts_ms_median",
    ] {
        assert!(json.get(key).is_some(), "{key}");
    }
}

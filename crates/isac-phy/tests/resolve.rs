//! `detector.resolve = "angle" | "clean"` on synthetic port data in the
//! channel convention: the done-when lines of the array-resolving detector.

use isac_phy::testsignal::{TestPath, TestSignal};
use isac_phy::{PhyStage, ResolveMode};
use isac_scenario::Scenario;
use isac_types::{CpiFrame, Detection};

fn scenario() -> Scenario {
    let path = format!(
        "{}/../../scenarios/single-target-ideal.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    Scenario::load(&path, &Default::default()).expect("scenario")
}

/// Amplitude for `snr_db` of port-summed cell S/N at unit noise sigma (Hann
/// on 624 tones x 64 occasions: processing gain 17750).
fn amp_for_snr(snr_db: f64) -> f64 {
    (10f64.powf(snr_db / 10.0) * 2.0 / 17750.0).sqrt()
}

fn path(s: &Scenario, excess_m: f64, v: f64, az: f64, el: f64, snr_db: f64, ph: f64) -> TestPath {
    TestPath {
        total_range_m: s.geometry().baseline_m() + excess_m,
        range_rate_mps: v,
        azimuth_rad: az,
        elevation_rad: el,
        amplitude: amp_for_snr(snr_db),
        phase_rad: ph,
    }
}

fn run(s: &Scenario, mode: ResolveMode, paths: Vec<TestPath>, seed: u64) -> Vec<Detection> {
    let mut settings = s.phy_settings();
    settings.detector.resolve = mode;
    let g = s.geometry();
    let mut all = vec![TestPath::direct(&g, 30.0)];
    all.extend(paths);
    let sig = TestSignal {
        paths: all,
        noise_sigma: 1.0,
        seed,
        impairments: vec![],
    };
    let mut f = CpiFrame::zeros(0, 0.0, 0, 0, 0);
    sig.synthesize(&settings, 0, &mut f);
    let mut phy = PhyStage::new(&settings).unwrap();
    phy.process(&f, 0.0).detections
}

/// A phase in [0, 2 pi) from a trial index (golden-ratio sequence).
fn phase(i: usize, k: usize) -> f64 {
    (((i * 7 + k * 3) as f64 * 0.618_033_988_75).fract()) * std::f64::consts::TAU
}

/// Fraction of trials with two detections near `v` whose azimuths are each
/// within 3 deg of the two truths.
fn two_in_one_cell(mode: ResolveMode, sep_deg: f64, snr_db: f64, trials: usize) -> f64 {
    let s = scenario();
    let (excess, v, el) = (60.0, 1.2, 0.2);
    let mut ok = 0;
    for i in 0..trials {
        let centre = -10.0 + 20.0 * i as f64 / trials as f64;
        let (a1, a2) = (centre - sep_deg / 2.0, centre + sep_deg / 2.0);
        let dets = run(
            &s,
            mode,
            vec![
                path(&s, excess, v, a1.to_radians(), el, snr_db, phase(i, 0)),
                path(&s, excess, v, a2.to_radians(), el, snr_db, phase(i, 1)),
            ],
            100 + i as u64,
        );
        let near: Vec<&Detection> = dets
            .iter()
            .filter(|d| {
                (d.excess_range_m - excess).abs() < 10.0 && (d.range_rate_mps - v).abs() < 0.3
            })
            .collect();
        if near.len() != 2 {
            continue;
        }
        let mut az: Vec<f64> = near.iter().map(|d| d.azimuth_deg).collect();
        az.sort_by(f64::total_cmp);
        if (az[0] - a1).abs() <= 3.0 && (az[1] - a2).abs() <= 3.0 {
            ok += 1;
        }
    }
    ok as f64 / trials as f64
}

#[test]
fn two_equal_echoes_30_deg_apart_at_25_db_are_two_detections() {
    for mode in [ResolveMode::Angle, ResolveMode::Clean] {
        let rate = two_in_one_cell(mode, 30.0, 25.0, 30);
        eprintln!("{mode:?}: 30 deg at 25 dB resolved in {rate}");
        assert!(rate >= 0.9, "{mode:?}: {rate}");
    }
    // Today's rule: one blended detection.
    assert_eq!(two_in_one_cell(ResolveMode::LocalMax, 30.0, 25.0, 5), 0.0);
}

#[test]
fn two_equal_echoes_15_deg_apart_at_35_db_are_two_detections() {
    for mode in [ResolveMode::Angle, ResolveMode::Clean] {
        let rate = two_in_one_cell(mode, 15.0, 35.0, 30);
        eprintln!("{mode:?}: 15 deg at 35 dB resolved in {rate}");
        assert!(rate >= 0.7, "{mode:?}: {rate}");
    }
}

#[test]
fn an_echo_20_db_below_its_neighbour_one_and_a_half_cells_away_is_reported() {
    let s = scenario();
    let cell_m = s.waveform.range_resolution_m;
    let (excess, v) = (60.0, 1.5);
    let trials = 30;
    let mut found = [0usize; 2];
    for i in 0..trials {
        let weak_at = excess + 1.5 * cell_m;
        let paths = vec![
            path(&s, excess, v, 0.1, 0.2, 40.0, phase(i, 0)),
            path(&s, weak_at, v, -0.2, 0.1, 20.0, phase(i, 1)),
        ];
        for (k, mode) in [ResolveMode::LocalMax, ResolveMode::Clean]
            .into_iter()
            .enumerate()
        {
            let dets = run(&s, mode, paths.clone(), 300 + i as u64);
            if dets.iter().any(|d| {
                (d.excess_range_m - weak_at).abs() < 0.3 * cell_m
                    && (d.range_rate_mps - v).abs() < 0.2
            }) {
                found[k] += 1;
            }
        }
    }
    let rate = |k: usize| found[k] as f64 / trials as f64;
    eprintln!(
        "weak neighbour reported: local-max {}, clean {}",
        rate(0),
        rate(1)
    );
    assert!(rate(1) >= 0.8, "clean: {}", rate(1));
}

#[test]
fn a_lone_44_db_echo_leaves_no_sidelobe_detections() {
    let s = scenario();
    let (excess, v) = (60.0, 2.0);
    let trials = 20;
    for mode in [ResolveMode::Angle, ResolveMode::Clean] {
        let (mut extra, mut own) = (0usize, 0usize);
        for i in 0..trials {
            let dets = run(
                &s,
                mode,
                vec![path(&s, excess, v, 0.15, 0.25, 44.0, phase(i, 0))],
                500 + i as u64,
            );
            let near = dets
                .iter()
                .filter(|d| {
                    (d.excess_range_m - excess).abs() < 60.0 && (d.range_rate_mps - v).abs() < 0.3
                })
                .count();
            if near >= 1 {
                own += 1;
            }
            extra += near.saturating_sub(1);
        }
        let per_cpi = extra as f64 / trials as f64;
        eprintln!("{mode:?}: lone 44 dB echo: {per_cpi} extra detections per CPI");
        assert_eq!(own, trials, "{mode:?}: the echo itself is reported");
        assert!(per_cpi <= 0.05, "{mode:?}: {per_cpi}");
    }
}

/// A 44 dB echo whose range rate lies inside the zero-Doppler notch spills
/// its Doppler sidelobes into the tested rows (the first about 33 dB down,
/// still a crossing). They belong to a peak the detector does not report
/// (it is in the notch), so `clean` reports none of them, as the default's
/// local-maximum window does.
#[test]
fn the_skirt_of_an_echo_inside_the_notch_is_not_reported() {
    let s = scenario();
    let notch = s.phy_settings().detector.notch_halfwidth_mps;
    let (excess, v) = (60.0, 0.5 * notch);
    let trials = 10;
    for mode in [ResolveMode::LocalMax, ResolveMode::Clean] {
        let mut skirt = 0usize;
        for i in 0..trials {
            let dets = run(
                &s,
                mode,
                vec![path(&s, excess, v, 0.15, 0.25, 44.0, phase(i, 0))],
                700 + i as u64,
            );
            skirt += dets
                .iter()
                .filter(|d| {
                    (d.excess_range_m - excess).abs() < 60.0 && d.range_rate_mps.abs() < notch + 0.5
                })
                .count();
        }
        eprintln!("{mode:?}: {skirt} skirt detections in {trials} CPIs (notch {notch})");
        assert_eq!(skirt, 0, "{mode:?}");
    }
}

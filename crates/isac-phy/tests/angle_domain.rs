//! `detector.domain = "angle"` on synthetic port data in the channel
//! convention: a weak echo detected at the coherent closed form's rate and
//! not by the power sum, two echoes of one cell kept apart, and the
//! target-absent false-alarm rate per range-Doppler cell (any beam).

use isac_phy::testsignal::{TestPath, TestSignal};
use isac_phy::{DetectionDomain, PhySettings, PhyStage, ResolveMode};
use isac_scenario::Scenario;
use isac_types::{CpiFrame, Detection};

fn scenario(file: &str) -> Scenario {
    let path = format!("{}/../../scenarios/{file}", env!("CARGO_MANIFEST_DIR"));
    Scenario::load(&path, &Default::default()).expect("scenario")
}

/// Amplitude for `snr_db` of per-port (= port-summed) cell S/N at unit
/// noise sigma, on bin centres (Hann on 624 tones x 64 occasions:
/// processing gain 17750).
fn amp_for_snr(snr_db: f64) -> f64 {
    (10f64.powf(snr_db / 10.0) * 2.0 / 17750.0).sqrt()
}

fn settings(s: &Scenario, domain: DetectionDomain, pfa: Option<f64>) -> PhySettings {
    let mut st = s.phy_settings();
    st.detector.domain = domain;
    if let Some(p) = pfa {
        st.detector.pfa = p;
    }
    st
}

fn frame(s: &Scenario, st: &PhySettings, paths: &[TestPath], seed: u64) -> CpiFrame {
    let g = s.geometry();
    let mut all = vec![TestPath::direct(&g, 30.0)];
    all.extend_from_slice(paths);
    let sig = TestSignal {
        paths: all,
        noise_sigma: 1.0,
        seed,
        impairments: vec![],
    };
    let mut f = CpiFrame::zeros(0, 0.0, 0, 0, 0);
    sig.synthesize(st, 0, &mut f);
    f
}

fn echo(s: &Scenario, excess_m: f64, v: f64, az: f64, el: f64, snr_db: f64, ph: f64) -> TestPath {
    TestPath {
        total_range_m: s.geometry().baseline_m() + excess_m,
        range_rate_mps: v,
        azimuth_rad: az,
        elevation_rad: el,
        amplitude: amp_for_snr(snr_db),
        phase_rad: ph,
    }
}

fn phase(i: usize, k: usize) -> f64 {
    (((i * 7 + k * 3) as f64 * 0.618_033_988_75).fract()) * std::f64::consts::TAU
}

fn near(dets: &[Detection], excess: f64, v: f64) -> usize {
    dets.iter()
        .filter(|d| (d.excess_range_m - excess).abs() < 10.0 && (d.range_rate_mps - v).abs() < 0.3)
        .count()
}

/// `P(sum_p |s_p + n_p|^2 > t)` over `ports` ports of complex unit-variance
/// noise with total signal energy `lambda` (non-central chi-square as a
/// Poisson mixture of Gamma tails): `ports = 1` is the coherent (Rician)
/// detection probability of one beam, `ports = 8` the power sum's.
fn pd_closed_form(ports: u32, lambda: f64, t: f64) -> f64 {
    let mut w = (-lambda).exp();
    let mut acc = 0.0;
    for j in 0..400u32 {
        acc += w * isac_dsp::gamma::gamma_q(ports + j, t);
        w *= lambda / (j + 1) as f64;
    }
    acc
}

#[test]
fn a_weak_echo_is_found_at_the_coherent_rate_in_the_angle_domain_and_not_by_the_power_sum() {
    let s = scenario("single-target-ideal.toml");
    // On a beam of the grid (u = 0.25, v = 0) and on range / Doppler bin
    // centres, so the array gain is the full 8 and the closed forms are exact
    // for the echo's peak cell.
    let st0 = s.phy_settings();
    let (excess, v) = (40.0 * st0.range_bin_m, 12.0 * st0.doppler_bin_mps);
    let (az, el) = (0.25f64.asin(), 0.0);
    let trials = 60;
    // E[X_(k)] of the power sum in per-port noise units.
    let (_, x_k) = isac_dsp::gamma::os_cfar_constants(1976, 1482, 8, 1e-4);
    for snr_db in [4.0] {
        let mut found = [0usize; 2];
        let mut pd = [0.0; 2];
        for (k, domain) in [DetectionDomain::RangeDoppler, DetectionDomain::Angle]
            .into_iter()
            .enumerate()
        {
            let st = settings(&s, domain, None);
            let mut phy = PhyStage::new(&st).unwrap();
            let lambda = 8.0 * 10f64.powf(snr_db / 10.0);
            let ports = if k == 0 { 8 } else { 1 };
            pd[k] = pd_closed_form(ports, lambda, phy.cfar_multiplier() * x_k);
            for i in 0..trials {
                let f = frame(
                    &s,
                    &st,
                    &[echo(&s, excess, v, az, el, snr_db, phase(i, 0))],
                    700 + i as u64,
                );
                if near(&phy.process(&f, 0.0).detections, excess, v) >= 1 {
                    found[k] += 1;
                }
            }
        }
        let rate = |k: usize| found[k] as f64 / trials as f64;
        eprintln!(
            "{snr_db} dB cell S/N: power sum {} (closed form {:.3}), angle domain {} \
             (closed form {:.3})",
            rate(0),
            pd[0],
            rate(1),
            pd[1]
        );
        // The closed forms are for the peak cell; a detection anywhere in
        // the echo's main lobe counts, so the measured rates sit at or a
        // little above them (measured: power sum 0.82 against 0.70, angle
        // domain 0.95 against 0.91; at 3 dB 0.70 / 0.46 and 0.85 / 0.74).
        assert!(
            (rate(1) - pd[1]).abs() <= 0.1,
            "angle {} vs {}",
            rate(1),
            pd[1]
        );
        assert!(rate(0) >= pd[0] - 0.1 && rate(0) <= pd[0] + 0.25);
        assert!(pd[1] >= pd[0] + 0.15, "{pd:?}");
        assert!(rate(1) >= rate(0) + 0.1, "{found:?}");
    }
}

/// Fraction of trials with two detections near the cell whose azimuths are
/// each within 3 deg of the two truths.
fn two_in_one_cell(domain: DetectionDomain, sep_deg: f64, snr_db: f64, trials: usize) -> f64 {
    let s = scenario("single-target-ideal.toml");
    let st = settings(&s, domain, None);
    let mut phy = PhyStage::new(&st).unwrap();
    let (excess, v, el) = (60.0, 1.2, 0.2);
    let mut ok = 0;
    for i in 0..trials {
        let centre = -10.0 + 20.0 * i as f64 / trials as f64;
        let (a1, a2) = (centre - sep_deg / 2.0, centre + sep_deg / 2.0);
        let f = frame(
            &s,
            &st,
            &[
                echo(&s, excess, v, a1.to_radians(), el, snr_db, phase(i, 0)),
                echo(&s, excess, v, a2.to_radians(), el, snr_db, phase(i, 1)),
            ],
            100 + i as u64,
        );
        let dets = phy.process(&f, 0.0).detections;
        let mut az: Vec<f64> = dets
            .iter()
            .filter(|d| {
                (d.excess_range_m - excess).abs() < 10.0 && (d.range_rate_mps - v).abs() < 0.3
            })
            .map(|d| d.azimuth_deg)
            .collect();
        if az.len() != 2 {
            continue;
        }
        az.sort_by(f64::total_cmp);
        if (az[0] - a1).abs() <= 3.0 && (az[1] - a2).abs() <= 3.0 {
            ok += 1;
        }
    }
    ok as f64 / trials as f64
}

#[test]
fn two_echoes_of_one_cell_30_deg_apart_are_two_detections_in_the_angle_domain() {
    let rate = two_in_one_cell(DetectionDomain::Angle, 30.0, 25.0, 30);
    eprintln!("angle domain: 30 deg at 25 dB resolved in {rate}");
    assert!(rate >= 0.5, "{rate}");
    assert_eq!(
        two_in_one_cell(DetectionDomain::RangeDoppler, 30.0, 25.0, 5),
        0.0
    );
}

#[test]
fn target_absent_false_alarms_per_cell_meet_the_nominal_rate_in_the_angle_domain() {
    // Count-based: crossings (cells with any beam above the threshold) over
    // cells tested, at a nominal 1e-3 so that 24 CPIs give ~600 expected.
    let s = scenario("single-target-ideal.toml");
    let pfa = 1e-3;
    let st = settings(&s, DetectionDomain::Angle, Some(pfa));
    let mut phy = PhyStage::new(&st).unwrap();
    let (mut crossers, mut cells) = (0usize, 0usize);
    for i in 0..24 {
        let f = frame(&s, &st, &[], 9000 + i);
        phy.process(&f, 0.0);
        crossers += phy.last_stats().crossers;
        cells += phy.last_stats().cells_tested;
    }
    let realized = crossers as f64 / cells as f64;
    eprintln!(
        "angle domain: {crossers} crossings of {cells} cells: realized Pfa {realized:.3e} \
         at nominal {pfa:.0e} ({:.2}x)",
        realized / pfa
    );
    assert!(
        (realized / pfa - 1.0).abs() <= 0.2,
        "realized {realized} vs {pfa}"
    );
    // Resolve modes share the threshold.
    let _ = ResolveMode::Clean;
}

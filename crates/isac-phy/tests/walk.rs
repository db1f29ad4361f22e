//! Range-walk compensation (`detector.range_walk`) against closed forms: a
//! point echo of known range rate (inside the interval and folded up to
//! three times) through the PHY, against the same echo without its walk.

use isac_dsp::window::Window;
use isac_phy::{PhySettings, PhyStage};
use isac_scenario::Scenario;
use isac_types::consts::SPEED_OF_LIGHT_MPS;
use isac_types::{CpiFrame, DetectionReport};
use num_complex::{Complex32, Complex64};
use std::f64::consts::PI;

fn settings(overrides: &[&str]) -> PhySettings {
    let path = format!(
        "{}/../../scenarios/paper-3uav-ideal.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let o = isac_scenario::Overrides::parse(overrides).expect("overrides parse");
    Scenario::load(&path, &o).expect("scenario").phy_settings()
}

/// One CPI: the static direct path (amplitude 1) and one echo whose total
/// path is `r_c` at the CPI's reference time (occasion `(N - 1) / 2`) and
/// moves at `v`. With `walk` the delay of every tone moves (the channel's
/// convention); without it the echo has the same Doppler (at the band's
/// centre tone) but stays at `r_c`: the focused reference. A little noise
/// so the CFAR has a floor.
fn frame(s: &PhySettings, r_c: f64, v: f64, amp: f64, walk: bool) -> CpiFrame {
    let (occ, ports, tones) = (s.occasions, s.ports(), s.tones());
    let f = &s.tone_offsets_hz;
    let f_cen = 0.5 * (f[0] + f[tones - 1]);
    let l = s.geometry.baseline_m();
    let centre = 0.5 * (occ as f64 - 1.0);
    let mut data = vec![Complex32::new(0.0, 0.0); occ * ports * tones];
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut noise = || {
        // xorshift, uniform in [-1, 1): small noise, exact enough here
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    };
    for n in 0..occ {
        let dt = (n as f64 - centre) * s.srs_period_s;
        for k in 0..tones {
            let fk = s.carrier_hz + f[k];
            let cyc_d = (fk * l / SPEED_OF_LIGHT_MPS).fract();
            let cyc_e = if walk {
                (fk * (r_c + v * dt) / SPEED_OF_LIGHT_MPS).fract()
            } else {
                (fk * r_c / SPEED_OF_LIGHT_MPS).fract()
                    + ((s.carrier_hz + f_cen) * v * dt / SPEED_OF_LIGHT_MPS).fract()
            };
            let z = Complex64::from_polar(1.0, -2.0 * PI * cyc_d)
                + Complex64::from_polar(amp, -2.0 * PI * cyc_e);
            for p in 0..ports {
                let w = Complex64::new(noise(), noise()) * 1e-4;
                let v = z + w;
                data[(n * ports + p) * tones + k] = Complex32::new(v.re as f32, v.im as f32);
            }
        }
    }
    CpiFrame {
        cpi: 0,
        t0_s: 0.0,
        occasions: occ,
        ports,
        tones,
        data,
        second: Vec::new(),
    }
}

/// The report's strongest detection.
fn strongest(rep: &DetectionReport) -> &isac_types::Detection {
    rep.detections
        .iter()
        .max_by(|a, b| a.snr_db.total_cmp(&b.snr_db))
        .expect("a detection")
}

/// The map's peak power over the gate, and the report.
fn run(s: &PhySettings, f: &CpiFrame) -> (f64, DetectionReport) {
    let mut phy = PhyStage::new(s).expect("stage");
    let report = phy.process(f, 0.0);
    let (power, nd, m, _) = phy.power_map();
    let mut best = 0.0f64;
    for d in 0..nd {
        for c in 0..m {
            best = best.max(power[d * m + c] as f64);
        }
    }
    (best, report)
}

/// The unfocused map's peak loss of a walk of `v`, by hand: the occasions
/// summed at the echo's reference-time bin, each weighted by the Doppler
/// window and by the (demodulated, real) Hann range response at its offset
/// `v u_n T / range_bin_m`, against the same sum at zero offset.
fn walk_loss_db(s: &PhySettings, v: f64) -> f64 {
    let (occ, tones, nr) = (s.occasions, s.tones(), s.range_fft_size);
    let wk = Window::Hann.coefficients(tones);
    let wn = Window::Hann.coefficients(occ);
    let centre_k = 0.5 * (tones as f64 - 1.0);
    let resp = |delta: f64| -> f64 {
        wk.iter()
            .enumerate()
            .map(|(k, &w)| w as f64 * (2.0 * PI * (k as f64 - centre_k) * delta / nr as f64).cos())
            .sum()
    };
    let centre_n = 0.5 * (occ as f64 - 1.0);
    let num: f64 = wn
        .iter()
        .enumerate()
        .map(|(n, &w)| w as f64 * resp(v * (n as f64 - centre_n) * s.srs_period_s / s.range_bin_m))
        .sum();
    let den: f64 = wn.iter().map(|&w| w as f64).sum::<f64>() * resp(0.0);
    -20.0 * (num / den).log10()
}

/// Range rates on exact Doppler bins, inside the interval and folded
/// `-3 .. 2` times.
fn rates(s: &PhySettings) -> Vec<f64> {
    let bin = s.doppler_bin_mps;
    let interval = s.doppler_fft_size as f64 * bin;
    let inside = 36.0 * bin;
    vec![
        inside,
        inside + interval,
        inside + 2.0 * interval,
        inside - 3.0 * interval,
        -40.0 * bin - 2.0 * interval,
    ]
}

#[test]
fn keystone_focuses_a_walking_echo_and_keeps_its_reference_time_range() {
    let base = ["detector.range_gate_max_m=120"];
    let off = settings(&base);
    let on = settings(&[
        base[0],
        "detector.range_walk=keystone",
        "detector.range_walk_folds=3",
    ]);
    let bin = off.range_bin_m;
    let l = off.geometry.baseline_m();
    // Reference-time range on an exact bin, 60 m of excess.
    let r_c = ((l + 60.0) / bin).round() * bin;
    let amp = 0.05;
    for v in rates(&off) {
        let (p_ref, _) = run(&off, &frame(&off, r_c, v, amp, false));
        let (p_off, rep_off) = run(&off, &frame(&off, r_c, v, amp, true));
        let (p_on, rep) = run(&on, &frame(&on, r_c, v, amp, true));
        let loss_off = 10.0 * (p_ref / p_off).log10();
        let loss_on = 10.0 * (p_ref / p_on).log10();
        let hand = walk_loss_db(&off, v);
        eprintln!(
            "v {v:7.3} m/s: walk {:5.1} bins; loss off {loss_off:.3} dB (by hand {hand:.3}), \
             keystone {loss_on:.3} dB",
            v.abs() * off.cpi_duration_s() / bin
        );
        assert!(
            (loss_off - hand).abs() < 0.1 + 0.05 * hand,
            "v {v}: unfocused loss {loss_off} dB, by hand {hand} dB"
        );
        assert!(loss_on < 0.5, "v {v}: keystone loss {loss_on} dB");
        assert!(loss_on > -0.5, "v {v}: keystone gain {loss_on} dB");
        let det = strongest(&rep);
        let err_bins = (det.excess_range_m - (r_c - l)) / bin;
        // Unfocused, the smear is symmetric about the reference time: no
        // range bias either (the walk costs S/N, not range).
        let det_off = strongest(&rep_off);
        let err_off = (det_off.excess_range_m - (r_c - l)) / bin;
        eprintln!("  range error keystone {err_bins:+.3} bins, unfocused {err_off:+.3} bins");
        assert!(
            err_off.abs() < 0.25,
            "v {v}: unfocused range error {err_off} bins"
        );
        assert!(
            err_bins.abs() < 0.25,
            "v {v}: range error {err_bins} bins at the reference time"
        );
    }
    // The Hann window over occasions weights the ends little: a 20 m/s echo
    // (1.6 range cells of walk) loses half a dB unfocused, a 31 m/s one a dB.
    assert!((walk_loss_db(&off, 20.6) - 0.5).abs() < 0.05);
    assert!(walk_loss_db(&off, 31.0) > 1.0);
}

#[test]
fn keystone_without_folds_leaves_a_slow_echo_as_it_was() {
    let base = ["detector.range_gate_max_m=120"];
    let off = settings(&base);
    let on = settings(&[base[0], "detector.range_walk=keystone"]);
    let bin = off.range_bin_m;
    let l = off.geometry.baseline_m();
    let r_c = ((l + 45.0) / bin).round() * bin + 0.3 * bin;
    let v = 2.5;
    let (p_off, a) = run(&off, &frame(&off, r_c, v, 0.05, true));
    let (p_on, b) = run(&on, &frame(&on, r_c, v, 0.05, true));
    assert!((10.0 * (p_on / p_off).log10()).abs() < 0.1);
    let (da, db) = (&a.detections[0], &b.detections[0]);
    assert!((da.excess_range_m - db.excess_range_m).abs() < 0.1 * bin);
    assert!((da.range_rate_mps - db.range_rate_mps).abs() < 1e-3);
    assert!((da.azimuth_deg - db.azimuth_deg).abs() < 0.05);
}

#[test]
fn range_walk_settings_are_refused_with_the_key_at_fault() {
    let err = |o: &[&str]| -> String {
        let path = format!(
            "{}/../../scenarios/paper-3uav-ideal.toml",
            env!("CARGO_MANIFEST_DIR")
        );
        let o = isac_scenario::Overrides::parse(o).expect("overrides parse");
        match Scenario::load(&path, &o) {
            Ok(s) => match PhyStage::new(&s.phy_settings()) {
                Ok(_) => panic!("{o:?} accepted"),
                Err(e) => e.to_string(),
            },
            Err(e) => e.to_string(),
        }
    };
    let e = err(&["detector.range_walk=sideways"]);
    assert!(e.contains("range_walk"), "{e}");
    let e = err(&["detector.range_walk_folds=2"]);
    assert!(e.contains("detector.range_walk_folds"), "{e}");
    let e = err(&[
        "detector.range_walk=keystone",
        "detector.range_walk_folds=11",
    ]);
    assert!(e.contains("detector.range_walk_folds"), "{e}");
    let e = err(&["detector.range_walk=keystone", "detector.resolve=angle"]);
    assert!(e.contains("detector.range_walk"), "{e}");
    let e = err(&[
        "detector.range_walk=keystone",
        "detector.range_walk_folds=10",
        "detector.cfar_train_range=4",
    ]);
    assert!(e.contains("detector.range_walk_folds"), "{e}");
}

//! Channel synthesis: ground coefficient, OFDM cross-check, noise calibration
//! and determinism, path-file replay, link budget.

mod common;

use common::{nmse_db, scenario, settings};
use isac_channel::ground::{grazing_angle_rad, Ground, Polarization};
use isac_channel::noise::estimate_noise_variance;
use isac_channel::pathfile::{PathFile, PATH_FILE_FORMAT, PATH_FILE_VERSION};
use isac_channel::{link_budget, paths_at, ChannelEmulator, PathKind, PathStep};

#[test]
fn ground_coefficient_matches_hand_computed_fresnel_at_the_scene_grazing_angle() {
    let s = scenario("paper-3uav-ideal", &[]);
    // Scene: UE (55, 0, 1.5), gNB (-75, 0, 10): tan psi = 11.5 / 130, psi = 5.0553 deg.
    let psi = grazing_angle_rad(s.ue.position_m, s.gnb.position_m);
    assert!((psi.to_degrees() - 5.055_313_5).abs() < 1e-6);
    // Hand computation (Python, cmath) for the default very dry ground at
    // 3.31968 GHz: sigma = 0.00015 * 3.31968^2.52 = 0.0030850 S/m,
    // eta = 3 - j 0.016704; s = sqrt(eta - cos^2 psi);
    // Gamma_V = (eta sin psi - s) / (eta sin psi + s) = -0.685540 - j 0.000373,
    // Gamma_H = (sin psi - s) / (sin psi + s)         = -0.882909 + j 0.000459.
    let c = &s.channel;
    assert_eq!(c.ground_relative_permittivity, 3.0);
    let gv = Ground::new(
        c.ground_relative_permittivity,
        c.ground_conductivity_s_per_m,
        s.waveform.carrier_hz,
        Polarization::Vertical,
    );
    let z = gv.reflection(psi);
    assert!(
        (z.re - -0.685_540).abs() < 2e-5 && (z.im - -0.000_373).abs() < 2e-6,
        "{z}"
    );
    let gh = Ground {
        polarization: Polarization::Horizontal,
        ..gv
    };
    let z = gh.reflection(psi);
    assert!(
        (z.re - -0.882_909).abs() < 2e-5 && (z.im - 0.000_459).abs() < 2e-6,
        "{z}"
    );
    // And the `ground` path carries it: power = |Gamma|^2 (lambda / 4 pi d')^2.
    let r = paths_at(&s.channel_settings(), 0.0).unwrap();
    let g = r.paths.iter().find(|p| p.kind == PathKind::Ground).unwrap();
    let d = g.delay_s * isac_types::consts::SPEED_OF_LIGHT_MPS;
    let want =
        20.0 * (0.685_540_56 * s.waveform.wavelength_m / (4.0 * std::f64::consts::PI * d)).log10();
    assert!((g.power_db - want).abs() < 1e-4, "{} vs {want}", g.power_db);
}

#[test]
fn ofdm_time_domain_matches_frequency_domain_synthesis() {
    for (name, extra) in [
        ("all paths", vec![]),
        (
            "target echoes only",
            vec!["channel.los=false", "channel.ground_reflection=false"],
        ),
    ] {
        let mut o = vec!["channel.noise=false"];
        o.extend(extra);
        let s = scenario("paper-3uav-ideal", &o);
        let mut emu = ChannelEmulator::new(&s.channel_settings(), 9).unwrap();
        let cpi = 30;
        let mut fd = emu.new_frame(cpi);
        let mut td = emu.new_frame(cpi);
        emu.synthesize(cpi, &mut fd);
        emu.synthesize_ofdm(cpi, &mut td).unwrap();
        let e = nmse_db(&td.data, &fd.data);
        println!("{name}: OFDM vs frequency-domain NMSE {e:.1} dB");
        assert!(e < -40.0, "{name}: NMSE {e:.1} dB");
    }
}

#[test]
fn noise_has_the_calibrated_variance() {
    let s = scenario(
        "target-absent",
        &["channel.los=false", "channel.ground_reflection=false"],
    );
    let mut emu = ChannelEmulator::new(&s.channel_settings(), 11).unwrap();
    let mut f = emu.new_frame(0);
    emu.synthesize(0, &mut f);
    let var: f64 = f.data.iter().map(|z| z.norm_sqr() as f64).sum::<f64>() / f.data.len() as f64;
    let want = estimate_noise_variance(30e3, 5.0, 23.0, 624);
    // N_tone / P_tone = -124.204 dBm - (23 - 27.952) dBm = -119.252 dB.
    assert!((10.0 * want.log10() - -119.252).abs() < 0.001);
    // 319488 complex samples: the sample variance is within 1 %.
    assert!((var / want - 1.0).abs() < 0.01, "{var} vs {want}");
    // Real and imaginary parts each carry half.
    let re: f64 = f.data.iter().map(|z| (z.re as f64).powi(2)).sum::<f64>() / f.data.len() as f64;
    assert!((re / (want / 2.0) - 1.0).abs() < 0.015);
}

#[test]
fn noise_is_a_pure_function_of_seed_cpi_and_port() {
    // The same noise under different targets: noisy - noiseless is identical.
    let a = scenario("paper-3uav-ideal", &[]);
    let b = scenario("target-absent", &[]);
    let cpi = 12;
    let noise_of = |s: &isac_scenario::Scenario| {
        let mut e = ChannelEmulator::new(&s.channel_settings(), 42).unwrap();
        let mut noisy = e.new_frame(cpi);
        e.synthesize(cpi, &mut noisy);
        e.set_noise(false);
        let mut clean = e.new_frame(cpi);
        e.synthesize(cpi, &mut clean);
        noisy
            .data
            .iter()
            .zip(&clean.data)
            .map(|(x, y)| *x - *y)
            .collect::<Vec<_>>()
    };
    let na = noise_of(&a);
    let nb = noise_of(&b);
    let sigma = ChannelEmulator::new(&a.channel_settings(), 42)
        .unwrap()
        .noise_sigma();
    let worst = na
        .iter()
        .zip(&nb)
        .map(|(x, y)| (*x - *y).norm())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-3 * sigma, "worst {worst} vs sigma {sigma}");
    // A different seed or CPI gives different noise; the same seed repeats it.
    let mut e = ChannelEmulator::new(&a.channel_settings(), 42).unwrap();
    let mut f1 = e.new_frame(cpi);
    let mut f2 = e.new_frame(cpi);
    e.synthesize(cpi, &mut f1);
    e.synthesize(cpi, &mut f2);
    assert_eq!(f1.data, f2.data);
    e.synthesize(cpi + 1, &mut f2);
    assert_ne!(f1.data[..624], f2.data[..624]);
}

#[test]
fn path_file_replay_reproduces_the_builtin_model() {
    let s = scenario(
        "paper-3uav-ideal",
        &["scene.duration_s=1.28", "channel.noise=false"],
    );
    // One step every 40 ms (4 occasions): replay extrapolates with each path's Doppler.
    let steps: Vec<PathStep> = (0..=32)
        .map(|i| {
            let t = i as f64 * 0.04;
            PathStep {
                t_s: t,
                paths: paths_at(&s.channel_settings(), t).unwrap().paths,
            }
        })
        .collect();
    let pf = PathFile {
        format: PATH_FILE_FORMAT.into(),
        version: PATH_FILE_VERSION,
        generator: "isac-channel test (builtin model)".into(),
        carrier_hz: s.waveform.carrier_hz,
        steps,
    };
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("paths.json");
    std::fs::write(&file, serde_json::to_string(&pf).unwrap()).unwrap();
    let mut r = s.clone();
    r.channel.path_file = Some(file.to_string_lossy().into_owned());
    let mut builtin = ChannelEmulator::new(&s.channel_settings(), 5).unwrap();
    let mut replay = ChannelEmulator::new(&r.channel_settings(), 5).unwrap();
    assert!(replay.source().describe().starts_with("replay:"));
    for cpi in [0u64, 1] {
        let mut a = builtin.new_frame(cpi);
        let mut b = replay.new_frame(cpi);
        builtin.synthesize(cpi, &mut a);
        replay.synthesize(cpi, &mut b);
        let e = nmse_db(&b.data, &a.data);
        assert!(e < -60.0, "cpi {cpi}: NMSE {e:.1} dB");
    }
    // Target echoes alone, so the static paths do not hide an error.
    let mut r2 = r.clone();
    r2.channel.los = false;
    r2.channel.ground_reflection = false;
    let mut s2 = s.clone();
    s2.channel.los = false;
    s2.channel.ground_reflection = false;
    let mut a = ChannelEmulator::new(&s2.channel_settings(), 5).unwrap();
    let mut b = ChannelEmulator::new(&r2.channel_settings(), 5).unwrap();
    let (mut fa, mut fb) = (a.new_frame(1), b.new_frame(1));
    a.synthesize(1, &mut fa);
    b.synthesize(1, &mut fb);
    let e = nmse_db(&fb.data, &fa.data);
    assert!(e < -40.0, "targets only: NMSE {e:.1} dB");
}

#[test]
fn path_file_errors_name_the_problem() {
    let s = scenario("target-absent", &["scene.duration_s=1.28"]);
    let good = PathFile {
        format: PATH_FILE_FORMAT.into(),
        version: 1,
        generator: String::new(),
        carrier_hz: s.waveform.carrier_hz,
        steps: vec![PathStep {
            t_s: 0.0,
            paths: paths_at(&s.channel_settings(), 0.0).unwrap().paths,
        }],
    };
    let dir = tempfile::tempdir().unwrap();
    let check = |pf: &PathFile, text: Option<&str>, want: &str| {
        let file = dir.path().join("p.json");
        let body = text
            .map(str::to_string)
            .unwrap_or_else(|| serde_json::to_string(pf).unwrap());
        std::fs::write(&file, body).unwrap();
        let mut r = s.clone();
        r.channel.path_file = Some(file.to_string_lossy().into_owned());
        let e = ChannelEmulator::new(&r.channel_settings(), 0)
            .err()
            .expect("must fail")
            .to_string();
        assert!(e.contains(want), "{e}");
    };
    let mut bad = good.clone();
    bad.carrier_hz = 3.5e9;
    check(&bad, None, "carrier_hz");
    let mut bad = good.clone();
    bad.steps[0].paths[0].delay_s = -1.0;
    check(&bad, None, "steps[0].paths[0].delay_s");
    let mut bad = good.clone();
    bad.steps[0].paths[1].target = Some("UAV-Z".into());
    check(&bad, None, "UAV-Z");
    let mut bad = good.clone();
    bad.steps[0].t_s = 0.5;
    check(&bad, None, "at or before 0");
    check(&good, Some("{\"format\": 3"), "not a valid path file");
    // Covering the whole run is required (a single step at 0 does not reach 1.27 s).
    check(&good, None, "ends before");
    let mut r = s.clone();
    r.channel.path_file = Some("/nonexistent/paths.json".into());
    assert!(ChannelEmulator::new(&r.channel_settings(), 0)
        .err()
        .unwrap()
        .to_string()
        .contains("cannot read"));
}

#[test]
fn link_budget_of_the_paper_scene() {
    let s = scenario("paper-3uav-ideal", &[]);
    let b = link_budget(&s.channel_settings(), &s.budget_detector()).unwrap();
    assert!(
        (b.noise_floor_dbm - -93.2).abs() < 0.1,
        "{}",
        b.noise_floor_dbm
    );
    // kT_0 B over 30 kHz + 5 dB = -124.204 dBm (-173.98 dBm/Hz + 44.77 dB + 5 dB).
    assert!((b.noise_floor_per_tone_dbm - -124.204).abs() < 0.001);
    assert!((b.processing_gain_db - 10.0 * (624.0f64 * 64.0).log10()).abs() < 1e-12);
    assert!((b.array_gain_db - 10.0 * 8f64.log10()).abs() < 1e-12);
    // Direct path: 23 dBm - FSPL(130.28 m).
    let l = s.geometry().baseline_m();
    let fspl = 20.0 * (4.0 * std::f64::consts::PI * l / s.waveform.wavelength_m).log10();
    assert!((b.direct_path_dbm - (23.0 - fspl)).abs() < 1e-9);
    assert_eq!(b.targets.len(), 3);
    let a = &b.targets[0];
    assert_eq!(a.name, "UAV-A");
    // UAV-A's closest approach is y = 0 at t = 20 s (41.59 m excess range).
    assert!((a.closest_approach_t_s - 20.0).abs() < 0.02);
    assert!((a.closest_excess_range_m - 41.592).abs() < 0.01);
    // per-tone SNR = echo - noise over the band + 10 log10(1272 / 624).
    let want = a.echo_power_dbm - b.noise_floor_dbm + 10.0 * (1272.0f64 / 624.0).log10();
    assert!((a.per_tone_snr_db - want).abs() < 1e-9);
    // Hann x Hann without zero end points: 10 log10(2 (N + 1) / (3 N)) per
    // window, N = 624 and 64: -1.754 - 1.694 = -3.45 dB.
    let want_loss = 10.0 * (2.0f64 * 625.0 / (3.0 * 624.0) * 2.0 * 65.0 / (3.0 * 64.0)).log10();
    assert!(
        (b.window_loss_db - want_loss).abs() < 1e-9,
        "{}",
        b.window_loss_db
    );
    assert!(
        (a.expected_cell_snr_db - (a.per_tone_snr_db + b.processing_gain_db + b.window_loss_db))
            .abs()
            < 1e-12
    );
    let j = serde_json::to_value(&b).unwrap();
    for k in [
        "noise_floor_dbm",
        "noise_floor_per_tone_dbm",
        "direct_path_dbm",
        "processing_gain_db",
        "array_gain_db",
    ] {
        assert!(j[k].is_number(), "{k}");
    }
    for k in [
        "name",
        "closest_approach_t_s",
        "echo_power_dbm",
        "per_tone_snr_db",
        "expected_cell_snr_db",
    ] {
        assert!(!j["targets"][0][k].is_null(), "{k}");
    }
    // No targets is fine.
    let absent = scenario("target-absent", &[]);
    let e = link_budget(&absent.channel_settings(), &absent.budget_detector()).unwrap();
    assert!(e.targets.is_empty());
}

#[test]
fn impairments_are_off_by_default_and_seeded_when_on() {
    let s = scenario("single-target-ideal", &["channel.noise=false"]);
    let t = scenario(
        "single-target-ideal",
        &[
            "channel.noise=false",
            "channel.impairments.timing_sigma_s=2e-9",
            "channel.impairments.cfo_sigma_hz=5.0",
        ],
    );
    let mut a = ChannelEmulator::new(&s.channel_settings(), 4).unwrap();
    let mut b = ChannelEmulator::new(&t.channel_settings(), 4).unwrap();
    let (mut fa, mut fb) = (a.new_frame(3), b.new_frame(3));
    a.synthesize(3, &mut fa);
    b.synthesize(3, &mut fb);
    // Impairments rotate phases only: every element keeps its magnitude.
    for (x, y) in fa.data.iter().zip(&fb.data) {
        assert!((x.norm() - y.norm()).abs() <= 1e-5 * x.norm());
    }
    assert!(nmse_db(&fb.data, &fa.data) > -20.0);
    // Noise streams do not move when impairments are switched on.
    let n = scenario(
        "single-target-ideal",
        &["channel.impairments.timing_sigma_s=2e-9"],
    );
    let mut c = ChannelEmulator::new(&n.channel_settings(), 4).unwrap();
    let mut d = ChannelEmulator::new(&settings("single-target-ideal", &[]), 4).unwrap();
    let (mut fc, mut fd) = (c.new_frame(3), d.new_frame(3));
    c.synthesize(3, &mut fc);
    d.synthesize(3, &mut fd);
    c.set_noise(false);
    d.set_noise(false);
    let (mut gc, mut gd) = (c.new_frame(3), d.new_frame(3));
    c.synthesize(3, &mut gc);
    d.synthesize(3, &mut gd);
    let sigma = c.noise_sigma();
    for i in 0..fc.data.len() {
        let wc = fc.data[i] - gc.data[i];
        let wd = fd.data[i] - gd.data[i];
        assert!((wc - wd).norm() < 1e-3 * sigma);
    }
}

#[test]
fn bench_report_has_the_cli_keys() {
    let s = scenario("paper-3uav-ideal", &[]);
    let m = ChannelEmulator::new(&s.channel_settings(), 7)
        .unwrap()
        .manifest();
    assert_eq!(m.model, "builtin");
    assert_eq!(m.path_kinds.len(), 6);
    assert!((m.noise_variance_db - -119.252).abs() < 0.001);
    assert!((m.ground_eta_im - -0.016_704).abs() < 1e-5);
    let r = isac_channel::bench(&s.channel_settings(), 3).unwrap();
    assert_eq!((r.occasions, r.ports, r.tones), (64, 8, 624));
    assert_eq!(r.paths_first_occasion, 11);
    assert!(r.cpi_ms_median > 0.0 && r.realtime_factor > 0.0);
    let j = serde_json::to_value(&r).unwrap();
    assert!(j["cpi_ms_median"].is_number() && j["realtime_factor"].is_number());
    assert!(isac_channel::render_bench(&r).contains("real time"));
}

#[test]
fn gridded_synthesis_of_many_echoes_matches_the_direct_sum() {
    // swarm-50's echoes alone (no direct path or ground to hide an error
    // under), gridded against summed directly. The module's worst-case bound,
    // 1e-5 of the summed path amplitudes per tone, allows about -77 dB over
    // ~200 paths of random phase; the errors do not add coherently and about
    // -123 dB is measured, so the test holds -100 dB.
    let s = scenario(
        "swarm-50",
        &[
            "channel.noise=false",
            "channel.los=false",
            "channel.ground_reflection=false",
        ],
    );
    let mut emu = ChannelEmulator::new(&s.channel_settings(), 3).unwrap();
    for cpi in [0, 17] {
        let mut direct = emu.new_frame(cpi);
        let mut gridded = emu.new_frame(cpi);
        emu.set_gridding_min_paths(usize::MAX);
        emu.synthesize(cpi, &mut direct);
        emu.set_gridding_min_paths(0);
        emu.synthesize(cpi, &mut gridded);
        let e = nmse_db(&gridded.data, &direct.data);
        println!("cpi {cpi}: gridded vs direct NMSE {e:.1} dB");
        assert!(e < -100.0, "cpi {cpi}: NMSE {e:.1} dB");
        let energy: f64 = direct.data.iter().map(|z| z.norm_sqr() as f64).sum();
        assert!(energy > 0.0, "cpi {cpi}: the scene has echoes");
    }
}

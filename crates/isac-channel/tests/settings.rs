//! `Scenario::channel_settings()` carries what the emulator needs: the
//! projection equals the scenario's own derived quantities bit for bit, and
//! an emulator built from it synthesizes the closed-form channel of the
//! scene's geometry, waveform and array.

mod common;

use common::scenario;
use isac_channel::ChannelEmulator;
use isac_scenario::Scenario;
use isac_types::consts::SPEED_OF_LIGHT_MPS;
use isac_types::Vec3;
use num_complex::Complex64;
use std::f64::consts::PI;

/// `amplitude exp(-j 2 pi (f_c + f_k) length / c) exp(+j 2 pi u . r_p / lambda)`,
/// with the element positions of the array convention written out here from
/// the scenario's `[gnb]` (not from the emulator's array type).
fn plane_wave(
    s: &Scenario,
    amplitude: f64,
    length_m: f64,
    u: Vec3,
    port: usize,
    tone: usize,
) -> Complex64 {
    let w = &s.waveform;
    let lam = w.wavelength_m;
    let (rows, cols) = (s.gnb.rows as f64, s.gnb.columns as f64);
    let row = (port / s.gnb.columns) as f64 - (rows - 1.0) / 2.0;
    let col = (port % s.gnb.columns) as f64 - (cols - 1.0) / 2.0;
    let d = s.gnb.spacing_wavelengths * lam;
    let r = s.gnb.array.column_axis * (col * d) + s.gnb.array.row_axis * (row * d);
    let cycles = ((w.carrier_hz + w.tone_offset_hz(tone)) * length_m / SPEED_OF_LIGHT_MPS).fract();
    Complex64::from_polar(amplitude, -2.0 * PI * cycles + 2.0 * PI * u.dot(r) / lam)
}

/// Every port of occasion `n` against `want(port, tone)`, relative error bound `tol`.
fn check_occasion(
    f: &isac_types::CpiFrame,
    n: usize,
    ports: usize,
    want: impl Fn(usize, usize) -> Complex64,
    tol: f64,
) {
    for p in 0..ports {
        for (k, h) in f.tones_of(n, p).iter().enumerate() {
            let w = want(p, k);
            let h = Complex64::new(h.re as f64, h.im as f64);
            assert!(
                (h - w).norm() <= tol * w.norm(),
                "occasion {n} port {p} tone {k}: {h} vs {w}"
            );
        }
    }
}

#[test]
fn the_projection_keeps_the_scenarios_derived_quantities_bit_for_bit() {
    for name in ["paper-3uav", "single-target", "target-absent"] {
        let s = scenario(name, &[]);
        let c = s.channel_settings();
        let w = &s.waveform;
        assert_eq!(c.waveform.srs_tones, w.srs_tones, "{name}");
        for k in 0..w.srs_tones {
            assert_eq!(
                c.waveform.tone_offset_hz(k),
                w.tone_offset_hz(k),
                "{name} tone {k}"
            );
        }
        for (cpi, n) in [
            (0u64, 0usize),
            (7, 13),
            (s.cpi_count - 1, w.occasions_per_cpi - 1),
        ] {
            assert_eq!(
                c.occasion_time_s(cpi, n),
                s.occasion_time_s(cpi, n),
                "{name}"
            );
        }
        assert_eq!(c.geometry, s.geometry(), "{name}");
        assert_eq!(c.array.ports(), s.gnb.ports(), "{name}");
        assert_eq!(
            c.realism(),
            s.channel.realism.resolve(s.channel.profile),
            "{name}"
        );
        assert_eq!(
            (c.cpi_count, c.duration_s),
            (s.cpi_count, s.scene.duration_s)
        );
        assert_eq!(c.target_names().len(), s.targets.len(), "{name}");
        for (a, b) in c.targets.iter().zip(&s.targets) {
            assert_eq!((&a.name, a.rcs_dbsm), (&b.name, b.rcs_dbsm));
            assert_eq!(a.trajectory, b.trajectory);
        }
    }
}

#[test]
fn the_direct_path_of_the_projection_is_friis_with_the_baseline_delay() {
    let s = scenario(
        "paper-3uav-ideal",
        &[
            "channel.ground_reflection=false",
            "channel.target_paths=false",
            "channel.ground_target_paths=false",
            "channel.target_ground_paths=false",
            "channel.noise=false",
        ],
    );
    let mut emu = ChannelEmulator::new(&s.channel_settings(), 2).unwrap();
    let mut f = emu.new_frame(0);
    emu.synthesize(0, &mut f);
    let (g, u) = (s.gnb.position_m, s.ue.position_m);
    let d = (u - g).norm();
    let amp = s.waveform.wavelength_m / (4.0 * PI * d);
    let dir = (u - g).unit();
    for n in [0, s.waveform.occasions_per_cpi - 1] {
        check_occasion(
            &f,
            n,
            s.gnb.ports(),
            |p, k| plane_wave(&s, amp, d, dir, p, k),
            1e-4,
        );
    }
}

#[test]
fn the_target_echo_of_the_projection_follows_the_trajectory_and_the_radar_equation() {
    let s = scenario(
        "single-target-ideal",
        &[
            "channel.los=false",
            "channel.ground_reflection=false",
            "channel.ground_target_paths=false",
            "channel.target_ground_paths=false",
            "channel.noise=false",
        ],
    );
    let mut emu = ChannelEmulator::new(&s.channel_settings(), 2).unwrap();
    let cpi = s.cpi_count / 2;
    let mut f = emu.new_frame(cpi);
    emu.synthesize(cpi, &mut f);
    let (g, u) = (s.gnb.position_m, s.ue.position_m);
    let sigma = 10f64.powf(s.targets[0].rcs_dbsm / 10.0);
    for n in [0, 21, s.waveform.occasions_per_cpi - 1] {
        let t = s.occasion_time_s(cpi, n);
        let (p, _) = s.targets[0].trajectory.state_at(t).expect("live mid-run");
        let (ru, rg) = ((p - u).norm(), (p - g).norm());
        let amp = s.waveform.wavelength_m * sigma.sqrt() / ((4.0 * PI).powf(1.5) * ru * rg);
        let dir = (p - g).unit();
        check_occasion(
            &f,
            n,
            s.gnb.ports(),
            |q, k| plane_wave(&s, amp, ru + rg, dir, q, k),
            1e-4,
        );
    }
}

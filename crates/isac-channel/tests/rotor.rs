//! Rotor blades: the ideal profile's synthesized frame carries each blade's
//! line-model return exactly, at the phase the closed form gives at every
//! occasion; the returns spread over Doppler outside the notch; and a scene
//! without rotors is unchanged.

mod common;

use common::scenario;
use isac_channel::rotor::{sinc, GOLDEN_ANGLE_RAD};
use isac_channel::{ChannelEmulator, ChannelSettings, PathKind, RaySource, Rotors};
use isac_types::consts::{db_to_lin, SPEED_OF_LIGHT_MPS};
use isac_types::Vec3;
use num_complex::Complex64;
use std::f64::consts::PI;

fn hover_settings(extra: &[&str]) -> ChannelSettings {
    let mut o = vec!["channel.profile=ideal", "channel.noise=false"];
    o.extend_from_slice(extra);
    scenario("hover-1uav", &o).channel_settings()
}

fn without_rotors(s: &ChannelSettings) -> ChannelSettings {
    let mut b = s.clone();
    for t in &mut b.targets {
        t.rotors = None;
    }
    b
}

/// The closed form of the module docs, written out independently: every
/// blade's return on port `p`, tone `k` at `t_s`.
fn closed_form(s: &ChannelSettings, t_s: f64, port: usize, tone: usize) -> Complex64 {
    let q = s.targets[0].rotors.unwrap();
    let (c, _) = s.targets[0].trajectory.state_at(t_s).unwrap();
    let (g, u) = (s.geometry.gnb_m, s.geometry.ue_m);
    let lam = s.waveform.wavelength_m;
    let f = s.waveform.carrier_hz + s.waveform.tone_offset_hz(tone);
    let a = s.geometry.array;
    let (row, col) = (port / s.array.columns, port % s.array.columns);
    let r_p = (a.column_axis * (col as f64 - (s.array.columns as f64 - 1.0) / 2.0)
        + a.row_axis * (row as f64 - (s.array.rows as f64 - 1.0) / 2.0))
        * (s.array.spacing_wavelengths * lam);
    let mut sum = Complex64::new(0.0, 0.0);
    for r in 0..q.count {
        let phi = PI / 4.0 + 2.0 * PI * r as f64 / q.count as f64;
        let hub = c + Vec3::new(phi.cos(), phi.sin(), 0.0) * q.hub_radius_m;
        let sense = if r.is_multiple_of(2) { 1.0 } else { -1.0 };
        for k in 0..q.blades {
            let theta = sense * 2.0 * PI * q.rpm / 60.0 * t_s
                + r as f64 * GOLDEN_ANGLE_RAD
                + 2.0 * PI * k as f64 / q.blades as f64;
            let b = Vec3::new(theta.cos(), theta.sin(), 0.0);
            let (rt, rr) = ((hub - u).norm(), (hub - g).norm());
            let beta = b.dot((hub - u) * (1.0 / rt) + (hub - g) * (1.0 / rr));
            let amp = lam * db_to_lin(q.blade_rcs_dbsm).sqrt() / ((4.0 * PI).powf(1.5) * rt * rr)
                * sinc(PI * q.blade_length_m * beta / lam);
            let len = rt + rr + 0.5 * q.blade_length_m * beta;
            let dir = (hub + b * (0.5 * q.blade_length_m) - g).unit();
            let phase = -2.0 * PI * f * len / SPEED_OF_LIGHT_MPS + 2.0 * PI * dir.dot(r_p) / lam;
            sum += Complex64::from_polar(amp, phase);
        }
    }
    sum
}

#[test]
fn ideal_frames_carry_the_closed_form_blade_returns() {
    let s = hover_settings(&["channel.los=false", "channel.ground_reflection=false"]);
    let body = without_rotors(&s);
    // CPI 40 is inside the hover; 5 is on the first leg (moving body).
    for cpi in [5u64, 40] {
        let mut with = ChannelEmulator::new(&s, 1).unwrap();
        let mut without = ChannelEmulator::new(&body, 1).unwrap();
        let (mut a, mut b) = (with.new_frame(cpi), without.new_frame(cpi));
        with.synthesize(cpi, &mut a);
        without.synthesize(cpi, &mut b);
        let (ports, tones) = (a.ports, a.tones);
        let scale = {
            let q = s.targets[0].rotors.unwrap();
            let (c, _) = s.targets[0]
                .trajectory
                .state_at(s.occasion_time_s(cpi, 0))
                .unwrap();
            let lam = s.waveform.wavelength_m;
            (q.count * q.blades) as f64 * lam * db_to_lin(q.blade_rcs_dbsm).sqrt()
                / ((4.0 * PI).powf(1.5)
                    * (c - s.geometry.ue_m).norm()
                    * (c - s.geometry.gnb_m).norm())
        };
        for n in [0usize, 1, 17, 63] {
            let t = s.occasion_time_s(cpi, n);
            for (p, k) in [(0usize, 0usize), (5, 311), (7, 623)] {
                let i = (n * ports + p) * tones + k;
                let got = a.data[i] - b.data[i];
                let got = Complex64::new(got.re as f64, got.im as f64);
                let want = closed_form(&s, t, p, k);
                let err = (got - want).norm() / scale;
                assert!(
                    err < 1e-4,
                    "cpi {cpi} occasion {n} port {p} tone {k}: {got} vs {want} ({err:.2e})"
                );
            }
        }
    }
}

#[test]
fn blade_returns_spread_over_doppler_outside_the_notch() {
    // Rotor rays alone, carrier tone, port 0: the slow-time spectrum of one
    // hover CPI puts most of its energy outside +-0.42 m/s.
    let s = hover_settings(&[]);
    let src = RaySource::new(&s).unwrap();
    let lam = s.waveform.wavelength_m;
    let n_occ = s.waveform.occasions_per_cpi;
    let x: Vec<Complex64> = (0..n_occ)
        .map(|n| {
            let mut rays = Vec::new();
            src.dynamic_rays(s.occasion_time_s(40, n), &mut rays);
            rays.iter()
                .filter(|r| r.kind == PathKind::Rotor)
                .map(|r| {
                    r.amplitude * Complex64::from_polar(1.0, -2.0 * PI * (r.length_m / lam).fract())
                })
                .sum()
        })
        .collect();
    assert!(x.iter().any(|z| z.norm() > 0.0));
    let nd = 128;
    let bin_mps = lam / (nd as f64 * s.waveform.srs_period_s);
    let (mut inside, mut total) = (0.0, 0.0);
    for d in 0..nd {
        let z: Complex64 = x
            .iter()
            .enumerate()
            .map(|(n, v)| v * Complex64::from_polar(1.0, -2.0 * PI * (d * n) as f64 / nd as f64))
            .sum();
        let signed = if d < nd / 2 {
            d as f64
        } else {
            d as f64 - nd as f64
        };
        total += z.norm_sqr();
        if (signed * bin_mps).abs() < 0.42 {
            inside += z.norm_sqr();
        }
    }
    let outside = 1.0 - inside / total;
    println!("rotor energy outside the notch: {:.1} %", 100.0 * outside);
    assert!(outside > 0.5, "{outside}");
}

#[test]
fn rotors_follow_the_direct_target_switch_and_the_default_has_none() {
    let s = hover_settings(&["channel.target_paths=false"]);
    let src = RaySource::new(&s).unwrap();
    let mut rays = Vec::new();
    src.dynamic_rays(20.0, &mut rays);
    assert!(rays.iter().all(|r| r.kind != PathKind::Rotor));
    let s = hover_settings(&[]);
    let src = RaySource::new(&s).unwrap();
    rays.clear();
    src.dynamic_rays(20.0, &mut rays);
    let q = Rotors::QUADCOPTER;
    assert_eq!(
        rays.iter().filter(|r| r.kind == PathKind::Rotor).count(),
        q.count * q.blades
    );
    let body = without_rotors(&s);
    let src = RaySource::new(&body).unwrap();
    rays.clear();
    src.dynamic_rays(20.0, &mut rays);
    assert!(rays.iter().all(|r| r.kind != PathKind::Rotor));
}

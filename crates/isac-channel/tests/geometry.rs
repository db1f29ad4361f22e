//! Geometry of every path against DESIGN.md section 2, and the array convention
//! through the PHY's interferometric estimator.

mod common;

use common::scenario;
use isac_channel::paths::GeometricModel;
use isac_channel::{paths_at, ChannelEmulator, PathKind, Ray};
use isac_dsp::angle::interferometric_angles;
use isac_types::consts::SPEED_OF_LIGHT_MPS;
use isac_types::Vec3;

fn img(p: Vec3) -> Vec3 {
    Vec3::new(p.x, p.y, -p.z)
}

#[test]
fn los_delay_is_baseline_over_c() {
    let s = scenario("paper-3uav-ideal", &[]);
    let r = paths_at(&s.channel_settings(), 0.0).unwrap();
    let los = r.paths.iter().find(|p| p.kind == PathKind::Los).unwrap();
    let l = (s.ue.position_m - s.gnb.position_m).norm();
    assert!((los.delay_s - l / SPEED_OF_LIGHT_MPS).abs() < 1e-15);
    assert!(los.excess_range_m.abs() < 1e-9);
    assert_eq!(los.doppler_hz, 0.0);
    // Friis at 130.28 m: 20 log10(lambda / (4 pi L)).
    let want = 20.0 * (s.waveform.wavelength_m / (4.0 * std::f64::consts::PI * l)).log10();
    assert!((los.power_db - want).abs() < 1e-9);
    // Arrives from the UE: on boresight in azimuth, below the array in elevation.
    assert!(los.arrival_azimuth_deg.abs() < 1e-9);
    assert!((los.arrival_elevation_deg - (-8.5 / l).asin().to_degrees()).abs() < 1e-9);
    // Ground bounce: the UE image.
    let gr = r.paths.iter().find(|p| p.kind == PathKind::Ground).unwrap();
    let li = (img(s.ue.position_m) - s.gnb.position_m).norm();
    assert!((gr.excess_range_m - (li - l)).abs() < 1e-9);
    assert!((gr.arrival_elevation_deg - (-11.5 / li).asin().to_degrees()).abs() < 1e-9);
}

#[test]
fn target_paths_match_the_bistatic_conventions() {
    let s = scenario("paper-3uav-ideal", &[]);
    let g = s.geometry();
    let lam = s.waveform.wavelength_m;
    for t_s in [0.0, 7.3, 20.5, 33.0] {
        let r = paths_at(&s.channel_settings(), t_s).unwrap();
        for (i, tgt) in s.targets.iter().enumerate() {
            let Some((p, v)) = tgt.trajectory.state_at(t_s) else {
                continue;
            };
            let of = |k: PathKind| {
                r.paths
                    .iter()
                    .find(|x| x.kind == k && x.target.as_deref() == Some(tgt.name.as_str()))
                    .unwrap_or_else(|| panic!("{} {k:?} at {t_s}", tgt.name))
            };
            let d = of(PathKind::Target);
            assert!((d.excess_range_m - g.excess_range_m(p)).abs() < 0.01, "{i}");
            assert!((d.delay_s * SPEED_OF_LIGHT_MPS - g.total_range_m(p)).abs() < 0.01);
            assert!((d.doppler_hz - (-g.range_rate_mps(p, v) / lam)).abs() < 1e-9);
            assert!((d.arrival_azimuth_deg - g.azimuth_rad(p).to_degrees()).abs() < 1e-9);
            assert!((d.arrival_elevation_deg - g.elevation_rad(p).to_degrees()).abs() < 1e-9);
            // Radar equation: P_r/P_t = lambda^2 sigma / ((4 pi)^3 R_G^2 R_U^2).
            let rg = (p - g.gnb_m).norm();
            let ru = (p - g.ue_m).norm();
            let sigma = 10f64.powf(tgt.rcs_dbsm / 10.0);
            let want = 10.0
                * (lam * lam * sigma / ((4.0 * std::f64::consts::PI).powi(3) * rg * rg * ru * ru))
                    .log10();
            assert!((d.power_db - want).abs() < 1e-9);

            // UE -> ground -> target -> gNB: UE image to the target, then to the gNB.
            let gt = of(PathKind::GroundTarget);
            let len = (p - img(g.ue_m)).norm() + rg;
            assert!((gt.excess_range_m - (len - g.baseline_m())).abs() < 0.01);
            let rate = v.dot((p - img(g.ue_m)).unit() + (p - g.gnb_m).unit());
            assert!((gt.doppler_hz + rate / lam).abs() < 1e-9);
            assert!((gt.arrival_elevation_deg - d.arrival_elevation_deg).abs() < 1e-9);
            // UE -> target -> ground -> gNB: arrives from the target's image.
            let tg = of(PathKind::TargetGround);
            let len = ru + (p - img(g.gnb_m)).norm();
            assert!((tg.excess_range_m - (len - g.baseline_m())).abs() < 0.01);
            let di = img(p) - g.gnb_m;
            assert!(
                (tg.arrival_elevation_deg - (di.z / di.norm()).asin().to_degrees()).abs() < 1e-9
            );
            assert!(tg.arrival_elevation_deg < 0.0);
        }
    }
}

#[test]
fn doppler_sign_shows_in_the_synthesized_phase_progression() {
    // Only UAV-A's direct echo, noiseless: arg(H[n+1] / H[n]) = 2 pi f_D T_SRS.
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
    let mut emu = ChannelEmulator::new(&s.channel_settings(), 3).unwrap();
    let cpi = 5;
    let mut f = emu.new_frame(cpi);
    emu.synthesize(cpi, &mut f);
    let t = s.occasion_time_s(cpi, 10);
    let r = paths_at(&s.channel_settings(), t).unwrap();
    let fd = r.paths[0].doppler_hz;
    assert!(fd.abs() > 1.0, "the target must be moving in range: {fd}");
    let k = 300;
    let h0 = f.tones_of(10, 0)[k];
    let h1 = f.tones_of(11, 0)[k];
    let step = (h1 * h0.conj()).arg() as f64;
    assert!(
        (step - 2.0 * std::f64::consts::PI * fd * s.waveform.srs_period_s).abs() < 2e-3,
        "{step} vs {fd}"
    );
}

#[test]
fn interferometric_estimator_recovers_cone_angle_and_elevation_from_the_frame() {
    let s = scenario(
        "paper-3uav-ideal",
        &[
            "channel.los=false",
            "channel.ground_reflection=false",
            "channel.ground_target_paths=false",
            "channel.target_ground_paths=false",
            "channel.noise=false",
            "targets.1.start_time_s=100",
            "targets.2.start_time_s=100",
        ],
    );
    // Only UAV-A (B and C start after the scene): one plane wave per tone.
    let mut emu = ChannelEmulator::new(&s.channel_settings(), 1).unwrap();
    let g = s.geometry();
    for cpi in [0u64, 20, 45] {
        let mut f = emu.new_frame(cpi);
        emu.synthesize(cpi, &mut f);
        let n = 17;
        let t = s.occasion_time_s(cpi, n);
        let (p, _) = s.targets[0].trajectory.state_at(t).unwrap();
        for k in [0usize, 311, 623] {
            let snap: Vec<_> = (0..8).map(|q| f.tones_of(n, q)[k]).collect();
            let (az, el) = interferometric_angles(&snap, 2, 4, 0.5);
            let (az, el) = (az.expect("4 columns"), el.expect("2 rows"));
            assert!(
                (az - g.azimuth_rad(p)).abs() < 1e-4,
                "cpi {cpi}: az {} vs {}",
                az.to_degrees(),
                g.azimuth_rad(p).to_degrees()
            );
            assert!(
                (el - g.elevation_rad(p)).abs() < 1e-4,
                "el {} vs {}",
                el.to_degrees(),
                g.elevation_rad(p).to_degrees()
            );
        }
    }
}

#[test]
fn no_targets_gives_only_static_paths_and_bad_times_are_errors() {
    let s = scenario("target-absent", &[]);
    let r = paths_at(&s.channel_settings(), 10.0).unwrap();
    let kinds: Vec<PathKind> = r.paths.iter().map(|p| p.kind).collect();
    assert_eq!(kinds, vec![PathKind::Los, PathKind::Ground]);
    for t in [-0.001, s.scene.duration_s + 0.01, f64::NAN, f64::INFINITY] {
        let e = paths_at(&s.channel_settings(), t).unwrap_err();
        assert!(
            e.to_string().contains("outside the scenario timeline"),
            "{e}"
        );
    }
    let j = serde_json::to_value(&r).unwrap();
    assert_eq!(j["paths"][0]["kind"], "los");
    assert!(j["paths"][0]["target"].is_null());
    for key in [
        "delay_s",
        "excess_range_m",
        "doppler_hz",
        "gain_re",
        "gain_im",
        "power_db",
        "arrival_azimuth_deg",
        "arrival_elevation_deg",
    ] {
        assert!(j["paths"][1][key].is_number(), "{key}");
    }
}

#[test]
fn scatterers_are_static_bistatic_points() {
    let s = scenario(
        "target-absent",
        &["channel.scatterers=[{ position_m = [0.0, 30.0, 5.0], rcs_dbsm = 10.0 }]"],
    );
    let m = GeometricModel::new(&s.channel_settings()).unwrap();
    let mut rays: Vec<Ray> = Vec::new();
    m.rays_at(3.0, &mut rays);
    let sc = rays.iter().find(|r| r.kind == PathKind::Scatterer).unwrap();
    let p = Vec3::new(0.0, 30.0, 5.0);
    assert!((sc.length_m - s.geometry().total_range_m(p)).abs() < 1e-9);
    assert_eq!(sc.length_rate_mps, 0.0);
}

/// Under the paper profile the paths are the synthesized ones: a target with
/// a sphere radius echoes from the sphere's specular point (shorter than the
/// centre's path, by the closed form `specular_point` gives), and the
/// profile's per-CPI effects are named.
#[test]
fn paths_list_the_echo_the_paper_profile_synthesizes() {
    let paper = scenario("paper-3uav", &[]);
    let ideal = scenario("paper-3uav-ideal", &[]);
    let t_s = 10.0;
    let (rp, ri) = (
        paths_at(&paper.channel_settings(), t_s).unwrap(),
        paths_at(&ideal.channel_settings(), t_s).unwrap(),
    );
    assert_eq!(
        (rp.profile.as_str(), ri.profile.as_str()),
        ("paper", "ideal")
    );
    assert!(ri.effects.is_empty(), "{:?}", ri.effects);
    assert!(
        rp.effects.iter().any(|e| e.contains("specular point")),
        "{:?}",
        rp.effects
    );
    assert!(
        rp.effects.iter().any(|e| e.contains("drops out")),
        "{:?}",
        rp.effects
    );
    let g = paper.geometry();
    let radii = &paper.channel_settings().realism().sphere_radius_m;
    let mut moved = 0;
    for tgt in &paper.targets {
        let Some((c, _)) = tgt.trajectory.state_at(t_s) else {
            continue;
        };
        let find = |r: &isac_channel::PathsReport| {
            r.paths
                .iter()
                .find(|p| p.kind == PathKind::Target && p.target.as_deref() == Some(&tgt.name))
                .unwrap()
                .excess_range_m
        };
        let (p_m, i_m) = (find(&rp), find(&ri));
        assert!((i_m - g.excess_range_m(c)).abs() < 1e-6, "{}", tgt.name);
        let r = radii.get(&tgt.name).copied().unwrap_or(0.0);
        let want = if r > 0.0 {
            moved += 1;
            let sp = isac_channel::realism::specular_point(c, r, g.ue_m, g.gnb_m);
            g.excess_range_m(sp)
        } else {
            i_m
        };
        assert!((p_m - want).abs() < 1e-6, "{}: {p_m} vs {want}", tgt.name);
        if r > 0.0 {
            assert!(
                p_m < i_m - 0.5,
                "{}: the specular point is nearer",
                tgt.name
            );
        }
    }
    assert!(moved > 0, "paper-3uav gives at least one target a sphere");
}

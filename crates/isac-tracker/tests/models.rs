//! Measurement models: analytic Jacobians against central differences,
//! inversion against the forward model, angle wrapping.

use isac_scenario::TrackerConfig;
use isac_tracker::initiator::{apply_altitude_floor, apply_direction_floor};
use isac_tracker::measurement::wrap_angle_rad;
use isac_tracker::synth::paper_geometry;
use isac_tracker::{
    Bistatic2d, Bistatic3d, BistaticModel, GaussianState, Matrix, MeasurementModel, Vector,
};
use isac_types::{ArrayFrame, Vec3};
use proptest::prelude::*;

fn numeric_jacobian<const N: usize, const M: usize>(
    model: &dyn MeasurementModel<N, M>,
    x: &Vector<N>,
) -> nalgebra::SMatrix<f64, M, N> {
    let mut j = nalgebra::SMatrix::<f64, M, N>::zeros();
    for c in 0..N {
        let h = 1e-5 * (1.0 + x[c].abs());
        let (mut xp, mut xm) = (*x, *x);
        xp[c] += h;
        xm[c] -= h;
        let d = model.residual(&model.function(&xp), &model.function(&xm)) / (2.0 * h);
        j.set_column(c, &d);
    }
    j
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn jacobian_3d_matches_central_differences(
        x in -40.0f64..150.0, y in -120.0f64..120.0, z in 15.0f64..120.0,
        vx in -8.0f64..8.0, vy in -8.0f64..8.0, vz in -3.0f64..3.0, bore in -20.0f64..20.0,
    ) {
        let mut g = paper_geometry();
        g.array = ArrayFrame::from_boresight_deg(bore);
        let m = Bistatic3d::new(g, &TrackerConfig::baseline());
        let s = Vector::<6>::from_column_slice(&[x, y, z, vx, vy, vz]);
        let a = m.jacobian(&s);
        let n = numeric_jacobian(&m, &s);
        for r in 0..4 {
            for c in 0..6 {
                let tol = 1e-6 * (1.0 + a[(r, c)].abs());
                prop_assert!((a[(r, c)] - n[(r, c)]).abs() < tol, "H[{},{}] {} vs {}", r, c, a[(r, c)], n[(r, c)]);
            }
        }
    }

    #[test]
    fn jacobian_2d_matches_central_differences(
        x in -40.0f64..150.0, y in -120.0f64..120.0, vx in -8.0f64..8.0, vy in -8.0f64..8.0,
    ) {
        let m = Bistatic2d::new(paper_geometry(), &TrackerConfig::baseline());
        let s = Vector::<4>::new(x, y, vx, vy);
        let a = m.jacobian(&s);
        let n = numeric_jacobian(&m, &s);
        for r in 0..3 {
            for c in 0..4 {
                let tol = 1e-6 * (1.0 + a[(r, c)].abs());
                prop_assert!((a[(r, c)] - n[(r, c)]).abs() < tol);
            }
        }
    }

    #[test]
    fn inversion_3d_recovers_forward_point(
        x in -40.0f64..150.0, y in -120.0f64..120.0, z in 15.0f64..120.0,
        vx in -8.0f64..8.0, vy in -8.0f64..8.0,
    ) {
        let m = Bistatic3d::new(paper_geometry(), &TrackerConfig::baseline());
        let s = Vector::<6>::from_column_slice(&[x, y, z, vx, vy, 0.0]);
        let zm = m.function(&s);
        let (x0, p0) = m.invert(&zm, 3.0).expect("invertible in front of the array");
        for i in 0..3 {
            prop_assert!((x0[i] - s[i]).abs() < 1e-6);
        }
        // The born velocity reproduces the measured range rate exactly.
        prop_assert!((m.function(&x0)[1] - zm[1]).abs() < 1e-9);
        // The birth covariance is symmetric positive definite.
        prop_assert!((p0 - p0.transpose()).amax() < 1e-9 * p0.amax());
        prop_assert!(nalgebra::Cholesky::new(p0).is_some());
    }

    #[test]
    // x >= 0: on the far side of the ellipsoid's height maximum along the
    // cone, where the lower-elevation root is the true point.
    fn inversion_2d_recovers_forward_point_at_height_prior(
        x in 0.0f64..150.0, y in -120.0f64..120.0, vx in -8.0f64..8.0, vy in -8.0f64..8.0,
    ) {
        let cfg = TrackerConfig::baseline();
        let m = Bistatic2d::new(paper_geometry(), &cfg);
        let s = Vector::<4>::new(x, y, vx, vy);
        let zm = m.function(&s);
        let (x0, _) = m.invert(&zm, 3.0).expect("invertible");
        prop_assert!((x0[0] - x).abs() < 1e-6 && (x0[1] - y).abs() < 1e-6);
        // Where the range-rate gradient has a usable horizontal part (>= 0.2,
        // below which the birth velocity is left unknown), the born velocity
        // reproduces the measured range rate.
        let h = m.jacobian(&s);
        if h[(1, 2)].hypot(h[(1, 3)]) >= 0.2 {
            prop_assert!((m.function(&x0)[1] - zm[1]).abs() < 1e-9);
        }
        prop_assert!((m.position(&x0).z - cfg.height_prior_m).abs() < 1e-12);
    }
}

#[test]
fn residual_wraps_angles() {
    let m = Bistatic3d::new(paper_geometry(), &TrackerConfig::baseline());
    let z = Vector::<4>::new(200.0, 1.0, 3.1, -3.1);
    let zp = Vector::<4>::new(190.0, 0.5, -3.1, 3.1);
    let r = m.residual(&z, &zp);
    assert!((r[0] - 10.0).abs() < 1e-12 && (r[1] - 0.5).abs() < 1e-12);
    let want = 6.2 - 2.0 * std::f64::consts::PI;
    assert!((r[2] - want).abs() < 1e-12, "{}", r[2]);
    assert!((r[3] + want).abs() < 1e-12);
    assert_eq!(wrap_angle_rad(std::f64::consts::PI), std::f64::consts::PI);
    assert!((wrap_angle_rad(-std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-15);
}

#[test]
fn altitude_floor_is_one_elevation_look() {
    // UAV-A at closest approach: d = (102, 0, 45), |d|^2 = 12429, r_g = 102:
    // sigma_z = 9.3 deg x 12429 / 102 = 19.78 m.
    let m = Bistatic3d::new(paper_geometry(), &TrackerConfig::baseline());
    let v = m
        .single_look_altitude_variance_m2(Vec3::new(27.0, 0.0, 55.0))
        .expect("off zenith");
    let want = 9.3f64.to_radians() * 12429.0 / 102.0;
    assert!((v.sqrt() - want).abs() < 1e-9);
    assert!((v.sqrt() - 19.78).abs() < 0.01);
    // It is the sigma that one elevation look gives at fixed ground range:
    // z = z_G + r_g tan(el) => dz/d(el) = r_g / cos^2(el).
    let el = (45.0f64 / 102.0).atan();
    assert!((102.0 / el.cos().powi(2) * 9.3f64.to_radians() - want).abs() < 1e-9);
}

#[test]
fn elevation_look_keeps_the_measured_range_and_azimuth() {
    // UAV-A at closest approach, at rest. The look's direction moves the
    // position in elevation with the total range and azimuth held, so it is
    // orthogonal to both gradients; flooring a zero covariance along it gives
    // the EKF's predicted elevation exactly sigma_el^2 and the range and
    // azimuth nothing.
    let m = Bistatic3d::new(paper_geometry(), &TrackerConfig::baseline());
    let x = Vector::<6>::from_column_slice(&[27.0, 0.0, 55.0, 0.0, 2.0, 0.0]);
    let (dir, var) = m.elevation_look(&x).expect("off zenith");
    let norm: f64 = dir.iter().map(|d| d * d).sum::<f64>().sqrt();
    assert!((norm - 1.0).abs() < 1e-12);
    let h = m.jacobian(&x);
    for row in [0, 2] {
        let dot: f64 = (0..3).map(|k| h[(row, k)] * dir[k]).sum();
        assert!(dot.abs() < 1e-8, "row {row}: gradient . direction = {dot}");
    }
    let mut s = GaussianState::new(x, Matrix::<6, 6>::zeros(), 0.0);
    apply_direction_floor(&mut s, dir, var);
    let p = h * s.covariance * h.transpose();
    let sigma_el = 9.3f64.to_radians();
    assert!((p[(3, 3)] - sigma_el * sigma_el).abs() < 1e-9 * sigma_el * sigma_el);
    assert!(p[(0, 0)].abs() < 1e-12 && p[(2, 2)].abs() < 1e-12);
    // The paper's vertical floor at the same point widens the total range:
    // P_zz = (19.78 m)^2 seen through the range gradient's vertical part.
    let mut v = GaussianState::new(x, Matrix::<6, 6>::identity() * 1e-6, 0.0);
    apply_altitude_floor(&mut v, m.altitude_variance_floor_m2(&x).expect("floor"));
    let pv = h * v.covariance * h.transpose();
    let range_sd = pv[(0, 0)].sqrt();
    let want = h[(0, 2)].abs() * 19.78;
    assert!(
        (range_sd - want).abs() < 0.02 * want,
        "{range_sd} vs {want}"
    );
}

#[test]
fn direction_floor_raises_one_direction_only() {
    // P = diag(4, 9, 16) in position; floor 50 along (1, 1, 0)/sqrt 2, whose
    // variance is (4 + 9) / 2 = 6.5: it becomes 50, the orthogonal
    // (1, -1, 0)/sqrt 2 keeps 6.5 and z keeps 16; already above: untouched.
    let mut cov = Matrix::<6, 6>::identity();
    cov[(0, 0)] = 4.0;
    cov[(1, 1)] = 9.0;
    cov[(2, 2)] = 16.0;
    let mut s = GaussianState::new(Vector::<6>::zeros(), cov, 0.0);
    let r = 0.5f64.sqrt();
    apply_direction_floor(&mut s, [r, r, 0.0], 50.0);
    let along = |c: &Matrix<6, 6>, d: [f64; 3]| -> f64 {
        (0..3)
            .map(|i| (0..3).map(|k| d[i] * c[(i, k)] * d[k]).sum::<f64>())
            .sum()
    };
    assert!((along(&s.covariance, [r, r, 0.0]) - 50.0).abs() < 1e-12);
    assert!((along(&s.covariance, [r, -r, 0.0]) - 6.5).abs() < 1e-12);
    assert!((s.covariance[(2, 2)] - 16.0).abs() < 1e-12);
    assert_eq!(s.covariance[(3, 3)], 1.0);
    let before = s.covariance;
    apply_direction_floor(&mut s, [0.0, 0.0, 1.0], 10.0);
    assert_eq!(s.covariance, before, "16 >= 10: no change");
}

/// `auto` floors a report the array resolved along the elevation look and
/// any other report vertically: on the same synthetic transits, its tracks
/// are `elevation`'s when every detection carries `resolution` and
/// `vertical`'s when none does (and the two directions differ, so the
/// comparison decides something).
#[test]
fn auto_floor_follows_whether_the_array_resolved_the_report() {
    use isac_tracker::synth::{generate, paper_three_uav, SynthConfig};
    use isac_tracker::AltitudeFloorDirection as D;
    use isac_types::CellResolution;
    let plain = generate(&SynthConfig::paper(0.9, 0.5, 7), &paper_three_uav());
    let mut resolved = plain.clone();
    for d in resolved.reports.iter_mut().flat_map(|r| &mut r.detections) {
        d.resolution = Some(CellResolution {
            sources: 1,
            residual_db: -20.0,
        });
    }
    let run = |data: &isac_tracker::synth::SynthRun, direction| {
        let cfg = TrackerConfig {
            altitude_floor_direction: direction,
            ..TrackerConfig::default()
        };
        data.run_tracker(&cfg).expect("runs")
    };
    let vertical = run(&plain, D::Vertical);
    assert_eq!(run(&plain, D::Auto), vertical);
    assert_ne!(run(&plain, D::Elevation), vertical);
    assert_eq!(run(&resolved, D::Auto), run(&resolved, D::Elevation));
    assert_ne!(run(&resolved, D::Auto), run(&resolved, D::Vertical));
}

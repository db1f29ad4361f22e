use super::*;

fn fly(x: f64, y: f64, v: f64, turn: Option<Turn>) -> Segment {
    Segment::Fly {
        to_m: Vec3::new(x, y, 40.0),
        speed_mps: v,
        turn,
    }
}

fn heading(v: Vec3) -> f64 {
    v.y.atan2(v.x)
}

#[test]
fn a_turn_flies_a_circle_at_constant_speed_and_heading_rate_v_over_r() {
    let (v, r) = (8.0, 20.0);
    let segs = [
        fly(100.0, 0.0, v, Some(Turn::RadiusM(r))),
        fly(100.0, 100.0, v, None),
    ];
    let tr = build(Vec3::new(0.0, 0.0, 40.0), &segs, None, 0.0).unwrap();
    // 90 deg corner: tangent length r, arc length r pi / 2, centre (80, 20).
    let t_arc0 = (100.0 - r) / v;
    let t_arc1 = t_arc0 + r * std::f64::consts::FRAC_PI_2 / v;
    let centre = Vec3::new(100.0 - r, r, 40.0);
    let n = 20;
    for j in 0..=n {
        let t = t_arc0 + (t_arc1 - t_arc0) * j as f64 / n as f64;
        let (p, vel) = tr.state_at(t).unwrap();
        assert!(
            ((p - centre).norm() - r).abs() < 1e-9,
            "off the circle at {t}"
        );
        assert!((vel.norm() - v).abs() < 1e-9);
        let expected = (v / r) * (t - t_arc0);
        assert!((heading(vel) - expected).abs() < 1e-9, "heading at {t}");
    }
    // After the turn: straight north along x = 100.
    let (p, vel) = tr.state_at(t_arc1 + 2.0).unwrap();
    assert!((p - Vec3::new(100.0, r + 2.0 * v, 40.0)).norm() < 1e-9);
    assert!((vel - Vec3::new(0.0, v, 0.0)).norm() < 1e-9);
    let total = 2.0 * (100.0 - r) + r * std::f64::consts::FRAC_PI_2;
    assert!((tr.end_time_s() - total / v).abs() < 1e-9);
}

#[test]
fn a_turn_rate_sets_the_radius_from_the_leg_speed() {
    let (v, w_dps) = (10.0, 20.0);
    let segs = [
        fly(200.0, 0.0, v, Some(Turn::RateDps(w_dps))),
        fly(200.0, 200.0, v, None),
    ];
    let tr = build(Vec3::new(0.0, 0.0, 40.0), &segs, None, 0.0).unwrap();
    let r = v / w_dps.to_radians();
    let t0 = (200.0 - r) / v;
    let (_, a) = tr.state_at(t0 + 0.5).unwrap();
    let (_, b) = tr.state_at(t0 + 1.5).unwrap();
    assert!(((heading(b) - heading(a)).to_degrees() - w_dps).abs() < 1e-9);
}

#[test]
fn a_hold_keeps_the_target_at_rest_at_its_point() {
    let segs = [
        fly(50.0, 0.0, 5.0, None),
        Segment::Hold { duration_s: 12.0 },
        fly(50.0, 30.0, 3.0, None),
    ];
    let tr = build(Vec3::new(0.0, 0.0, 40.0), &segs, None, 2.0).unwrap();
    for t in [12.0, 15.0, 23.9] {
        let (p, v) = tr.state_at(t).unwrap();
        assert!((p - Vec3::new(50.0, 0.0, 40.0)).norm() < 1e-9);
        assert_eq!(v, Vec3::new(0.0, 0.0, 0.0));
    }
    let (p, v) = tr.state_at(25.0).unwrap();
    assert!((p - Vec3::new(50.0, 3.0, 40.0)).norm() < 1e-9);
    assert!((v - Vec3::new(0.0, 3.0, 0.0)).norm() < 1e-9);
    assert!((tr.end_time_s() - 34.0).abs() < 1e-9);
}

#[test]
fn an_acceleration_limited_speed_change_covers_v0_t_plus_a_t2_over_2() {
    let (v0, v1, a) = (4.0, 12.0, 2.0);
    let segs = [fly(100.0, 0.0, v0, None), fly(300.0, 0.0, v1, None)];
    let tr = build(Vec3::new(0.0, 0.0, 40.0), &segs, Some(a), 0.0).unwrap();
    let t_leg = 100.0 / v0;
    for tau in [0.5, 1.0, 2.5, 4.0] {
        let (p, v) = tr.state_at(t_leg + tau).unwrap();
        assert!((p.x - (100.0 + v0 * tau + 0.5 * a * tau * tau)).abs() < 1e-9);
        assert!((v.x - (v0 + a * tau)).abs() < 1e-9);
    }
    // Ramp over after (v1 - v0) / a = 4 s, then cruise.
    let (_, v) = tr.state_at(t_leg + 5.0).unwrap();
    assert!((v.x - v1).abs() < 1e-12);
}

#[test]
fn stopping_for_a_hold_decelerates_to_rest_at_the_point() {
    let segs = [
        fly(100.0, 0.0, 10.0, None),
        Segment::Hold { duration_s: 5.0 },
    ];
    let tr = build(Vec3::new(0.0, 0.0, 40.0), &segs, Some(5.0), 0.0).unwrap();
    // Braking takes 2 s over 10 m, starting at x = 90 m after 9 s.
    let (p, v) = tr.state_at(10.0).unwrap();
    assert!((p.x - 97.5).abs() < 1e-9 && (v.x - 5.0).abs() < 1e-9);
    let (p, v) = tr.state_at(11.0).unwrap();
    assert!((p.x - 100.0).abs() < 1e-9 && v.norm() < 1e-12);
    assert!((tr.end_time_s() - 16.0).abs() < 1e-9);
}

#[test]
fn the_truth_velocity_is_the_derivative_of_the_position() {
    let segs = [
        fly(60.0, 0.0, 6.0, Some(Turn::RadiusM(15.0))),
        fly(60.0, 60.0, 9.0, Some(Turn::RateDps(25.0))),
        fly(0.0, 60.0, 9.0, None),
        Segment::Hold { duration_s: 4.0 },
        fly(0.0, 20.0, 3.0, None),
    ];
    let tr = build(Vec3::new(0.0, 0.0, 40.0), &segs, Some(3.0), 1.0).unwrap();
    let h = 1e-4;
    let n = 2000;
    let (t0, t1) = (tr.start_time_s + h, tr.end_time_s() - h);
    for j in 0..=n {
        let t = t0 + (t1 - t0) * j as f64 / n as f64;
        let (_, v) = tr.state_at(t).unwrap();
        let (a, _) = tr.state_at(t - h).unwrap();
        let (b, _) = tr.state_at(t + h).unwrap();
        let fd = (b - a) * (1.0 / (2.0 * h));
        assert!((fd - v).norm() < 1e-3, "at t = {t}: fd {fd:?} vs {v:?}");
    }
}

#[test]
fn a_hover_only_target_never_moves() {
    let o = Vec3::new(10.0, 5.0, 30.0);
    let tr = build(o, &[Segment::Hold { duration_s: 30.0 }], None, 0.0).unwrap();
    assert_eq!(tr.state_at(17.0), Some((o, Vec3::new(0.0, 0.0, 0.0))));
    assert_eq!(tr.end_time_s(), 30.0);
}

#[test]
fn impossible_plans_name_the_segment_field() {
    let o = Vec3::new(0.0, 0.0, 40.0);
    let turn_into_hold = [
        fly(50.0, 0.0, 5.0, Some(Turn::RadiusM(5.0))),
        Segment::Hold { duration_s: 1.0 },
    ];
    assert_eq!(
        build(o, &turn_into_hold, None, 0.0).unwrap_err().0,
        "segments[0].turn_radius_m"
    );
    let too_wide = [
        fly(50.0, 0.0, 5.0, Some(Turn::RadiusM(80.0))),
        fly(50.0, 50.0, 5.0, None),
    ];
    assert_eq!(
        build(o, &too_wide, None, 0.0).unwrap_err().0,
        "segments[0].turn_radius_m"
    );
    let reverse = [
        fly(50.0, 0.0, 5.0, Some(Turn::RateDps(10.0))),
        fly(0.0, 0.0, 5.0, None),
    ];
    assert_eq!(
        build(o, &reverse, None, 0.0).unwrap_err().0,
        "segments[0].turn_rate_dps"
    );
    let short = [fly(5.0, 0.0, 2.0, None), fly(10.0, 0.0, 20.0, None)];
    assert_eq!(
        build(o, &short, Some(1.0), 0.0).unwrap_err().0,
        "segments[1].to_m"
    );
    let repeat = [fly(0.0, 0.0, 2.0, None)];
    assert_eq!(
        build(o, &repeat, None, 0.0).unwrap_err().0,
        "segments[0].to_m"
    );
}

#[test]
fn constant_speed_legs_match_the_waypoint_form() {
    let wps = [(0.0, 0.0), (40.0, 0.0), (40.0, 30.0)];
    let pts: Vec<Vec3> = wps.iter().map(|&(x, y)| Vec3::new(x, y, 40.0)).collect();
    let old = Trajectory::new(pts.clone(), 4.0, 3.0);
    let segs: Vec<Segment> = wps[1..]
        .iter()
        .map(|&(x, y)| fly(x, y, 4.0, None))
        .collect();
    let new = build(pts[0], &segs, None, 3.0).unwrap();
    assert!((old.end_time_s() - new.end_time_s()).abs() < 1e-12);
    for j in 0..=70 {
        let t = 3.0 + j as f64 * 0.25;
        let (a, va) = old.state_at(t).unwrap();
        let (b, vb) = new.state_at(t).unwrap();
        assert!((a - b).norm() < 1e-9 && (va - vb).norm() < 1e-9, "at {t}");
    }
}

//! The segment form of a target: the embedded manoeuvre scene loads and
//! flies its plan, and every bad segment is an error naming its field.

use isac_scenario::{catalog, Scenario};

const MANOEUVRE: &str = include_str!("../../../scenarios/manoeuvre-1uav.toml");

fn err_of(text: &str) -> String {
    match Scenario::from_toml_str(text, "bad.toml", &Default::default()) {
        Ok(_) => panic!("accepted a bad scenario:\n{text}"),
        Err(e) => e.to_string(),
    }
}

fn expect(from: &str, to: &str, field: &str, what: &str) {
    assert!(MANOEUVRE.contains(from), "the scene has no `{from}`");
    let e = err_of(&MANOEUVRE.replacen(from, to, 1));
    assert!(e.contains(field), "expected field `{field}` in: {e}");
    assert!(e.contains(what), "expected `{what}` in: {e}");
}

#[test]
fn the_manoeuvre_scene_hovers_and_turns() {
    let (s, _) =
        catalog::load("manoeuvre-1uav", &Default::default()).expect("embedded scene loads");
    let tr = &s.targets[0].trajectory;
    // Some CPIs see the target at rest (the hover), none faster than 5 m/s.
    let speeds: Vec<f64> = (0..s.cpi_count)
        .filter_map(|k| tr.state_at(s.cpi_time_s(k)))
        .map(|(_, v)| v.norm())
        .collect();
    assert!(
        speeds.iter().filter(|v| **v == 0.0).count() >= 5,
        "no hover seen"
    );
    assert!(speeds.iter().all(|v| *v <= 5.0 + 1e-9));
    assert!(speeds.iter().any(|v| (v - 5.0).abs() < 1e-9));
    // The run lasts until the last leg ends at (40, 40, 50).
    let (p, _) = tr.state_at(tr.end_time_s()).unwrap();
    assert!(
        (p.x - 40.0).abs() < 1e-6 && (p.y - 40.0).abs() < 1e-6,
        "{p:?}"
    );
}

#[test]
fn bad_segments_name_their_field() {
    expect(
        "hold_s = 6.0",
        "hold_s = 0.0",
        "targets[0].segments[2].hold_s",
        "",
    );
    expect(
        "hold_s = 6.0",
        "hold_s = 6.0\nspeed_mps = 2.0",
        "targets[0].segments[2].speed_mps",
        "only hold_s",
    );
    expect(
        "turn_radius_m = 8.0",
        "turn_radius_m = 80.0",
        "targets[0].segments[3].turn_radius_m",
        "needs",
    );
    expect(
        "turn_rate_dps = 20.0",
        "turn_rate_dps = 20.0\nturn_radius_m = 5.0",
        "targets[0].segments[0].turn_rate_dps",
        "not both",
    );
    expect(
        "to_m = [-20.0, 40.0, 50.0]",
        "to_m = [-20.0, 40.0, 55.0]",
        "targets[0].segments[3].to_m",
        "level",
    );
    expect(
        "to_m = [40.0, 40.0, 50.0]",
        "to_m = [400.0, 40.0, 50.0]",
        "targets[0].segments[4].to_m",
        "outside the scene",
    );
    expect(
        "accel_mps2 = 2.0",
        "accel_mps2 = 0.05",
        "targets[0].segments[1].to_m",
        "too short",
    );
    expect(
        "accel_mps2 = 2.0",
        "accel_mps2 = -1.0",
        "targets[0].accel_mps2",
        "",
    );
    expect(
        "start_m = [27.0, -45.0, 50.0]",
        "start_m = [27.0, -45.0, 50.0]\nwaypoints_m = [[0.0, 0.0, 50.0], [1.0, 0.0, 50.0]]",
        "targets[0].start_m",
        "not both",
    );
    expect(
        "[[targets.segments]]\nto_m = [27.0, 10.0, 50.0]",
        "[[targets.segments]]\nturn_radius_m = 3.0",
        "targets[0].segments[0].to_m",
        "is required",
    );
    expect(
        "speed_mps = 3.0\naccel",
        "accel",
        "targets[0].segments[0].speed_mps",
        "is required",
    );
}

#[test]
fn a_hover_can_be_written_for_the_whole_run() {
    let text = MANOEUVRE.replace(
        &MANOEUVRE[MANOEUVRE.find("[[targets.segments]]").unwrap()..],
        "[[targets.segments]]\nhold_s = 12.8\n",
    );
    let s = Scenario::from_toml_str(&text, "hover.toml", &Default::default())
        .expect("a hover is valid");
    assert_eq!(s.cpi_count, 20);
    for k in 0..s.cpi_count {
        let (p, v) = s.targets[0].trajectory.state_at(s.cpi_time_s(k)).unwrap();
        assert_eq!((p.x, p.y, p.z), (27.0, -45.0, 50.0));
        assert_eq!(v.norm(), 0.0);
    }
}

#[test]
fn the_stop_and_go_benchmark_hovers_twice_and_turns_at_20_deg_per_s() {
    let (s, _) =
        catalog::load("manoeuvre-stopgo", &Default::default()).expect("embedded scene loads");
    let tr = &s.targets[0].trajectory;
    let states: Vec<_> = (0..s.cpi_count)
        .filter_map(|k| tr.state_at(s.cpi_time_s(k)))
        .collect();
    // Two separate runs of CPIs at rest (the hovers), each at least 5 CPIs
    // long (5 s at 0.64 s).
    let mut runs = Vec::new();
    let mut run = 0;
    for (_, v) in &states {
        if v.norm() == 0.0 {
            run += 1;
        } else if run > 0 {
            runs.push(run);
            run = 0;
        }
    }
    assert_eq!(runs.len(), 2, "hover runs {runs:?}");
    assert!(runs.iter().all(|r| *r >= 5), "hover runs {runs:?}");
    // Heading rate between consecutive moving CPIs: the turns reach, and
    // never exceed, 20 deg/s.
    let dt = s.cpi_time_s(1) - s.cpi_time_s(0);
    let rates: Vec<f64> = states
        .windows(2)
        .filter(|w| w[0].1.norm() > 0.5 && w[1].1.norm() > 0.5)
        .map(|w| {
            let (a, b) = (w[0].1, w[1].1);
            let turn = (a.x * b.y - a.y * b.x).atan2(a.x * b.x + a.y * b.y);
            turn.abs().to_degrees() / dt
        })
        .collect();
    let max = rates.iter().copied().fold(0.0, f64::max);
    assert!(
        max > 15.0 && max <= 20.0 + 1e-6,
        "max heading rate {max} deg/s"
    );
    let (p, _) = tr.state_at(tr.end_time_s()).unwrap();
    assert!((p.x - 45.0).abs() < 1e-6 && (p.y - 40.0).abs() < 1e-6);
}

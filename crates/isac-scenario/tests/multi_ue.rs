//! Several UEs: `[[ue]]` lists, their SRS resources, the rules that refuse
//! two UEs the gNB could not tell apart, and each pair's bistatic model.

use isac_scenario::{Overrides, Scenario};
use isac_types::Vec3;

const BASE: &str = include_str!("../../../scenarios/paper-3uav-ideal.toml");

/// The paper scene with its `[ue]` table replaced by `ues` (TOML text).
fn with_ues(ues: &str) -> String {
    let start = BASE.find("[ue]\n").expect("base has a [ue] table");
    let end = start + BASE[start..].find("\n[").expect("a section follows [ue]") + 1;
    format!("{}{ues}\n{}", &BASE[..start], &BASE[end..])
}

fn load(text: &str) -> Result<Scenario, String> {
    Scenario::from_toml_str(text, "multi.toml", &Overrides::default()).map_err(|e| e.to_string())
}

const THREE: &str = "[[ue]]\nposition_m = [55.0, 0.0, 1.5]\n\
    [[ue]]\nposition_m = [0.0, 55.0, 1.5]\ncomb_offset = 1\n\
    [[ue]]\nposition_m = [0.0, -55.0, 1.5]\ncyclic_shift = 4\ntx_power_dbm = 20.0\n";

#[test]
fn a_one_entry_list_is_the_single_table() {
    let table = load(BASE).unwrap();
    let list = load(&with_ues("[[ue]]\nposition_m = [55.0, 0.0, 1.5]\n")).unwrap();
    assert_eq!(table.pair_count(), 1);
    assert_eq!(list.pair_count(), 1);
    assert_eq!(
        serde_json::to_value(&table.ue).unwrap(),
        serde_json::to_value(&list.ue).unwrap()
    );
    // One UE records the scenario exactly as before: no `ues` key.
    let json = serde_json::to_value(&table).unwrap();
    assert!(json.get("ues").is_none(), "{json}");
}

#[test]
fn three_ues_resolve_their_resources() {
    let s = load(&with_ues(THREE)).unwrap();
    assert_eq!(s.pair_count(), 3);
    let r: Vec<_> = s.ues.iter().map(|u| u.resource).collect();
    assert_eq!((r[0].comb_offset, r[0].cyclic_shift), (0, 0));
    assert_eq!((r[1].comb_offset, r[1].cyclic_shift), (1, 0));
    assert_eq!((r[2].comb_offset, r[2].cyclic_shift), (0, 4));
    // 10 ms at 30 kHz is 20 slots; the default symbol is the slot's last.
    assert!(r
        .iter()
        .all(|x| x.periodicity_slots == 20 && x.symbol == 13));
    assert_eq!(s.ues[2].tx_power_dbm, 20.0);
    // Each pair's scenario carries its UE and its resource as the waveform's.
    let p2 = s.pair(1).unwrap();
    assert_eq!(p2.ue.position_m, Vec3::new(0.0, 55.0, 1.5));
    assert_eq!(p2.waveform.comb_offset, 1);
    assert_eq!(s.pair(2).unwrap().waveform.cyclic_shift, 4);
    assert!(s.pair(3).is_none());
    let json = serde_json::to_value(&s).unwrap();
    assert_eq!(json["ues"].as_array().map(Vec::len), Some(3));
}

#[test]
fn each_pair_has_the_closed_form_bistatic_range_and_range_rate() {
    let s = load(&with_ues(THREE)).unwrap();
    let g = s.gnb.position_m;
    let (p, v) = (Vec3::new(10.0, 20.0, 50.0), Vec3::new(3.0, -2.0, 0.5));
    for k in 0..s.pair_count() {
        let u = s.ues[k].position_m;
        let geo = s.pair(k).unwrap().geometry();
        // Excess range |p - g| + |p - u| - |g - u|; its rate is the sum of
        // the unit vectors from g and from u to p, dotted with v.
        let excess = (p - g).norm() + (p - u).norm() - (g - u).norm();
        let rate = (p - g).dot(v) / (p - g).norm() + (p - u).dot(v) / (p - u).norm();
        assert!((geo.excess_range_m(p) - excess).abs() < 1e-9, "pair {k}");
        assert!((geo.range_rate_mps(p, v) - rate).abs() < 1e-12, "pair {k}");
    }
    // The pairs see the same target differently (the point of several UEs).
    let r: Vec<f64> = (0..3)
        .map(|k| s.pair(k).unwrap().geometry().excess_range_m(p))
        .collect();
    assert!(
        (r[0] - r[1]).abs() > 1.0 && (r[1] - r[2]).abs() > 1.0,
        "{r:?}"
    );
}

#[test]
fn two_ues_on_one_resource_are_refused_naming_both() {
    let two = "[[ue]]\nposition_m = [55.0, 0.0, 1.5]\n[[ue]]\nposition_m = [0.0, 55.0, 1.5]\n";
    let e = load(&with_ues(two)).unwrap_err();
    assert!(e.contains("ue[0]") && e.contains("ue[1]"), "{e}");
    assert!(e.contains("collide") && e.contains("every 20 slots"), "{e}");
    // Another slot offset, symbol or comb offset separates them.
    for fix in ["slot_offset = 3", "symbol = 12", "comb_offset = 1"] {
        let ok = format!("{two}{fix}\n");
        assert!(load(&with_ues(&ok)).is_ok(), "{fix}");
    }
    // Periodicities 20 and 40 slots with offsets 0 and 20 meet in slot 20.
    let meet = format!("{two}periodicity_slots = 40\nslot_offset = 20\n");
    let e = load(&with_ues(&meet)).unwrap_err();
    assert!(e.contains("every 40 slots"), "{e}");
}

#[test]
fn a_cyclic_shift_window_shorter_than_the_scene_is_refused() {
    // Comb 2 at 30 kHz: one shift step is 624.6 m of path. A 2 km scene
    // puts echoes past it, so adjacent shifts alias; shifts 4 apart do not.
    let wide = with_ues(
        "[[ue]]\nposition_m = [55.0, 0.0, 1.5]\n[[ue]]\nposition_m = [0.0, 55.0, 1.5]\n\
         cyclic_shift = 1\n",
    )
    .replace("x_max_m = 100.0", "x_max_m = 1000.0");
    let e = load(&wide).unwrap_err();
    assert!(
        e.contains("ue[1].cyclic_shift") && e.contains("alias"),
        "{e}"
    );
    assert!(load(&wide.replace("cyclic_shift = 1", "cyclic_shift = 4")).is_ok());
}

#[test]
fn resource_fields_are_checked_by_name() {
    let two = "[[ue]]\nposition_m = [55.0, 0.0, 1.5]\n[[ue]]\nposition_m = [0.0, 55.0, 1.5]\n";
    for (extra, field, what) in [
        ("comb_offset = 2", "ue[1].comb_offset", "below the comb"),
        ("cyclic_shift = 8", "ue[1].cyclic_shift", "below 8"),
        ("symbol = 14", "ue[1].symbol", "below 14"),
        (
            "periodicity_slots = 3",
            "ue[1].periodicity_slots",
            "not an NR",
        ),
        (
            "slot_offset = 20",
            "ue[1].slot_offset",
            "below the periodicity",
        ),
        (
            "position_m = [-75.0, 0.0, 10.0]",
            "ue[1].position_m",
            "1 m from the gNB",
        ),
    ] {
        let text = with_ues(&format!("{two}{extra}\n"))
            .replace("position_m = [0.0, 55.0, 1.5]\nposition_m", "position_m");
        let e = load(&text).unwrap_err();
        assert!(e.contains(field) && e.contains(what), "{extra}: {e}");
    }
    // The first UE's resource is the waveform's.
    let e = load(&with_ues(
        "[ue]\nposition_m = [55.0, 0.0, 1.5]\ncomb_offset = 1\n",
    ))
    .unwrap_err();
    assert!(
        e.contains("ue.comb_offset") && e.contains("waveform"),
        "{e}"
    );
    let e = load(&with_ues("")).unwrap_err();
    assert!(e.contains("ue"), "{e}");
    let nine: String = (0..9)
        .map(|k| format!("[[ue]]\nposition_m = [55.0, {k}.0, 1.5]\nslot_offset = {k}\n"))
        .collect();
    let e = load(&with_ues(&nine)).unwrap_err();
    assert!(e.contains("9 UEs") && e.contains("1 to 8"), "{e}");
}

#[test]
fn the_design_screens_every_pair() {
    let s = load(&with_ues(THREE)).unwrap();
    let r = isac_scenario::design::design(&s, 60.0);
    let m = r.multistatic.expect("three UEs have multistatic screens");
    assert_eq!(m.ues.len(), 3);
    assert_eq!(m.targets.len(), 3);
    for t in &m.targets {
        assert!(t.seen_fraction >= t.seen_twice_fraction);
        // Seen by some pair at least as often as by pair 1 alone.
        let p1 = m.ues[0]
            .notch_fraction
            .iter()
            .find(|n| n.name == t.name)
            .unwrap();
        assert!(t.seen_fraction >= 1.0 - p1.fraction - 1e-12, "{}", t.name);
    }
    for tp in &m.target_pairs {
        let best = tp.resolvable_per_pair.iter().copied().fold(0.0, f64::max);
        assert!(tp.resolvable_by_any_fraction >= best - 1e-12);
    }
    assert!(isac_scenario::design::design(&load(BASE).unwrap(), 60.0)
        .multistatic
        .is_none());
}

#[test]
fn a_staggered_second_resource_is_refused_with_several_ues() {
    let text = with_ues(THREE);
    let e = isac_scenario::Overrides::parse(&["waveform.stagger_offset_s=0.0015"])
        .and_then(|o| Scenario::from_toml_str(&text, "ues.toml", &o))
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("waveform.stagger_offset_s") && e.contains("one UE"),
        "{e}"
    );
}

/// mirror-2uav-multistatic's two UAVs are mirror images about pair 1's
/// baseline plane: the same excess range and range rate in pair 1 at every
/// CPI, while pairs 2 and 3 see them metres and m/s apart; the design screen
/// says the same (resolvable in pair 1 never, in pairs 2 and 3 always).
#[test]
fn mirror_uavs_share_pair_1s_cell_and_no_other_pairs() {
    let (s, _) = isac_scenario::catalog::load("mirror-2uav-multistatic", &Overrides::default())
        .expect("embedded scene loads");
    assert_eq!(s.pair_count(), 3);
    let pairs: Vec<_> = (0..3)
        .map(|k| s.pair(k).expect("a pair per UE").geometry())
        .collect();
    let (mut closest_range_m, mut closest_rate_mps) = (f64::INFINITY, f64::INFINITY);
    for cpi in 0..s.cpi_count {
        let truth = s.truth_at_cpi(cpi);
        let [n, so] = truth.as_slice() else {
            panic!("two targets live at CPI {cpi}: {truth:?}");
        };
        let g = &pairs[0];
        let d_range = g.excess_range_m(n.position_m) - g.excess_range_m(so.position_m);
        let d_rate = g.range_rate_mps(n.position_m, n.velocity_mps)
            - g.range_rate_mps(so.position_m, so.velocity_mps);
        assert!(
            d_range.abs() < 1e-9 && d_rate.abs() < 1e-12,
            "cpi {cpi}: {d_range} m, {d_rate} m/s"
        );
        for g in &pairs[1..] {
            let d_range = g.excess_range_m(n.position_m) - g.excess_range_m(so.position_m);
            let d_rate = g.range_rate_mps(n.position_m, n.velocity_mps)
                - g.range_rate_mps(so.position_m, so.velocity_mps);
            closest_range_m = closest_range_m.min(d_range.abs());
            closest_rate_mps = closest_rate_mps.min(d_rate.abs());
        }
    }
    // At their closest (the start, 16 m apart across pair 1's plane) pairs
    // 2 and 3 still read them several range cells (c / B = 8 m) apart.
    assert!(closest_range_m > 8.0, "{closest_range_m} m");
    assert!(closest_rate_mps > 0.5, "{closest_rate_mps} m/s");
    let screen = isac_scenario::design_pairs::screen(&s).expect("a several-UE screen");
    let resolvable = &screen.target_pairs[0].resolvable_per_pair;
    assert_eq!(resolvable, &[0.0, 1.0, 1.0]);
}

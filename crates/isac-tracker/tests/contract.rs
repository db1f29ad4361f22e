//! Contract tests over the push API: the same synthetic 3-UAV detections
//! (drawn from the measurement model on the paper's geometry) through GNN,
//! PDA and JPDA; one identifier over a single-target transit; the range bias
//! reaching the estimator; the 2-D arm; coast-bridging; identifiers.

use isac_scenario::{AssociationKind, TrackerConfig, TrackerMode};
use isac_tracker::synth::{
    generate, paper_three_uav, single_target, SynthConfig, SynthRun, SynthTarget,
};
use isac_tracker::{Tracker, TrackerError};
use isac_types::{AltitudeSource, TrackRecord, TrackStatus, Vec3};
use std::collections::{BTreeMap, BTreeSet};

fn run(cfg: &TrackerConfig, data: &SynthRun) -> Vec<Vec<TrackRecord>> {
    data.run_tracker(cfg)
        .expect("valid config, monotonic times")
}

fn horizontal(r: &TrackRecord, p: Vec3) -> f64 {
    (r.state[0] - p.x).hypot(r.state[1] - p.y)
}

/// Fraction of CPIs (from `warmup` on, target present) with a confirmed
/// track within `radius_m` horizontally, and the confirmed identifiers that
/// were the nearest such track at some CPI.
fn served(
    data: &SynthRun,
    out: &[Vec<TrackRecord>],
    target: usize,
    warmup: usize,
    radius_m: f64,
) -> (f64, BTreeSet<u64>) {
    let (mut hit, mut total) = (0, 0);
    let mut ids = BTreeSet::new();
    for (k, recs) in out.iter().enumerate().skip(warmup) {
        let Some((p, _)) = data.truth[k][target] else {
            continue;
        };
        total += 1;
        let best = recs
            .iter()
            .filter(|r| r.status == TrackStatus::Confirmed)
            .map(|r| (horizontal(r, p), r.id))
            .filter(|(d, _)| *d < radius_m)
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((_, id)) = best {
            hit += 1;
            ids.insert(id);
        }
    }
    (hit as f64 / total.max(1) as f64, ids)
}

/// Clutter density of the synthetic false alarms: rate / volume of the
/// clutter box (150 m x 16 m/s x 120 deg x 70 deg).
fn clutter_density(false_alarms_per_cpi: f64) -> f64 {
    false_alarms_per_cpi / (150.0 * 16.0 * 120f64.to_radians() * 70f64.to_radians())
}

/// Per CPI, a one-to-one greedy (nearest first) assignment of confirmed
/// tracks to targets within `radius_m`; per target the served fraction and
/// the identifiers it was served by.
fn served_one_to_one(
    data: &SynthRun,
    out: &[Vec<TrackRecord>],
    warmup: usize,
    radius_m: f64,
) -> Vec<(f64, BTreeSet<u64>)> {
    let nt = data.truth[0].len();
    let mut hit = vec![0usize; nt];
    let mut total = vec![0usize; nt];
    let mut ids = vec![BTreeSet::new(); nt];
    for (k, recs) in out.iter().enumerate().skip(warmup) {
        let mut pairs = Vec::new();
        for (i, st) in data.truth[k].iter().enumerate() {
            let Some((p, _)) = st else { continue };
            total[i] += 1;
            for r in recs.iter().filter(|r| r.status == TrackStatus::Confirmed) {
                let d = horizontal(r, *p);
                if d < radius_m {
                    pairs.push((d, i, r.id));
                }
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (mut tgt_done, mut used) = (BTreeSet::new(), BTreeSet::new());
        for (_, i, id) in pairs {
            if !tgt_done.contains(&i) && !used.contains(&id) {
                tgt_done.insert(i);
                used.insert(id);
                hit[i] += 1;
                ids[i].insert(id);
            }
        }
    }
    (0..nt)
        .map(|i| (hit[i] as f64 / total[i].max(1) as f64, ids[i].clone()))
        .collect()
}

#[test]
fn three_uav_contract_gnn_pda_jpda() {
    // At the paper's sigmas UAV-B lies inside 2 x gate of UAV-A for most of
    // the transit (the paper's contention), so birth inhibition keeps it
    // unserved by design. The contract is run with a detector twice as
    // precise, where the three are resolvable, and the filter told so.
    let mut sc = SynthConfig::paper(0.9, 2.0, 42);
    sc.sigmas.range_m /= 2.0;
    sc.sigmas.range_rate_mps /= 2.0;
    sc.sigmas.azimuth_rad /= 2.0;
    sc.sigmas.elevation_rad /= 2.0;
    let data = generate(&sc, &paper_three_uav());
    for kind in [
        AssociationKind::Gnn,
        AssociationKind::Pda,
        AssociationKind::Jpda,
    ] {
        let cfg = TrackerConfig {
            association: match kind {
                // The default preset's JPDA (its fallback), as before the groups.
                AssociationKind::Jpda => TrackerConfig::default().association,
                k => isac_tracker::AssociationConfig::of_kind(k),
            },
            sigma_range_m: 3.0,
            sigma_range_rate_mps: 0.445,
            sigma_azimuth_deg: 3.1,
            sigma_elevation_deg: 4.65,
            clutter_density: clutter_density(2.0),
            // UAV-C (low, weak) sits inside 2 x gate of UAV-A even at these
            // sigmas; inhibit births only inside the gate itself.
            birth_inhibition_gates: 1.0,
            elevation_birth_escape: true,
            incumbent_priority: false,
            ..TrackerConfig::baseline()
        };
        let out = run(&cfg, &data);
        let names: Vec<String> = paper_three_uav().iter().map(|t| t.name.clone()).collect();
        for (i, (frac, ids)) in served_one_to_one(&data, &out, 8, 25.0)
            .into_iter()
            .enumerate()
        {
            println!("{kind:?} {}: served {frac:.2} by ids {ids:?}", names[i]);
            assert!(
                frac > 0.6,
                "{kind:?} {}: only {frac:.2} of CPIs with its own confirmed track",
                names[i]
            );
        }
    }
}

#[test]
fn single_target_transit_holds_one_identifier() {
    // Realistic noise (the filter's sigmas), P_D 0.9, 3 false alarms per CPI.
    // The filter is told the synthetic detector's clutter density.
    let cfg = TrackerConfig {
        clutter_density: clutter_density(3.0),
        ..TrackerConfig::baseline()
    };
    let mut ok = 0;
    let seeds = 1u64..=10;
    for seed in seeds.clone() {
        let data = generate(&SynthConfig::paper(0.9, 3.0, seed), &single_target());
        let out = run(&cfg, &data);
        let (frac, ids) = served(&data, &out, 0, 8, 25.0);
        println!("seed {seed}: served {frac:.2} identifiers {ids:?}");
        assert!(frac > 0.8, "seed {seed}: target served only {frac:.2}");
        ok += usize::from(ids.len() == 1);
    }
    // "One identifier for the whole transit on most seeds" (issue 5).
    assert!(ok >= 8, "only {ok} of 10 seeds held one identifier");
}

#[test]
fn range_bias_correction_reaches_the_estimator() {
    // The synthetic detector under-reads excess range by 7.5 m, as the paper's chain.
    let mut sc = SynthConfig::paper(1.0, 0.0, 9);
    sc.range_under_read_m = 7.5;
    let data = generate(&sc, &single_target());
    let geometry = data.reports[0].geometry;
    let mean_range_error = |bias: f64| {
        let cfg = TrackerConfig {
            range_bias_m: bias,
            ..TrackerConfig::baseline()
        };
        let out = run(&cfg, &data);
        let mut errs = Vec::new();
        for (k, recs) in out.iter().enumerate().skip(10) {
            let (Some((p, _)), Some(r)) = (data.truth[k][0], recs.first()) else {
                continue;
            };
            let est = Vec3::new(r.state[0], r.state[1], r.state[2]);
            errs.push(geometry.total_range_m(est) - geometry.total_range_m(p));
        }
        errs.iter().sum::<f64>() / errs.len() as f64
    };
    let uncorrected = mean_range_error(0.0);
    let corrected = mean_range_error(7.5);
    println!("mean total-range error: uncorrected {uncorrected:.2} m, corrected {corrected:.2} m");
    // The correction moves the estimate by the configured 7.5 m ...
    assert!(
        (corrected - uncorrected - 7.5).abs() < 1.0,
        "shift {}",
        corrected - uncorrected
    );
    // ... and removes most of the under-read (a few metres of EKF bias remain).
    assert!(corrected.abs() < uncorrected.abs() && corrected.abs() < 4.0);
}

#[test]
fn two_d_mode_publishes_the_height_prior() {
    let data = generate(&SynthConfig::paper(1.0, 0.0, 3), &single_target());
    let cfg = TrackerConfig {
        mode: TrackerMode::TwoD,
        ..TrackerConfig::baseline()
    };
    let out = run(&cfg, &data);
    let last = out.last().unwrap();
    assert!(!last.is_empty());
    for r in last {
        assert_eq!(r.state[2], 55.0);
        assert_eq!(r.state[5], 0.0);
        assert_eq!(r.altitude_source, AltitudeSource::Prior);
        assert_eq!(r.covariance[2][2], 0.0);
    }
    let (frac, ids) = served(&data, &out, 0, 8, 20.0);
    assert!(
        frac > 0.9 && ids.len() == 1,
        "2-D served {frac} ids {ids:?}"
    );
}

#[test]
fn altitude_is_withheld_for_a_low_elevation_target() {
    // UAV-C at 30 m (true elevation about 8 deg < 2 x 9.3 deg) vs UAV-A at 55 m.
    let low = SynthTarget::transit(
        "low",
        Vec3::new(60.0, -50.0, 30.0),
        Vec3::new(60.0, 55.0, 30.0),
        2.5,
        25.0,
    );
    let high = single_target().remove(0);
    let share = |tg: SynthTarget| {
        let data = generate(&SynthConfig::paper(1.0, 0.0, 4), &[tg]);
        let out = run(&TrackerConfig::baseline(), &data);
        let recs: Vec<&TrackRecord> = out
            .iter()
            .flatten()
            .filter(|r| r.status == TrackStatus::Confirmed)
            .collect();
        recs.iter()
            .filter(|r| r.altitude_source == AltitudeSource::Withheld)
            .count() as f64
            / recs.len() as f64
    };
    let (w_low, w_high) = (share(low), share(high));
    println!("withheld share: low {w_low:.2}, high {w_high:.2}");
    assert!(w_low > 0.5 && w_high < 0.35);
    let off = TrackerConfig {
        altitude_gate: false,
        ..TrackerConfig::baseline()
    };
    let data = generate(&SynthConfig::paper(1.0, 0.0, 4), &single_target());
    assert!(run(&off, &data)
        .iter()
        .flatten()
        .all(|r| r.altitude_source == AltitudeSource::Measured));
}

#[test]
fn coast_bridging_republishes_without_touching_the_filter() {
    let mut data = generate(&SynthConfig::paper(1.0, 0.0, 5), &single_target());
    // Blank CPIs 20..30 (6.4 s): longer than 5 misses, shorter than the 8 s horizon.
    for r in &mut data.reports[20..30] {
        r.detections.clear();
    }
    let cfg = TrackerConfig::baseline();
    let mut plain = Tracker::new(&cfg).unwrap();
    let mut bridged = Tracker::new(&cfg).unwrap();
    let mut ids = BTreeSet::new();
    for (k, (t, r)) in data.times_s.iter().zip(&data.reports).enumerate() {
        let a = plain.step(*t, r).unwrap();
        bridged.step(*t, r).unwrap();
        if k > 0 {
            // A report earlier than a bridging pass is rejected.
            let pass = bridged.step_time(*t + 0.3).unwrap();
            assert!(pass.iter().all(|x| x.coasted));
            assert!(bridged.step(*t, r).is_err());
        }
        if k == 25 {
            let c = plain.step_time(*t + 0.32).unwrap();
            assert!(!c.is_empty() && c.iter().all(|x| x.coasted));
        }
        for x in a.iter().filter(|x| x.status == TrackStatus::Confirmed) {
            ids.insert(x.id);
        }
    }
    assert_eq!(ids.len(), 1, "bridged gap kept one identifier: {ids:?}");
}

#[test]
fn step_time_reads_but_never_advances_the_filter() {
    let data = generate(&SynthConfig::paper(1.0, 0.0, 6), &single_target());
    let cfg = TrackerConfig::baseline();
    let mut a = Tracker::new(&cfg).unwrap();
    let mut b = Tracker::new(&cfg).unwrap();
    let mut last_bridge = Vec::new();
    for (t, r) in data.times_s.iter().zip(&data.reports) {
        let ra = a.step(*t, r).unwrap();
        let rb = b.step(*t, r).unwrap();
        assert_eq!(ra, rb);
        // Republish twice in the gap; b's next step must match a's exactly.
        b.step_time(*t + 0.2).unwrap();
        last_bridge = b.step_time(*t + 0.5).unwrap();
        a.step_time(*t + 0.5).unwrap();
    }
    assert!(!last_bridge.is_empty());
    assert!(last_bridge
        .iter()
        .all(|r| r.coasted && r.status == TrackStatus::Confirmed));
}

#[test]
fn identifiers_are_monotonic_and_never_recycled() {
    let data = generate(&SynthConfig::paper(0.8, 4.0, 8), &paper_three_uav());
    let out = run(&TrackerConfig::baseline(), &data);
    let mut first_seen: BTreeMap<u64, usize> = BTreeMap::new();
    let mut last_seen: BTreeMap<u64, usize> = BTreeMap::new();
    for (k, recs) in out.iter().enumerate() {
        for r in recs {
            first_seen.entry(r.id).or_insert(k);
            last_seen.insert(r.id, k);
        }
    }
    // An identifier's lifetime is one contiguous interval, and identifiers
    // appear in increasing order of birth.
    for (id, &k0) in &first_seen {
        let k1 = last_seen[id];
        assert!(
            (k0..=k1).all(|k| out[k].iter().any(|r| r.id == *id)),
            "id {id} reappeared"
        );
    }
    let mut by_birth: Vec<(usize, u64)> = first_seen.iter().map(|(id, k)| (*k, *id)).collect();
    by_birth.sort();
    assert!(by_birth
        .windows(2)
        .all(|w| w[0].0 < w[1].0 || w[0].1 < w[1].1 || w[0].0 == w[1].0));
    assert!(by_birth
        .windows(2)
        .all(|w| w[0].0 == w[1].0 || w[0].1 < w[1].1));
}

#[test]
fn bad_input_is_an_error_naming_the_field() {
    let bad = TrackerConfig {
        gate: -1.0,
        ..TrackerConfig::baseline()
    };
    let e = Tracker::new(&bad).err().unwrap();
    assert!(e.to_string().contains("tracker.gate"), "{e}");
    // An associator that does not exist is refused by the file format.
    let pmbm = serde_json::from_str::<AssociationKind>("\"pmbm\"").unwrap_err();
    assert!(
        pmbm.to_string().contains("unknown variant `pmbm`"),
        "{pmbm}"
    );
    let data = generate(&SynthConfig::paper(1.0, 0.0, 1), &single_target());
    let mut t = Tracker::new(&TrackerConfig::baseline()).unwrap();
    t.step(5.0, &data.reports[0]).unwrap();
    assert!(matches!(
        t.step(4.0, &data.reports[1]),
        Err(TrackerError::TimeWentBackwards { .. })
    ));
    assert!(matches!(
        t.step(f64::NAN, &data.reports[1]),
        Err(TrackerError::NonFiniteTime { .. })
    ));
    // Non-finite detections are dropped and counted, not fatal.
    let mut r = data.reports[2].clone();
    r.detections[0].azimuth_deg = f64::NAN;
    t.step(6.0, &r).unwrap();
    assert_eq!(t.stats().detections_dropped, 1);
}

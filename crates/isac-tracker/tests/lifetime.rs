//! Track lifetime with a per-track expected detection probability
//! (`tracker.confirmer.expected_pd`): a target whose truth ends leaves no
//! confirmed track 3 CPIs later, while a target inside the zero-Doppler
//! notch, which the detector cannot see, keeps its track.

use isac_tracker::synth::{generate, paper_geometry, paper_three_uav, SynthConfig, SynthRun};
use isac_tracker::{ConfirmerConfig, ExpectedPd, TrackerConfig};
use isac_types::{MeasurementSigmas, TrackRecord, TrackStatus};
use std::collections::BTreeSet;

const NOTCH_MPS: f64 = 0.42;
/// UAV-B's truth ends here, at its CPI 39 (UAV-B's transit would last 34 s).
const B_END_S: f64 = 25.0;

/// UAV-A (full transit, through the notch) and UAV-B (ending at
/// [`B_END_S`]), P_D 0.9, no clutter, an emulator-like precise detector
/// (0.5 m, 0.03 m/s, 0.5 deg, as `tests/notch.rs`), detections in the notch
/// blanked.
fn scene(seed: u64) -> SynthRun {
    let mut targets: Vec<_> = paper_three_uav().into_iter().take(2).collect();
    targets[1].end_s = B_END_S;
    precise_run(&targets, seed)
}

/// `targets` seen at P_D 0.9 without clutter by the precise detector, the
/// reports carrying its characterization (which the sensor noise model
/// floors at), detections in the notch blanked.
fn precise_run(targets: &[isac_tracker::synth::SynthTarget], seed: u64) -> SynthRun {
    let mut sc = SynthConfig::paper(0.9, 0.0, seed);
    sc.sigmas.range_m = 0.5;
    sc.sigmas.range_rate_mps = 0.03;
    sc.sigmas.azimuth_rad = 0.5f64.to_radians();
    sc.sigmas.elevation_rad = 0.5f64.to_radians();
    let mut data = generate(&sc, targets);
    for rep in data.reports.iter_mut() {
        rep.operating.sigmas = MeasurementSigmas {
            range_m: 0.5,
            range_rate_mps: 0.03,
            azimuth_deg: 0.5,
            elevation_deg: 0.5,
        };
    }
    data.blank_notch(NOTCH_MPS);
    data
}

/// The default preset with the expected-Pd rule `mode`, withholding
/// confirmed tracks below existence 0.6.
fn config(mode: ExpectedPd) -> TrackerConfig {
    let mut cfg = TrackerConfig::default();
    let ConfirmerConfig::Existence(e) = &mut cfg.confirmer else {
        panic!("the default preset is existence-based");
    };
    e.expected_pd = mode;
    e.publish_existence = 0.6;
    cfg.validate().expect("valid");
    cfg
}

/// Confirmed identifiers nearest to target `k` within 20 m while present.
fn identifiers(data: &SynthRun, out: &[Vec<TrackRecord>], k: usize) -> BTreeSet<u64> {
    data.confirmed_ids_near(out, k, 20.0, 0)
}

fn last_present(data: &SynthRun, k: usize) -> usize {
    (0..data.truth.len())
        .filter(|&c| data.truth[c][k].is_some())
        .max()
        .expect("present")
}

/// CPIs where target `k`'s true range rate is inside the notch.
fn blanked(data: &SynthRun, k: usize) -> Vec<usize> {
    let g = paper_geometry();
    (0..data.times_s.len())
        .filter(|&c| {
            data.truth[c][k].is_some_and(|(p, v)| g.range_rate_mps(p, v).abs() < NOTCH_MPS)
        })
        .collect()
}

fn published(out: &[Vec<TrackRecord>], cpi: usize, ids: &BTreeSet<u64>) -> bool {
    out[cpi]
        .iter()
        .any(|r| r.status == TrackStatus::Confirmed && ids.contains(&r.id))
}

#[test]
fn an_ended_target_leaves_no_confirmed_track_while_a_notched_one_keeps_its_own() {
    for seed in 1..=5 {
        let data = scene(seed);
        let end = last_present(&data, 1);
        let notch = blanked(&data, 0);
        assert!(notch.len() >= 10, "seed {seed}: UAV-A's notch {notch:?}");

        // Without the rule the ended target's track is still published 3
        // CPIs after its truth ends (the coast-bridging horizon holds it):
        // the test bites.
        let off = data.run_tracker(&config(ExpectedPd::Off)).expect("runs");
        let b_off = identifiers(&data, &off, 1);
        assert!(
            published(&off, end + 3, &b_off),
            "seed {seed}: expected_pd off withholds UAV-B's track already"
        );

        for mode in [ExpectedPd::Learned, ExpectedPd::Curve] {
            let out = data.run_tracker(&config(mode)).expect("runs");
            let b = identifiers(&data, &out, 1);
            assert!(!b.is_empty(), "seed {seed} {mode:?}: UAV-B never tracked");
            for cpi in end + 3..out.len() {
                assert!(
                    !published(&out, cpi, &b),
                    "seed {seed} {mode:?}: UAV-B's track {b:?} confirmed at CPI {cpi}, {} after its truth ended",
                    cpi - end
                );
            }
            // UAV-A keeps one track through the notch, published at every
            // notch CPI but the last (where its coasted prediction may
            // already leave the notch before the target does) and again
            // after it.
            let a = identifiers(&data, &out, 0);
            assert_eq!(a.len(), 1, "seed {seed} {mode:?}: UAV-A ids {a:?}");
            for &cpi in &notch[..notch.len() - 1] {
                assert!(
                    published(&out, cpi, &a),
                    "seed {seed} {mode:?}: UAV-A's track {a:?} not published at CPI {cpi}, inside the notch"
                );
            }
            let after = notch[notch.len() - 1] + 1;
            assert!(
                (after..out.len()).any(|c| published(&out, c, &a)),
                "seed {seed} {mode:?}: UAV-A's track {a:?} not published after the notch"
            );
        }
        // Without the rule the constant P_D decays UAV-A's existence at the
        // end of the notch (its coasted range-rate sigma grows) and it is
        // withheld there: what the expected P_D removes.
        let a_off = identifiers(&data, &off, 0);
        assert!(
            notch[..notch.len() - 1]
                .iter()
                .any(|&c| !published(&off, c, &a_off)),
            "seed {seed}: expected_pd off publishes UAV-A through the notch"
        );
    }
}

#[test]
fn the_tracker_curve_is_the_shipped_characterization() {
    assert_eq!(
        isac_tracker::paper_pd_curve(),
        isac_eval::detector::characterization::default_pd_curve()
    );
}

#[test]
fn settings_are_validated() {
    let with = |f: &dyn Fn(&mut isac_tracker::ExistenceSettings)| {
        let mut cfg = TrackerConfig::default();
        let ConfirmerConfig::Existence(e) = &mut cfg.confirmer else {
            panic!("existence");
        };
        f(e);
        cfg.validate().map_err(|e| e.to_string())
    };
    assert!(with(&|_| {}).is_ok());
    for w in [0.0, -0.1, 1.5, f64::NAN] {
        let err = with(&|e| e.expected_pd_weight = w).unwrap_err();
        assert!(err.contains("confirmer.expected_pd_weight"), "{err}");
    }
    // The default preset's rate is learned; the key needs one.
    let err = with(&|e| {
        e.expected_pd = ExpectedPd::Off;
        e.delete_after_expected_misses = 3;
    })
    .unwrap_err();
    assert!(
        err.contains("confirmer.delete_after_expected_misses"),
        "{err}"
    );
    assert!(err.contains("expected_pd"), "{err}");
    assert!(with(&|e| {
        e.expected_pd = ExpectedPd::Learned;
        e.delete_after_expected_misses = 3;
    })
    .is_ok());
    let err = with(&|e| {
        e.expected_pd = ExpectedPd::Curve;
        e.delete_after_expected_misses = isac_tracker::config::MAX_EXPECTED_MISSES + 1;
    })
    .unwrap_err();
    assert!(err.contains("at most"), "{err}");
}

/// UAV-A alone, its truth ending at 20 s, inside its notch (range rate ~0).
fn ends_in_the_notch(seed: u64) -> SynthRun {
    let mut targets: Vec<_> = paper_three_uav().into_iter().take(1).collect();
    targets[0].end_s = 20.0;
    precise_run(&targets, seed)
}

#[test]
fn a_blind_miss_keeps_the_existence_only_inside_the_blind_coast_cap() {
    // With a notch margin of 3 sigmas the coasted track's growing
    // range-rate sigma keeps it "blind" long after its target ended inside
    // the notch; the expected-P_D rule holds its existence only for
    // `blind_coast_max_s` after the last hit, as the deleter excuses the
    // blind misses only there.
    for seed in 1..=3 {
        let data = ends_in_the_notch(seed);
        let last_hit = (0..data.reports.len())
            .filter(|&c| !data.reports[c].detections.is_empty())
            .max()
            .expect("detected");
        let mut cfg = config(ExpectedPd::Learned);
        cfg.notch_margin_sigmas = 3.0;
        let cap_cpis = (cfg.blind_coast_max_s / 0.64).ceil() as usize;
        let after = last_hit + cap_cpis + 3;
        assert!(after < data.reports.len(), "seed {seed}: run too short");
        let out = data.run_tracker(&cfg).expect("runs");
        let a = identifiers(&data, &out, 0);
        assert_eq!(a.len(), 1, "seed {seed}: UAV-A ids {a:?}");
        for cpi in after..out.len() {
            assert!(
                !published(&out, cpi, &a),
                "seed {seed}: UAV-A's track {a:?} published at CPI {cpi}, {} after its last hit",
                cpi - last_hit
            );
        }
        // Without the cap (a blind coast as long as the run) it is: the test
        // bites.
        let mut uncapped = cfg.clone();
        uncapped.blind_coast_max_s = 1000.0;
        let out = data.run_tracker(&uncapped).expect("runs");
        assert!(
            published(&out, after, &a),
            "seed {seed}: the uncapped blind coast withholds the track already"
        );
    }
}

#[test]
fn one_empty_report_does_not_withhold_a_steadily_detected_track() {
    // A target detected at every CPI learns a rate near 1; the detector's
    // whole-CPI dropouts (the characterization's highest P_D is 0.951) cap
    // the rate a miss is judged with, so one empty report (a dropout)
    // leaves the track published.
    let ceiling = isac_tracker::pd_ceiling(&isac_tracker::paper_pd_curve());
    assert!((ceiling - 0.950_980_392_156_862_7).abs() < 1e-12);
    for seed in 1..=3 {
        let targets: Vec<_> = paper_three_uav().into_iter().skip(1).take(1).collect();
        let mut sc = SynthConfig::paper(1.0, 0.0, seed);
        sc.sigmas.range_m = 0.5;
        sc.sigmas.range_rate_mps = 0.03;
        let mut data = generate(&sc, &targets);
        let dropout = 42;
        data.reports[dropout].detections.clear();
        data.origin[dropout].clear();
        let out = data
            .run_tracker(&config(ExpectedPd::Learned))
            .expect("runs");
        let b = identifiers(&data, &out, 0);
        assert_eq!(b.len(), 1, "seed {seed}: UAV-B ids {b:?}");
        assert!(
            published(&out, dropout, &b),
            "seed {seed}: UAV-B's track {b:?} withheld at the dropout"
        );
    }
}

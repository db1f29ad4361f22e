//! Doppler-blind-zone-aware detection model (`tracker.notch_aware`): a
//! synthetic UAV-A transit whose detections are blanked by a zero-Doppler
//! notch (|measured range rate| < 0.42 m/s), as the PHY does, so the target
//! disappears for about 13 CPIs around closest approach.

use isac_scenario::TrackerConfig;
use isac_tracker::synth::{generate, paper_geometry, single_target, SynthConfig, SynthRun};
use isac_tracker::{
    Bistatic3d, BistaticModel, ConstantVelocity, DistanceHypothesiser, DopplerNotch,
    ExtendedKalmanUpdater, GaussianState, Hypothesiser, Matrix, MeasurementModel, Observations,
    Track, Vector,
};
use isac_types::{TrackRecord, TrackStatus};
use std::collections::BTreeSet;
use std::sync::Arc;

const NOTCH_MPS: f64 = 0.42;

/// Synthetic transit with an emulator-like precise detector (0.5 m,
/// 0.03 m/s, 0.5 deg), P_D 0.9, `false_alarms` per CPI, then the notch.
fn notched_transit(seed: u64, false_alarms: f64) -> SynthRun {
    let mut sc = SynthConfig::paper(0.9, false_alarms, seed);
    sc.sigmas.range_m = 0.5;
    sc.sigmas.range_rate_mps = 0.03;
    sc.sigmas.azimuth_rad = 0.5f64.to_radians();
    sc.sigmas.elevation_rad = 0.5f64.to_radians();
    let mut data = generate(&sc, &single_target());
    data.blank_notch(NOTCH_MPS);
    data
}

fn run(cfg: &TrackerConfig, data: &SynthRun) -> Vec<Vec<TrackRecord>> {
    data.run_tracker(cfg)
        .expect("valid config, monotonic times")
}

/// CPIs where the target's true range rate is inside the notch.
fn blanked(data: &SynthRun) -> Vec<usize> {
    let g = paper_geometry();
    (0..data.times_s.len())
        .filter(|&k| {
            data.truth[k][0].is_some_and(|(p, v)| g.range_rate_mps(p, v).abs() < NOTCH_MPS)
        })
        .collect()
}

/// Confirmed identifiers nearest to the target within 25 m (after CPI 8).
fn identifiers(data: &SynthRun, out: &[Vec<TrackRecord>]) -> BTreeSet<u64> {
    data.confirmed_ids_near(out, 0, 25.0, 8)
}

#[test]
fn transit_through_the_notch_keeps_one_identifier() {
    let aware = TrackerConfig::baseline();
    assert!(aware.notch_aware);
    let paper = TrackerConfig {
        notch_aware: false,
        ..TrackerConfig::baseline()
    };
    let (mut one_aware, mut one_paper) = (0, 0);
    // No false alarms: the notch is the only cause of misses beyond P_D.
    for seed in 1u64..=10 {
        let data = notched_transit(seed, 0.0);
        let gap = blanked(&data);
        assert!(
            gap.len() >= 12,
            "seed {seed}: notch spans {} CPIs",
            gap.len()
        );
        // Only the edges can leak a detection (measured rate noise 0.03 m/s).
        let leaked: usize = gap
            .iter()
            .map(|k| data.origin[*k].iter().filter(|o| o.is_some()).count())
            .sum();
        assert!(
            leaked <= 2,
            "seed {seed}: {leaked} target detections in the notch"
        );
        let out = run(&aware, &data);
        let ids = identifiers(&data, &out);
        let ids_paper = identifiers(&data, &run(&paper, &data));
        println!(
            "seed {seed}: notch CPIs {}..={}, ids aware {ids:?}, paper {ids_paper:?}",
            gap[0],
            gap[gap.len() - 1]
        );
        one_aware += usize::from(ids.len() == 1);
        one_paper += usize::from(ids_paper.len() == 1);
        if ids.len() == 1 {
            // The one track is published through the whole blind zone,
            // stays on the target, and is flagged coasted there except where
            // an edge leak (measured rate noise) gave it a hit.
            let id = *ids.first().expect("one id");
            let mut coasted = 0;
            for &k in &gap {
                let r = out[k]
                    .iter()
                    .find(|r| r.id == id)
                    .unwrap_or_else(|| panic!("seed {seed}: track {id} missing at CPI {k}"));
                coasted += usize::from(r.coasted);
                let (p, _) = data.truth[k][0].expect("present");
                let d = (r.state[0] - p.x).hypot(r.state[1] - p.y);
                assert!(d < 10.0, "seed {seed}: CPI {k} coasted {d:.1} m off");
            }
            assert!(
                coasted + leaked >= gap.len(),
                "seed {seed}: coasted on {coasted} of {} blind CPIs",
                gap.len()
            );
        }
    }
    println!("one identifier: notch-aware {one_aware}/10, paper {one_paper}/10");
    assert!(
        one_aware >= 9,
        "notch-aware held one identifier on {one_aware}/10"
    );
    // The paper's rule survives only when an edge leak lands inside the
    // 13-CPI gap (4 of 10 seeds here; 0 of 10 on the emulated chain).
    assert!(
        one_paper <= 5,
        "paper behaviour held one identifier on {one_paper}/10"
    );
}

#[test]
fn blind_coast_is_capped() {
    // A cap shorter than the notch ends the track inside it.
    let capped = TrackerConfig {
        blind_coast_max_s: 3.0,
        ..TrackerConfig::baseline()
    };
    let data = notched_transit(1, 1.0);
    let gap = blanked(&data);
    let out = run(&capped, &data);
    let ids = identifiers(&data, &out);
    assert!(
        ids.len() >= 2,
        "a 3 s cap kept {ids:?} through an 8 s notch"
    );
    let last = out[gap[gap.len() - 1]]
        .iter()
        .filter(|r| r.status == TrackStatus::Confirmed)
        .count();
    assert_eq!(last, 0, "a confirmed track outlived the 3 s cap");
}

fn hypothesiser(notch: Option<DopplerNotch>) -> DistanceHypothesiser<6, 4> {
    DistanceHypothesiser {
        predictor: Arc::new(ConstantVelocity {
            sigma_accel_mps2: 0.5,
        }),
        updater: Arc::new(ExtendedKalmanUpdater::plain(true)),
        gate: 20.0,
        pd: 0.8,
        clutter_density: 1e-4,
        gate_probability: 0.9995,
        fingerprint_sigma_db: None,
        notch,
        survival_probability: None,
        expected_pd: None,
    }
}

#[test]
fn missed_weight_uses_the_blanking_probability() {
    let model = Bistatic3d::new(paper_geometry(), &TrackerConfig::baseline());
    let notch = DopplerNotch {
        halfwidth_mps: NOTCH_MPS,
        margin_sigmas: 0.0,
    };
    let cov = Matrix::<6, 6>::identity() * 0.01;
    // Closest approach: velocity along +y, perpendicular to u_G + u_U, so the
    // range rate is exactly 0. Thirty metres earlier it is about -1.4 m/s.
    let at = |y: f64| {
        let x = Vector::<6>::from_column_slice(&[27.0, y, 55.0, 0.0, 2.0, 0.0]);
        Track::born(1, GaussianState::new(x, cov, 0.0), 20.0, 0.0)
    };
    // Predicted range rate and its state-only sigma, sqrt(h_v P h_v^T).
    let rate = |y: f64| {
        let x = Vector::<6>::from_column_slice(&[27.0, y, 55.0, 0.0, 2.0, 0.0]);
        let h = model.jacobian(&x).row(1).into_owned();
        (
            model.function(&x)[1],
            (h * cov * h.transpose())[(0, 0)].sqrt(),
        )
    };
    let (lambda, pd, pg) = (1e-4, 0.8, 0.9995);
    let obs = Observations::<4>::default();
    let blind = hypothesiser(Some(notch)).hypothesise(&at(0.0), &model, &obs, 0.0);
    let (v0, s0) = rate(0.0);
    assert!(v0.abs() < 1e-12 && s0 > 0.1 && s0 < 0.2, "{v0} {s0}");
    let p_in = notch.probability_inside(v0, s0);
    assert!(p_in > 0.99, "{p_in}");
    assert!(blind.blind);
    let expected = lambda * (1.0 - pd * pg * (1.0 - p_in));
    assert!((blind.hypotheses[0].weight() - expected).abs() < 1e-15);
    // Thirty metres before closest approach the notch is irrelevant.
    let open = hypothesiser(Some(notch)).hypothesise(&at(-30.0), &model, &obs, 0.0);
    let (v1, s1) = rate(-30.0);
    assert!(
        v1 < -1.2 && notch.probability_inside(v1, s1) < 1e-9,
        "{v1} {s1}"
    );
    assert!(!open.blind);
    assert!((open.hypotheses[0].weight() - lambda * (1.0 - pd * pg)).abs() < 1e-15);
    let off = hypothesiser(None).hypothesise(&at(0.0), &model, &obs, 0.0);
    assert!(!off.blind);
    assert_eq!(off.hypotheses[0].weight(), lambda * (1.0 - pd * pg));
    // A margin of k predicted sigmas widens the blind zone of the deletion excuse.
    let wide = DopplerNotch {
        halfwidth_mps: NOTCH_MPS,
        margin_sigmas: 100.0,
    };
    assert!(
        hypothesiser(Some(wide))
            .hypothesise(&at(-30.0), &model, &obs, 0.0)
            .blind
    );
}

#[test]
fn detection_leaving_the_notch_keeps_its_weight() {
    // A blind track at closest approach and two detections, one at the
    // predicted range rate, one 1 m/s away. With range-rate sigma 0.05 m/s
    // (the emulated detector's precision, not the paper's 0.89) the second
    // says the target is outside the notch: its weight carries
    // P(|v| >= w | z) ~ 1, the first's ~ 0.
    let cfg = TrackerConfig {
        sigma_range_rate_mps: 0.05,
        ..TrackerConfig::baseline()
    };
    let model = Bistatic3d::new(paper_geometry(), &cfg);
    let mut cov = Matrix::<6, 6>::identity() * 0.01;
    for i in 3..6 {
        cov[(i, i)] = 0.04; // sigma_v 0.2 m/s per axis
    }
    let x = Vector::<6>::from_column_slice(&[27.0, 0.0, 55.0, 0.0, 2.0, 0.0]);
    let track = Track::born(1, GaussianState::new(x, cov, 0.0), 20.0, 0.0);
    let z0 = model.function(&x);
    let mut obs = Observations::<4>::default();
    for dv in [0.0, 1.0] {
        let mut z = z0;
        z[1] += dv;
        obs.measurements.push(z);
        obs.snr_db.push(20.0);
        obs.elevation_rad.push(z[3]);
    }
    let notch = DopplerNotch {
        halfwidth_mps: NOTCH_MPS,
        margin_sigmas: 0.0,
    };
    let aware = hypothesiser(Some(notch)).hypothesise(&track, &model, &obs, 0.0);
    let plain = hypothesiser(None).hypothesise(&track, &model, &obs, 0.0);
    assert_eq!(aware.hypotheses.len(), 3);
    let ratio = |k: usize| aware.hypotheses[k].weight() / plain.hypotheses[k].weight();
    println!(
        "weight ratio at dv 0: {:.4}, at dv 1 m/s: {:.4}",
        ratio(1),
        ratio(2)
    );
    assert!(ratio(1) < 0.05, "in-notch detection kept {}", ratio(1));
    assert!(
        ratio(2) > 0.95,
        "out-of-notch detection lost weight: {}",
        ratio(2)
    );
}

#[test]
fn blind_zone_closed_form() {
    let n = DopplerNotch {
        halfwidth_mps: 0.42,
        margin_sigmas: 2.0,
    };
    assert!(n.blind(0.41, 0.0));
    assert!(!n.blind(-0.42, 0.0));
    assert!(n.blind(-0.6, 0.1)); // 0.42 + 2 x 0.1 = 0.62
    assert!(!n.blind(0.63, 0.1));
}

#[test]
fn the_notch_comes_from_the_detectors_report() {
    // issue 9: the tracker kept its own copy of the detector's half-width.
    // A detector that reports no notch (half-width 0) must leave a
    // notch-aware tracker with nothing to model: the paper's behaviour.
    let mut data = notched_transit(3, 0.0);
    for rep in &mut data.reports {
        rep.operating.notch_halfwidth_mps = 0.0;
    }
    let aware = run(&TrackerConfig::baseline(), &data);
    let paper = run(
        &TrackerConfig {
            notch_aware: false,
            ..TrackerConfig::baseline()
        },
        &data,
    );
    assert_eq!(aware, paper);
    // With the detector's real notch reported, the blind-zone model acts.
    let mut real = data.clone();
    for rep in &mut real.reports {
        rep.operating.notch_halfwidth_mps = NOTCH_MPS;
    }
    assert_ne!(run(&TrackerConfig::baseline(), &real), aware);
}

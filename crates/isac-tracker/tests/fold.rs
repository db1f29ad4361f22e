//! Folded range rate (docs/tracker.md, "Folded range rate"): the range-rate
//! residual wrapped into the report's unambiguous interval, fold hypotheses
//! at birth, and the mutual exclusion of siblings.

use isac_tracker::lifecycle::fold_states;
use isac_tracker::synth::{generate, paper_geometry, SynthConfig, SynthTarget};
use isac_tracker::{
    Bistatic3d, BistaticModel, GaussianState, Matrix, MeasurementModel, Tracker, TrackerConfig,
    Vector,
};
use isac_types::{wrap_into_interval, MeasurementSigmas, TrackRecord, TrackStatus, Vec3};
use std::collections::BTreeSet;

/// lambda / T at 3319.68 MHz and 10 ms.
const INTERVAL: f64 = 299_792_458.0 / 3_319.68e6 / 0.01;

fn model(interval: Option<f64>) -> Bistatic3d {
    Bistatic3d::new(paper_geometry(), &TrackerConfig::baseline()).with_range_rate_interval(interval)
}

#[test]
fn range_rate_residual_is_wrapped_into_the_interval() {
    let m = model(Some(9.0));
    let z = Vector::<4>::new(100.0, 3.0, 0.1, 0.2);
    // Predicted 11 m/s: 3 - 11 = -8, one interval up is +1.
    let r = m.residual(&z, &Vector::<4>::new(98.0, 11.0, 0.1, 0.2));
    assert!((r[1] - 1.0).abs() < 1e-12, "{}", r[1]);
    assert!((r[0] - 2.0).abs() < 1e-12);
    // Predicted -14: 3 + 14 = 17, two intervals down is -1.
    let r = m.residual(&z, &Vector::<4>::new(100.0, -14.0, 0.1, 0.2));
    assert!((r[1] + 1.0).abs() < 1e-12, "{}", r[1]);
    // Inside the interval: bit for bit the plain difference.
    let p = Vector::<4>::new(100.0, 3.0 - 0.1 - 0.2, 0.1, 0.2);
    let plain = model(None).residual(&z, &p);
    assert_eq!(m.residual(&z, &p), plain);
    // No interval: never wrapped; the sigma-point difference never folds.
    let far = Vector::<4>::new(100.0, 11.0, 0.1, 0.2);
    assert!((model(None).residual(&z, &far)[1] + 8.0).abs() < 1e-12);
    assert!((m.difference(&z, &far)[1] + 8.0).abs() < 1e-12);
}

#[test]
fn fold_hypotheses_move_only_the_range_rate_by_k_intervals() {
    let m = model(Some(INTERVAL));
    let x = Vector::<6>::from_column_slice(&[27.0, -40.0, 55.0, 0.0, 2.0, 0.0]);
    let birth = GaussianState {
        mean: x,
        covariance: Matrix::<6, 6>::identity(),
        t_s: 0.32,
    };
    let states = fold_states(&m, &birth, 2, INTERVAL);
    assert_eq!(states.len(), 5);
    let z0 = m.function(&x);
    // Order: the reported fold, then -1, +1, -2, +2.
    for (s, k) in states.iter().zip([0.0, -1.0, 1.0, -2.0, 2.0]) {
        let z = m.function(&s.mean);
        assert!(
            (z[1] - (z0[1] + k * INTERVAL)).abs() < 1e-9,
            "k {k}: {}",
            z[1]
        );
        for row in [0, 2, 3] {
            assert_eq!(z[row], z0[row]);
        }
        assert_eq!(s.covariance, birth.covariance);
        assert_eq!(s.t_s, birth.t_s);
        // The measured fold is the same for every hypothesis.
        assert!(
            (wrap_into_interval(z[1], INTERVAL) - wrap_into_interval(z0[1], INTERVAL)).abs() < 1e-9
        );
    }
}

/// UAV-A's line at 12 m/s (range rate folded once or twice), P_D 0.9, an
/// emulator-like precise detector, no clutter; the reported rate folded
/// into `[-I/2, I/2)` as the PHY reports it.
fn fast_run(seed: u64) -> isac_tracker::synth::SynthRun {
    let target = SynthTarget::transit(
        "UAV-F",
        Vec3::new(27.0, -100.0, 55.0),
        Vec3::new(27.0, 100.0, 55.0),
        12.0,
        26.0,
    );
    let mut sc = SynthConfig::paper(0.9, 0.0, seed);
    sc.sigmas.range_m = 1.5;
    sc.sigmas.range_rate_mps = 0.03;
    sc.sigmas.azimuth_rad = 1.0f64.to_radians();
    sc.sigmas.elevation_rad = 1.0f64.to_radians();
    sc.cpis = 26;
    let mut data = generate(&sc, &[target]);
    for rep in data.reports.iter_mut() {
        // The detector's characterization, which the sensor noise model floors at.
        rep.operating.sigmas = MeasurementSigmas {
            range_m: 1.5,
            range_rate_mps: 0.03,
            azimuth_deg: 1.0,
            elevation_deg: 1.0,
        };
        rep.operating.range_rate_interval_mps = Some(INTERVAL);
        for d in rep.detections.iter_mut() {
            d.range_rate_mps = wrap_into_interval(d.range_rate_mps, INTERVAL);
        }
    }
    data
}

/// The default preset with `fold_hypotheses = folds` and
/// `fold_max_range_rate_mps = max_mps`.
fn run(
    data: &isac_tracker::synth::SynthRun,
    folds: u32,
    max_mps: f64,
) -> (Vec<Vec<TrackRecord>>, Tracker) {
    let cfg = TrackerConfig {
        fold_hypotheses: folds,
        fold_max_range_rate_mps: max_mps,
        ..TrackerConfig::default()
    };
    cfg.validate().expect("valid");
    let mut tracker = Tracker::new(&cfg).expect("tracker");
    let out = data
        .times_s
        .iter()
        .zip(&data.reports)
        .map(|(t, r)| tracker.step(*t, r).expect("step"))
        .collect();
    (out, tracker)
}

/// Confirmed records near the truth, and of those how many carry the
/// truth's range rate (not a fold off).
fn unfolded(
    data: &isac_tracker::synth::SynthRun,
    out: &[Vec<TrackRecord>],
) -> (usize, usize, BTreeSet<u64>) {
    let g = paper_geometry();
    let (mut near, mut right, mut ids) = (0, 0, BTreeSet::new());
    for (recs, truth) in out.iter().zip(&data.truth) {
        let Some((p, v)) = truth[0] else { continue };
        let rate = g.measure(p, v).range_rate_mps;
        for r in recs.iter().filter(|r| r.status == TrackStatus::Confirmed) {
            let q = Vec3::new(r.state[0], r.state[1], r.state[2]);
            if (q - p).norm() > 20.0 {
                continue;
            }
            near += 1;
            ids.insert(r.id);
            let w = Vec3::new(r.state[3], r.state[4], r.state[5]);
            right += usize::from((g.measure(q, w).range_rate_mps - rate).abs() < 0.5 * INTERVAL);
        }
    }
    (near, right, ids)
}

/// At least 15 confirmed CPIs near the truth, every one on the right
/// fold, under one identifier.
fn assert_tracked_on_its_fold(
    seed: u64,
    data: &isac_tracker::synth::SynthRun,
    out: &[Vec<TrackRecord>],
) {
    let (near, right, ids) = unfolded(data, out);
    assert!(
        near >= 15,
        "seed {seed}: {near} confirmed CPIs near the truth"
    );
    assert_eq!(
        right, near,
        "seed {seed}: {right} of {near} on the right fold"
    );
    assert_eq!(ids.len(), 1, "seed {seed}: identifiers {ids:?}");
}

#[test]
fn fold_hypotheses_track_a_fast_target_on_its_right_fold() {
    for seed in 1..=5 {
        let data = fast_run(seed);
        // Its range rate spans -18.3 .. 17.7 m/s: two folds each side.
        let (out, tracker) = run(&data, 2, 0.0);
        assert_tracked_on_its_fold(seed, &data, &out);
        let s = tracker.stats().tracks;
        // Each birth spawned its four other folds.
        assert_eq!(s.born % 5, 0, "seed {seed}: {s:?}");
        assert_eq!(s.fold_births, s.born / 5 * 4, "seed {seed}: {s:?}");
        // Only one track of a fold group is ever confirmed at once.
        for recs in &out {
            let confirmed = recs
                .iter()
                .filter(|r| r.status == TrackStatus::Confirmed)
                .count();
            assert!(confirmed <= 1, "seed {seed}: {confirmed} confirmed");
        }
    }
}

#[test]
fn without_fold_hypotheses_the_fast_target_is_not_tracked_on_its_fold() {
    for seed in 1..=5 {
        let data = fast_run(seed);
        let (out, tracker) = run(&data, 0, 0.0);
        let (near, right, _) = unfolded(&data, &out);
        // Never tracked on its fold (issue 30). The default IMM's turn modes
        // may hold a wrong-fold track near it for a few CPIs (seed 4: 5),
        // against the 15 or more the fold hypotheses give.
        assert_eq!(right, 0, "seed {seed}: {right} of {near} on the right fold");
        assert!(
            near < 15,
            "seed {seed}: {near} confirmed CPIs near the truth"
        );
        assert_eq!(tracker.stats().tracks.fold_births, 0);
    }
}

#[test]
fn the_default_preset_sizes_the_folds_by_the_interval() {
    assert_eq!(TrackerConfig::default().fold_max_range_rate_mps, 40.0);
    for seed in 1..=5 {
        let data = fast_run(seed);
        let (out, tracker) = run(&data, 0, TrackerConfig::default().fold_max_range_rate_mps);
        assert_tracked_on_its_fold(seed, &data, &out);
        let s = tracker.stats().tracks;
        // |z| < I/2 = 4.52 m/s: k = -4..=4 all lie within 40 m/s when
        // |z| <= 40 - 4 I = 3.88 m/s, else one of +-4 is out: every birth
        // is a group of 8 or 9.
        let groups = s.born - s.fold_births;
        assert!(
            (8 * groups..=9 * groups).contains(&s.born),
            "seed {seed}: {s:?}"
        );
    }
}

#[test]
fn fold_max_range_rate_must_be_a_finite_non_negative_speed() {
    for bad in [-1.0, f64::NAN, f64::INFINITY] {
        let cfg = TrackerConfig {
            fold_max_range_rate_mps: bad,
            ..TrackerConfig::default()
        };
        assert_eq!(cfg.validate().unwrap_err().key, "fold_max_range_rate_mps");
    }
}

//! Linear-Gaussian reductions: with a linear model, EKF = KF; PDA with one
//! detection, P_D = 1 and no clutter = KF; JPDA with one track = KF; JPDA
//! marginals sum to one and match a hand enumeration.

use isac_tracker::hypothesis::{DistanceHypothesiser, Hypothesiser, Observations, TrackHypotheses};
use isac_tracker::state::reduce_mixture;
use isac_tracker::{
    ConstantVelocity, DataAssociator, ExtendedKalmanUpdater, GaussianState, Hypothesis, Jpda,
    Matrix, MeasurementModel, Pda, Predictor, Track, TrackerError, Updater, Vector,
};
use std::sync::Arc;

/// z = H x + w with H picking the two positions of a 2-D CV state.
struct LinearPosition {
    r: Matrix<2, 2>,
}

impl MeasurementModel<4, 2> for LinearPosition {
    fn function(&self, x: &Vector<4>) -> Vector<2> {
        Vector::<2>::new(x[0], x[1])
    }
    fn jacobian(&self, _x: &Vector<4>) -> Matrix<2, 4> {
        Matrix::<2, 4>::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0)
    }
    fn residual(&self, z: &Vector<2>, p: &Vector<2>) -> Vector<2> {
        z - p
    }
    fn noise_covariance(&self) -> Matrix<2, 2> {
        self.r
    }
}

fn prior() -> GaussianState<4> {
    let mut p = Matrix::<4, 4>::identity() * 9.0;
    p[(0, 2)] = 1.0;
    p[(2, 0)] = 1.0;
    GaussianState::new(Vector::<4>::new(10.0, -5.0, 1.0, 2.0), p, 0.0)
}

fn model() -> LinearPosition {
    LinearPosition {
        r: Matrix::<2, 2>::new(4.0, 0.5, 0.5, 2.0),
    }
}

/// Textbook KF predict + update written out independently.
fn textbook(z: &Vector<2>, dt: f64, joseph: bool) -> GaussianState<4> {
    let s0 = prior();
    let mut f = Matrix::<4, 4>::identity();
    f[(0, 2)] = dt;
    f[(1, 3)] = dt;
    let q = 0.25;
    let (a, b, c) = (q * dt.powi(3) / 3.0, q * dt * dt / 2.0, q * dt);
    let qm = Matrix::<4, 4>::new(
        a, 0.0, b, 0.0, 0.0, a, 0.0, b, b, 0.0, c, 0.0, 0.0, b, 0.0, c,
    );
    let x = f * s0.mean;
    let p = f * s0.covariance * f.transpose() + qm;
    let h = model().jacobian(&x);
    let r = model().r;
    let s = h * p * h.transpose() + r;
    let k = p * h.transpose() * s.try_inverse().unwrap();
    let xn = x + k * (z - h * x);
    let pn = if joseph {
        let i = Matrix::<4, 4>::identity() - k * h;
        i * p * i.transpose() + k * r * k.transpose()
    } else {
        (Matrix::<4, 4>::identity() - k * h) * p
    };
    GaussianState::new(xn, pn, dt)
}

fn hypothesiser(pd: f64, clutter: f64) -> DistanceHypothesiser<4, 2> {
    DistanceHypothesiser {
        predictor: Arc::new(ConstantVelocity {
            sigma_accel_mps2: 0.5,
        }),
        updater: Arc::new(ExtendedKalmanUpdater::plain(true)),
        gate: 1e6,
        pd,
        clutter_density: clutter,
        gate_probability: 1.0,
        fingerprint_sigma_db: None,
        notch: None,
        survival_probability: None,
        expected_pd: None,
    }
}

fn track() -> Track<4> {
    Track::born(1, prior(), 20.0, 0.0)
}

fn posterior(th: &TrackHypotheses<4, 2>, weights: &[f64]) -> GaussianState<4> {
    let ekf = ExtendedKalmanUpdater::plain(true);
    let comps: Vec<(f64, GaussianState<4>)> = th
        .hypotheses
        .iter()
        .zip(weights)
        .map(|(h, &w)| match h {
            Hypothesis::Missed { .. } => (w, th.prediction.clone()),
            Hypothesis::Detection { residual, .. } => (
                w,
                ekf.update(
                    &th.prediction,
                    th.measurement_prediction.as_ref().unwrap(),
                    residual,
                    &model(),
                ),
            ),
        })
        .collect();
    reduce_mixture(&comps)
}

fn assert_close(a: &GaussianState<4>, b: &GaussianState<4>, tol: f64) {
    assert!(
        (a.mean - b.mean).amax() < tol,
        "mean {:?} vs {:?}",
        a.mean,
        b.mean
    );
    assert!((a.covariance - b.covariance).amax() < tol, "cov differs");
}

#[test]
fn ekf_on_linear_model_is_the_kalman_filter() {
    let z = Vector::<2>::new(12.5, -2.0);
    for joseph in [true, false] {
        let cv = ConstantVelocity {
            sigma_accel_mps2: 0.5,
        };
        let ekf = ExtendedKalmanUpdater::plain(joseph);
        let pred = cv.predict(&prior(), 0.64);
        let mp = ekf.predict_measurement(&pred, &model()).unwrap();
        let post = ekf.update(&pred, &mp, &(z - mp.mean), &model());
        assert_close(&post, &textbook(&z, 0.64, joseph), 1e-12);
    }
}

#[test]
fn pda_and_jpda_with_one_detection_pd1_no_clutter_are_the_kalman_filter() {
    let obs = Observations {
        hover: Vec::new(),
        measurements: vec![Vector::<2>::new(12.5, -2.0)],
        snr_db: vec![20.0],
        elevation_rad: vec![0.0],
        notch_halfwidth_mps: None,
        bins: None,
        nms_window_bins: None,
        resolution: None,
        array_widths: None,
        sigmas: Vec::new(),
        range_gate_m: None,
        range_rate_interval_mps: None,
        resolved_folds: Vec::new(),
    };
    let th = hypothesiser(1.0, 0.0).hypothesise(&track(), &model(), &obs, 0.64);
    assert_eq!(th.hypotheses.len(), 2);
    assert!(matches!(th.hypotheses[0], Hypothesis::Missed { .. }));
    let kf = textbook(&obs.measurements[0], 0.64, true);
    let pda = DataAssociator::<4, 2>::associate(&Pda, std::slice::from_ref(&th), 1);
    assert_eq!(pda[0].weights, vec![0.0, 1.0]);
    assert_close(&posterior(&th, &pda[0].weights), &kf, 1e-12);
    let jpda = DataAssociator::<4, 2>::associate(
        &Jpda {
            max_events: 1000,
            fallback: isac_tracker::JpdaFallback::Pda,
        },
        std::slice::from_ref(&th),
        1,
    );
    assert_eq!(jpda[0].weights, vec![0.0, 1.0]);
    assert_close(&posterior(&th, &jpda[0].weights), &kf, 1e-12);
}

#[test]
fn pda_weights_match_closed_form() {
    // beta_i = e_i / (b + sum e_j) with e_i = P_D N_i and b = lambda (1 - P_D P_G).
    let obs = Observations {
        hover: Vec::new(),
        measurements: vec![Vector::<2>::new(12.5, -2.0), Vector::<2>::new(9.0, 1.0)],
        snr_db: vec![20.0, 20.0],
        elevation_rad: vec![0.0, 0.0],
        notch_halfwidth_mps: None,
        bins: None,
        nms_window_bins: None,
        resolution: None,
        array_widths: None,
        sigmas: Vec::new(),
        range_gate_m: None,
        range_rate_interval_mps: None,
        resolved_folds: Vec::new(),
    };
    let (pd, lambda) = (0.8, 0.01);
    let th = hypothesiser(pd, lambda).hypothesise(&track(), &model(), &obs, 0.64);
    let mp = th.measurement_prediction.clone().unwrap();
    let e: Vec<f64> = obs
        .measurements
        .iter()
        .map(|z| pd * mp.likelihood(&(z - mp.mean)))
        .collect();
    let b = lambda * (1.0 - pd);
    let tot = b + e[0] + e[1];
    let a = DataAssociator::<4, 2>::associate(&Pda, std::slice::from_ref(&th), 2);
    assert!((a[0].weights[0] - b / tot).abs() < 1e-14);
    assert!((a[0].weights[1] - e[0] / tot).abs() < 1e-14);
    assert!((a[0].weights[2] - e[1] / tot).abs() < 1e-14);
}

#[test]
fn jpda_marginals_sum_to_one_and_match_hand_enumeration() {
    // Two tracks, two detections, both gated by both.
    let mut t2 = track();
    t2.state.mean[0] = 13.0;
    t2.state.mean[1] = -1.0;
    let obs = Observations {
        hover: Vec::new(),
        measurements: vec![Vector::<2>::new(12.5, -2.0), Vector::<2>::new(13.5, -0.5)],
        snr_db: vec![20.0, 20.0],
        elevation_rad: vec![0.0, 0.0],
        notch_halfwidth_mps: None,
        bins: None,
        nms_window_bins: None,
        resolution: None,
        array_widths: None,
        sigmas: Vec::new(),
        range_gate_m: None,
        range_rate_interval_mps: None,
        resolved_folds: Vec::new(),
    };
    let h = hypothesiser(0.9, 0.002);
    let ths = vec![
        h.hypothesise(&track(), &model(), &obs, 0.64),
        h.hypothesise(&t2, &model(), &obs, 0.64),
    ];
    let a = DataAssociator::<4, 2>::associate(
        &Jpda {
            max_events: 1000,
            fallback: isac_tracker::JpdaFallback::Pda,
        },
        &ths,
        2,
    );
    for assoc in &a {
        let s: f64 = assoc.weights.iter().sum();
        assert!((s - 1.0).abs() < 1e-12);
        assert!(assoc.exact);
    }
    // Hand enumeration: events (h1, h2) with h in {miss, d0, d1}, no shared detection.
    let w = |t: usize, k: usize| ths[t].hypotheses[k].weight();
    let events = [(0, 0), (0, 1), (0, 2), (1, 0), (2, 0), (1, 2), (2, 1)];
    let total: f64 = events.iter().map(|&(a, b)| w(0, a) * w(1, b)).sum();
    for k in 0..3 {
        let m0: f64 = events
            .iter()
            .filter(|e| e.0 == k)
            .map(|&(a, b)| w(0, a) * w(1, b))
            .sum();
        let m1: f64 = events
            .iter()
            .filter(|e| e.1 == k)
            .map(|&(a, b)| w(0, a) * w(1, b))
            .sum();
        assert!((a[0].weights[k] - m0 / total).abs() < 1e-12);
        assert!((a[1].weights[k] - m1 / total).abs() < 1e-12);
    }
    // A budget of one event forces the PDA fallback, flagged inexact, still normalized.
    let f = DataAssociator::<4, 2>::associate(
        &Jpda {
            max_events: 1,
            fallback: isac_tracker::JpdaFallback::Pda,
        },
        &ths,
        2,
    );
    assert!(f
        .iter()
        .all(|x| !x.exact && (x.weights.iter().sum::<f64>() - 1.0).abs() < 1e-12));
}

#[test]
fn non_positive_definite_innovation_is_an_error() {
    let ekf = ExtendedKalmanUpdater::plain(true);
    let bad = LinearPosition {
        r: Matrix::<2, 2>::new(-100.0, 0.0, 0.0, 1.0),
    };
    assert_eq!(
        ekf.predict_measurement(&prior(), &bad).unwrap_err(),
        TrackerError::NotPositiveDefinite
    );
    let mut nan = prior();
    nan.covariance[(0, 0)] = f64::NAN;
    assert_eq!(
        ekf.predict_measurement(&nan, &model()).unwrap_err(),
        TrackerError::NotPositiveDefinite
    );
}

#[test]
fn iterated_update_on_linear_model_is_the_kalman_filter() {
    // H is constant, so every Gauss-Newton iterate equals the first, and the
    // Hessians vanish, so the second-order terms are zero.
    let z = Vector::<2>::new(12.5, -2.0);
    let cv = ConstantVelocity {
        sigma_accel_mps2: 0.5,
    };
    for joseph in [true, false] {
        let kf = textbook(&z, 0.64, joseph);
        for iterations in [0, 1, 2, 5, 20] {
            let ekf = ExtendedKalmanUpdater {
                joseph,
                iterations,
                second_order: true,
            };
            let pred = cv.predict(&prior(), 0.64);
            let mp = ekf.predict_measurement(&pred, &model()).unwrap();
            let post = ekf.update(&pred, &mp, &(z - mp.mean), &model());
            assert_close(&post, &kf, 1e-12);
        }
    }
}

//! Consistency over a whole single-target transit (UAV-A, y -40 -> 42 m at
//! 2 m/s, 64 CPIs), 400 Monte Carlo runs, with the default preset's filter:
//! its process noise and the sensor model's floor as `R` (the characterized
//! paper-profile sigmas x `sensor_floor_scale`), each run started from the
//! birth covariance of the first measurement (the initiator's inversion) with
//! the initial error drawn from it. The per-CPI ANEES is printed for the EKF,
//! the second-order EKF and the cubature updater, with the number of CPIs
//! outside the per-CPI 95 % band and outside the simultaneous band; the
//! harness itself is checked with the filter linearized at the true state.
//! See docs/tracker.md ("Transit consistency") for what is asserted and why.

use isac_tracker::synth::paper_geometry;
use isac_tracker::{
    Bistatic3d, BistaticModel, ConstantVelocity, CubatureKalmanUpdater, ExtendedKalmanUpdater,
    GaussianState, Matrix, MeasurementModel, Predictor, Sigmas, TrackerConfig, Updater, Vector,
};
use isac_types::special::{average_band, average_band_95};
use isac_types::MeasurementSigmas;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const RUNS: usize = 400;
const CPIS: usize = 64;

fn gaussian<const D: usize>(rng: &mut ChaCha8Rng, cov: &Matrix<D, D>) -> Vector<D> {
    isac_tracker::synth::draw_gaussian(rng, cov).expect("PD")
}

/// The default preset's filter model on the paper geometry.
fn default_model() -> (Bistatic3d, ConstantVelocity) {
    let cfg = TrackerConfig::default();
    let f = isac_tracker::SensorNoise::from_config(&cfg).floor_scale;
    let floor = MeasurementSigmas {
        range_m: 3.4 * f,
        range_rate_mps: 0.031 * f,
        azimuth_deg: 1.6 * f,
        elevation_deg: 4.1 * f,
    };
    let model = Bistatic3d::new(paper_geometry(), &cfg).with_sigmas(Sigmas::from(floor));
    let cv = ConstantVelocity {
        sigma_accel_mps2: cfg.sigma_accel_mps2,
    };
    (model, cv)
}

/// Per-CPI ANEES over `RUNS` transits, each CPI's posterior from
/// `step(prediction, measurement, truth)`.
fn profile_with(
    seed: u64,
    step: impl Fn(&GaussianState<6>, &Vector<4>, &Vector<6>) -> GaussianState<6>,
) -> Vec<f64> {
    let (model, cv) = default_model();
    let cfg = TrackerConfig::default();
    let dt = 0.64;
    let (f, q, r) = (
        cv.transition::<6>(dt),
        cv.process_noise::<6>(dt),
        model.noise_covariance(),
    );
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut per = vec![0.0; CPIS];
    for _ in 0..RUNS {
        let mut truth = Vector::<6>::from_column_slice(&[27.0, -40.0, 55.0, 0.0, 2.0, 0.0]);
        let z0 = model.function(&truth);
        let (_, p0) = model
            .invert(&z0, cfg.birth_velocity_sigma_mps)
            .expect("invertible");
        let mut est = GaussianState::new(truth + gaussian(&mut rng, &p0), p0, 0.0);
        for (k, acc) in per.iter_mut().enumerate() {
            truth = f * truth + gaussian(&mut rng, &q);
            let z = model.function(&truth) + gaussian(&mut rng, &r);
            let pred = cv.predict(&est, (k + 1) as f64 * dt);
            est = step(&pred, &z, &truth);
            let e = truth - est.mean;
            *acc += (e.transpose() * est.covariance.try_inverse().expect("invertible") * e)[(0, 0)];
        }
    }
    per.iter().map(|a| a / RUNS as f64).collect()
}

/// Per-CPI ANEES over `RUNS` transits with a filter's own updater.
fn profile(updater: &dyn Updater<6, 4>, seed: u64) -> Vec<f64> {
    let (model, _) = default_model();
    profile_with(seed, |pred, z, _| {
        let mp = updater
            .predict_measurement(pred, &model)
            .expect("PD innovation");
        updater.update(pred, &mp, &model.residual(z, &mp.mean), &model)
    })
}

/// The simultaneous band over the transit: each CPI's two-sided band at
/// `1 - 0.05 / CPIS` (Bonferroni), so a consistent filter leaves it at any
/// CPI with probability at most 0.05. The per-CPI 95 % band is left by a
/// consistent filter at about 5 % of the CPIs (3.1 of 64 on average, at
/// least one in 79 of 100 independent batches: docs/tracker.md).
fn simultaneous_band(dof: usize, runs: usize, cpis: usize) -> (f64, f64) {
    average_band(dof, runs, 0.05 / cpis as f64)
}

/// The set-up itself is consistent: the EKF linearized at the true state
/// (no linearization error; not a filter, a check of the birth covariance,
/// the process noise and `R` of the harness) stays inside the simultaneous
/// band at every CPI. Its per-CPI 95 % band count is printed, not asserted.
#[test]
fn transit_harness_is_consistent_without_linearization_error() {
    let (model, _) = default_model();
    let r = model.noise_covariance();
    let p = profile_with(21, |pred, z, truth| {
        let h = model.jacobian(truth);
        let zhat = model.function(truth) + h * (pred.mean - truth);
        let nu = model.residual(z, &zhat);
        let s = h * pred.covariance * h.transpose() + r;
        let k = pred.covariance * h.transpose() * s.try_inverse().expect("PD innovation");
        let a = Matrix::<6, 6>::identity() - k * h;
        let pc = a * pred.covariance * a.transpose() + k * r * k.transpose();
        GaussianState::new(pred.mean + k * nu, (pc + pc.transpose()) * 0.5, pred.t_s)
    });
    let (lo, hi) = average_band_95(6, RUNS);
    let (slo, shi) = simultaneous_band(6, RUNS, CPIS);
    let per_cpi = p.iter().filter(|a| **a < lo || **a > hi).count();
    let sim: Vec<usize> = (0..CPIS).filter(|k| p[*k] < slo || p[*k] > shi).collect();
    println!(
        "truth-linearized: per-CPI band [{lo:.2}, {hi:.2}] left at {per_cpi} of {CPIS} CPIs, \
         simultaneous band [{slo:.2}, {shi:.2}] left at {} ({sim:?})",
        sim.len()
    );
    assert!(
        sim.is_empty(),
        "the harness without linearization error leaves the simultaneous band at CPIs {sim:?}"
    );
}

#[test]
fn transit_anees_profiles() {
    let (lo, hi) = average_band_95(6, RUNS);
    let (slo, shi) = simultaneous_band(6, RUNS, CPIS);
    let ekf = ExtendedKalmanUpdater::plain(true);
    let so = ExtendedKalmanUpdater {
        second_order: true,
        ..ExtendedKalmanUpdater::plain(true)
    };
    let arms: [(&str, &dyn Updater<6, 4>); 3] = [
        ("ekf", &ekf),
        ("second order", &so),
        ("cubature", &CubatureKalmanUpdater),
    ];
    let mut out = Vec::new();
    for (label, u) in arms {
        let p = profile(u, 21);
        let outside = p.iter().filter(|a| **a < lo || **a > hi).count();
        let sim = p.iter().filter(|a| **a < slo || **a > shi).count();
        let worst = p.iter().cloned().fold(0.0, f64::max);
        println!(
            "{label}: band [{lo:.2}, {hi:.2}], CPI 10 / 20 / 40 / 64: {:.2} / {:.2} / {:.2} / {:.2}, \
             max {worst:.2}, {outside} of {CPIS} CPIs outside (simultaneous band: {sim})",
            p[9], p[19], p[39], p[63]
        );
        out.push((label, p, outside));
    }
    // Not asserted: the band itself. No filter here stays inside it over
    // the transit (docs/tracker.md, "Transit consistency"); what holds is
    // that the cubature rule removes most of the EKF's drift.
    let last = |k: usize| out[k].1[CPIS - 1];
    assert!(
        last(2) < 0.75 * last(0),
        "cubature {} vs EKF {} at CPI {CPIS}",
        last(2),
        last(0)
    );
    assert!(out
        .iter()
        .all(|(_, p, _)| p.iter().all(|a| a.is_finite() && *a > 0.0)));
}

//! Filter consistency: a single target simulated from the filter's own
//! motion model (process noise drawn from Q) and measured with the
//! measurement model itself (noise drawn from R). Average NEES and NIS over
//! runs and time must lie inside their 95 % chi-square bands. Every filter
//! (3-D and the 2-D height-prior arm, Joseph and short form) faces the same bounds.
//!
//! Window: 10 CPIs. Over a 60-CPI transit the plain EKF leaves the band
//! (linearization of the range rate, docs/tracker.md); the last test holds
//! the measured long-window effect of the second-order update instead.

use isac_scenario::TrackerConfig;
use isac_tracker::synth::paper_geometry;
use isac_tracker::{
    Bistatic2d, Bistatic3d, BistaticModel, ConstantVelocity, ExtendedKalmanUpdater, GaussianState,
    Matrix, Predictor, Updater, Vector,
};
use isac_types::special::average_band_95;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

fn gaussian<const D: usize>(rng: &mut ChaCha8Rng, cov: &Matrix<D, D>) -> Vector<D> {
    let l = nalgebra::Cholesky::new(*cov).expect("PD").l();
    let w = Vector::<D>::from_fn(|_, _| StandardNormal.sample(rng));
    l * w
}

/// Returns (average NEES, average NIS, samples).
fn simulate<const N: usize, const M: usize, O: BistaticModel<N, M>>(
    model: &O,
    x0: Vector<N>,
    ekf: ExtendedKalmanUpdater,
    runs: usize,
    steps: usize,
    seed: u64,
) -> (f64, f64, usize)
where
    ExtendedKalmanUpdater: Updater<N, M>,
{
    let cv = ConstantVelocity {
        sigma_accel_mps2: 0.5,
    };
    let dt = 0.64;
    let f = cv.transition::<N>(dt);
    let q = cv.process_noise::<N>(dt);
    let r = model.noise_covariance();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut nees, mut nis, mut n) = (0.0, 0.0, 0usize);
    for _ in 0..runs {
        let mut truth = x0;
        let mut p0 = Matrix::<N, N>::identity() * 4.0;
        for i in N / 2..N {
            p0[(i, i)] = 1.0;
        }
        let mut est = GaussianState::new(truth + gaussian(&mut rng, &p0), p0, 0.0);
        for k in 1..=steps {
            truth = f * truth + gaussian(&mut rng, &q);
            let z = model.function(&truth) + gaussian(&mut rng, &r);
            let pred = cv.predict(&est, k as f64 * dt);
            let mp = ekf
                .predict_measurement(&pred, model)
                .expect("PD innovation");
            let nu = model.residual(&z, &mp.mean);
            nis += mp.distance2(&nu);
            est = ekf.update(&pred, &mp, &nu, model);
            let e = truth - est.mean;
            let pinv = est.covariance.try_inverse().expect("invertible");
            nees += (e.transpose() * pinv * e)[(0, 0)];
            n += 1;
        }
    }
    (nees / n as f64, nis / n as f64, n)
}

fn check<const N: usize, const M: usize>(label: &str, (nees, nis, n): (f64, f64, usize)) {
    let (nlo, nhi) = average_band_95(N, n);
    let (ilo, ihi) = average_band_95(M, n);
    println!("{label}: ANEES {nees:.3} in [{nlo:.3}, {nhi:.3}], ANIS {nis:.3} in [{ilo:.3}, {ihi:.3}] over {n}");
    assert!(
        nees > nlo && nees < nhi,
        "{label}: NEES {nees} outside [{nlo}, {nhi}]"
    );
    assert!(
        nis > ilo && nis < ihi,
        "{label}: NIS {nis} outside [{ilo}, {ihi}]"
    );
}

#[test]
fn three_d_filter_is_consistent() {
    let model = Bistatic3d::new(paper_geometry(), &TrackerConfig::baseline());
    let x0 = Vector::<6>::from_column_slice(&[27.0, -30.0, 55.0, 0.0, 2.0, 0.0]);
    for (joseph, seed) in [(true, 11), (false, 12)] {
        check::<6, 4>(
            &format!("3-D joseph={joseph}"),
            simulate(
                &model,
                x0,
                ExtendedKalmanUpdater::plain(joseph),
                20,
                10,
                seed,
            ),
        );
    }
}

#[test]
fn two_d_filter_is_consistent() {
    let cfg = TrackerConfig::baseline();
    let model = Bistatic2d::new(paper_geometry(), &cfg);
    let x0 = Vector::<4>::new(27.0, -30.0, 0.0, 2.0);
    check::<4, 3>(
        "2-D",
        simulate(&model, x0, ExtendedKalmanUpdater::plain(true), 20, 10, 13),
    );
}

fn second_order() -> ExtendedKalmanUpdater {
    ExtendedKalmanUpdater {
        second_order: true,
        ..ExtendedKalmanUpdater::plain(true)
    }
}

/// The sigmas `isac calibrate` measures on the emulated chain.
fn calibrated() -> TrackerConfig {
    TrackerConfig {
        sigma_range_m: 1.7,
        sigma_range_rate_mps: 0.021,
        sigma_azimuth_deg: 0.94,
        sigma_elevation_deg: 3.3,
        ..TrackerConfig::baseline()
    }
}

#[test]
fn second_order_filter_is_consistent_at_paper_sigmas() {
    let x0 = Vector::<6>::from_column_slice(&[27.0, -30.0, 55.0, 0.0, 2.0, 0.0]);
    let model = Bistatic3d::new(paper_geometry(), &TrackerConfig::baseline());
    check::<6, 4>(
        "3-D second order, paper sigmas",
        simulate(&model, x0, second_order(), 100, 10, 21),
    );
}

#[test]
fn second_order_update_removes_most_of_the_long_window_drift() {
    // 10 CPIs and a 60-CPI transit (38 s) with the calibrated sigmas: the range rate is
    // so precise that the bilinear term v . dg/dp dx the EKF drops exceeds
    // its sigma; the plain EKF is overconfident by an order of magnitude.
    let x0 = Vector::<6>::from_column_slice(&[27.0, -30.0, 55.0, 0.0, 2.0, 0.0]);
    let model = Bistatic3d::new(paper_geometry(), &calibrated());
    for (cpis, seed) in [(10, 22), (60, 23)] {
        let plain = simulate(
            &model,
            x0,
            ExtendedKalmanUpdater::plain(true),
            50,
            cpis,
            seed,
        );
        let so = simulate(&model, x0, second_order(), 50, cpis, seed);
        let (lo, hi) = average_band_95(6, plain.2);
        println!(
            "{cpis} CPIs x 50 runs, calibrated sigmas: ANEES plain {:.2}, second order {:.2} \
             (band [{lo:.2}, {hi:.2}]); ANIS {:.2} / {:.2}",
            plain.0, so.0, plain.1, so.1
        );
        assert!(
            plain.0 > 3.0 * hi,
            "plain EKF ANEES {} expected far out of band",
            plain.0
        );
        assert!(
            so.0 < 1.25 * hi,
            "second-order ANEES {} expected near the band",
            so.0
        );
        assert!(so.0 > lo, "second-order ANEES {} below the band", so.0);
    }
}

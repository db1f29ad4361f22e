//! Per-CPI average NEES of the 3-D EKF over Monte Carlo runs on a simulated
//! single target (truth from the CV model, measurements from the model):
//! shows where the EKF's linearization leaves the chi-square band.
//! `cargo run --release -p isac-tracker --example nees_profile [runs] [cpis] [iterations] [second_order 0|1] [cubature 0|1]`
//! (`iterations`: iterated-EKF relinearizations, 0 = plain EKF; `cubature 1`
//! replaces the EKF by the cubature updater).

use isac_scenario::TrackerConfig;
use isac_tracker::synth::paper_geometry;
use isac_tracker::{
    Bistatic3d, BistaticModel, ConstantVelocity, CubatureKalmanUpdater, ExtendedKalmanUpdater,
    GaussianState, Matrix, MeasurementModel, Predictor, Updater, Vector,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn gaussian<const D: usize>(rng: &mut ChaCha8Rng, cov: &Matrix<D, D>) -> Vector<D> {
    isac_tracker::synth::draw_gaussian(rng, cov).expect("PD")
}

fn main() {
    let mut args = std::env::args()
        .skip(1)
        .map(|a| a.parse::<usize>().unwrap_or(0));
    let runs = args.next().filter(|n| *n > 0).unwrap_or(400);
    let steps = args.next().filter(|n| *n > 0).unwrap_or(20);
    let iterations = args.next().unwrap_or(0);
    let second_order = args.next().unwrap_or(0) == 1;
    let cubature = args.next().unwrap_or(0) == 1;
    let model = Bistatic3d::new(paper_geometry(), &TrackerConfig::baseline());
    let cv = ConstantVelocity {
        sigma_accel_mps2: 0.5,
    };
    let ekf: Box<dyn Updater<6, 4>> = if cubature {
        Box::new(CubatureKalmanUpdater)
    } else {
        Box::new(ExtendedKalmanUpdater {
            joseph: true,
            iterations,
            second_order,
        })
    };
    let dt = 0.64;
    let (f, q, r) = (
        cv.transition::<6>(dt),
        cv.process_noise::<6>(dt),
        model.noise_covariance(),
    );
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut per = vec![0.0; steps + 1];
    for _ in 0..runs {
        let mut truth = Vector::<6>::from_column_slice(&[27.0, -30.0, 55.0, 0.0, 2.0, 0.0]);
        let mut p0 = Matrix::<6, 6>::identity() * 4.0;
        for i in 3..6 {
            p0[(i, i)] = 1.0;
        }
        let mut est = GaussianState::new(truth + gaussian(&mut rng, &p0), p0, 0.0);
        for (k, acc) in per.iter_mut().enumerate().skip(1) {
            truth = f * truth + gaussian(&mut rng, &q);
            let z = model.function(&truth) + gaussian(&mut rng, &r);
            let pred = cv.predict(&est, k as f64 * dt);
            let mp = ekf
                .predict_measurement(&pred, &model)
                .expect("PD innovation");
            est = ekf.update(&pred, &mp, &model.residual(&z, &mp.mean), &model);
            let e = truth - est.mean;
            *acc += (e.transpose() * est.covariance.try_inverse().expect("invertible") * e)[(0, 0)];
        }
    }
    let (lo, hi) = isac_types::special::average_band_95(6, runs);
    println!("runs {runs}, iterations {iterations}, second order {second_order}, cubature {cubature}, per-CPI 95 % band [{lo:.2}, {hi:.2}]");
    for (k, acc) in per.iter().enumerate().skip(1) {
        println!("cpi {k:3}  ANEES {:.2}", acc / runs as f64);
    }
}

//! Iterated EKF on the bistatic 3-D model: zero iterations is the plain EKF
//! bit for bit, and the converged iterate is the stationary point of the MAP
//! cost `J(x) = |x - x_p|^2_{P^-1} + |z - h(x)|^2_{R^-1}` (Gauss-Newton's
//! fixed point), which the single EKF step is not.

use isac_scenario::TrackerConfig;
use isac_tracker::synth::paper_geometry;
use isac_tracker::{
    Bistatic3d, BistaticModel, ExtendedKalmanUpdater, GaussianState, Matrix, MeasurementModel,
    Updater, Vector,
};

fn model() -> Bistatic3d {
    Bistatic3d::new(paper_geometry(), &TrackerConfig::baseline())
}

/// A prediction 15 m and 1.5 m/s off a target at (27, -30, 55) m with a
/// position uncertainty of the size the paper's angle sigmas leave.
fn case() -> (GaussianState<6>, Vector<4>) {
    let m = model();
    let truth = Vector::<6>::from_column_slice(&[27.0, -30.0, 55.0, 0.0, 2.0, 0.0]);
    let mut p = Matrix::<6, 6>::identity() * 225.0;
    for i in 3..6 {
        p[(i, i)] = 2.0;
    }
    p[(0, 3)] = 10.0;
    p[(3, 0)] = 10.0;
    let off = Vector::<6>::from_column_slice(&[12.0, -9.0, 4.0, 1.0, -1.0, 0.5]);
    let z = m.function(&truth) + Vector::<4>::new(1.0, 0.05, 0.01, -0.02);
    (GaussianState::new(truth + off, p, 1.0), z)
}

/// Gradient of the MAP cost at `x` (up to the factor 2).
fn cost_gradient(pred: &GaussianState<6>, z: &Vector<4>, x: &Vector<6>) -> Vector<6> {
    let m = model();
    let pinv = pred.covariance.try_inverse().unwrap();
    let rinv = m.noise_covariance().try_inverse().unwrap();
    let nu = m.residual(z, &m.function(x));
    pinv * (x - pred.mean) - m.jacobian(x).transpose() * rinv * nu
}

#[test]
fn zero_iterations_is_the_plain_ekf_exactly() {
    let m = model();
    let (pred, z) = case();
    for joseph in [true, false] {
        let ekf = ExtendedKalmanUpdater {
            joseph,
            iterations: 0,
            second_order: false,
        };
        let mp = ekf.predict_measurement(&pred, &m).unwrap();
        let nu = m.residual(&z, &mp.mean);
        let post = ekf.update(&pred, &mp, &nu, &m);
        // The EKF written out: K = P H^T S^-1, x = x_p + K nu, Joseph or short form.
        let k = mp.cross_covariance * mp.inverse;
        let mean = pred.mean + k * nu;
        let cov = if joseph {
            let a = Matrix::<6, 6>::identity() - k * mp.jacobian;
            a * pred.covariance * a.transpose() + k * mp.noise * k.transpose()
        } else {
            pred.covariance - k * mp.covariance * k.transpose()
        };
        let reference = GaussianState::new(mean, cov, pred.t_s);
        assert_eq!(post, reference, "joseph={joseph}");
    }
}

#[test]
fn iterations_reach_the_map_stationary_point() {
    let m = model();
    let (pred, z) = case();
    let grad = |iterations: usize| {
        let ekf = ExtendedKalmanUpdater {
            joseph: true,
            iterations,
            second_order: false,
        };
        let mp = ekf.predict_measurement(&pred, &m).unwrap();
        let post = ekf.update(&pred, &mp, &m.residual(&z, &mp.mean), &m);
        // Scale-free size: the gradient in the prior's metric.
        let g = cost_gradient(&pred, &z, &post.mean);
        (g.transpose() * pred.covariance * g)[(0, 0)].sqrt()
    };
    let (g0, g1, g10) = (grad(0), grad(1), grad(10));
    println!("MAP gradient norm: EKF {g0:.3e}, 1 iteration {g1:.3e}, 10 iterations {g10:.3e}");
    assert!(
        g0 > 1e-3,
        "the plain EKF step should not be stationary: {g0}"
    );
    assert!(g1 < g0, "one relinearization should descend: {g1} vs {g0}");
    assert!(
        g10 < 1e-6 * g0,
        "10 iterations should converge: {g10} vs {g0}"
    );
}

/// `h(x) = x^T A x` on a 2-D state: a quadratic model.
struct Quadratic {
    a: Matrix<2, 2>,
}

impl MeasurementModel<2, 1> for Quadratic {
    fn function(&self, x: &Vector<2>) -> Vector<1> {
        Vector::<1>::new((x.transpose() * self.a * x)[(0, 0)])
    }
    fn jacobian(&self, x: &Vector<2>) -> Matrix<1, 2> {
        (self.a * x * 2.0).transpose()
    }
    fn residual(&self, z: &Vector<1>, p: &Vector<1>) -> Vector<1> {
        z - p
    }
    fn noise_covariance(&self) -> Matrix<1, 1> {
        Matrix::<1, 1>::new(0.3)
    }
}

#[test]
fn second_order_prediction_is_exact_for_a_quadratic_model() {
    // For x ~ N(m, P): E[x^T A x] = m^T A m + tr(A P) and
    // Var[x^T A x] = 4 m^T A P A m + 2 tr(A P A P).
    let q = Quadratic {
        a: Matrix::<2, 2>::new(1.5, 0.4, 0.4, -0.7),
    };
    let m = Vector::<2>::new(2.0, -1.0);
    let p = Matrix::<2, 2>::new(0.8, 0.3, 0.3, 0.5);
    let a = q.a;
    let mean = (m.transpose() * a * m)[(0, 0)] + (a * p).trace();
    let var = 4.0 * (m.transpose() * a * p * a * m)[(0, 0)] + 2.0 * (a * p * a * p).trace();
    let ekf = ExtendedKalmanUpdater {
        second_order: true,
        ..ExtendedKalmanUpdater::plain(true)
    };
    let mp = ekf
        .predict_measurement(&GaussianState::new(m, p, 0.0), &q)
        .unwrap();
    assert!((mp.mean[0] - mean).abs() < 1e-9, "{} vs {mean}", mp.mean[0]);
    let s = mp.covariance[(0, 0)] - 0.3;
    assert!((s - var).abs() < 1e-9, "{s} vs {var}");
    // Without the terms: the linearization's m^T A m and 4 m^T A P A m.
    let lin = ExtendedKalmanUpdater::plain(true)
        .predict_measurement(&GaussianState::new(m, p, 0.0), &q)
        .unwrap();
    assert!((mp.mean[0] - lin.mean[0] - (a * p).trace()).abs() < 1e-9);
}

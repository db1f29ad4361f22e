//! [`CubatureKalmanUpdater`]: the third-degree spherical-radial cubature
//! rule (Arasaratnam and Haykin 2009; the unscented transform with
//! `alpha = 1, beta = 0, kappa = 0`) as an [`Updater`] beside the EKF.
//!
//! `2N` points `x + sqrt(N) L e_i`, `x - sqrt(N) L e_i` (`P = L L^T`),
//! weight `1 / 2N` each, go through `h` itself, so the predicted measurement
//! and its covariance carry the curvature the EKF's Jacobian drops (the
//! bilinear `v . g(p)` of the range rate above all). Angular components are
//! averaged as residuals about `h(x)` (the model's wrapping residual), never
//! as raw angles. `jacobian` holds the statistical linearization
//! `H = P_xz^T P^-1`, which the notch model and the Joseph form read.
//! The covariance update is the short form `P - K S K^T` (the Joseph form
//! with a statistical `H` is not the cubature posterior).

use crate::error::TrackerError;
use crate::measurement::MeasurementModel;
use crate::state::{debug_assert_symmetric, symmetrized, GaussianState, Matrix, Vector};
use crate::updater::{MeasurementPrediction, Updater};
use nalgebra::Cholesky;

/// Cubature Kalman update.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CubatureKalmanUpdater;

/// The `2N` cubature points of `(mean, cov)`, `None` when `cov` has no
/// Cholesky factor.
fn points<const N: usize>(mean: &Vector<N>, cov: &Matrix<N, N>) -> Option<Vec<Vector<N>>> {
    let l = Cholesky::new(symmetrized(cov))?.l() * (N as f64).sqrt();
    let mut out = Vec::with_capacity(2 * N);
    for i in 0..N {
        let c = l.column(i).into_owned();
        out.push(mean + c);
        out.push(mean - c);
    }
    Some(out)
}

impl<const N: usize, const M: usize> Updater<N, M> for CubatureKalmanUpdater {
    fn predict_measurement(
        &self,
        predicted: &GaussianState<N>,
        model: &dyn MeasurementModel<N, M>,
    ) -> Result<MeasurementPrediction<N, M>, TrackerError> {
        let x = &predicted.mean;
        let p = &predicted.covariance;
        let pts = points(x, p).ok_or(TrackerError::NotPositiveDefinite)?;
        let w = 1.0 / pts.len() as f64;
        let centre = model.function(x);
        let dz: Vec<Vector<M>> = pts
            .iter()
            .map(|c| model.difference(&model.function(c), &centre))
            .collect();
        let offset: Vector<M> = dz.iter().fold(Vector::<M>::zeros(), |a, d| a + d * w);
        let mean = centre + offset;
        let mut pzz = Matrix::<M, M>::zeros();
        let mut pxz = Matrix::<N, M>::zeros();
        for (c, d) in pts.iter().zip(&dz) {
            let e = d - offset;
            pzz += e * e.transpose() * w;
            pxz += (c - x) * e.transpose() * w;
        }
        let r = model.noise_covariance();
        let s = symmetrized(&(pzz + r));
        let pinv = Cholesky::new(symmetrized(p))
            .ok_or(TrackerError::NotPositiveDefinite)?
            .inverse();
        let h = pxz.transpose() * pinv;
        MeasurementPrediction::from_parts(mean, s, pxz, h, r)
    }

    fn update(
        &self,
        predicted: &GaussianState<N>,
        prediction: &MeasurementPrediction<N, M>,
        residual: &Vector<M>,
        _model: &dyn MeasurementModel<N, M>,
    ) -> GaussianState<N> {
        let k = prediction.gain();
        let mean = predicted.mean + k * residual;
        let cov = predicted.covariance - k * prediction.covariance * k.transpose();
        let out = GaussianState::new(mean, cov, predicted.t_s);
        debug_assert_symmetric(&out.covariance);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::updater::ExtendedKalmanUpdater;

    /// A linear model: the cubature rule is exact, so it is the Kalman filter.
    struct Linear;
    impl MeasurementModel<2, 1> for Linear {
        fn function(&self, x: &Vector<2>) -> Vector<1> {
            Vector::<1>::new(2.0 * x[0] - x[1])
        }
        fn jacobian(&self, _x: &Vector<2>) -> Matrix<1, 2> {
            Matrix::<1, 2>::new(2.0, -1.0)
        }
        fn residual(&self, z: &Vector<1>, p: &Vector<1>) -> Vector<1> {
            z - p
        }
        fn noise_covariance(&self) -> Matrix<1, 1> {
            Matrix::<1, 1>::new(0.5)
        }
    }

    /// `h = x0^2`: the cubature mean `x^2 + P` is the exact expectation.
    struct Square;
    impl MeasurementModel<1, 1> for Square {
        fn function(&self, x: &Vector<1>) -> Vector<1> {
            Vector::<1>::new(x[0] * x[0])
        }
        fn jacobian(&self, x: &Vector<1>) -> Matrix<1, 1> {
            Matrix::<1, 1>::new(2.0 * x[0])
        }
        fn residual(&self, z: &Vector<1>, p: &Vector<1>) -> Vector<1> {
            z - p
        }
        fn noise_covariance(&self) -> Matrix<1, 1> {
            Matrix::<1, 1>::new(0.1)
        }
    }

    #[test]
    fn cubature_is_the_kalman_filter_on_a_linear_model() {
        let s = GaussianState::new(
            Vector::<2>::new(1.0, 3.0),
            Matrix::<2, 2>::new(4.0, 1.0, 1.0, 2.0),
            0.0,
        );
        let ckf = CubatureKalmanUpdater;
        let ekf = ExtendedKalmanUpdater::plain(false);
        let a = Updater::<2, 1>::predict_measurement(&ckf, &s, &Linear).unwrap();
        let b = Updater::<2, 1>::predict_measurement(&ekf, &s, &Linear).unwrap();
        assert!((a.mean - b.mean).amax() < 1e-12);
        assert!((a.covariance - b.covariance).amax() < 1e-12);
        assert!((a.jacobian - b.jacobian).amax() < 1e-12);
        let nu = Vector::<1>::new(0.7);
        let pa = ckf.update(&s, &a, &nu, &Linear);
        let pb = ekf.update(&s, &b, &nu, &Linear);
        assert!((pa.mean - pb.mean).amax() < 1e-12);
        assert!((pa.covariance - pb.covariance).amax() < 1e-12);
    }

    #[test]
    fn cubature_mean_is_exact_for_a_square() {
        let s = GaussianState::new(Vector::<1>::new(2.0), Matrix::<1, 1>::new(0.25), 0.0);
        let a = Updater::<1, 1>::predict_measurement(&CubatureKalmanUpdater, &s, &Square).unwrap();
        // E[x^2] = mu^2 + P = 4.25 (the EKF says 4).
        assert!((a.mean[0] - 4.25).abs() < 1e-12);
    }
}

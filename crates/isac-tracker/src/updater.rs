//! The [`Updater`] role: predict the measurement of a predicted state and
//! fold a measurement residual into it. [`ExtendedKalmanUpdater`] linearizes
//! with the model's own analytic Jacobian; a non-positive-definite innovation
//! covariance is an error, never a NaN.

use crate::error::TrackerError;
use crate::measurement::MeasurementModel;
use crate::state::{debug_assert_symmetric, symmetrized, GaussianState, Matrix, Vector};
use nalgebra::Cholesky;

/// A predicted measurement with everything an update and a gate need.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasurementPrediction<const N: usize, const M: usize> {
    /// Predicted measurement `h(x)`.
    pub mean: Vector<M>,
    /// Innovation covariance `S = H P H^T + R`.
    pub covariance: Matrix<M, M>,
    /// Cross covariance `P H^T`.
    pub cross_covariance: Matrix<N, M>,
    /// Jacobian `H` at the predicted state.
    pub jacobian: Matrix<M, N>,
    /// Measurement noise `R` used.
    pub noise: Matrix<M, M>,
    /// `S^-1`.
    pub inverse: Matrix<M, M>,
    /// `ln sqrt(det(2 pi S))`, the Gaussian normalizer.
    pub log_normalizer: f64,
}

impl<const N: usize, const M: usize> MeasurementPrediction<N, M> {
    /// Squared Mahalanobis distance `nu^T S^-1 nu` of a residual.
    pub fn distance2(&self, residual: &Vector<M>) -> f64 {
        (residual.transpose() * self.inverse * residual)[(0, 0)]
    }

    /// Gaussian likelihood `N(nu; 0, S)` of a residual.
    pub fn likelihood(&self, residual: &Vector<M>) -> f64 {
        (-0.5 * self.distance2(residual) - self.log_normalizer).exp()
    }

    /// Kalman gain `K = P H^T S^-1`.
    pub fn gain(&self) -> Matrix<N, M> {
        self.cross_covariance * self.inverse
    }
}

/// Role: measurement prediction and update.
pub trait Updater<const N: usize, const M: usize>: Send + Sync {
    /// Predict the measurement of `predicted` under `model`.
    ///
    /// # Errors
    /// [`TrackerError::NotPositiveDefinite`] when `S` has no Cholesky factor.
    fn predict_measurement(
        &self,
        predicted: &GaussianState<N>,
        model: &dyn MeasurementModel<N, M>,
    ) -> Result<MeasurementPrediction<N, M>, TrackerError>;

    /// Posterior after absorbing `residual` (already wrapped by the model).
    fn update(
        &self,
        predicted: &GaussianState<N>,
        prediction: &MeasurementPrediction<N, M>,
        residual: &Vector<M>,
    ) -> GaussianState<N>;
}

/// Extended Kalman filter update, optionally in Joseph form
/// `P = (I - K H) P (I - K H)^T + K R K^T` (guaranteed PSD) instead of the
/// short form `P = P - K S K^T`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExtendedKalmanUpdater {
    /// Use the Joseph-form covariance update.
    pub joseph: bool,
}

impl<const N: usize, const M: usize> Updater<N, M> for ExtendedKalmanUpdater {
    fn predict_measurement(
        &self,
        predicted: &GaussianState<N>,
        model: &dyn MeasurementModel<N, M>,
    ) -> Result<MeasurementPrediction<N, M>, TrackerError> {
        let h = model.jacobian(&predicted.mean);
        let r = model.noise_covariance();
        let pht = predicted.covariance * h.transpose();
        let s = symmetrized(&(h * pht + r));
        if !s.iter().all(|v| v.is_finite()) {
            return Err(TrackerError::NotPositiveDefinite);
        }
        let chol = Cholesky::new(s).ok_or(TrackerError::NotPositiveDefinite)?;
        let l = chol.l();
        let mut log_det = 0.0;
        for i in 0..M {
            let d = l[(i, i)];
            if d <= 0.0 || !d.is_finite() {
                return Err(TrackerError::NotPositiveDefinite);
            }
            log_det += 2.0 * d.ln();
        }
        let inverse = symmetrized(&chol.inverse());
        let log_normalizer = 0.5 * (M as f64 * (2.0 * std::f64::consts::PI).ln() + log_det);
        Ok(MeasurementPrediction {
            mean: model.function(&predicted.mean),
            covariance: s,
            cross_covariance: pht,
            jacobian: h,
            noise: r,
            inverse,
            log_normalizer,
        })
    }

    fn update(
        &self,
        predicted: &GaussianState<N>,
        prediction: &MeasurementPrediction<N, M>,
        residual: &Vector<M>,
    ) -> GaussianState<N> {
        let k = prediction.gain();
        let mean = predicted.mean + k * residual;
        let p = &predicted.covariance;
        let cov = if self.joseph {
            let a = Matrix::<N, N>::identity() - k * prediction.jacobian;
            a * p * a.transpose() + k * prediction.noise * k.transpose()
        } else {
            p - k * prediction.covariance * k.transpose()
        };
        let out = GaussianState::new(mean, cov, predicted.t_s);
        debug_assert_symmetric(&out.covariance);
        out
    }
}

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
    /// Measurement noise used: `R`, plus the second-order linearization
    /// term with [`ExtendedKalmanUpdater::second_order`].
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

    /// Factor `s` and assemble the prediction.
    ///
    /// # Errors
    /// [`TrackerError::NotPositiveDefinite`] when `s` has no Cholesky factor.
    pub fn from_parts(
        mean: Vector<M>,
        s: Matrix<M, M>,
        cross_covariance: Matrix<N, M>,
        jacobian: Matrix<M, N>,
        noise: Matrix<M, M>,
    ) -> Result<Self, TrackerError> {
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
            mean,
            covariance: s,
            cross_covariance,
            jacobian,
            noise,
            inverse,
            log_normalizer,
        })
    }

    /// The same prediction for a detection with its own measurement noise
    /// `r` in place of the model's `r0` (any other part of `noise`, e.g. the
    /// second-order term, is kept).
    ///
    /// # Errors
    /// [`TrackerError::NotPositiveDefinite`] when the new `S` has no Cholesky factor.
    pub fn with_measurement_noise(
        &self,
        r0: &Matrix<M, M>,
        r: &Matrix<M, M>,
    ) -> Result<Self, TrackerError> {
        let noise = self.noise - r0 + r;
        let s = symmetrized(&(self.covariance - self.noise + noise));
        MeasurementPrediction::from_parts(self.mean, s, self.cross_covariance, self.jacobian, noise)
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

    /// Posterior after absorbing `residual` (already wrapped by the model;
    /// the measurement is `prediction.mean + residual`). `model` is the one
    /// `prediction` came from: an iterated update relinearizes it.
    fn update(
        &self,
        predicted: &GaussianState<N>,
        prediction: &MeasurementPrediction<N, M>,
        residual: &Vector<M>,
        model: &dyn MeasurementModel<N, M>,
    ) -> GaussianState<N>;
}

/// Extended Kalman filter update, optionally in Joseph form
/// `P = (I - K H) P (I - K H)^T + K R K^T` (guaranteed PSD) instead of the
/// short form `P = P - K S K^T`, and optionally iterated.
///
/// Iterated EKF (Gauss-Newton on the MAP cost, Bell and Cathey 1993): starting
/// from the plain EKF mean `x_1 = x_p + K_0 nu`, each relinearization at the
/// current iterate `x_i` uses `H_i = dh/dx(x_i)`, `K_i = P H_i^T (H_i P H_i^T + R)^-1`
/// and `x_{i+1} = x_p + K_i (z - h(x_i) - H_i (x_p - x_i))`; the covariance is
/// the update with the last `K_i, H_i`. On a linear model every iterate equals
/// the Kalman update. Iteration stops early when the mean moves by less than
/// `1e-9 (1 + |x|)` per component, or when `S_i` has no Cholesky factor or the
/// iterate is not finite (the last good iterate is kept).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExtendedKalmanUpdater {
    /// Use the Joseph-form covariance update.
    pub joseph: bool,
    /// Gauss-Newton relinearizations after the first EKF step (0 = plain EKF).
    pub iterations: usize,
    /// Gaussian second-order filter terms: the predicted measurement gains
    /// `1/2 tr(H_i'' P)` and the noise `1/2 tr(H_i'' P H_j'' P)` (the variance
    /// of the quadratic term the linearization drops), so `S` covers the
    /// linearization error. Exact mean and covariance for a quadratic `h`.
    pub second_order: bool,
}

impl ExtendedKalmanUpdater {
    /// The plain (non-iterated) EKF.
    pub fn plain(joseph: bool) -> Self {
        ExtendedKalmanUpdater {
            joseph,
            iterations: 0,
            second_order: false,
        }
    }
}

/// Second-order terms of `h` at `x` under covariance `p`: the mean bias
/// `b_i = 1/2 tr(H_i'' P)` and the covariance `C_ij = 1/2 tr(H_i'' P H_j'' P)`
/// of the quadratic part (Gaussian second-order filter).
pub fn second_order_terms<const N: usize, const M: usize>(
    p: &Matrix<N, N>,
    model: &dyn MeasurementModel<N, M>,
    x: &Vector<N>,
) -> (Vector<M>, Matrix<M, M>) {
    let hp: [Matrix<N, N>; M] = model.hessians(x).map(|h| h * p);
    let mut bias = Vector::<M>::zeros();
    let mut cov = Matrix::<M, M>::zeros();
    for i in 0..M {
        bias[i] = 0.5 * hp[i].trace();
        for j in i..M {
            let c = 0.5 * (hp[i] * hp[j]).trace();
            cov[(i, j)] = c;
            cov[(j, i)] = c;
        }
    }
    (bias, cov)
}

/// One linearization: Jacobian, gain and innovation covariance at a point.
struct Linearization<const N: usize, const M: usize> {
    jacobian: Matrix<M, N>,
    gain: Matrix<N, M>,
    innovation_covariance: Matrix<M, M>,
}

/// Gauss-Newton relinearizations of the update of `predicted` by measurement
/// `z`, starting from the plain EKF iterate `mean`.
fn relinearize<const N: usize, const M: usize>(
    predicted: &GaussianState<N>,
    model: &dyn MeasurementModel<N, M>,
    z: &Vector<M>,
    bias: &Vector<M>,
    noise: &Matrix<M, M>,
    mut mean: Vector<N>,
    iterations: usize,
) -> (Vector<N>, Option<Linearization<N, M>>) {
    let p = &predicted.covariance;
    let mut last = None;
    for _ in 0..iterations {
        let h = model.jacobian(&mean);
        let pht = p * h.transpose();
        let s = symmetrized(&(h * pht + noise));
        let Some(chol) = Cholesky::new(s) else { break };
        let k = pht * chol.inverse();
        let nu = model.residual(z, &(model.function(&mean) + bias)) + h * (mean - predicted.mean);
        let next = predicted.mean + k * nu;
        if !next.iter().all(|v| v.is_finite()) {
            break;
        }
        let converged = next
            .iter()
            .zip(mean.iter())
            .all(|(a, b)| (a - b).abs() <= 1e-9 * (1.0 + a.abs()));
        mean = next;
        last = Some(Linearization {
            jacobian: h,
            gain: k,
            innovation_covariance: s,
        });
        if converged {
            break;
        }
    }
    (mean, last)
}

impl<const N: usize, const M: usize> Updater<N, M> for ExtendedKalmanUpdater {
    fn predict_measurement(
        &self,
        predicted: &GaussianState<N>,
        model: &dyn MeasurementModel<N, M>,
    ) -> Result<MeasurementPrediction<N, M>, TrackerError> {
        let h = model.jacobian(&predicted.mean);
        let mut mean = model.function(&predicted.mean);
        let mut r = model.noise_covariance();
        if self.second_order {
            let (bias, extra) = second_order_terms(&predicted.covariance, model, &predicted.mean);
            mean += bias;
            r += extra;
        }
        let pht = predicted.covariance * h.transpose();
        let s = symmetrized(&(h * pht + r));
        MeasurementPrediction::from_parts(mean, s, pht, h, r)
    }

    fn update(
        &self,
        predicted: &GaussianState<N>,
        prediction: &MeasurementPrediction<N, M>,
        residual: &Vector<M>,
        model: &dyn MeasurementModel<N, M>,
    ) -> GaussianState<N> {
        let k0 = prediction.gain();
        let first = predicted.mean + k0 * residual;
        let z = prediction.mean + residual;
        // The second-order mean bias of the prediction, kept at every iterate.
        let bias = if self.second_order && self.iterations > 0 {
            prediction.mean - model.function(&predicted.mean)
        } else {
            Vector::<M>::zeros()
        };
        let (mean, lin) = relinearize(
            predicted,
            model,
            &z,
            &bias,
            &prediction.noise,
            first,
            self.iterations,
        );
        let (k, h, s) = match &lin {
            Some(l) => (l.gain, l.jacobian, l.innovation_covariance),
            None => (k0, prediction.jacobian, prediction.covariance),
        };
        let p = &predicted.covariance;
        let cov = if self.joseph {
            let a = Matrix::<N, N>::identity() - k * h;
            a * p * a.transpose() + k * prediction.noise * k.transpose()
        } else {
            p - k * s * k.transpose()
        };
        let out = GaussianState::new(mean, cov, predicted.t_s);
        debug_assert_symmetric(&out.covariance);
        out
    }
}

//! Gaussian state and the static-dimension matrix aliases every part uses.
//! Dimensions live in the types (`N` state, `M` measurement), so a Jacobian
//! of the wrong shape does not compile.

use nalgebra::{SMatrix, SVector};

/// Column vector of `D` reals.
pub type Vector<const D: usize> = SVector<f64, D>;
/// `R x C` real matrix.
pub type Matrix<const R: usize, const C: usize> = SMatrix<f64, R, C>;

/// A Gaussian estimate of an `N`-dimensional state at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussianState<const N: usize> {
    /// Mean (ENU positions first, then velocities).
    pub mean: Vector<N>,
    /// Covariance, symmetric positive semi-definite.
    pub covariance: Matrix<N, N>,
    /// Sensor-timeline time of the estimate, s.
    pub t_s: f64,
}

impl<const N: usize> GaussianState<N> {
    /// Build a state, symmetrizing the covariance.
    pub fn new(mean: Vector<N>, covariance: Matrix<N, N>, t_s: f64) -> Self {
        GaussianState {
            mean,
            covariance: symmetrized(&covariance),
            t_s,
        }
    }
}

/// `(A + A^T) / 2`: removes the round-off asymmetry of a covariance update.
pub fn symmetrized<const N: usize>(a: &Matrix<N, N>) -> Matrix<N, N> {
    (a + a.transpose()) * 0.5
}

/// Debug-build check that a covariance is symmetric to round-off.
pub(crate) fn debug_assert_symmetric<const N: usize>(a: &Matrix<N, N>) {
    if cfg!(debug_assertions) {
        let scale = a.amax().max(1e-300);
        let asym = (a - a.transpose()).amax();
        debug_assert!(
            asym <= 1e-9 * scale,
            "covariance not symmetric: {asym} of {scale}"
        );
    }
}

/// Reduce a weighted Gaussian mixture (weights summing to one) to its mean
/// and covariance: `x = sum w_i x_i`, `P = sum w_i (P_i + (x_i - x)(x_i - x)^T)`.
/// A single component of weight 1 is returned unchanged, so a one-hypothesis
/// association is exactly the Kalman update.
///
/// # Panics
/// When `components` is empty.
pub fn reduce_mixture<const N: usize>(components: &[(f64, GaussianState<N>)]) -> GaussianState<N> {
    assert!(!components.is_empty(), "reduce_mixture of an empty mixture");
    let live: Vec<&(f64, GaussianState<N>)> = components.iter().filter(|(w, _)| *w > 0.0).collect();
    if live.len() == 1 && live[0].0 == 1.0 {
        return live[0].1.clone();
    }
    let t_s = components[0].1.t_s;
    let total: f64 = live.iter().map(|(w, _)| *w).sum();
    let mut mean = Vector::<N>::zeros();
    for (w, s) in &live {
        mean += s.mean * (*w / total);
    }
    let mut cov = Matrix::<N, N>::zeros();
    for (w, s) in &live {
        let d = s.mean - mean;
        cov += (s.covariance + d * d.transpose()) * (*w / total);
    }
    GaussianState::new(mean, cov, t_s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mixture_of_two_points_closed_form() {
        // Two 1-D components at -1 and +1 with unit variance, equal weight:
        // mean 0, variance 1 + 1 = 2.
        let a = GaussianState::new(Vector::<1>::new(-1.0), Matrix::<1, 1>::new(1.0), 0.0);
        let b = GaussianState::new(Vector::<1>::new(1.0), Matrix::<1, 1>::new(1.0), 0.0);
        let m = reduce_mixture(&[(0.5, a.clone()), (0.5, b)]);
        assert!(m.mean[0].abs() < 1e-15);
        assert!((m.covariance[(0, 0)] - 2.0).abs() < 1e-15);
        let one = reduce_mixture(&[(0.0, a.clone()), (1.0, a.clone())]);
        assert_eq!(one, a);
    }
}

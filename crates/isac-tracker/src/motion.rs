//! Motion model and the [`Predictor`] role: constant velocity with
//! white-acceleration process noise, in any number of spatial axes (`N = 2 d`
//! states: `d` positions then `d` velocities).

use crate::state::{debug_assert_symmetric, reduce_mixture, GaussianState, Matrix};
use crate::track::Track;

/// Weighted mode-conditioned estimates of one track (the IMM's): mode
/// probability and state, in the predictor's mode order.
pub type ModeSet<const N: usize> = Vec<(f64, GaussianState<N>)>;

/// Role: carry a state forward in time.
pub trait Predictor<const N: usize>: Send + Sync {
    /// The prior propagated to `t_s` (which may equal its own time).
    fn predict(&self, prior: &GaussianState<N>, t_s: f64) -> GaussianState<N>;

    /// A multiple-model predictor's mode-conditioned predictions of
    /// `modes` at `t_s` (mixed, then each mode's model), weighted by the
    /// predicted mode probabilities. Empty for a single-model predictor
    /// (the default), and for a track without modes.
    fn predict_modes(&self, _modes: &[(f64, GaussianState<N>)], _t_s: f64) -> ModeSet<N> {
        Vec::new()
    }

    /// The modes a track born with `state` starts with (empty for a
    /// single-model predictor, the default).
    fn initial_modes(&self, _state: &GaussianState<N>) -> ModeSet<N> {
        Vec::new()
    }

    /// A track's prediction at `t_s`: its state's, or the moment-matched
    /// mixture of its modes' predictions when it has modes.
    fn predict_track(&self, track: &Track<N>, t_s: f64) -> GaussianState<N> {
        let modes = self.predict_modes(&track.modes, t_s);
        if modes.is_empty() {
            self.predict(&track.state, t_s)
        } else {
            reduce_mixture(&modes)
        }
    }
}

/// Constant-velocity motion with continuous white acceleration of spectral
/// density `sigma_a^2` per axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstantVelocity {
    /// Acceleration sigma, m/s^2.
    pub sigma_accel_mps2: f64,
}

impl ConstantVelocity {
    /// Transition matrix `F(dt)`: position += velocity x dt.
    ///
    /// # Panics
    /// When `N` is odd (a caller contract: states are positions then velocities).
    pub fn transition<const N: usize>(&self, dt_s: f64) -> Matrix<N, N> {
        assert!(N & 1 == 0, "constant-velocity state dimension must be even");
        let d = N / 2;
        let mut f = Matrix::<N, N>::identity();
        for i in 0..d {
            f[(i, i + d)] = dt_s;
        }
        f
    }

    /// Process noise `Q(dt)`: per axis `q [dt^3/3, dt^2/2; dt^2/2, dt]`,
    /// `q = sigma_a^2`.
    ///
    /// # Panics
    /// When `N` is odd.
    pub fn process_noise<const N: usize>(&self, dt_s: f64) -> Matrix<N, N> {
        assert!(N & 1 == 0, "constant-velocity state dimension must be even");
        let d = N / 2;
        let q = self.sigma_accel_mps2 * self.sigma_accel_mps2;
        let dt = dt_s.abs();
        let mut m = Matrix::<N, N>::zeros();
        for i in 0..d {
            m[(i, i)] = q * dt * dt * dt / 3.0;
            m[(i, i + d)] = q * dt * dt / 2.0;
            m[(i + d, i)] = q * dt * dt / 2.0;
            m[(i + d, i + d)] = q * dt;
        }
        m
    }
}

impl<const N: usize> Predictor<N> for ConstantVelocity {
    fn predict(&self, prior: &GaussianState<N>, t_s: f64) -> GaussianState<N> {
        let dt = t_s - prior.t_s;
        if dt == 0.0 {
            return prior.clone();
        }
        linear_predict(
            prior,
            &self.transition::<N>(dt),
            &self.process_noise::<N>(dt),
            t_s,
        )
    }
}

/// `N(F x, F P F^T + Q)` at `t_s`: the prediction of every linear motion
/// model (constant velocity, a coordinated turn at a fixed rate).
pub(crate) fn linear_predict<const N: usize>(
    prior: &GaussianState<N>,
    f: &Matrix<N, N>,
    q: &Matrix<N, N>,
    t_s: f64,
) -> GaussianState<N> {
    let p = f * prior.covariance * f.transpose() + q;
    let out = GaussianState::new(f * prior.mean, p, t_s);
    debug_assert_symmetric(&out.covariance);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::Vector;

    #[test]
    fn predictions_compose() {
        // For white-acceleration CV, predicting a then b equals predicting a + b.
        let cv = ConstantVelocity {
            sigma_accel_mps2: 0.5,
        };
        let mut p = Matrix::<6, 6>::identity() * 4.0;
        p[(0, 3)] = 0.5;
        p[(3, 0)] = 0.5;
        let s = GaussianState::new(
            Vector::<6>::from_column_slice(&[1.0, 2.0, 3.0, 0.5, -1.0, 0.1]),
            p,
            0.0,
        );
        let two = cv.predict(&cv.predict(&s, 0.64), 1.92);
        let one = cv.predict(&s, 1.92);
        assert!((two.mean - one.mean).amax() < 1e-12);
        assert!((two.covariance - one.covariance).amax() < 1e-12);
    }

    #[test]
    fn process_noise_closed_form() {
        let cv = ConstantVelocity {
            sigma_accel_mps2: 2.0,
        };
        let q = cv.process_noise::<4>(3.0);
        // q = 4: dt^3/3 * 4 = 36, dt^2/2 * 4 = 18, dt * 4 = 12.
        assert_eq!(q[(0, 0)], 36.0);
        assert_eq!(q[(0, 2)], 18.0);
        assert_eq!(q[(2, 2)], 12.0);
        assert_eq!(q[(0, 1)], 0.0);
    }
}

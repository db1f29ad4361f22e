//! Coordinated turn at a known horizontal turn rate: the IMM's turning
//! modes ([`crate::imm`]). The state is the constant-velocity model's
//! (`d` positions then `d` velocities, `N = 2 d`, `d` = 2 or 3): the
//! horizontal velocity `(vx, vy)` rotates at `omega` rad/s, any vertical
//! axis moves at constant velocity. The turn rate is the mode's parameter,
//! not a state, so every mode of the IMM shares one state space.

use crate::motion::{linear_predict, ConstantVelocity, Predictor};
use crate::state::{GaussianState, Matrix};

/// Coordinated turn at `turn_rate_rad_s` (positive: counter-clockwise seen
/// from above, a left turn in ENU) with the constant-velocity model's white
/// acceleration of `sigma_accel_mps2` per axis as process noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoordinatedTurn {
    /// Horizontal turn rate, rad/s (0 is constant velocity).
    pub turn_rate_rad_s: f64,
    /// Acceleration sigma of the process noise, m/s^2.
    pub sigma_accel_mps2: f64,
}

impl CoordinatedTurn {
    /// Transition matrix `F(dt)`: for `w = omega dt`,
    /// `x += (sin w vx - (1 - cos w) vy) / omega`,
    /// `y += ((1 - cos w) vx + sin w vy) / omega`, the velocity rotated by
    /// `w`; `omega dt -> 0` is the constant-velocity matrix.
    ///
    /// # Panics
    /// When `N` is not 4 or 6 (a caller contract).
    pub fn transition<const N: usize>(&self, dt_s: f64) -> Matrix<N, N> {
        assert!(
            N == 4 || N == 6,
            "coordinated turn needs a 2-D or 3-D state"
        );
        let d = N / 2;
        let mut f = ConstantVelocity {
            sigma_accel_mps2: self.sigma_accel_mps2,
        }
        .transition::<N>(dt_s);
        let w = self.turn_rate_rad_s * dt_s;
        let (s, c) = w.sin_cos();
        // sin(w) / omega and (1 - cos w) / omega, by their series near 0.
        let (a, b) = if w.abs() < 1e-6 {
            (dt_s * (1.0 - w * w / 6.0), dt_s * w / 2.0)
        } else {
            (s / self.turn_rate_rad_s, (1.0 - c) / self.turn_rate_rad_s)
        };
        let (vx, vy) = (d, d + 1);
        f[(0, vx)] = a;
        f[(0, vy)] = -b;
        f[(1, vx)] = b;
        f[(1, vy)] = a;
        f[(vx, vx)] = c;
        f[(vx, vy)] = -s;
        f[(vy, vx)] = s;
        f[(vy, vy)] = c;
        f
    }
}

impl<const N: usize> Predictor<N> for CoordinatedTurn {
    fn predict(&self, prior: &GaussianState<N>, t_s: f64) -> GaussianState<N> {
        let dt = t_s - prior.t_s;
        if dt == 0.0 {
            return prior.clone();
        }
        let f = self.transition::<N>(dt);
        let q = ConstantVelocity {
            sigma_accel_mps2: self.sigma_accel_mps2,
        }
        .process_noise::<N>(dt);
        linear_predict(prior, &f, &q, t_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::Vector;

    #[test]
    fn a_quarter_turn_is_the_closed_form_arc() {
        // 3 m/s east at the origin, turning left at 20 deg/s: after a
        // quarter turn (4.5 s) the target is at (r, r) of the circle
        // centred (0, r), r = v / omega, flying north at 3 m/s.
        let omega = 20f64.to_radians();
        let ct = CoordinatedTurn {
            turn_rate_rad_s: omega,
            sigma_accel_mps2: 0.3,
        };
        let s = GaussianState::new(
            Vector::<6>::from_column_slice(&[0.0, 0.0, 50.0, 3.0, 0.0, 0.2]),
            Matrix::<6, 6>::identity(),
            0.0,
        );
        let t = std::f64::consts::FRAC_PI_2 / omega;
        let p = ct.predict(&s, t);
        let r = 3.0 / omega;
        let want = [r, r, 50.0 + 0.2 * t, 0.0, 3.0, 0.2];
        for (i, w) in want.iter().enumerate() {
            assert!((p.mean[i] - w).abs() < 1e-12, "{i}: {} vs {w}", p.mean[i]);
        }
        // A right turn mirrors it: (r, -r), flying south.
        let right = CoordinatedTurn {
            turn_rate_rad_s: -omega,
            ..ct
        };
        let q = right.predict(&s, t);
        assert!((q.mean[0] - r).abs() < 1e-12 && (q.mean[1] + r).abs() < 1e-12);
        assert!((q.mean[4] + 3.0).abs() < 1e-12);
    }

    #[test]
    fn predictions_compose_and_a_zero_rate_is_constant_velocity() {
        let ct = CoordinatedTurn {
            turn_rate_rad_s: 0.3,
            sigma_accel_mps2: 0.5,
        };
        let s = GaussianState::new(
            Vector::<4>::from_column_slice(&[1.0, 2.0, 0.5, -1.0]),
            Matrix::<4, 4>::identity() * 2.0,
            0.0,
        );
        // The mean composes exactly (rotations compose); the covariance
        // does not (the white-acceleration Q is the CV one, not rotated).
        let two = ct.predict(&ct.predict(&s, 0.64), 1.92);
        let one = ct.predict(&s, 1.92);
        assert!((two.mean - one.mean).amax() < 1e-12);
        let zero = CoordinatedTurn {
            turn_rate_rad_s: 0.0,
            ..ct
        };
        let cv = ConstantVelocity {
            sigma_accel_mps2: 0.5,
        };
        let (a, b) = (zero.predict(&s, 1.3), cv.predict(&s, 1.3));
        assert!((a.mean - b.mean).amax() < 1e-12);
        assert!((a.covariance - b.covariance).amax() < 1e-12);
    }
}

//! Trajectories: a path parameterized by arc length (straight lines and
//! circular arcs) flown with a piecewise speed profile (cruise, constant
//! acceleration, hold). Position is `path(s(t))` and velocity
//! `path'(s(t)) * s'(t)`, both in closed form.

use crate::Vec3;
use serde::{Deserialize, Serialize};

/// One piece of the path, starting at cumulative arc length `s0_m`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum PathPiece {
    /// A straight line from `start_m` along the unit vector `dir`.
    Line {
        /// Start point, ENU m.
        start_m: Vec3,
        /// Unit direction.
        dir: Vec3,
    },
    /// A circular arc of `radius_m` about `centre_m`, starting at
    /// `centre + radius * radial` heading along the unit vector `tangent`
    /// (orthogonal to `radial`).
    Arc {
        /// Centre, ENU m.
        centre_m: Vec3,
        /// Radius, m (> 0).
        radius_m: f64,
        /// Unit vector from the centre to the arc's start.
        radial: Vec3,
        /// Unit direction of flight at the arc's start.
        tangent: Vec3,
    },
}

/// One piece of the speed profile: from `t0_s`, at arc length `s0_m`, the
/// speed is `v0_mps + a_mps2 * tau` for `duration_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpeedPiece {
    /// Start time, s.
    pub t0_s: f64,
    /// Arc length at the start, m.
    pub s0_m: f64,
    /// Speed at the start, m/s (>= 0).
    pub v0_mps: f64,
    /// Constant acceleration along the path, m/s^2.
    pub a_mps2: f64,
    /// Duration, s (>= 0).
    pub duration_s: f64,
}

/// A target flying a path with a speed profile, from `start_time_s` to
/// `end_time_s()`. Outside that interval the target is absent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Time the flight starts, s.
    pub start_time_s: f64,
    /// Position of a target with an empty path (a hover), ENU m.
    origin_m: Vec3,
    /// Path pieces.
    path: Vec<PathPiece>,
    /// Cumulative arc length at the start of each piece, plus the total, m.
    cumulative_m: Vec<f64>,
    /// Speed profile, in time order.
    profile: Vec<SpeedPiece>,
    /// Time the flight ends, s.
    end_s: f64,
}

impl Trajectory {
    /// Straight segments between validated waypoints (>= 2, distinct
    /// consecutive) at one positive speed, starting at the first waypoint.
    pub fn new(waypoints_m: Vec<Vec3>, speed_mps: f64, start_time_s: f64) -> Self {
        let mut cumulative_m = Vec::with_capacity(waypoints_m.len());
        let mut s = 0.0;
        cumulative_m.push(0.0);
        for w in waypoints_m.windows(2) {
            s += (w[1] - w[0]).norm();
            cumulative_m.push(s);
        }
        let path = waypoints_m
            .windows(2)
            .zip(cumulative_m.windows(2))
            .map(|(w, c)| PathPiece::Line {
                start_m: w[0],
                dir: (w[1] - w[0]) * (1.0 / (c[1] - c[0])),
            })
            .collect();
        let length_m = s;
        Trajectory {
            start_time_s,
            origin_m: waypoints_m[0],
            path,
            cumulative_m,
            profile: vec![SpeedPiece {
                t0_s: start_time_s,
                s0_m: 0.0,
                v0_mps: speed_mps,
                a_mps2: 0.0,
                duration_s: length_m / speed_mps,
            }],
            end_s: start_time_s + length_m / speed_mps,
        }
    }

    /// A general trajectory: path pieces with their lengths (m, > 0), a
    /// speed profile whose pieces follow each other in time from
    /// `start_time_s`, and the start point used when the path is empty.
    pub fn from_parts(
        origin_m: Vec3,
        pieces: Vec<(PathPiece, f64)>,
        profile: Vec<SpeedPiece>,
        start_time_s: f64,
    ) -> Self {
        let mut cumulative_m = vec![0.0];
        let mut s = 0.0;
        for (_, len) in &pieces {
            s += len;
            cumulative_m.push(s);
        }
        let end_s = profile
            .last()
            .map(|p| p.t0_s + p.duration_s)
            .unwrap_or(start_time_s);
        Trajectory {
            start_time_s,
            origin_m,
            path: pieces.into_iter().map(|(p, _)| p).collect(),
            cumulative_m,
            profile,
            end_s,
        }
    }

    /// Total path length, m.
    pub fn length_m(&self) -> f64 {
        *self.cumulative_m.last().unwrap_or(&0.0)
    }

    /// Time the flight ends, s.
    pub fn end_time_s(&self) -> f64 {
        self.end_s
    }

    /// True when the target exists at `t_s`.
    pub fn is_live(&self, t_s: f64) -> bool {
        t_s >= self.start_time_s && t_s <= self.end_time_s()
    }

    /// The speed profile's pieces, in time order.
    pub fn profile(&self) -> &[SpeedPiece] {
        &self.profile
    }

    /// Arc length (m) and speed along the path (m/s) at `t_s` (inside the flight).
    fn progress(&self, t_s: f64) -> (f64, f64) {
        let k = self
            .profile
            .partition_point(|p| p.t0_s <= t_s)
            .saturating_sub(1);
        let Some(p) = self.profile.get(k) else {
            return (0.0, 0.0);
        };
        // The last piece is not clamped: the path's length bounds it.
        let tau = if k + 1 < self.profile.len() {
            (t_s - p.t0_s).min(p.duration_s)
        } else {
            t_s - p.t0_s
        };
        let s = p.s0_m + p.v0_mps * tau + 0.5 * p.a_mps2 * tau * tau;
        (s.min(self.length_m()), (p.v0_mps + p.a_mps2 * tau).max(0.0))
    }

    /// Position and velocity at `t_s`, or `None` outside the flight.
    pub fn state_at(&self, t_s: f64) -> Option<(Vec3, Vec3)> {
        if !self.is_live(t_s) {
            return None;
        }
        if self.path.is_empty() {
            return Some((self.origin_m, Vec3::new(0.0, 0.0, 0.0)));
        }
        let (s, speed) = self.progress(t_s);
        let last = self.path.len() - 1;
        let i = match self
            .cumulative_m
            .binary_search_by(|c| c.partial_cmp(&s).unwrap_or(std::cmp::Ordering::Less))
        {
            Ok(i) => i.min(last),
            Err(i) => i.saturating_sub(1).min(last),
        };
        let ds = s - self.cumulative_m[i];
        let (p, dir) = match self.path[i] {
            PathPiece::Line { start_m, dir } => (start_m + dir * ds, dir),
            PathPiece::Arc {
                centre_m,
                radius_m,
                radial,
                tangent,
            } => {
                let (sin, cos) = (ds / radius_m).sin_cos();
                (
                    centre_m + (radial * cos + tangent * sin) * radius_m,
                    tangent * cos - radial * sin,
                )
            }
        };
        Some((p, dir * speed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_transit() {
        let t = Trajectory::new(
            vec![Vec3::new(27.0, -40.0, 55.0), Vec3::new(27.0, 42.0, 55.0)],
            2.0,
            0.0,
        );
        assert_eq!(t.end_time_s(), 41.0);
        let (p, v) = t.state_at(10.0).unwrap();
        assert_eq!(p, Vec3::new(27.0, -20.0, 55.0));
        assert_eq!(v, Vec3::new(0.0, 2.0, 0.0));
        assert!(t.state_at(41.5).is_none());
        assert!(t.state_at(-0.1).is_none());
    }

    #[test]
    fn polyline_turns_at_waypoints() {
        let t = Trajectory::new(
            vec![
                Vec3::new(0.0, 0.0, 50.0),
                Vec3::new(10.0, 0.0, 50.0),
                Vec3::new(10.0, 10.0, 50.0),
            ],
            1.0,
            5.0,
        );
        let (p, v) = t.state_at(20.0).unwrap();
        assert!((p - Vec3::new(10.0, 5.0, 50.0)).norm() < 1e-12);
        assert!((v - Vec3::new(0.0, 1.0, 0.0)).norm() < 1e-12);
        let (p, _) = t.state_at(25.0).unwrap();
        assert!((p - Vec3::new(10.0, 10.0, 50.0)).norm() < 1e-12);
    }

    #[test]
    fn an_empty_path_hovers_at_its_origin() {
        let o = Vec3::new(3.0, 4.0, 30.0);
        let hold = SpeedPiece {
            t0_s: 2.0,
            s0_m: 0.0,
            v0_mps: 0.0,
            a_mps2: 0.0,
            duration_s: 10.0,
        };
        let t = Trajectory::from_parts(o, vec![], vec![hold], 2.0);
        assert_eq!(t.end_time_s(), 12.0);
        assert_eq!(t.state_at(7.0), Some((o, Vec3::new(0.0, 0.0, 0.0))));
        assert!(t.state_at(12.5).is_none());
    }
}

//! Piecewise-straight constant-speed trajectories.

use crate::Vec3;
use serde::{Deserialize, Serialize};

/// A target flying straight segments between waypoints at constant speed,
/// starting at `start_time_s`. Outside `[start, end]` the target is absent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Waypoints, ENU m (at least two, consecutive ones distinct).
    pub waypoints_m: Vec<Vec3>,
    /// Speed along the path, m/s (> 0).
    pub speed_mps: f64,
    /// Time at the first waypoint, s.
    pub start_time_s: f64,
    /// Cumulative path length at each waypoint, m (derived).
    cumulative_m: Vec<f64>,
}

impl Trajectory {
    /// Build from validated waypoints (>= 2, distinct consecutive) and a positive speed.
    pub fn new(waypoints_m: Vec<Vec3>, speed_mps: f64, start_time_s: f64) -> Self {
        let mut cumulative_m = Vec::with_capacity(waypoints_m.len());
        let mut s = 0.0;
        cumulative_m.push(0.0);
        for w in waypoints_m.windows(2) {
            s += (w[1] - w[0]).norm();
            cumulative_m.push(s);
        }
        Trajectory {
            waypoints_m,
            speed_mps,
            start_time_s,
            cumulative_m,
        }
    }

    /// Total path length, m.
    pub fn length_m(&self) -> f64 {
        *self.cumulative_m.last().unwrap_or(&0.0)
    }

    /// Time the last waypoint is reached, s.
    pub fn end_time_s(&self) -> f64 {
        self.start_time_s + self.length_m() / self.speed_mps
    }

    /// True when the target exists at `t_s`.
    pub fn is_live(&self, t_s: f64) -> bool {
        t_s >= self.start_time_s && t_s <= self.end_time_s()
    }

    /// Position and velocity at `t_s`, or `None` outside the flight.
    pub fn state_at(&self, t_s: f64) -> Option<(Vec3, Vec3)> {
        if !self.is_live(t_s) {
            return None;
        }
        let s = ((t_s - self.start_time_s) * self.speed_mps).min(self.length_m());
        // Segment containing arc length s.
        let i = match self
            .cumulative_m
            .binary_search_by(|c| c.partial_cmp(&s).unwrap_or(std::cmp::Ordering::Less))
        {
            Ok(i) => i.min(self.waypoints_m.len() - 2),
            Err(i) => i.saturating_sub(1).min(self.waypoints_m.len() - 2),
        };
        let a = self.waypoints_m[i];
        let b = self.waypoints_m[i + 1];
        let seg = self.cumulative_m[i + 1] - self.cumulative_m[i];
        let dir = (b - a) * (1.0 / seg);
        let p = a + dir * (s - self.cumulative_m[i]);
        Some((p, dir * self.speed_mps))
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
}

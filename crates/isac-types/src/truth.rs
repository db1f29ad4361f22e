//! Ground-truth samples (`truth.csv`).

use crate::vec3::Vec3;
use serde::{Deserialize, Serialize};

/// True kinematic state of one target at one sensor-timeline instant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TruthSample {
    /// Sensor-timeline time, seconds.
    pub t: f64,
    /// Target name as declared in the scenario.
    pub target: String,
    /// Position, ENU metres.
    pub position_m: Vec3,
    /// Velocity, ENU m/s.
    pub velocity_mps: Vec3,
}

//! What the design screens read off the geometry: each target's kinematic
//! [`Look`] at each CPI, and the median they summarise a column of looks
//! with. Its own module so that the screens (`design`, `design_crlb`,
//! `design_waveform`, `design_mc`) share it without importing each other.

use crate::validate::Scenario;
use isac_types::{BistaticGeometry, Vec3};

/// Kinematic observables of one target at one CPI.
#[derive(Debug, Clone, Copy)]
pub struct Look {
    /// Position, m.
    pub position_m: Vec3,
    /// Excess range, m.
    pub excess_range_m: f64,
    /// Range rate, m/s.
    pub range_rate_mps: f64,
    /// Cone azimuth, deg.
    pub azimuth_deg: f64,
    /// Elevation, deg.
    pub elevation_deg: f64,
    /// Ground bearing, deg.
    pub ground_bearing_deg: f64,
}

impl Look {
    /// Observe a point moving with `v` from the bistatic pair.
    pub fn of(g: &BistaticGeometry, p: Vec3, v: Vec3) -> Look {
        Look {
            position_m: p,
            excess_range_m: g.excess_range_m(p),
            range_rate_mps: g.range_rate_mps(p, v),
            azimuth_deg: g.azimuth_rad(p).to_degrees(),
            elevation_deg: g.elevation_rad(p).to_degrees(),
            ground_bearing_deg: g.ground_bearing_rad(p).to_degrees(),
        }
    }
}

/// Every target's look at every CPI (`None` where not live).
pub fn looks(s: &Scenario) -> Vec<Vec<Option<Look>>> {
    let g = s.geometry();
    s.targets
        .iter()
        .map(|t| {
            (0..s.cpi_count)
                .map(|k| {
                    t.trajectory
                        .state_at(s.cpi_time_s(k))
                        .map(|(p, v)| Look::of(&g, p, v))
                })
                .collect()
        })
        .collect()
}

/// Median of a non-empty slice (NaN for an empty one).
pub fn median(v: &[f64]) -> f64 {
    isac_types::special::median(v).unwrap_or(f64::NAN)
}

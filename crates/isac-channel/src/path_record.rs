//! One propagation path as users see it: a record of `isac paths --json`
//! and of a path file's steps. Its own module so that the path file
//! (`pathfile`) and the paths report (`record`, which may replay that
//! file) both read it without depending on each other.

use crate::paths::{PathKind, Ray};
use isac_types::consts::SPEED_OF_LIGHT_MPS;
use serde::{Deserialize, Serialize};

/// One path as users (and path files) see it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PathRecord {
    /// `los`, `ground`, `target`, `ground-target`, `target-ground` or `scatterer`.
    pub kind: PathKind,
    /// Target name (target kinds), else null.
    #[serde(default)]
    pub target: Option<String>,
    /// Propagation delay, s.
    pub delay_s: f64,
    /// Path length minus the UE-gNB baseline, m (derived; optional in path files).
    #[serde(default)]
    pub excess_range_m: f64,
    /// Doppler `-(d length / dt) / lambda`, Hz.
    pub doppler_hz: f64,
    /// Complex gain at the carrier, real part (includes the propagation phase
    /// `exp(-j 2 pi f_c tau)`, as a ray tracer reports it).
    pub gain_re: f64,
    /// Imaginary part of the gain.
    pub gain_im: f64,
    /// `|gain|^2` in dB (derived; optional in path files).
    #[serde(default)]
    pub power_db: f64,
    /// Arrival cone angle `asin(u . column_axis)`, deg.
    pub arrival_azimuth_deg: f64,
    /// Arrival elevation `asin(u . up)`, deg.
    pub arrival_elevation_deg: f64,
}

impl PathRecord {
    /// Record of a ray; `names` are the scenario's target names.
    pub fn from_ray(r: &Ray, names: &[String], wavelength_m: f64, baseline_m: f64) -> Self {
        let g = r.gain_at_carrier(wavelength_m);
        PathRecord {
            kind: r.kind,
            target: r.target.and_then(|i| names.get(i).cloned()),
            delay_s: r.delay_s(),
            excess_range_m: r.length_m - baseline_m,
            doppler_hz: r.doppler_hz(wavelength_m),
            gain_re: g.re,
            gain_im: g.im,
            power_db: 10.0 * g.norm_sqr().log10(),
            arrival_azimuth_deg: r.cos_col.clamp(-1.0, 1.0).asin().to_degrees(),
            arrival_elevation_deg: r.cos_row.clamp(-1.0, 1.0).asin().to_degrees(),
        }
    }

    /// Total path length `c * delay`, m.
    pub fn length_m(&self) -> f64 {
        self.delay_s * SPEED_OF_LIGHT_MPS
    }
}

//! The sensor noise model (`tracker.noise_model = "sensor"`): each
//! detection's measurement sigmas from what the report says about it.
//!
//! For a peak of integrated S/N `eta` (the cell S/N, linear) in a transform
//! of resolution `delta`, the Cramer-Rao bound of a single-tone frequency
//! estimate over `n` samples (Rife and Boorstyn 1974) is
//!
//! ```text
//! sigma = delta * sqrt(6) / (2 pi) * sqrt(n^2 / (n^2 - 1)) / sqrt(eta)
//! ```
//!
//! (`n -> inf` for the 624-tone range and 64-occasion Doppler transforms).
//! Range uses the range resolution `c / B`, range rate `lambda / T_CPI`, and
//! the two angles the array's sine-space resolution `lambda / (n d)` over its
//! columns (azimuth) or rows (elevation), divided by the cosine of the
//! measured angle (the model measures the angle, not its sine). An array
//! axis with one element measures nothing: the floor alone.
//!
//! Each sigma is `sqrt(floor^2 + (k sigma_crb)^2)`: `floor` is the detector's
//! characterized residual (`DetectorOperatingData::sigmas`, the
//! outlier-inclusive residual spread the node reports) times
//! `sensor_floor_scale`; `k = sensor_crb_scale` carries the windows'
//! main-lobe widening and interpolation loss. A strong echo is therefore as
//! good as the characterization says and no better; a weak one is worse, by
//! the bound.

use crate::config::{NoiseConfig, SensorSettings, TrackerConfig};
use crate::measurement::Sigmas;
use isac_types::{DetectorOperatingData, MeasurementSigmas};

/// Largest `1 / cos(angle)` applied to an angular bound (about 84 deg).
const MAX_SECANT: f64 = 10.0;

/// Per-detection sigmas from the report's operating data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorNoise {
    /// Multiplier of the Cramer-Rao-type term.
    pub crb_scale: f64,
    /// Multiplier of the characterized floor.
    pub floor_scale: f64,
}

/// `sqrt(6) / (2 pi) sqrt(n^2 / (n^2 - 1))`, the bound's factor for `n`
/// samples (`None` for fewer than 2: nothing is resolved).
fn tone_factor(n: Option<u32>) -> Option<f64> {
    let k = 6f64.sqrt() / (2.0 * std::f64::consts::PI);
    match n {
        None => Some(k),
        Some(n) if n >= 2 => {
            let n2 = f64::from(n).powi(2);
            Some(k * (n2 / (n2 - 1.0)).sqrt())
        }
        Some(_) => None,
    }
}

impl SensorNoise {
    /// From the tracker config.
    pub fn from_config(cfg: &TrackerConfig) -> Self {
        match &cfg.noise {
            NoiseConfig::Sensor(s) => SensorNoise::from_settings(s),
            NoiseConfig::Constant(_) => SensorNoise::from_settings(&SensorSettings::default()),
        }
    }

    /// The model of `noise = { kind = "sensor", ... }`.
    pub fn from_settings(s: &SensorSettings) -> Self {
        SensorNoise {
            crb_scale: s.crb_scale,
            floor_scale: s.floor_scale,
        }
    }

    /// The floor alone: the detector's characterized sigmas times the floor scale.
    pub fn floor(&self, op: &DetectorOperatingData) -> MeasurementSigmas {
        let s = &op.sigmas;
        let f = self.floor_scale;
        MeasurementSigmas {
            range_m: s.range_m * f,
            range_rate_mps: s.range_rate_mps * f,
            azimuth_deg: s.azimuth_deg * f,
            elevation_deg: s.elevation_deg * f,
        }
    }

    /// Sigmas of one detection of cell S/N `snr_db` measured at `azimuth_deg`,
    /// `elevation_deg` (radian form, for the tracker's models).
    pub fn sigmas(
        &self,
        op: &DetectorOperatingData,
        snr_db: f64,
        azimuth_deg: f64,
        elevation_deg: f64,
    ) -> Sigmas {
        let floor = Sigmas::from(self.floor(op));
        // Below 0 dB the bound is not the estimator's error any more (the
        // peak is noise-limited); the detector does not report such cells.
        let eta = 10f64.powf(snr_db.max(0.0) / 10.0);
        let root = eta.sqrt();
        let crb = |delta: f64, n: Option<u32>| -> Option<f64> {
            tone_factor(n).map(|k| self.crb_scale * k * delta / root)
        };
        let combine = |floor: f64, b: Option<f64>| match b {
            Some(b) if b.is_finite() => floor.hypot(b),
            _ => floor,
        };
        let a = &op.array;
        let sine_res = |n: u32| a.wavelength_m / (f64::from(n) * a.spacing_m);
        let secant = |deg: f64| (1.0 / deg.to_radians().cos().abs()).min(MAX_SECANT);
        Sigmas {
            range_m: combine(floor.range_m, crb(op.range_resolution_m, None)),
            range_rate_mps: combine(
                floor.range_rate_mps,
                crb(op.range_rate_resolution_mps, None),
            ),
            azimuth_rad: combine(
                floor.azimuth_rad,
                crb(sine_res(a.columns.max(1)), Some(a.columns)).map(|b| b * secant(azimuth_deg)),
            ),
            elevation_rad: combine(
                floor.elevation_rad,
                crb(sine_res(a.rows.max(1)), Some(a.rows)).map(|b| b * secant(elevation_deg)),
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noise() -> SensorNoise {
        SensorNoise {
            crb_scale: 1.0,
            floor_scale: 1.0,
        }
    }

    #[test]
    fn strong_echo_reaches_the_floor_weak_echo_the_bound() {
        let op = DetectorOperatingData::paper_reference();
        let floor = Sigmas::from(op.sigmas);
        let strong = noise().sigmas(&op, 60.0, 0.0, 0.0);
        assert!((strong.range_m - floor.range_m).abs() < 1e-3 * floor.range_m);
        let weak = noise().sigmas(&op, 0.0, 0.0, 0.0);
        // Range at eta = 1: sqrt(6)/(2 pi) x 8.01 m = 3.12 m on top of the floor.
        let bound = 6f64.sqrt() / (2.0 * std::f64::consts::PI) * op.range_resolution_m;
        assert!((weak.range_m - floor.range_m.hypot(bound)).abs() < 1e-9);
        assert!((bound - 3.12).abs() < 0.01, "{bound}");
        // Monotone in S/N, and the 2-row elevation bound exceeds the
        // 4-column azimuth one (coarser sine-space resolution).
        let mid = noise().sigmas(&op, 10.0, 0.0, 0.0);
        assert!(weak.elevation_rad > mid.elevation_rad && mid.elevation_rad > strong.elevation_rad);
        let zero_floor = SensorNoise {
            floor_scale: 0.0,
            ..noise()
        };
        let b = zero_floor.sigmas(&op, 10.0, 0.0, 0.0);
        assert!(b.elevation_rad > b.azimuth_rad);
        // Off broadside the angle bound grows as 1 / cos.
        let off = zero_floor.sigmas(&op, 10.0, 60.0, 0.0);
        assert!((off.azimuth_rad / b.azimuth_rad - 2.0).abs() < 1e-9);
    }

    #[test]
    fn a_single_element_axis_is_the_floor() {
        let mut op = DetectorOperatingData::paper_reference();
        op.array.rows = 1;
        let s = noise().sigmas(&op, 5.0, 0.0, 0.0);
        assert_eq!(s.elevation_rad, op.sigmas.elevation_deg.to_radians());
    }
}

//! What a reader of a finished run needs of its scenario, as plain data read
//! from `manifest.json` (the validated scenario it records): the name, the
//! CPI clock, the geometry, the targets and the scene boundary. Figures and
//! the dashboard's view read this, so they need neither the scenario format
//! nor the chain.

use crate::{Manifest, RecordError};
use isac_types::{ArrayFrame, BistaticGeometry, Vec3};
use serde::Deserialize;

/// A run's scene as its manifest records it.
#[derive(Debug, Clone, PartialEq)]
pub struct RunScene {
    /// Scenario name.
    pub name: String,
    /// Whole CPIs in the run.
    pub cpi_count: u64,
    /// CPI duration, s.
    pub cpi_duration_s: f64,
    /// SRS occasions per CPI.
    pub occasions_per_cpi: usize,
    /// SRS period, s.
    pub srs_period_s: f64,
    /// gNB, UE and array orientation.
    pub geometry: BistaticGeometry,
    /// Range bias the tracker removed, m.
    pub range_bias_m: f64,
    /// Target names, in scenario order.
    pub targets: Vec<String>,
    /// Scene boundary `[x_min, x_max, y_min, y_max, z_max]`, m.
    pub bounds_m: [f64; 5],
}

#[derive(Deserialize)]
struct Raw {
    name: String,
    cpi_count: u64,
    waveform: RawWaveform,
    gnb: RawGnb,
    ue: RawUe,
    targets: Vec<RawTarget>,
    scene: RawBounds,
}
#[derive(Deserialize)]
struct RawWaveform {
    cpi_duration_s: f64,
    occasions_per_cpi: usize,
    srs_period_s: f64,
}
#[derive(Deserialize)]
struct RawGnb {
    position_m: Vec3,
    array: ArrayFrame,
}
#[derive(Deserialize)]
struct RawUe {
    position_m: Vec3,
}
#[derive(Deserialize)]
struct RawTarget {
    name: String,
}
#[derive(Deserialize)]
struct RawBounds {
    x_min_m: f64,
    x_max_m: f64,
    y_min_m: f64,
    y_max_m: f64,
    z_max_m: f64,
}

impl RunScene {
    /// The scene of the manifest `m` (its `scenario` block); `file` names
    /// the manifest in errors.
    pub fn of_manifest(m: &Manifest, file: &str) -> Result<RunScene, RecordError> {
        let raw: Raw =
            serde_json::from_value(m.scenario.clone()).map_err(|e| RecordError::Field {
                file: file.to_string(),
                field: "scenario".into(),
                message: e.to_string(),
            })?;
        Ok(RunScene {
            name: raw.name,
            cpi_count: raw.cpi_count,
            cpi_duration_s: raw.waveform.cpi_duration_s,
            occasions_per_cpi: raw.waveform.occasions_per_cpi,
            srs_period_s: raw.waveform.srs_period_s,
            geometry: BistaticGeometry {
                gnb_m: raw.gnb.position_m,
                ue_m: raw.ue.position_m,
                array: raw.gnb.array,
            },
            range_bias_m: m.in_force.range_bias_m,
            targets: raw.targets.into_iter().map(|t| t.name).collect(),
            bounds_m: [
                raw.scene.x_min_m,
                raw.scene.x_max_m,
                raw.scene.y_min_m,
                raw.scene.y_max_m,
                raw.scene.z_max_m,
            ],
        })
    }

    /// Reference time of CPI `cpi`, s: the mean of its occasion times (the
    /// scenario's own formula, so the stamps of the run's files match it).
    pub fn cpi_time_s(&self, cpi: u64) -> f64 {
        (cpi as f64 * self.occasions_per_cpi as f64) * self.srs_period_s
            + 0.5 * (self.occasions_per_cpi as f64 - 1.0) * self.srs_period_s
    }
}

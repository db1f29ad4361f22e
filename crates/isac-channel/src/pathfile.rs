//! Path files: propagation paths computed elsewhere (e.g. Sionna RT), replayed.
//!
//! JSON, documented in `docs/channel.md`:
//!
//! ```json
//! { "format": "isac-uav-paths", "version": 1, "generator": "...",
//!   "carrier_hz": 3319680000.0,
//!   "steps": [ { "t_s": 0.0, "paths": [ { "kind": "los", "target": null,
//!       "delay_s": 4.3456e-7, "doppler_hz": 0.0, "gain_re": 1e-5, "gain_im": -4e-5,
//!       "arrival_azimuth_deg": 0.0, "arrival_elevation_deg": -3.74 } ] } ] }
//! ```
//!
//! Each path record has the shape of an `isac paths --json` record
//! ([`PathRecord`]); `excess_range_m` and `power_db` are optional on input. The
//! gain is the complex gain at the carrier, including `exp(-j 2 pi f_c tau)`
//! (the Sionna convention). Replay at time `t` takes the latest step with
//! `t_s <= t` (the first step before it) and evolves each path with its own
//! Doppler, the frozen-geometry model ray tracers use between snapshots:
//! `tau(t) = tau_s - f_D (t - t_s) / f_c` and the carrier phase follows.

use crate::error::ChannelError;
use crate::path_record::PathRecord;
use crate::paths::{PathKind, Ray};
use isac_types::consts::SPEED_OF_LIGHT_MPS;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Format tag of a path file.
pub const PATH_FILE_FORMAT: &str = "isac-uav-paths";
/// Format version this crate reads and writes.
pub const PATH_FILE_VERSION: u32 = 1;

/// One time step of a path file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathStep {
    /// Sensor time, s.
    pub t_s: f64,
    /// Every path at that time.
    pub paths: Vec<PathRecord>,
}

/// A whole path file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathFile {
    /// Must be `isac-uav-paths`.
    pub format: String,
    /// Must be 1.
    pub version: u32,
    /// Free text: the tool and version that wrote it.
    #[serde(default)]
    pub generator: String,
    /// Carrier the gains were computed at, Hz.
    pub carrier_hz: f64,
    /// Time steps, strictly increasing `t_s`.
    pub steps: Vec<PathStep>,
}

/// A path of a step, converted once for replay.
#[derive(Debug, Clone)]
struct ReplayPath {
    kind: PathKind,
    target: Option<usize>,
    amplitude: Complex64,
    length_m: f64,
    length_rate_mps: f64,
    cos_col: f64,
    cos_row: f64,
}

/// A validated path file ready to replay.
#[derive(Debug, Clone)]
pub struct Replay {
    file: String,
    times_s: Vec<f64>,
    steps: Vec<Vec<ReplayPath>>,
}

impl PathFile {
    /// Read a path file from disk.
    pub fn load(path: &str) -> Result<PathFile, ChannelError> {
        let text = std::fs::read_to_string(path).map_err(|source| ChannelError::PathFileIo {
            file: path.to_string(),
            source,
        })?;
        PathFile::from_json_str(&text, path)
    }

    /// Parse path-file JSON; `file` names it in errors.
    pub fn from_json_str(text: &str, file: &str) -> Result<PathFile, ChannelError> {
        serde_json::from_str(text).map_err(|e| ChannelError::PathFile {
            file: file.to_string(),
            message: format!("not a valid path file: {e}"),
        })
    }
}

impl Replay {
    /// Validate `pf` for a scenario with carrier `carrier_hz`, target `names`
    /// and last occasion time `end_s`.
    pub fn new(
        pf: &PathFile,
        file: &str,
        carrier_hz: f64,
        names: &[String],
        end_s: f64,
    ) -> Result<Replay, ChannelError> {
        let err = |m: String| ChannelError::PathFile {
            file: file.to_string(),
            message: m,
        };
        if pf.format != PATH_FILE_FORMAT {
            return Err(err(format!(
                "`format` must be `{PATH_FILE_FORMAT}`, got `{}`",
                pf.format
            )));
        }
        if pf.version != PATH_FILE_VERSION {
            return Err(err(format!(
                "`version` {} is not supported (expected {PATH_FILE_VERSION})",
                pf.version
            )));
        }
        if !pf.carrier_hz.is_finite() || (pf.carrier_hz - carrier_hz).abs() > 1e3 {
            return Err(err(format!(
                "`carrier_hz` {} does not match the scenario carrier {carrier_hz} Hz",
                pf.carrier_hz
            )));
        }
        if pf.steps.is_empty() {
            return Err(err("`steps` is empty".into()));
        }
        let lam = SPEED_OF_LIGHT_MPS / carrier_hz;
        let mut times_s = Vec::with_capacity(pf.steps.len());
        let mut steps = Vec::with_capacity(pf.steps.len());
        let mut max_gap = 0.0f64;
        for (i, st) in pf.steps.iter().enumerate() {
            if !st.t_s.is_finite() {
                return Err(err(format!("steps[{i}].t_s must be finite")));
            }
            if let Some(&prev) = times_s.last() {
                if st.t_s <= prev {
                    return Err(err(format!(
                        "steps[{i}].t_s = {} does not increase",
                        st.t_s
                    )));
                }
                max_gap = max_gap.max(st.t_s - prev);
            }
            times_s.push(st.t_s);
            let mut paths = Vec::with_capacity(st.paths.len());
            for (j, p) in st.paths.iter().enumerate() {
                let at = |f: &str| format!("steps[{i}].paths[{j}].{f}");
                for (f, v) in [
                    ("delay_s", p.delay_s),
                    ("doppler_hz", p.doppler_hz),
                    ("gain_re", p.gain_re),
                    ("gain_im", p.gain_im),
                    ("arrival_azimuth_deg", p.arrival_azimuth_deg),
                    ("arrival_elevation_deg", p.arrival_elevation_deg),
                ] {
                    if !v.is_finite() {
                        return Err(err(format!("{} must be finite", at(f))));
                    }
                }
                if p.delay_s <= 0.0 {
                    return Err(err(format!("{} must be positive", at("delay_s"))));
                }
                let cc = p.arrival_azimuth_deg.to_radians().sin();
                let cr = p.arrival_elevation_deg.to_radians().sin();
                if p.arrival_azimuth_deg.abs() > 90.0
                    || p.arrival_elevation_deg.abs() > 90.0
                    || cc * cc + cr * cr > 1.0 + 1e-9
                {
                    return Err(err(format!(
                        "{}: azimuth {} deg and elevation {} deg are not one direction",
                        at("arrival_azimuth_deg"),
                        p.arrival_azimuth_deg,
                        p.arrival_elevation_deg
                    )));
                }
                let target = match &p.target {
                    None => None,
                    Some(n) => Some(names.iter().position(|m| m == n).ok_or_else(|| {
                        err(format!(
                            "{}: `{n}` is not a target of the scenario",
                            at("target")
                        ))
                    })?),
                };
                let length_m = p.delay_s * SPEED_OF_LIGHT_MPS;
                // Strip the carrier phase so the synthesis can re-apply it at any delay.
                let a = Complex64::new(p.gain_re, p.gain_im);
                let amplitude = a * Complex64::from_polar(1.0, 2.0 * PI * (length_m / lam).fract());
                paths.push(ReplayPath {
                    kind: p.kind,
                    target,
                    amplitude,
                    length_m,
                    length_rate_mps: -p.doppler_hz * lam,
                    cos_col: cc,
                    cos_row: cr,
                });
            }
            steps.push(paths);
        }
        if times_s[0] > 1e-9 {
            return Err(err(format!(
                "steps[0].t_s = {} must be at or before 0",
                times_s[0]
            )));
        }
        let last = *times_s.last().unwrap_or(&0.0);
        if last + max_gap < end_s - 1e-9 {
            return Err(err(format!(
                "the last step ({last} s) ends before the scenario's last occasion ({end_s} s)"
            )));
        }
        Ok(Replay {
            file: file.to_string(),
            times_s,
            steps,
        })
    }

    /// The file replayed.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// Append the paths at `t_s` (from the latest step at or before it).
    pub fn rays_at(&self, t_s: f64, out: &mut Vec<Ray>) {
        let i = self
            .times_s
            .partition_point(|&x| x <= t_s)
            .saturating_sub(1);
        let dt = t_s - self.times_s[i];
        for p in &self.steps[i] {
            out.push(Ray {
                kind: p.kind,
                target: p.target,
                amplitude: p.amplitude,
                length_m: p.length_m + p.length_rate_mps * dt,
                length_rate_mps: p.length_rate_mps,
                cos_col: p.cos_col,
                cos_row: p.cos_row,
            });
        }
    }
}

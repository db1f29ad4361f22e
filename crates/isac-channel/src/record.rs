//! `isac paths`: every propagation path at one instant, as JSON records or a table.

use crate::error::ChannelError;
use crate::paths::{PathKind, Ray};
use crate::settings::ChannelSettings;
use crate::source::RaySource;
use isac_types::consts::SPEED_OF_LIGHT_MPS;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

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

/// Every path at one instant.
#[derive(Debug, Clone, Serialize)]
pub struct PathsReport {
    /// Scenario name.
    pub scenario: String,
    /// Sensor time, s.
    pub t_s: f64,
    /// `builtin` or the replayed path file.
    pub model: String,
    /// Carrier, Hz.
    pub carrier_hz: f64,
    /// UE-gNB baseline, m.
    pub baseline_m: f64,
    /// The channel profile (`ideal` or `paper`).
    pub profile: String,
    /// The profile's effects in force ([`crate::ResolvedRealism::effects`]);
    /// empty on the ideal profile.
    pub effects: Vec<String>,
    /// The paths as synthesized (static first, then targets in scenario
    /// order): target echoes at the point the profile puts them.
    pub paths: Vec<PathRecord>,
}

/// `isac paths SCENARIO --t SECONDS`: the paths of the configured model
/// (built-in, or the replayed `channel.path_file`) at `t_s`.
/// Errors on a time outside `[0, duration_s]`; a scene without targets
/// gives only its static paths.
pub fn paths_at(settings: &ChannelSettings, t_s: f64) -> Result<PathsReport, ChannelError> {
    let source = RaySource::new(settings)?;
    paths_from_source(settings, &source, t_s)
}

/// [`paths_at`] with an already-built source.
pub fn paths_from_source(
    settings: &ChannelSettings,
    source: &RaySource,
    t_s: f64,
) -> Result<PathsReport, ChannelError> {
    let duration_s = settings.duration_s;
    if !t_s.is_finite() || t_s < 0.0 || t_s > duration_s {
        return Err(ChannelError::TimeOutOfRange { t_s, duration_s });
    }
    let mut rays = Vec::new();
    source.rays_at(t_s, &mut rays);
    // What the emulator synthesizes, not the bare geometry: the profile's
    // deterministic moves applied (the per-CPI draws are named, not drawn).
    let builtin = matches!(source, RaySource::Builtin(_));
    let realism = crate::realism::Realism::new(settings, 0, builtin)?;
    for r in rays.iter_mut() {
        *r = realism.geometric(r, t_s);
    }
    let resolved = realism.resolved();
    let names = settings.target_names();
    let lam = settings.waveform.wavelength_m;
    let baseline_m = settings.geometry.baseline_m();
    Ok(PathsReport {
        scenario: settings.name.clone(),
        t_s,
        model: source.describe(),
        carrier_hz: settings.waveform.carrier_hz,
        baseline_m,
        profile: format!("{:?}", resolved.profile).to_lowercase(),
        effects: resolved.effects(),
        paths: rays
            .iter()
            .map(|r| PathRecord::from_ray(r, &names, lam, baseline_m))
            .collect(),
    })
}

/// Human-readable table of a [`PathsReport`].
pub fn render_paths(r: &PathsReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} at t = {:.3} s ({} model, fc {:.2} MHz, baseline {:.3} m): {} paths",
        r.scenario,
        r.t_s,
        r.model,
        r.carrier_hz / 1e6,
        r.baseline_m,
        r.paths.len()
    );
    let _ = writeln!(s, "profile {}", r.profile);
    for e in &r.effects {
        let _ = writeln!(s, "  {e}");
    }
    let _ = writeln!(
        s,
        "{:<14} {:<10} {:>11} {:>10} {:>10} {:>9} {:>8} {:>8}",
        "kind", "target", "delay_ns", "dR_m", "doppler_Hz", "power_dB", "az_deg", "el_deg"
    );
    for p in &r.paths {
        let _ = writeln!(
            s,
            "{:<14} {:<10} {:>11.3} {:>10.3} {:>10.3} {:>9.2} {:>8.2} {:>8.2}",
            p.kind.as_str(),
            p.target.as_deref().unwrap_or("-"),
            p.delay_s * 1e9,
            p.excess_range_m,
            p.doppler_hz,
            p.power_db,
            p.arrival_azimuth_deg,
            p.arrival_elevation_deg
        );
    }
    s
}

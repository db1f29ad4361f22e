//! `isac paths`: every propagation path at one instant, as JSON records or a table.

use crate::error::ChannelError;
pub use crate::path_record::PathRecord;
use crate::settings::ChannelSettings;
use crate::source::RaySource;
use serde::Serialize;
use std::fmt::Write as _;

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

//! Where the paths come from: the built-in geometric model or a replayed path file.

use crate::error::ChannelError;
use crate::pathfile::{PathFile, Replay};
use crate::paths::{GeometricModel, PathSwitches, Ray};
use crate::settings::ChannelSettings;

/// The propagation model in force for a scene.
pub enum RaySource {
    /// Built-in image-method / radar-equation model.
    Builtin(GeometricModel),
    /// `channel.path_file`, filtered by the path switches.
    Replay {
        /// The validated file.
        replay: Replay,
        /// Kinds kept.
        switches: PathSwitches,
    },
}

impl RaySource {
    /// The model of `s` (`channel.path_file` selects replay).
    pub fn new(s: &ChannelSettings) -> Result<Self, ChannelError> {
        match &s.channel.path_file {
            None => Ok(RaySource::Builtin(GeometricModel::new(s)?)),
            Some(f) => {
                let pf = PathFile::load(f)?;
                let names = s.target_names();
                let end_s = s.occasion_time_s(
                    s.cpi_count.saturating_sub(1),
                    s.waveform.occasions_per_cpi - 1,
                );
                let replay = Replay::new(&pf, f, s.waveform.carrier_hz, &names, end_s)?;
                Ok(RaySource::Replay {
                    replay,
                    switches: PathSwitches::from_settings(s),
                })
            }
        }
    }

    /// Turn every path kind on (the benchmark's "every path on").
    pub fn enable_all(&mut self) {
        let all = PathSwitches {
            los: true,
            ground: true,
            target: true,
            ground_target: true,
            target_ground: true,
            scatterer: true,
        };
        match self {
            RaySource::Builtin(m) => m.set_switches(all),
            RaySource::Replay { switches, .. } => *switches = all,
        }
    }

    /// The path switches in force.
    pub fn switches(&self) -> PathSwitches {
        match self {
            RaySource::Builtin(m) => m.switches(),
            RaySource::Replay { switches, .. } => *switches,
        }
    }

    /// `builtin` or `replay:<file>`.
    pub fn describe(&self) -> String {
        match self {
            RaySource::Builtin(_) => "builtin".into(),
            RaySource::Replay { replay, .. } => format!("replay:{}", replay.file()),
        }
    }

    /// Paths that are the same at every instant (built-in model only), appended.
    pub fn static_rays(&self, out: &mut Vec<Ray>) {
        if let RaySource::Builtin(m) = self {
            m.static_rays(out);
        }
    }

    /// Paths at `t_s` that are not in [`RaySource::static_rays`], appended.
    pub fn dynamic_rays(&self, t_s: f64, out: &mut Vec<Ray>) {
        match self {
            RaySource::Builtin(m) => m.target_rays(t_s, out),
            RaySource::Replay { replay, switches } => {
                let start = out.len();
                replay.rays_at(t_s, out);
                let mut k = start;
                for i in start..out.len() {
                    if switches.allows(out[i].kind) {
                        out[k] = out[i];
                        k += 1;
                    }
                }
                out.truncate(k);
            }
        }
    }

    /// Every path at `t_s`, appended (static first).
    pub fn rays_at(&self, t_s: f64, out: &mut Vec<Ray>) {
        self.static_rays(out);
        self.dynamic_rays(t_s, out);
    }
}

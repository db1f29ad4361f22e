//! `[channel.realism]`: the paper-fidelity effects of `channel.profile = "paper"`.
//!
//! Plain data only; the physics is in [`crate::realism`]. Every effect is
//! its own key so a campaign can switch one off (`--set
//! channel.realism.fluctuation=steady`). An unset key takes the profile's
//! value: `ideal` turns every effect off (the exact channel, bit for bit),
//! `paper` turns them on with the values documented in `docs/channel.md`.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Which family of channel effects is in force (`channel.profile`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ChannelProfile {
    /// The exact channel: steady echoes from the target centre, no dropouts,
    /// no timing wander, per-tone power from the SRS comb.
    #[default]
    Ideal,
    /// The paper-fidelity channel (docs/channel.md, "Paper profile").
    Paper,
}

/// Echo amplitude fluctuation model, drawn once per CPI per target per path class.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Fluctuation {
    /// Swerling 0: constant echo amplitude.
    Steady,
    /// Swerling I: complex Gaussian gain, exponential power (2 degrees of freedom).
    Swerling1,
    /// Swerling III: chi-square power with 4 degrees of freedom, uniform phase.
    Swerling3,
}

/// What the UE's `ue.tx_power_dbm` is the power of (`channel.realism.power_reference`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PowerReference {
    /// The power of the SRS tones only: per-tone power `P_tx / N_SRS` (624 tones,
    /// -4.9 dBm per tone at 23 dBm).
    Comb,
    /// The power of a full-carrier symbol: per-tone power `P_tx / (12 N_PRB)`
    /// (1272 subcarriers, -8.0 dBm per tone at 23 dBm), so the comb-2 SRS is
    /// 3.1 dB weaker than under `comb`.
    FullCarrier,
}

/// Per-effect switches of the realism profile. `None` = the profile's value.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RealismConfig {
    /// Echo fluctuation model (paper: `swerling1`).
    pub fluctuation: Option<Fluctuation>,
    /// Per-tone power convention (paper: `comb`, the convention of the paper's
    /// ~50 dB coherent processing gain; docs/channel.md).
    pub power_reference: Option<PowerReference>,
    /// Probability that a target's echoes are absent for a whole CPI (paper: 0.05).
    pub dropout_probability: Option<f64>,
    /// Standard deviation of the per-occasion step of a random-walk timing
    /// wander of the static paths, s (paper: 5e-12).
    pub timing_walk_step_s: Option<f64>,
    /// Diffuse-sphere radius per target name, m: the echo leaves the sphere's
    /// specular point instead of its centre (paper: none unless listed).
    pub sphere_radius_m: BTreeMap<String, f64>,
}

/// The realism effects in force after the profile has filled the unset keys.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResolvedRealism {
    /// Profile the values came from.
    pub profile: ChannelProfile,
    /// Echo fluctuation model.
    pub fluctuation: Fluctuation,
    /// Per-tone power convention.
    pub power_reference: PowerReference,
    /// Whole-CPI echo dropout probability per target.
    pub dropout_probability: f64,
    /// Timing random-walk step on the static paths, s.
    pub timing_walk_step_s: f64,
    /// Diffuse-sphere radius per target name, m.
    pub sphere_radius_m: BTreeMap<String, f64>,
}

impl ResolvedRealism {
    /// The effects in force, one phrase each, for a reader of the paths:
    /// what moves a path (named first) and what varies per CPI.
    pub fn effects(&self) -> Vec<String> {
        let mut e = Vec::new();
        for (name, r) in &self.sphere_radius_m {
            if *r > 0.0 {
                e.push(format!(
                    "{name}: echo from the specular point of a {r} m sphere (paths shown there)"
                ));
            }
        }
        if self.fluctuation != Fluctuation::Steady {
            e.push(format!(
                "echo gain fluctuates per CPI ({:?}; gains shown are the mean)",
                self.fluctuation
            ));
        }
        if self.dropout_probability > 0.0 {
            e.push(format!(
                "each target's echo drops out of a whole CPI with probability {}",
                self.dropout_probability
            ));
        }
        if self.timing_walk_step_s > 0.0 {
            e.push(format!(
                "static paths' timing wanders by {} s per occasion (random walk)",
                self.timing_walk_step_s
            ));
        }
        if self.power_reference != PowerReference::Comb {
            e.push(format!("power reference {:?}", self.power_reference));
        }
        e
    }

    /// True when every effect is off (the channel is the ideal one).
    pub fn is_ideal(&self) -> bool {
        self.fluctuation == Fluctuation::Steady
            && self.power_reference == PowerReference::Comb
            && self.dropout_probability == 0.0
            && self.timing_walk_step_s == 0.0
            && self.sphere_radius_m.values().all(|r| *r == 0.0)
    }
}

/// Paper profile: whole-CPI dropout probability (app detchar's 0.95 plateau).
pub const PAPER_DROPOUT_PROBABILITY: f64 = 0.05;
/// Paper profile: timing random-walk step per occasion, s.
pub const PAPER_TIMING_WALK_STEP_S: f64 = 5e-12;

impl RealismConfig {
    /// Fill the unset keys from `profile`.
    pub fn resolve(&self, profile: ChannelProfile) -> ResolvedRealism {
        let paper = profile == ChannelProfile::Paper;
        ResolvedRealism {
            profile,
            fluctuation: self.fluctuation.unwrap_or(if paper {
                Fluctuation::Swerling1
            } else {
                Fluctuation::Steady
            }),
            // Both profiles: the convention the paper's link budget implies.
            power_reference: self.power_reference.unwrap_or(PowerReference::Comb),
            dropout_probability: self.dropout_probability.unwrap_or(if paper {
                PAPER_DROPOUT_PROBABILITY
            } else {
                0.0
            }),
            timing_walk_step_s: self.timing_walk_step_s.unwrap_or(if paper {
                PAPER_TIMING_WALK_STEP_S
            } else {
                0.0
            }),
            sphere_radius_m: self.sphere_radius_m.clone(),
        }
    }

    /// Check the values; `Err((dotted key, message))` names the bad key.
    /// `target_names` are the scenario's targets (sphere radii must name one).
    pub fn validate(&self, target_names: &[&str]) -> Result<(), (String, String)> {
        if let Some(p) = self.dropout_probability {
            if !(0.0..1.0).contains(&p) {
                return Err((
                    "channel.realism.dropout_probability".into(),
                    format!("must be in [0, 1), got {p}"),
                ));
            }
        }
        if let Some(s) = self.timing_walk_step_s {
            if !s.is_finite() || !(0.0..=1e-8).contains(&s) {
                return Err((
                    "channel.realism.timing_walk_step_s".into(),
                    format!("must be finite, in [0, 1e-8] s, got {s}"),
                ));
            }
        }
        for (name, r) in &self.sphere_radius_m {
            let key = format!("channel.realism.sphere_radius_m.{name}");
            if !target_names.contains(&name.as_str()) {
                return Err((key, "names no target of the scenario".into()));
            }
            if !r.is_finite() || !(0.0..=50.0).contains(r) {
                return Err((key, format!("must be in [0, 50] m, got {r}")));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profiles_fill_unset_keys_and_explicit_keys_win() {
        let c = RealismConfig::default();
        assert!(c.resolve(ChannelProfile::Ideal).is_ideal());
        let p = c.resolve(ChannelProfile::Paper);
        assert_eq!(p.fluctuation, Fluctuation::Swerling1);
        assert_eq!(p.power_reference, PowerReference::Comb);
        assert!(!p.is_ideal());
        let c = RealismConfig {
            fluctuation: Some(Fluctuation::Steady),
            dropout_probability: Some(0.0),
            ..Default::default()
        };
        let p = c.resolve(ChannelProfile::Paper);
        assert_eq!(p.fluctuation, Fluctuation::Steady);
        assert_eq!(p.dropout_probability, 0.0);
        assert_eq!(p.timing_walk_step_s, PAPER_TIMING_WALK_STEP_S);
    }

    #[test]
    fn validation_names_the_key() {
        let c = RealismConfig {
            dropout_probability: Some(1.5),
            ..Default::default()
        };
        assert_eq!(
            c.validate(&[]).unwrap_err().0,
            "channel.realism.dropout_probability"
        );
        let mut c = RealismConfig::default();
        c.sphere_radius_m.insert("UAV-Z".into(), 2.0);
        assert_eq!(
            c.validate(&["UAV-A"]).unwrap_err().0,
            "channel.realism.sphere_radius_m.UAV-Z"
        );
        let c = RealismConfig {
            timing_walk_step_s: Some(-1.0),
            ..Default::default()
        };
        assert!(c.validate(&[]).is_err());
    }
}

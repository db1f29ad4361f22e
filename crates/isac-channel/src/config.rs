//! `[channel]`: the emulator's propagation switches, ground model, noise,
//! impairments, path file and realism profile (the scenario file's section,
//! re-exported by `isac_scenario`).

use serde::{Deserialize, Serialize};

/// A static point scatterer (clutter beyond flat LOS).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScattererConfig {
    /// Position, ENU m.
    pub position_m: [f64; 3],
    /// Bistatic RCS, dBsm.
    pub rcs_dbsm: f64,
}

/// Receiver impairments (off by default), for the PHY to compensate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImpairmentConfig {
    /// Carrier frequency offset standard deviation per occasion, Hz.
    pub cfo_sigma_hz: f64,
    /// Timing offset standard deviation per occasion, s.
    pub timing_sigma_s: f64,
}

impl Default for ImpairmentConfig {
    fn default() -> Self {
        ImpairmentConfig {
            cfo_sigma_hz: 0.0,
            timing_sigma_s: 0.0,
        }
    }
}

/// Channel-emulator settings. Every field is a dotted key `channel.<name>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ChannelConfig {
    /// Line-of-sight UE -> gNB path.
    pub los: bool,
    /// Specular ground reflection UE -> ground -> gNB.
    pub ground_reflection: bool,
    /// Target echoes UE -> target -> gNB.
    pub target_paths: bool,
    /// UE -> ground -> target -> gNB.
    pub ground_target_paths: bool,
    /// UE -> target -> ground -> gNB.
    pub target_ground_paths: bool,
    /// Ground relative permittivity. Default 3: ITU-R P.2040-3 Table 3 "very dry
    /// ground" (eps_r = 3, valid 1-10 GHz; the ground classes of ITU-R P.527),
    /// the material Sionna RT calls `itu_very_dry_ground`.
    pub ground_relative_permittivity: f64,
    /// Ground conductivity, S/m. Default 0.003085: the same ITU-R P.2040-3 "very dry
    /// ground", `sigma = 0.00015 f_GHz^2.52` S/m, evaluated at the default carrier
    /// 3.31968 GHz (recompute it when changing the carrier).
    pub ground_conductivity_s_per_m: f64,
    /// Polarization of the Fresnel coefficient: `vertical` or `horizontal`.
    pub polarization: String,
    /// Additive white Gaussian noise on.
    pub noise: bool,
    /// Static point scatterers.
    pub scatterers: Vec<ScattererConfig>,
    /// Receiver impairments.
    pub impairments: ImpairmentConfig,
    /// Replay propagation paths from this path file instead of the built-in model.
    pub path_file: Option<String>,
    /// Synthesize through the OFDM time-domain path (CP-OFDM symbol, delayed
    /// copies, FFT, LS) instead of the frequency-domain shortcut. Slow; for checks.
    pub ofdm_time_domain: bool,
    /// Channel profile: `ideal` (exact, the default) or `paper` (docs/channel.md).
    pub profile: crate::profile::ChannelProfile,
    /// Per-effect realism switches; unset keys take the profile's value.
    pub realism: crate::profile::RealismConfig,
    /// Grid the moving paths of an occasion with the non-uniform FFT
    /// (docs/channel.md, "Many moving paths") once there are at least this
    /// many; 0 sums every path directly. The default,
    /// [`crate::emulator::SUGGESTED_GRIDDED_MIN_PATHS`], keeps the paper's
    /// scenes (9 moving paths) on the direct sum and grids swarms (about
    /// -123 dB NMSE against the direct sum on swarm-50).
    pub gridded_min_paths: usize,
}

impl Default for ChannelConfig {
    fn default() -> Self {
        ChannelConfig {
            los: true,
            ground_reflection: true,
            target_paths: true,
            ground_target_paths: true,
            target_ground_paths: true,
            // ITU-R P.2040-3 Table 3 "very dry ground" at 3.31968 GHz:
            // eps_r = 3, sigma = 0.00015 * 3.31968^2.52 = 0.003085 S/m.
            ground_relative_permittivity: 3.0,
            ground_conductivity_s_per_m: 0.003085,
            polarization: "vertical".to_string(),
            noise: true,
            scatterers: Vec::new(),
            impairments: ImpairmentConfig::default(),
            path_file: None,
            ofdm_time_domain: false,
            profile: crate::profile::ChannelProfile::Ideal,
            realism: crate::profile::RealismConfig::default(),
            gridded_min_paths: crate::emulator::SUGGESTED_GRIDDED_MIN_PATHS,
        }
    }
}

//! The scenario file as written: serde structs, unknown keys rejected, units in
//! every field name. See `docs/scenario.md` for the reference page.

use crate::channel::ChannelConfig;
use isac_phy::DetectorConfig;
use isac_tracker::TrackerConfig;
use serde::{Deserialize, Serialize};

/// Top level of a scenario file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScenario {
    /// Short name, used for run directories.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Scene boundary and duration.
    pub scene: RawScene,
    /// gNB receive array.
    pub gnb: RawGnb,
    /// SRS transmitters: one `[ue]` table or a `[[ue]]` list of 1 to
    /// [`crate::ue_list::MAX_UES`], each one bistatic pair with the gNB.
    pub ue: crate::ue_list::UeList,
    /// Waveform and CPI structure.
    #[serde(default)]
    pub waveform: RawWaveform,
    /// Channel emulator switches.
    #[serde(default)]
    pub channel: ChannelConfig,
    /// PHY sensing stage.
    #[serde(default)]
    pub detector: DetectorConfig,
    /// Tracker xApp.
    #[serde(default)]
    pub tracker: TrackerConfig,
    /// Targets (may be empty: the target-absent control).
    #[serde(default)]
    pub targets: Vec<RawTarget>,
    /// Evaluation settings (`isac_eval::EvalSettings` keys; checked by it).
    #[serde(default)]
    pub eval: toml::Table,
}

/// Scene boundary in the ground plane, and how long the run lasts.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScene {
    /// West edge, m.
    pub x_min_m: f64,
    /// East edge, m.
    pub x_max_m: f64,
    /// South edge, m.
    pub y_min_m: f64,
    /// North edge, m.
    pub y_max_m: f64,
    /// Highest altitude a target may fly at, m.
    #[serde(default = "default_ceiling")]
    pub z_max_m: f64,
    /// Run length, s. Default: until the last target's trajectory ends.
    #[serde(default)]
    pub duration_s: Option<f64>,
    /// The surveillance volume the tracker holds its tracks to
    /// (`[scene.volume]`). Default: the scene's extent up to `z_max_m`.
    #[serde(default)]
    pub volume: Option<isac_tracker::VolumeBox>,
}

fn default_ceiling() -> f64 {
    500.0
}

/// The gNB receive array.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawGnb {
    /// Array phase centre, ENU m.
    pub position_m: [f64; 3],
    /// Element rows (vertical, elevation baseline).
    #[serde(default = "default_rows")]
    pub rows: usize,
    /// Element columns (horizontal, azimuth baseline).
    #[serde(default = "default_columns")]
    pub columns: usize,
    /// Element spacing in wavelengths.
    #[serde(default = "default_spacing")]
    pub spacing_wavelengths: f64,
    /// Boresight direction in the ground plane, degrees from +x towards +y.
    #[serde(default)]
    pub boresight_deg: f64,
    /// Receiver noise figure, dB.
    #[serde(default = "default_nf")]
    pub noise_figure_db: f64,
}

fn default_rows() -> usize {
    2
}
fn default_columns() -> usize {
    4
}
fn default_spacing() -> f64 {
    0.5
}
fn default_nf() -> f64 {
    5.0
}

/// A UE that transmits an SRS: its place, power and SRS resource (TS 38.211
/// sec. 6.4.1.4, TS 38.331 `SRS-Resource`). A resource field left out is the
/// `[waveform]`'s (comb offset, cyclic shift, period) or NR's default (the
/// last symbol of the slot, slot offset 0).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawUe {
    /// Position, ENU m.
    pub position_m: [f64; 3],
    /// Total transmit power, dBm (spread over the SRS tones).
    #[serde(default = "default_tx")]
    pub tx_power_dbm: f64,
    /// Comb offset `k_TC` (0 .. comb-1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub comb_offset: Option<usize>,
    /// Cyclic shift `n_SRS^cs` (below 8, 12 or 6 for comb 2, 4 or 8).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cyclic_shift: Option<usize>,
    /// OFDM symbol of the slot the SRS occupies (0 .. 13; NR Rel-15 SRS
    /// uses the last six, 8 .. 13).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub symbol: Option<usize>,
    /// Periodicity, slots (an NR value: 1, 2, 4, 5, 8, 10, 16, 20, ... 2560).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub periodicity_slots: Option<u32>,
    /// Slot offset within the period (0 .. periodicity_slots - 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slot_offset: Option<u32>,
}

fn default_tx() -> f64 {
    23.0
}

/// NR numerology, SRS allocation and CPI structure.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawWaveform {
    /// Carrier frequency, Hz.
    pub carrier_hz: f64,
    /// Subcarrier spacing, Hz.
    pub scs_hz: f64,
    /// Carrier bandwidth in PRBs (12 subcarriers each).
    pub carrier_prbs: usize,
    /// SRS bandwidth in PRBs.
    pub srs_prbs: usize,
    /// First PRB of the SRS allocation inside the carrier.
    pub srs_start_prb: usize,
    /// SRS transmission comb (2 or 4): one tone every `comb` subcarriers.
    pub comb: usize,
    /// Comb offset (0 .. comb-1).
    pub comb_offset: usize,
    /// SRS cyclic shift index n_SRS^cs (0 .. 7 for comb 2).
    pub cyclic_shift: usize,
    /// Sequence group u (0 .. 29).
    pub sequence_group: usize,
    /// SRS period, s.
    pub srs_period_s: f64,
    /// SRS occasions per CPI.
    pub occasions_per_cpi: usize,
    /// Range (inverse) DFT size, points.
    pub range_fft_size: usize,
    /// Doppler FFT size, points.
    pub doppler_fft_size: usize,
    /// Staggered periodicity: a second periodic SRS resource of the UE with
    /// the same period, `stagger_offset_s` later (a whole number of slots,
    /// `0 < d < T`; TS 38.331 `SRS-Resource` `periodicityAndOffset`). The
    /// detector compares the two resources' maps at each detection to
    /// resolve the range-rate fold (docs/phy.md, "Staggered periodicity").
    /// Absent (the default): one resource.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stagger_offset_s: Option<f64>,
}

impl Default for RawWaveform {
    fn default() -> Self {
        RawWaveform {
            carrier_hz: 3319.68e6,
            scs_hz: 30e3,
            carrier_prbs: 106,
            srs_prbs: 104,
            srs_start_prb: 1,
            comb: 2,
            comb_offset: 0,
            cyclic_shift: 0,
            sequence_group: 0,
            srs_period_s: 0.01,
            occasions_per_cpi: 64,
            range_fft_size: 4096,
            doppler_fft_size: 128,
            stagger_offset_s: None,
        }
    }
}

/// One target: a name, a declared RCS and a trajectory, written either as
/// `waypoints_m` flown at one `speed_mps`, or as `start_m` and `segments`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTarget {
    /// Unique name (e.g. `UAV-A`).
    pub name: String,
    /// Declared bistatic radar cross-section, dBsm.
    pub rcs_dbsm: f64,
    /// Ground speed along the waypoints, m/s (the default of every segment).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_mps: Option<f64>,
    /// Time the target starts at its first waypoint, s.
    #[serde(default)]
    pub start_time_s: f64,
    /// Require all waypoints at one altitude.
    #[serde(default = "default_true")]
    pub level: bool,
    /// Waypoints, ENU m; the target flies straight segments between them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub waypoints_m: Option<Vec<[f64; 3]>>,
    /// Start point of a segmented trajectory, ENU m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_m: Option<[f64; 3]>,
    /// Flight legs and holds, flown in order from `start_m`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub segments: Vec<RawSegment>,
    /// Largest speed change along the path, m/s^2. Default: speed changes
    /// are instantaneous.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accel_mps2: Option<f64>,
    /// Rotor blades: a preset name (`"quadcopter"`) or a table of `preset`,
    /// `count`, `blades`, `rpm`, `blade_length_m`, `blade_rcs_dbsm`,
    /// `hub_radius_m` (the preset's values under the keys given). Default:
    /// no rotors.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotors: Option<toml::Value>,
}

/// One segment of a trajectory: a flight leg (`to_m`, optional `speed_mps`
/// and a turn into the next leg) or a hover (`hold_s` alone).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSegment {
    /// End point of a flight leg, ENU m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to_m: Option<[f64; 3]>,
    /// Speed on this leg, m/s. Default: the target's `speed_mps`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_mps: Option<f64>,
    /// Coordinated turn into the next leg with this radius, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turn_radius_m: Option<f64>,
    /// Coordinated turn into the next leg at this heading rate, deg/s
    /// (radius = speed / rate).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turn_rate_dps: Option<f64>,
    /// Hover at the current point for this long, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hold_s: Option<f64>,
}

fn default_true() -> bool {
    true
}

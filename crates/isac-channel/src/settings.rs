//! [`ChannelSettings`]: everything the channel emulator is built from — its
//! own `[channel]` section plus the scene it emulates (waveform, array, the
//! bistatic pair, the targets' flights and RCS, the timeline). The scenario
//! reader composes it (`Scenario::channel_settings`); the emulator never sees
//! the file format.

use crate::config::ChannelConfig;
use crate::profile::ResolvedRealism;
use isac_dsp::window::Window;
use isac_types::{BistaticGeometry, Trajectory};
use serde::Serialize;

/// The SRS waveform as the emulator synthesizes it (TS 38.211 6.4.1.4).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SrsWaveform {
    /// Carrier frequency, Hz.
    pub carrier_hz: f64,
    /// Carrier wavelength, m.
    pub wavelength_m: f64,
    /// Subcarrier spacing, Hz.
    pub scs_hz: f64,
    /// Carrier bandwidth, PRBs.
    pub carrier_prbs: usize,
    /// First PRB of the SRS allocation.
    pub srs_start_prb: usize,
    /// Transmission comb (2, 4 or 8).
    pub comb: usize,
    /// Comb offset (0 .. comb - 1).
    pub comb_offset: usize,
    /// Cyclic shift index `n_SRS^cs`.
    pub cyclic_shift: usize,
    /// Sequence group `u` (0 .. 29).
    pub sequence_group: usize,
    /// Number of SRS tones (`srs_prbs * 12 / comb`).
    pub srs_tones: usize,
    /// Spacing between SRS tones (`scs * comb`), Hz.
    pub tone_spacing_hz: f64,
    /// Occupied carrier bandwidth (`carrier_prbs * 12 * scs`), Hz.
    pub occupied_bandwidth_hz: f64,
    /// SRS period, s.
    pub srs_period_s: f64,
    /// SRS occasions per CPI.
    pub occasions_per_cpi: usize,
    /// CPI duration (`occasions * period`), s.
    pub cpi_duration_s: f64,
    /// Staggered periodicity: the second SRS resource's occasions come this
    /// long after the first's, s (`waveform.stagger_offset_s`; `None`: one
    /// resource). Synthesized into [`isac_types::CpiFrame::second`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stagger_offset_s: Option<f64>,
}

impl SrsWaveform {
    /// Baseband frequency offset of SRS tone `k` relative to the carrier, Hz.
    pub fn tone_offset_hz(&self, k: usize) -> f64 {
        let sc = self.srs_start_prb * 12 + self.comb_offset + k * self.comb;
        let centre = self.carrier_prbs as f64 * 12.0 / 2.0;
        (sc as f64 - centre) * self.scs_hz
    }
}

/// The gNB's receive array and front end.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReceiveArray {
    /// Element rows (elevation baseline).
    pub rows: usize,
    /// Element columns (azimuth baseline).
    pub columns: usize,
    /// Element spacing, wavelengths.
    pub spacing_wavelengths: f64,
    /// Receiver noise figure, dB.
    pub noise_figure_db: f64,
}

impl ReceiveArray {
    /// Receive ports (`rows * columns`), port index `row * columns + column`.
    pub fn ports(&self) -> usize {
        self.rows * self.columns
    }
}

/// One target of the scene: its flight and its echo strength.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChannelTarget {
    /// Unique name (path records, path files, sphere radii).
    pub name: String,
    /// Bistatic RCS, dBsm.
    pub rcs_dbsm: f64,
    /// Flight; the target is absent outside it.
    pub trajectory: Trajectory,
    /// Rotor blades (`None`: a body without rotors, the default).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotors: Option<crate::rotor::Rotors>,
}

/// The validated inputs of [`crate::ChannelEmulator::new`], [`crate::paths_at`],
/// [`crate::link_budget`] and [`crate::bench()`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChannelSettings {
    /// Scenario name (echoed in reports).
    pub name: String,
    /// The `[channel]` section.
    pub channel: ChannelConfig,
    /// The SRS waveform.
    pub waveform: SrsWaveform,
    /// The receive array.
    pub array: ReceiveArray,
    /// The bistatic pair (gNB array phase centre and frame, UE).
    pub geometry: BistaticGeometry,
    /// UE transmit power, dBm.
    pub tx_power_dbm: f64,
    /// Targets, in scenario order (rays name them by index).
    pub targets: Vec<ChannelTarget>,
    /// Whole CPIs of the run.
    pub cpi_count: u64,
    /// Run length, s.
    pub duration_s: f64,
}

impl ChannelSettings {
    /// Sensor time of occasion `n` of CPI `k`, s.
    pub fn occasion_time_s(&self, cpi: u64, occasion: usize) -> f64 {
        (cpi as f64 * self.waveform.occasions_per_cpi as f64 + occasion as f64)
            * self.waveform.srs_period_s
    }

    /// The realism effects in force: the profile's values under the explicit keys.
    pub fn realism(&self) -> ResolvedRealism {
        self.channel.realism.resolve(self.channel.profile)
    }

    /// Target names, in scenario order.
    pub fn target_names(&self) -> Vec<String> {
        self.targets.iter().map(|t| t.name.clone()).collect()
    }
}

/// The detector facts the link budget predicts the PHY's cell S/N with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BudgetDetector {
    /// Taper over tones before the range transform.
    pub range_window: Window,
    /// Taper over occasions before the Doppler transform.
    pub doppler_window: Window,
    /// Half-width of the zero-Doppler notch, m/s (slower echoes are not reported).
    pub notch_halfwidth_mps: f64,
}

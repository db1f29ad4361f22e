//! The SRS channel emulator of isac-uav.
//!
//! Turns [`ChannelSettings`] (the `[channel]` section of a scenario, [`config`],
//! plus the scene it emulates) into per-CPI channel
//! estimates `H[occasion][port][tone]` ([`isac_types::CpiFrame`]) the way the
//! paper's Sionna-RT emulator fed the OAI gNB, but ~1000x faster:
//!
//! * [`srs`]: the TS 38.211 6.4.1.4 low-PAPR SRS sequence and comb mapping;
//! * [`paths`]: the built-in propagation model (LOS, ground bounce by the image
//!   method with a dry-ground Fresnel coefficient ([`ground`]), per-target
//!   bistatic echoes and their two single-bounce ground variants, static
//!   scatterers; rotor blades by the line model of [`rotor`]), [`record`] for `isac paths`;
//! * [`pathfile`]: replay of paths computed elsewhere (Sionna RT via
//!   `tools/sionna_paths.py`);
//! * [`emulator`]: the fast frequency-domain synthesis with calibrated AWGN
//!   ([`noise`]) and optional impairments, [`array`](mod@array) the UPA phase convention;
//! * [`ofdm`]: the time-domain cross-check (CP-OFDM symbol, fractionally
//!   delayed Doppler-rotated copies, FFT, LS);
//! * [`budget`]: `isac link-budget`; [`bench`](mod@bench): `isac bench channel`.
//!
//! Conventions and normalisation are in `docs/channel.md`. The crate never
//! reads the scenario format: the scenario reader builds the settings.
#![deny(missing_docs)]

pub mod array;
pub mod bench;
pub mod boxmuller;
pub mod budget;
pub mod config;
pub mod emulator;
mod error;
pub mod gauss;
pub mod ground;
mod kernels;
pub mod noise;
mod nufft;
pub mod ofdm;
mod path_record;
pub mod pathfile;
pub mod paths;
pub mod profile;
pub mod realism;
pub mod record;
pub mod rotor;
pub mod settings;
pub mod source;
pub mod srs;
pub mod stream;

pub use bench::{bench, render_bench, BenchReport, Gridding, SynthesisCase};
pub use budget::{link_budget, render_link_budget, LinkBudget, TargetBudget};
pub use config::{ChannelConfig, ImpairmentConfig, ScattererConfig};
pub use emulator::{ChannelEmulator, ChannelManifest};
pub use error::ChannelError;
pub use pathfile::{PathFile, PathStep};
pub use paths::{PathKind, Ray};
pub use profile::{ChannelProfile, Fluctuation, PowerReference, RealismConfig, ResolvedRealism};
pub use record::{paths_at, render_paths, PathRecord, PathsReport};
pub use rotor::Rotors;
pub use settings::{BudgetDetector, ChannelSettings, ChannelTarget, ReceiveArray, SrsWaveform};
pub use source::RaySource;

//! The PHY sensing stage of isac-uav: one CPI of SRS channel estimates
//! ([`isac_types::CpiFrame`]) in, one [`isac_types::DetectionReport`] out.
//!
//! [`PhyStage::new`] plans everything once from its [`PhySettings`] (the
//! `[detector]` section, [`DetectorConfig`], plus the waveform and array a
//! receiver is configured with — never the emulator's settings or the truth);
//! [`PhyStage::process`] then runs, per CPI and on one core:
//!
//! 1. optional per-occasion timing / common-phase sync to the direct path
//!    (`detector.occasion_sync`, off by default; turn it on with impairments);
//! 2. the direct-path timing reference: strongest peak of the slow-time-averaged
//!    range profile, sub-bin interpolated (excess range is measured from it);
//! 3. clutter deflation per port (rank `K_c` slow-time directions, power iteration);
//! 4. range: the windowed 4096-point inverse DFT evaluated only over the gate
//!    plus CFAR support (chirp-z);
//! 5. Doppler: windowed 128-point FFT over occasions, per port and gate bin;
//! 6. non-coherent power sum over ports;
//! 7. exact 2-D OS-CFAR over the gate, zero-Doppler notch rows untested;
//! 8. capacity (declared / adaptive), greedy NMS, and per detection: sub-bin
//!    excess range and range rate, interferometric azimuth and elevation,
//!    cell SNR against the CFAR noise estimate;
//!
//! Optional between 5 and 6 (`detector.range_walk`): each Doppler
//! row and fold hypothesis sums the occasions along its own range walk.
//! 9. optional hover detector (`detector.hover`, [`hover`]): per range cell the
//!    energy outside the notch against a range CFAR, for bodies in the notch.
//!
//! [`RdMap::from_phy`] is the stage's display product: the last CPI's
//! range-Doppler map, downsampled, in dB.
//!
//! Design notes, formulas and measurements are in `docs/phy.md`.
#![deny(missing_docs)]

mod angle_domain;
pub mod bench;
mod bins;
pub mod config;
mod error;
pub mod hover;
mod process;
pub mod rdmap;
mod resolve;
mod resolve_plan;
mod settings;
mod stage;
mod stagger;
pub mod testsignal;
mod walk;

pub use bench::{bench, bench_frame, PhyBench};
pub use config::{
    CapacityMode, DetectionDomain, DetectorConfig, NmsMode, RangeWalkMode, ResolveMode, WindowKind,
};
pub use error::PhyError;
pub use rdmap::RdMap;
pub use settings::PhySettings;
pub use stage::{CpiStats, PartTimes, PhyStage, POWER_ITERATION_TOLERANCE};

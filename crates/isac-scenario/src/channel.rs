//! `[channel]`: the emulator's settings, owned by `isac_channel` (its
//! `config` module) and re-exported here as the file's section.

pub use isac_channel::config::{ChannelConfig, ImpairmentConfig, ScattererConfig};

//! `[channel.realism]`: the paper-fidelity effects of `channel.profile =
//! "paper"`, owned by `isac_channel` (its `profile` module) and re-exported
//! here as the file's section.

pub use isac_channel::profile::{
    ChannelProfile, Fluctuation, PowerReference, RealismConfig, ResolvedRealism,
    PAPER_DROPOUT_PROBABILITY, PAPER_TIMING_WALK_STEP_S,
};

//! Piecewise-straight constant-speed trajectories: plain data shared with the
//! channel emulator, defined in `isac_types` and re-exported here.

pub use isac_types::Trajectory;

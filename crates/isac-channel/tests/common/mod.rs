//! Shared helpers for the integration tests.
#![allow(dead_code)]

use isac_channel::ChannelSettings;
use isac_scenario::Scenario;
use num_complex::Complex32;

/// A shipped scenario with overrides.
pub fn scenario(name: &str, overrides: &[&str]) -> Scenario {
    let path = format!("{}/../../scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let o = isac_scenario::Overrides::parse(overrides).expect("overrides parse");
    Scenario::load(&path, &o).expect("scenario loads")
}

/// The channel settings of a shipped scenario with overrides.
pub fn settings(name: &str, overrides: &[&str]) -> ChannelSettings {
    scenario(name, overrides).channel_settings()
}

/// Normalised mean-square error `sum |a - b|^2 / sum |b|^2`, dB.
pub fn nmse_db(a: &[Complex32], b: &[Complex32]) -> f64 {
    let mut e = 0.0f64;
    let mut p = 0.0f64;
    for (x, y) in a.iter().zip(b) {
        e += (*x - *y).norm_sqr() as f64;
        p += y.norm_sqr() as f64;
    }
    10.0 * (e / p).log10()
}

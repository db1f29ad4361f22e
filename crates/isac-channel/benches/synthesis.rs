//! Criterion benchmarks of the channel emulator's per-CPI synthesis (64
//! occasions x 8 ports x 624 tones, noise on): the paper's three-UAV scene, and
//! swarm-50's ~200 moving paths per occasion summed directly against gridded
//! (`crate::nufft`): `cargo bench -p isac-channel`. Read the figures as ratios
//! to each other or to `isac bench phy`'s FFT floor measured alongside.

use criterion::{criterion_group, criterion_main, Criterion};
use isac_channel::ChannelEmulator;
use isac_scenario::Scenario;

fn emulator(name: &str) -> ChannelEmulator {
    let path = format!("{}/../../scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let s = Scenario::load(&path, &isac_scenario::Overrides::default()).expect("scenario");
    ChannelEmulator::new(&s.channel_settings(), 1).expect("emulator")
}

fn synthesis(c: &mut Criterion) {
    let mut emu = emulator("paper-3uav");
    let mut frame = emu.new_frame(16);
    c.bench_function("channel CPI 64 x 8 x 624, paper-3uav", |b| {
        b.iter(|| emu.synthesize(16, &mut frame))
    });
    let mut emu = emulator("swarm-50");
    let mut frame = emu.new_frame(16);
    for (label, min_paths) in [("direct", usize::MAX), ("gridded", 0)] {
        emu.set_gridding_min_paths(min_paths);
        c.bench_function(
            &format!("channel CPI 64 x 8 x 624, swarm-50 {label}"),
            |b| b.iter(|| emu.synthesize(16, &mut frame)),
        );
    }
}

criterion_group!(benches, synthesis);
criterion_main!(benches);

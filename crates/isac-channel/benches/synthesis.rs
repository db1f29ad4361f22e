//! Criterion benchmark of the channel emulator's per-CPI synthesis (ray
//! accumulation over 64 occasions x 8 ports x 624 tones, noise on) on the
//! paper's three-UAV scene: `cargo bench -p isac-channel`.

use criterion::{criterion_group, criterion_main, Criterion};
use isac_channel::ChannelEmulator;
use isac_scenario::Scenario;

fn synthesis(c: &mut Criterion) {
    let path = format!(
        "{}/../../scenarios/paper-3uav.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let s = Scenario::load(&path, &isac_scenario::Overrides::default()).expect("scenario");
    let mut emu = ChannelEmulator::new(&s.channel_settings(), 1).expect("emulator");
    let mut frame = emu.new_frame(16);
    c.bench_function("channel CPI 64 x 8 x 624, paper-3uav", |b| {
        b.iter(|| emu.synthesize(16, &mut frame))
    });
}

criterion_group!(benches, synthesis);
criterion_main!(benches);

//! Criterion benchmarks of the channel emulator's per-CPI synthesis (64
//! occasions x 8 ports x 624 tones, noise on): the paper's three-UAV scene, and
//! swarm-50's ~200 moving paths per occasion summed directly against gridded
//! (`crate::nufft`): `cargo bench -p isac-channel`. The cases are
//! [`isac_channel::SynthesisCase`], which `isac bench kernels` (the results
//! page's per-kernel table, beside the FFT floor) times in-process as well.

use criterion::{criterion_group, criterion_main, Criterion};
use isac_channel::{Gridding, SynthesisCase};
use isac_scenario::Scenario;

fn case(name: &str, gridding: Gridding) -> SynthesisCase {
    let path = format!("{}/../../scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let s = Scenario::load(&path, &isac_scenario::Overrides::default()).expect("scenario");
    SynthesisCase::new(&s.channel_settings(), 16, gridding).expect("emulator")
}

fn synthesis(c: &mut Criterion) {
    let mut paper = case("paper-3uav", Gridding::Configured);
    c.bench_function("channel CPI 64 x 8 x 624, paper-3uav", |b| {
        b.iter(|| paper.run())
    });
    for (label, gridding) in [("direct", Gridding::Direct), ("gridded", Gridding::Gridded)] {
        let mut swarm = case("swarm-50", gridding);
        c.bench_function(
            &format!("channel CPI 64 x 8 x 624, swarm-50 {label}"),
            |b| b.iter(|| swarm.run()),
        );
    }
}

criterion_group!(benches, synthesis);
criterion_main!(benches);

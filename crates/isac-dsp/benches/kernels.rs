//! Criterion benchmarks of the PHY's pure kernels at the reference sizes
//! (624 tones, 64 occasions, 4096-point range zoom over ~240 gate bins,
//! 128 x 300 OS-CFAR map): `cargo bench -p isac-dsp`. The cases are
//! [`isac_dsp::benchcases`], which `isac bench kernels` (the results page's
//! per-kernel table) times in-process as well.

use criterion::{criterion_group, criterion_main, Criterion};
use isac_dsp::benchcases::reference_cases;

fn kernels(c: &mut Criterion) {
    for mut case in reference_cases() {
        c.bench_function(case.name(), |b| b.iter(|| case.run()));
    }
}

criterion_group!(benches, kernels);
criterion_main!(benches);

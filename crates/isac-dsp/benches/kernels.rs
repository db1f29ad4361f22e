//! Criterion benchmarks of the PHY's pure kernels at the reference sizes
//! (624 tones, 64 occasions, 4096-point range zoom over ~240 gate bins,
//! 128 x 300 OS-CFAR map): `cargo bench -p isac-dsp`. The cases are
//! [`isac_dsp::benchcases`], which `isac bench kernels` (the results page's
//! per-kernel table) times in-process as well.

use criterion::{criterion_group, criterion_main, Criterion};
use isac_dsp::benchcases::{CfarCase, DeflationCase, KernelCase, ZoomCase};

fn bench_case(c: &mut Criterion, mut case: impl KernelCase) {
    c.bench_function(case.name(), |b| b.iter(|| case.run()));
}

fn zoom(c: &mut Criterion) {
    bench_case(c, ZoomCase::reference());
}

fn cfar(c: &mut Criterion) {
    bench_case(c, CfarCase::reference());
}

fn deflation(c: &mut Criterion) {
    bench_case(c, DeflationCase::reference());
}

criterion_group!(benches, zoom, cfar, deflation);
criterion_main!(benches);

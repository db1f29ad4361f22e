//! Criterion benchmark of one tracker step against target count (synthetic
//! detections from the paper geometry, P_D 0.9, 2 false alarms per CPI), per
//! associator, reported per step: `cargo bench -p isac-tracker`. The cases
//! are [`isac_tracker::StepCase`], which `isac bench kernels` (the results
//! page's per-kernel table) times in-process as well.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use isac_tracker::{AssociationKind, StepCase};

fn step(c: &mut Criterion) {
    let mut group = c.benchmark_group("tracker step");
    for &n in &[3usize, 10, 20, 50] {
        for kind in [
            AssociationKind::Gnn,
            AssociationKind::Pda,
            AssociationKind::Jpda,
        ] {
            let case = StepCase::new(n, kind);
            // One whole 24-CPI run per iteration; the throughput makes
            // criterion report the time per step.
            group.throughput(Throughput::Elements(case.steps() as u64));
            group.bench_with_input(
                BenchmarkId::new(format!("{kind:?}").to_lowercase(), n),
                &n,
                |b, _| b.iter(|| case.run()),
            );
        }
    }
    group.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);

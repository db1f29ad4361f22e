//! Criterion benchmark of one tracker step against target count (synthetic
//! detections from the paper geometry, P_D 0.9, 2 false alarms per CPI), per
//! associator, reported per step: `cargo bench -p isac-tracker`.

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use isac_tracker::synth::{generate, swarm, SynthConfig};
use isac_tracker::{AssociationKind, Tracker, TrackerConfig};

fn step(c: &mut Criterion) {
    let mut group = c.benchmark_group("tracker step");
    for &n in &[3usize, 10, 20, 50] {
        let mut sc = SynthConfig::paper(0.9, 2.0, 7);
        sc.cpis = 24;
        let run = generate(&sc, &swarm(n, 7));
        for kind in [
            AssociationKind::Gnn,
            AssociationKind::Pda,
            AssociationKind::Jpda,
        ] {
            let cfg = TrackerConfig {
                association: isac_tracker::AssociationConfig::of_kind(kind),
                ..TrackerConfig::baseline()
            };
            // One whole 24-CPI run per iteration; the throughput makes
            // criterion report the time per step.
            group.throughput(Throughput::Elements(run.reports.len() as u64));
            group.bench_with_input(
                BenchmarkId::new(format!("{kind:?}").to_lowercase(), n),
                &n,
                |b, _| {
                    b.iter(|| {
                        let mut tr = Tracker::new(&cfg).expect("valid");
                        for (t, r) in run.times_s.iter().zip(&run.reports) {
                            black_box(tr.step(*t, r).expect("monotonic"));
                        }
                    })
                },
            );
        }
    }
    group.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);

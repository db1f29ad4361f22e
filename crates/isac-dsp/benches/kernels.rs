//! Criterion benchmarks of the PHY's pure kernels at the reference sizes
//! (624 tones, 64 occasions, 4096-point range zoom over ~240 gate bins,
//! 128 x 300 OS-CFAR map): `cargo bench -p isac-dsp`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use isac_dsp::cfar::{CfarWindow, OsCfar};
use isac_dsp::deflate::{accumulate_mean_energy, Deflator, MatrixView};
use isac_dsp::slowtime::LowpassPlan;
use isac_dsp::zoom::ZoomIdft;
use num_complex::Complex32;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn noise(n: usize, seed: u64) -> Vec<Complex32> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| Complex32::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)))
        .collect()
}

fn zoom(c: &mut Criterion) {
    let (size, tones, outputs) = (4096, 624, 300);
    let z = ZoomIdft::new(size, tones, outputs);
    let window = vec![1.0f32; tones];
    let mut premul = vec![Complex32::new(0.0, 0.0); tones];
    z.prepare(100, &window, &mut premul);
    let input = noise(tones, 1);
    let mut out = vec![Complex32::new(0.0, 0.0); outputs];
    let mut work = vec![Complex32::new(0.0, 0.0); z.work_len()];
    let mut scratch = vec![Complex32::new(0.0, 0.0); z.scratch_len()];
    c.bench_function("chirp-z zoom 624 -> 300 of 4096", |b| {
        b.iter(|| {
            z.process(
                black_box(&input),
                &premul,
                100,
                &mut out,
                &mut work,
                &mut scratch,
            );
            black_box(&out);
        })
    });
}

fn cfar(c: &mut Criterion) {
    let (rows, cols) = (128, 300);
    let window = CfarWindow {
        guard_range: 14,
        guard_doppler: 5,
        train_range: 28,
        train_doppler: 8,
    };
    let h = window.half_range();
    let n = window.training_cells();
    let k = (0.75 * n as f64).round() as usize;
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let map: Vec<f32> = (0..rows * cols).map(|_| rng.gen_range(0.0..2.0)).collect();
    let enabled = vec![true; rows];
    let mut cf = OsCfar::new(window, k, 2.37, rows, cols, h..cols - h);
    let mut out = Vec::with_capacity(rows * cols);
    c.bench_function("OS-CFAR 128 x 300 map, 28x8 training", |b| {
        b.iter(|| {
            out.clear();
            black_box(cf.detect(black_box(&map), &enabled, &mut out));
        })
    });
}

fn deflation(c: &mut Criterion) {
    let (rows, cols) = (64, 624);
    let data = noise(rows * cols, 3);
    let mut d = Deflator::new(rows, cols, 1, 8, 1e-6);
    let view = MatrixView {
        data: &data,
        rows,
        cols,
        row_stride: cols,
    };
    c.bench_function("rank-1 deflation 64 x 624 (power iteration)", |b| {
        b.iter(|| {
            d.compute(black_box(&view));
            black_box(d.u(0));
        })
    });
}

fn deflation_parts(c: &mut Criterion) {
    let (rows, cols) = (64, 624);
    let data = noise(rows * cols, 4);
    let view = MatrixView {
        data: &data,
        rows,
        cols,
        row_stride: cols,
    };
    // The chain's setting: rank 1, the slow-time projection on (2 bins), the
    // column energies handed in from the direct path's pass.
    let mut d = Deflator::new(rows, cols, 1, 8, 1e-9);
    d.set_slow_time_lowpass(Some(2));
    let mut energy = vec![0.0f64; cols];
    let mut mean = vec![Complex32::new(0.0, 0.0); cols];
    c.bench_function("mean + column energies, 64 x 624 (one pass)", |b| {
        b.iter(|| {
            mean.fill(Complex32::new(0.0, 0.0));
            energy.fill(0.0);
            for r in 0..rows {
                accumulate_mean_energy(&mut mean, &mut energy, &data[r * cols..(r + 1) * cols]);
            }
            black_box((&mean, &energy));
        })
    });
    c.bench_function(
        "rank-1 deflation 64 x 624, energies given, lowpass 2",
        |b| {
            b.iter(|| {
                d.compute_with_energy(black_box(&view), &energy);
                black_box(d.u(0));
            })
        },
    );
    let mut u = noise(rows, 5);
    let mut plan = LowpassPlan::new(rows, 2);
    let mut scratch = Vec::new();
    c.bench_function("slow-time lowpass 64, 2 bins (planned)", |b| {
        b.iter(|| {
            black_box(plan.apply(black_box(&mut u), &mut scratch));
        })
    });
    let premul = noise(cols, 6);
    let mut out = vec![Complex32::new(0.0, 0.0); cols];
    c.bench_function("deflated row x premul, 624 (rank 1)", |b| {
        b.iter(|| {
            for r in 0..rows {
                d.deflate_row_times(r, &data[r * cols..(r + 1) * cols], &premul, &mut out);
                black_box(&out);
            }
        })
    });
}

criterion_group!(benches, zoom, cfar, deflation, deflation_parts);
criterion_main!(benches);

//! The PHY's pure kernels at the reference sizes, each set up once and run
//! by [`KernelCase::run`]: the cases `cargo bench -p isac-dsp` times with
//! criterion and `isac bench kernels` times in-process (the per-kernel
//! table of the results page), so both time the same calls on the same
//! inputs.

use crate::cfar::{CfarWindow, OsCfar};
use crate::deflate::{Deflator, MatrixView};
use crate::zoom::ZoomIdft;
use num_complex::Complex32;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

/// A kernel set up on its inputs, run once per call.
pub trait KernelCase {
    /// The criterion benchmark's name of this case.
    fn name(&self) -> &'static str;
    /// One call of the kernel.
    fn run(&mut self);
}

/// Uniform complex noise in the unit square, seeded.
pub fn noise(n: usize, seed: u64) -> Vec<Complex32> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| Complex32::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)))
        .collect()
}

/// The chirp-z range zoom: 624 tones to 300 bins of a 4096-point grid.
pub struct ZoomCase {
    z: ZoomIdft,
    premul: Vec<Complex32>,
    input: Vec<Complex32>,
    out: Vec<Complex32>,
    work: Vec<Complex32>,
    scratch: Vec<Complex32>,
}

impl ZoomCase {
    /// The reference sizes.
    pub fn reference() -> ZoomCase {
        let (size, tones, outputs) = (4096, 624, 300);
        let z = ZoomIdft::new(size, tones, outputs);
        let window = vec![1.0f32; tones];
        let mut premul = vec![Complex32::new(0.0, 0.0); tones];
        z.prepare(100, &window, &mut premul);
        let work = vec![Complex32::new(0.0, 0.0); z.work_len()];
        let scratch = vec![Complex32::new(0.0, 0.0); z.scratch_len()];
        ZoomCase {
            z,
            premul,
            input: noise(tones, 1),
            out: vec![Complex32::new(0.0, 0.0); outputs],
            work,
            scratch,
        }
    }
}

impl KernelCase for ZoomCase {
    fn name(&self) -> &'static str {
        "chirp-z zoom 624 -> 300 of 4096"
    }

    fn run(&mut self) {
        self.z.process(
            black_box(&self.input),
            &self.premul,
            100,
            &mut self.out,
            &mut self.work,
            &mut self.scratch,
        );
        black_box(&self.out);
    }
}

/// OS-CFAR over a 128 x 300 power map with a 28 x 8 training window.
pub struct CfarCase {
    cf: OsCfar,
    map: Vec<f32>,
    enabled: Vec<bool>,
    out: Vec<crate::cfar::Crosser>,
}

impl CfarCase {
    /// The reference sizes.
    pub fn reference() -> CfarCase {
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
        CfarCase {
            cf: OsCfar::new(window, k, 2.37, rows, cols, h..cols - h),
            map,
            enabled: vec![true; rows],
            out: Vec::with_capacity(rows * cols),
        }
    }
}

impl KernelCase for CfarCase {
    fn name(&self) -> &'static str {
        "OS-CFAR 128 x 300 map, 28x8 training"
    }

    fn run(&mut self) {
        self.out.clear();
        black_box(
            self.cf
                .detect(black_box(&self.map), &self.enabled, &mut self.out),
        );
    }
}

/// Rank-1 clutter deflation of a 64 x 624 slow-time x tone matrix.
pub struct DeflationCase {
    d: Deflator,
    data: Vec<Complex32>,
    rows: usize,
    cols: usize,
}

impl DeflationCase {
    /// The reference sizes.
    pub fn reference() -> DeflationCase {
        let (rows, cols) = (64, 624);
        DeflationCase {
            d: Deflator::new(rows, cols, 1, 8, 1e-6),
            data: noise(rows * cols, 3),
            rows,
            cols,
        }
    }
}

impl KernelCase for DeflationCase {
    fn name(&self) -> &'static str {
        "rank-1 deflation 64 x 624 (power iteration)"
    }

    fn run(&mut self) {
        let view = MatrixView {
            data: &self.data,
            rows: self.rows,
            cols: self.cols,
            row_stride: self.cols,
        };
        self.d.compute(black_box(&view));
        black_box(self.d.u(0));
    }
}

/// Every PHY kernel case at its reference size, in the bench's order.
pub fn reference_cases() -> Vec<Box<dyn KernelCase + Send>> {
    vec![
        Box::new(ZoomCase::reference()),
        Box::new(CfarCase::reference()),
        Box::new(DeflationCase::reference()),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_case_runs_and_names_itself() {
        let mut names = Vec::new();
        for mut c in reference_cases() {
            c.run();
            c.run();
            names.push(c.name());
        }
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), 3);
    }
}

//! The PHY's pure kernels at the reference sizes, each set up once and run
//! by [`KernelCase::run`]: the cases `cargo bench -p isac-dsp` times with
//! criterion and `isac bench kernels` times in-process (the per-kernel
//! table of the results page), so both time the same calls on the same
//! inputs.

use crate::cfar::{CfarWindow, OsCfar};
use crate::deflate::{accumulate_mean_energy, Deflator, MatrixView};
use crate::slowtime::LowpassPlan;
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

/// The chain's deflation as it runs per port: rank 1, the slow-time
/// projection on 2 bins, the column energies handed in from the direct
/// path's pass (`Deflator::compute_with_energy`).
pub struct DeflationPartsCase {
    d: Deflator,
    data: Vec<Complex32>,
    energy: Vec<f64>,
    mean: Vec<Complex32>,
    premul: Vec<Complex32>,
    out: Vec<Complex32>,
    u: Vec<Complex32>,
    plan: LowpassPlan,
    scratch: Vec<num_complex::Complex64>,
    rows: usize,
    cols: usize,
    part: DeflationPart,
}

/// Which step of the per-port deflation a [`DeflationPartsCase`] times.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeflationPart {
    /// The direct path's mean and the column energies, one pass over the rows.
    MeanEnergy,
    /// The power iteration with the energies given.
    GivenEnergy,
    /// The planned slow-time lowpass of one direction.
    Lowpass,
    /// Every deflated row times the range gate's factor.
    DeflatedRows,
}

impl DeflationPartsCase {
    /// The reference sizes for `part`.
    pub fn reference(part: DeflationPart) -> DeflationPartsCase {
        let (rows, cols) = (64, 624);
        let data = noise(rows * cols, 4);
        let mut d = Deflator::new(rows, cols, 1, 8, 1e-7);
        d.set_slow_time_lowpass(Some(2));
        let mut mean = vec![Complex32::new(0.0, 0.0); cols];
        let mut energy = vec![0.0f64; cols];
        for r in 0..rows {
            accumulate_mean_energy(&mut mean, &mut energy, &data[r * cols..(r + 1) * cols]);
        }
        let view = MatrixView {
            data: &data,
            rows,
            cols,
            row_stride: cols,
        };
        d.compute_with_energy(&view, &energy);
        DeflationPartsCase {
            d,
            data,
            energy,
            mean,
            premul: noise(cols, 6),
            out: vec![Complex32::new(0.0, 0.0); cols],
            u: noise(rows, 5),
            plan: LowpassPlan::new(rows, 2),
            scratch: Vec::new(),
            rows,
            cols,
            part,
        }
    }
}

impl KernelCase for DeflationPartsCase {
    fn name(&self) -> &'static str {
        match self.part {
            DeflationPart::MeanEnergy => "mean + column energies, 64 x 624 (one pass)",
            DeflationPart::GivenEnergy => "rank-1 deflation 64 x 624, energies given, lowpass 2",
            DeflationPart::Lowpass => "slow-time lowpass 64, 2 bins (planned)",
            DeflationPart::DeflatedRows => "deflated row x premul, 624 (rank 1)",
        }
    }

    fn run(&mut self) {
        let (rows, cols) = (self.rows, self.cols);
        match self.part {
            DeflationPart::MeanEnergy => {
                self.mean.fill(Complex32::new(0.0, 0.0));
                self.energy.fill(0.0);
                for r in 0..rows {
                    accumulate_mean_energy(
                        &mut self.mean,
                        &mut self.energy,
                        &self.data[r * cols..(r + 1) * cols],
                    );
                }
                black_box((&self.mean, &self.energy));
            }
            DeflationPart::GivenEnergy => {
                let view = MatrixView {
                    data: &self.data,
                    rows,
                    cols,
                    row_stride: cols,
                };
                self.d.compute_with_energy(black_box(&view), &self.energy);
                black_box(self.d.u(0));
            }
            DeflationPart::Lowpass => {
                black_box(self.plan.apply(black_box(&mut self.u), &mut self.scratch));
            }
            DeflationPart::DeflatedRows => {
                for r in 0..rows {
                    self.d.deflate_row_times(
                        r,
                        &self.data[r * cols..(r + 1) * cols],
                        &self.premul,
                        &mut self.out,
                    );
                    black_box(&self.out);
                }
            }
        }
    }
}

/// Every PHY kernel case at its reference size, in the bench's order.
pub fn reference_cases() -> Vec<Box<dyn KernelCase + Send>> {
    vec![
        Box::new(ZoomCase::reference()),
        Box::new(CfarCase::reference()),
        Box::new(DeflationCase::reference()),
        Box::new(DeflationPartsCase::reference(DeflationPart::MeanEnergy)),
        Box::new(DeflationPartsCase::reference(DeflationPart::GivenEnergy)),
        Box::new(DeflationPartsCase::reference(DeflationPart::Lowpass)),
        Box::new(DeflationPartsCase::reference(DeflationPart::DeflatedRows)),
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
        assert_eq!(names.len(), 7);
    }
}

//! FFT plans shared by the whole process: one rustfft planner, so every
//! chain built for one waveform (each UE's PHY, each sensing thread's)
//! holds the same plan of each length, twiddles and all, instead of one
//! copy each. A plan is immutable once made, so sharing it changes no bit.

use rustfft::{Fft, FftPlanner};
use std::sync::{Arc, Mutex, OnceLock};

fn planner() -> &'static Mutex<FftPlanner<f32>> {
    static PLANNER: OnceLock<Mutex<FftPlanner<f32>>> = OnceLock::new();
    PLANNER.get_or_init(|| Mutex::new(FftPlanner::new()))
}

/// The process's forward FFT plan of `len` points.
pub fn forward(len: usize) -> Arc<dyn Fft<f32>> {
    // A panic while planning cannot leave the planner's cache half-written
    // in a way a later plan would read wrongly: take it even if poisoned.
    let mut p = planner().lock().unwrap_or_else(|e| e.into_inner());
    p.plan_fft_forward(len)
}

/// The process's inverse FFT plan of `len` points (unnormalized).
pub fn inverse(len: usize) -> Arc<dyn Fft<f32>> {
    let mut p = planner().lock().unwrap_or_else(|e| e.into_inner());
    p.plan_fft_inverse(len)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rustfft::num_complex::Complex32;

    /// Two requests of one length get one plan; it is the plan a private
    /// planner makes, bit for bit, on a test vector.
    #[test]
    fn one_plan_per_length_with_a_private_planners_bits() {
        for len in [64, 128, 624, 4096] {
            let (a, b) = (inverse(len), inverse(len));
            assert!(Arc::ptr_eq(&a, &b), "len {len}: one shared inverse plan");
            assert!(Arc::ptr_eq(&forward(len), &forward(len)), "len {len}");
            let own = FftPlanner::<f32>::new().plan_fft_inverse(len);
            let x: Vec<Complex32> = (0..len)
                .map(|i| Complex32::new((i as f32 * 0.37).sin(), (i as f32 * 0.11).cos()))
                .collect();
            let (mut y, mut z) = (x.clone(), x);
            a.process(&mut y);
            own.process(&mut z);
            assert_eq!(y, z, "len {len}");
        }
    }
}

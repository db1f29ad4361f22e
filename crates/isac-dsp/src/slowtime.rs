//! Slow-time low-pass projection of a deflation direction.
//!
//! The clutter deflation's slow-time direction `u` is a singular vector of the
//! whole port matrix, so a moving echo leaks into it: `u = u_static + e s_D`
//! with `s_D` the echo's Doppler signature. Subtracting `u (u^H H)` then puts
//! a copy of the (far stronger) direct path, modulated at the echo's Doppler,
//! at the direct path's range: a ghost with exactly the target's range rate.
//! A static component, even one wandering slowly, lives in the lowest
//! slow-time frequencies, so keeping only the DFT bins `|k| <= keep_bins` of `u`
//! (then re-orthogonalizing against the earlier directions and normalizing)
//! removes the leak of every echo outside the zero-Doppler notch while
//! leaving the static estimate as it was.

use num_complex::{Complex32, Complex64};
use std::f64::consts::PI;

/// Keep only the slow-time DFT bins `-keep_bins ..= keep_bins` of `u` (in place),
/// using `scratch` (resized to `u.len()`). Returns the fraction of `u`'s energy
/// removed. `keep_bins >= u.len() / 2` leaves `u` unchanged.
///
/// Plans the transform on every call; a caller that projects many vectors of
/// one length keeps a [`LowpassPlan`] instead (same bits).
pub fn lowpass(u: &mut [Complex32], keep_bins: usize, scratch: &mut Vec<Complex64>) -> f64 {
    LowpassPlan::new(u.len(), keep_bins).apply(u, scratch)
}

/// The unit phasors of [`lowpass`] for one length and bin count, computed
/// once: `e^{-j w_k i}` (analysis) and `e^{+j w_k i}` (synthesis) for every
/// kept bin `k` and sample `i`, `w_k = 2 pi k / n`. Each phasor is the value
/// the unplanned form computes at its point of use, so the results are the same
/// bits; only the `2 (2 keep + 1) n` sines and cosines per call are saved.
#[derive(Debug, Clone)]
pub struct LowpassPlan {
    n: usize,
    /// `None` when the projection keeps every bin (identity).
    bins: Option<usize>,
    /// `analysis[b * n + i] = e^{-j w_k i}`, `k = b - keep`.
    analysis: Vec<Complex64>,
    /// `synthesis[b * n + i] = e^{+j w_k i}`.
    synthesis: Vec<Complex64>,
    /// Per-call coefficients of the kept bins.
    coef: Vec<Complex64>,
}

impl LowpassPlan {
    /// Plan the projection of length-`n` vectors onto the bins `|k| <= keep_bins`.
    pub fn new(n: usize, keep_bins: usize) -> Self {
        let identity = n == 0 || 2 * keep_bins + 1 >= n;
        let mut plan = LowpassPlan {
            n,
            bins: (!identity).then_some(2 * keep_bins + 1),
            analysis: Vec::new(),
            synthesis: Vec::new(),
            coef: Vec::new(),
        };
        if identity {
            return plan;
        }
        for k in -(keep_bins as i64)..=keep_bins as i64 {
            let w = 2.0 * PI * k as f64 / n as f64;
            for i in 0..n {
                plan.analysis
                    .push(Complex64::from_polar(1.0, -w * i as f64));
                plan.synthesis
                    .push(Complex64::from_polar(1.0, w * i as f64));
            }
        }
        plan.coef = vec![Complex64::new(0.0, 0.0); 2 * keep_bins + 1];
        plan
    }

    /// Vector length `n` the plan is for.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True for a plan of empty vectors.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// [`lowpass`] of `u` (length [`LowpassPlan::len`]), same bits.
    ///
    /// # Panics
    /// If `u` is not `n` long.
    pub fn apply(&mut self, u: &mut [Complex32], scratch: &mut Vec<Complex64>) -> f64 {
        assert_eq!(u.len(), self.n, "LowpassPlan::apply: length");
        let n = self.n;
        let Some(bins) = self.bins else {
            return 0.0;
        };
        let before: f64 = u.iter().map(|z| z.norm_sqr() as f64).sum();
        scratch.clear();
        scratch.resize(n, Complex64::new(0.0, 0.0));
        // Coefficients of the kept bins only: O(n (2 keep + 1)).
        for (b, c) in self.coef.iter_mut().enumerate() {
            let ph = &self.analysis[b * n..(b + 1) * n];
            let s = u
                .iter()
                .zip(ph)
                .fold(Complex64::new(0.0, 0.0), |acc, (z, &e)| {
                    acc + Complex64::new(z.re as f64, z.im as f64) * e
                });
            *c = s / n as f64;
        }
        for (i, s) in scratch.iter_mut().enumerate() {
            *s = (0..bins).fold(Complex64::new(0.0, 0.0), |acc, b| {
                acc + self.coef[b] * self.synthesis[b * n + i]
            });
        }
        let after: f64 = scratch.iter().map(|z| z.norm_sqr()).sum();
        for (z, s) in u.iter_mut().zip(scratch.iter()) {
            *z = Complex32::new(s.re as f32, s.im as f32);
        }
        if before > 0.0 {
            1.0 - after / before
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn removes_a_doppler_leak_and_keeps_the_constant() {
        let n = 64;
        let mut u: Vec<Complex32> = (0..n)
            .map(|i| {
                let leak = Complex64::from_polar(0.05, 2.0 * PI * 10.0 * i as f64 / n as f64);
                let z = Complex64::new(1.0, 0.0) + leak;
                Complex32::new(z.re as f32, z.im as f32)
            })
            .collect();
        let mut s = Vec::new();
        let removed = lowpass(&mut u, 2, &mut s);
        assert!((removed - 0.0025 / 1.0025).abs() < 1e-5, "{removed}");
        for z in &u {
            assert!((z.re - 1.0).abs() < 1e-5 && z.im.abs() < 1e-5, "{z}");
        }
        // Wide enough to keep everything: untouched.
        let mut v = u.clone();
        assert_eq!(lowpass(&mut v, 40, &mut s), 0.0);
        assert_eq!(u, v);
    }

    /// The unplanned form as it was first written (phasors at their point of use).
    fn lowpass_reference(u: &mut [Complex32], keep_bins: usize) -> f64 {
        let n = u.len();
        if n == 0 || 2 * keep_bins + 1 >= n {
            return 0.0;
        }
        let before: f64 = u.iter().map(|z| z.norm_sqr() as f64).sum();
        let kept: Vec<(f64, Complex64)> = (-(keep_bins as i64)..=keep_bins as i64)
            .map(|k| {
                let w = 2.0 * PI * k as f64 / n as f64;
                let c: Complex64 = u
                    .iter()
                    .enumerate()
                    .map(|(i, z)| {
                        Complex64::new(z.re as f64, z.im as f64)
                            * Complex64::from_polar(1.0, -w * i as f64)
                    })
                    .sum();
                (w, c / n as f64)
            })
            .collect();
        let out: Vec<Complex64> = (0..n)
            .map(|i| {
                kept.iter()
                    .map(|(w, c)| c * Complex64::from_polar(1.0, w * i as f64))
                    .sum()
            })
            .collect();
        let after: f64 = out.iter().map(|z| z.norm_sqr()).sum();
        for (z, s) in u.iter_mut().zip(&out) {
            *z = Complex32::new(s.re as f32, s.im as f32);
        }
        1.0 - after / before
    }

    #[test]
    fn the_plan_gives_the_reference_bits() {
        let mut plan = LowpassPlan::new(64, 2);
        let mut s = Vec::new();
        for seed in 0..5u32 {
            let u0: Vec<Complex32> = (0..64)
                .map(|i| {
                    let x = (i as f32 * 0.71 + seed as f32).sin();
                    let y = (i as f32 * 0.23 - seed as f32).cos();
                    Complex32::new(1.0 + 0.1 * x, 0.05 * y)
                })
                .collect();
            let (mut a, mut b) = (u0.clone(), u0.clone());
            let ra = plan.apply(&mut a, &mut s);
            let rb = lowpass_reference(&mut b, 2);
            assert_eq!(ra.to_bits(), rb.to_bits());
            let bits = |v: &[Complex32]| {
                v.iter()
                    .map(|z| (z.re.to_bits(), z.im.to_bits()))
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(&a), bits(&b));
        }
    }
}

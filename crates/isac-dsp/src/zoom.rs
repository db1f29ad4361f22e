//! A zero-padded inverse DFT evaluated only on a contiguous band of output bins.
//!
//! The range transform of the sensing chain is
//! `y[m] = sum_{k < K} x[k] w[k] exp(+j 2 pi k m / N)` with `K = 624` tones
//! zero-padded to `N = 4096`, but the detector only needs the `M` bins of its
//! range gate (about 300). [`ZoomIdft`] computes exactly those bins,
//! `y[s + j]` for `j < M` (indices mod `N`), by one of two methods chosen at
//! plan time:
//!
//! * **Chirp-z (Bluestein)** when `K + M - 1 <= N / 2`: with
//!   `k j = (k^2 + j^2 - (j - k)^2) / 2`,
//!   `y[s + j] = c[j] sum_k a[k] b[j - k]` where
//!   `a[k] = x[k] w[k] e^{j 2 pi k s / N} e^{j pi k^2 / N}`,
//!   `b[l] = e^{-j pi l^2 / N}` and `c[j] = e^{j pi j^2 / N}`: one linear
//!   convolution, done as two FFTs of length `L >= K + M - 1` (1024 for the
//!   paper's gate against one 4096-point FFT).
//! * **Full FFT** otherwise: one `N`-point inverse FFT, then the band is copied out.
//!
//! The per-gate factor `w[k] e^{j 2 pi k s / N} e^{j pi k^2 / N}` depends on the
//! start bin `s`, which moves with the direct-path estimate of each CPI, so it
//! is prepared once per CPI by [`ZoomIdft::prepare`] into a caller buffer and
//! reused for every (occasion, port) row.

use crate::cplx::{mul_in_place, mul_into};
use num_complex::Complex32;
use rustfft::Fft;
use std::f64::consts::PI;
use std::sync::Arc;

enum Method {
    Full {
        fft: Arc<dyn Fft<f32>>,
    },
    Chirp {
        len: usize,
        fwd: Arc<dyn Fft<f32>>,
        inv: Arc<dyn Fft<f32>>,
        /// FFT of the chirp filter `b`, scaled by `1 / len`.
        filter: Vec<Complex32>,
        /// `e^{j pi k^2 / N}`, `k < K`.
        pre: Vec<Complex32>,
        /// `e^{j pi j^2 / N}`, `j < M`.
        post: Vec<Complex32>,
    },
}

/// Plan of a band-limited zero-padded inverse DFT: `inputs` samples, `size`
/// point transform, `outputs` consecutive output bins.
pub struct ZoomIdft {
    size: usize,
    inputs: usize,
    outputs: usize,
    method: Method,
    scratch_len: usize,
}

/// `e^{j pi q^2 / n}` with the square reduced mod `2n` in integers, so that the
/// phase is exact even for large `q`.
fn chirp(q: usize, n: usize) -> Complex32 {
    let r = ((q as u128 * q as u128) % (2 * n as u128)) as f64;
    let ph = PI * r / n as f64;
    Complex32::new(ph.cos() as f32, ph.sin() as f32)
}

impl ZoomIdft {
    /// Plan a `size`-point inverse DFT of `inputs` samples (the rest zero),
    /// evaluated on `outputs` consecutive bins.
    ///
    /// # Panics
    /// If `inputs == 0`, `outputs == 0`, `inputs > size` or `outputs > size`.
    pub fn new(size: usize, inputs: usize, outputs: usize) -> Self {
        assert!(inputs > 0 && outputs > 0, "ZoomIdft: empty input or output");
        assert!(
            inputs <= size && outputs <= size,
            "ZoomIdft: {inputs} inputs / {outputs} outputs exceed the {size}-point transform"
        );
        let need = inputs + outputs - 1;
        let len = need.next_power_of_two();
        let method = if 2 * len <= size {
            let fwd = crate::plans::forward(len);
            let inv = crate::plans::inverse(len);
            let mut filter = vec![Complex32::new(0.0, 0.0); len];
            // b[l] = e^{-j pi l^2 / N} for l in -(K-1) ..= M-1, stored circularly.
            for (l, f) in filter.iter_mut().enumerate().take(outputs) {
                *f = chirp(l, size).conj();
            }
            for l in 1..inputs {
                filter[len - l] = chirp(l, size).conj();
            }
            let mut scratch = vec![Complex32::new(0.0, 0.0); fwd.get_inplace_scratch_len()];
            fwd.process_with_scratch(&mut filter, &mut scratch);
            let scale = 1.0 / len as f32;
            for f in filter.iter_mut() {
                *f *= scale;
            }
            Method::Chirp {
                len,
                pre: (0..inputs).map(|k| chirp(k, size)).collect(),
                post: (0..outputs).map(|j| chirp(j, size)).collect(),
                fwd,
                inv,
                filter,
            }
        } else {
            Method::Full {
                fft: crate::plans::inverse(size),
            }
        };
        let scratch_len = match &method {
            Method::Full { fft } => fft.get_inplace_scratch_len(),
            Method::Chirp { fwd, inv, .. } => fwd
                .get_inplace_scratch_len()
                .max(inv.get_inplace_scratch_len()),
        };
        ZoomIdft {
            size,
            inputs,
            outputs,
            method,
            scratch_len,
        }
    }

    /// Transform size `N`.
    pub fn size(&self) -> usize {
        self.size
    }

    /// Number of input samples `K`.
    pub fn inputs(&self) -> usize {
        self.inputs
    }

    /// Number of output bins `M`.
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// True when the plan uses the chirp-z method (false: full FFT).
    pub fn is_chirp(&self) -> bool {
        matches!(self.method, Method::Chirp { .. })
    }

    /// Length of the work buffer [`ZoomIdft::process`] needs.
    pub fn work_len(&self) -> usize {
        match &self.method {
            Method::Full { .. } => self.size,
            Method::Chirp { len, .. } => *len,
        }
    }

    /// Length of the FFT scratch buffer [`ZoomIdft::process`] needs.
    pub fn scratch_len(&self) -> usize {
        self.scratch_len
    }

    /// The FFT calls of one [`ZoomIdft::process`], alone, on `work` (for
    /// benchmarking the FFT floor of a chain; the content of `work` is destroyed).
    ///
    /// # Panics
    /// If `work` or `scratch` is shorter than [`work_len`](Self::work_len) /
    /// [`scratch_len`](Self::scratch_len).
    pub fn fft_only(&self, work: &mut [Complex32], scratch: &mut [Complex32]) {
        let scratch = &mut scratch[..self.scratch_len];
        match &self.method {
            Method::Full { fft } => fft.process_with_scratch(&mut work[..self.size], scratch),
            Method::Chirp { len, fwd, inv, .. } => {
                fwd.process_with_scratch(&mut work[..*len], scratch);
                inv.process_with_scratch(&mut work[..*len], scratch);
            }
        }
    }

    /// Fill `premul` (length `K`) with the per-gate input factor for output
    /// start bin `start` (taken mod `N`) and taper `window` (length `K`).
    ///
    /// # Panics
    /// If `window` or `premul` is not `K` long.
    pub fn prepare(&self, start: usize, window: &[f32], premul: &mut [Complex32]) {
        assert_eq!(
            window.len(),
            self.inputs,
            "ZoomIdft::prepare: window length"
        );
        assert_eq!(
            premul.len(),
            self.inputs,
            "ZoomIdft::prepare: premul length"
        );
        let n = self.size as u64;
        let s = start as u64 % n;
        for (k, (p, &w)) in premul.iter_mut().zip(window).enumerate() {
            let base = match &self.method {
                Method::Full { .. } => Complex32::new(1.0, 0.0),
                Method::Chirp { pre, .. } => {
                    // e^{j 2 pi k s / N}, exact integer phase.
                    let r = (k as u64 * s) % n;
                    let ph = 2.0 * PI * r as f64 / n as f64;
                    Complex32::new(ph.cos() as f32, ph.sin() as f32) * pre[k]
                }
            };
            *p = base * w;
        }
    }

    /// Output bins `start .. start + M` (mod `N`) of the zero-padded inverse
    /// DFT of `input * window`, with `premul` from [`ZoomIdft::prepare`] for
    /// the same `start` and window. `work` and `scratch` are caller-owned and
    /// may hold anything.
    ///
    /// # Panics
    /// If `input`/`premul` are not `K` long, `out` is not `M` long, or `work` /
    /// `scratch` are shorter than [`work_len`](Self::work_len) /
    /// [`scratch_len`](Self::scratch_len).
    pub fn process(
        &self,
        input: &[Complex32],
        premul: &[Complex32],
        start: usize,
        out: &mut [Complex32],
        work: &mut [Complex32],
        scratch: &mut [Complex32],
    ) {
        assert_eq!(input.len(), self.inputs, "ZoomIdft::process: input length");
        assert_eq!(
            premul.len(),
            self.inputs,
            "ZoomIdft::process: premul length"
        );
        mul_into(&mut work[..self.inputs], input, premul);
        self.process_premultiplied(start, out, work, scratch);
    }

    /// [`ZoomIdft::process`] when the caller has already written
    /// `input * premul` into `work[..K]` (the rest of `work` may hold
    /// anything): the same operations from there on, so the same bits.
    ///
    /// # Panics
    /// If `out` is not `M` long, or `work` / `scratch` are shorter than
    /// [`work_len`](Self::work_len) / [`scratch_len`](Self::scratch_len).
    pub fn process_premultiplied(
        &self,
        start: usize,
        out: &mut [Complex32],
        work: &mut [Complex32],
        scratch: &mut [Complex32],
    ) {
        assert_eq!(out.len(), self.outputs, "ZoomIdft::process: output length");
        let k = self.inputs;
        let scratch = &mut scratch[..self.scratch_len];
        match &self.method {
            Method::Full { fft } => {
                let work = &mut work[..self.size];
                work[k..].fill(Complex32::new(0.0, 0.0));
                fft.process_with_scratch(work, scratch);
                let s = start % self.size;
                let first = (self.size - s).min(self.outputs);
                out[..first].copy_from_slice(&work[s..s + first]);
                let rest = self.outputs - first;
                out[first..].copy_from_slice(&work[..rest]);
            }
            Method::Chirp {
                len,
                fwd,
                inv,
                filter,
                post,
                ..
            } => {
                let work = &mut work[..*len];
                work[k..].fill(Complex32::new(0.0, 0.0));
                fwd.process_with_scratch(work, scratch);
                mul_in_place(work, filter);
                inv.process_with_scratch(work, scratch);
                mul_into(out, work, post);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn direct(
        input: &[Complex32],
        window: &[f32],
        n: usize,
        start: usize,
        m: usize,
    ) -> Vec<Complex32> {
        (0..m)
            .map(|j| {
                let bin = ((start + j) % n) as f64;
                let mut acc = num_complex::Complex64::new(0.0, 0.0);
                for (k, (&x, &w)) in input.iter().zip(window).enumerate() {
                    let ph = 2.0 * PI * k as f64 * bin / n as f64;
                    let x = num_complex::Complex64::new(x.re as f64, x.im as f64) * w as f64;
                    acc += x * num_complex::Complex64::new(ph.cos(), ph.sin());
                }
                Complex32::new(acc.re as f32, acc.im as f32)
            })
            .collect()
    }

    fn check(n: usize, k: usize, m: usize, start: usize, want_chirp: bool) {
        let mut rng = ChaCha8Rng::seed_from_u64(7 + start as u64);
        let input: Vec<Complex32> = (0..k)
            .map(|_| Complex32::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)))
            .collect();
        let window = crate::window::Window::Hann.coefficients(k);
        let z = ZoomIdft::new(n, k, m);
        assert_eq!(z.is_chirp(), want_chirp);
        let mut premul = vec![Complex32::new(0.0, 0.0); k];
        z.prepare(start, &window, &mut premul);
        // Dirty work and scratch buffers on purpose.
        let mut work = vec![Complex32::new(9.0, -3.0); z.work_len()];
        let mut scratch = vec![Complex32::new(-5.0, 2.0); z.scratch_len()];
        let mut out = vec![Complex32::new(0.0, 0.0); m];
        z.process(&input, &premul, start, &mut out, &mut work, &mut scratch);
        let want = direct(&input, &window, n, start, m);
        let peak = want.iter().map(|c| c.norm()).fold(0.0f32, f32::max);
        for (j, (a, b)) in out.iter().zip(&want).enumerate() {
            assert!(
                (a - b).norm() < 2e-5 * peak.max(1.0) * (k as f32).sqrt(),
                "bin {j}: {a} vs {b}"
            );
        }
    }

    #[test]
    fn chirp_method_equals_direct_dft() {
        check(4096, 624, 300, 60, true);
        check(4096, 624, 300, 3900, true); // band wraps past N
        check(512, 40, 25, 7, true);
    }

    #[test]
    fn full_method_equals_direct_dft() {
        check(4096, 624, 1500, 100, false);
        check(256, 100, 200, 200, false); // band wraps past N
    }
}

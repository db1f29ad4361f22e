//! Many paths at once by a non-uniform FFT (Gaussian gridding).
//!
//! The moving paths of one occasion add, on port `p` and tone `k`,
//! `H[p][k] = sum_r c[r][p] exp(-j 2 pi k x_r)` with `x_r = frac(df tau_r)`
//! (the tone-0 phase and the steering folded into `c`). Summed directly this
//! costs `paths x tones x ports`; here each path is spread onto a uniform
//! grid of `N` cells (a power of two, at least `1.5 x tones`) with a Gaussian
//! of `2 W` taps, each port's grid is FFT'd once and divided by the Gaussian's
//! Fourier transform: `paths x ports x 2W + ports x N log N`, which no longer
//! grows as paths x tones (Greengard & Lee, SIAM Rev. 46(3), 2004).
//!
//! # Accuracy
//!
//! Tones are centred (`k = kc + h`, `h = tones / 2`, the shift folded into `c`)
//! so the nearest alias of a tone is `N - |kc|` away. With the Gaussian
//! `g(u) = exp(-u^2 / (2 s^2))` (`u` in grid cells) and `|kc| <= km`:
//! - aliasing `exp(-2 pi^2 s^2 ((N - km)^2 - km^2) / N^2)` sets `s^2` to
//!   `ln(1 / eps) / (2 pi^2 ((N - km)^2 - km^2) / N^2)`;
//! - truncating the Gaussian beyond `W` cells costs at most
//!   `2.5 exp(-W^2 / (2 s^2))` divided by `g_hat(km / N)`, which sets `W`.
//!
//! Both are held below `eps = 1e-6` of `sum_r |c[r][p]|`; the `f32` grid and
//! FFT add rounding of the same order, so the module's tests hold the result to
//! `1e-5` of that sum against the direct sum.

use num_complex::Complex32;
use rustfft::{Fft, FftPlanner};
use std::f64::consts::PI;
use std::sync::Arc;

/// Aliasing and truncation budget, relative to `sum_r |c[r][p]|`.
const EPS: f64 = 1e-6;

/// The gridding plan of one `ports x tones` shape, with its working memory.
pub(crate) struct ToneNufft {
    tones: usize,
    ports: usize,
    /// Centring shift `h = tones / 2`: tone `k` is centred frequency `k - h`.
    half: usize,
    /// Grid cells `N` (a power of two).
    n: usize,
    /// Taps each side of a path's cell (`2 W` in all).
    w: usize,
    /// `-1 / (2 s^2)` and `1 / s^2` of the Gaussian, per grid cell.
    neg_inv_2s2: f64,
    inv_s2: f64,
    /// `exp(-j^2 / (2 s^2))` for `j = -W + 1 ..= W`.
    taps_e3: Vec<f64>,
    /// `1 / g_hat(kc / N)` per tone `k`.
    deconv: Vec<f32>,
    fft: Arc<dyn Fft<f32>>,
    /// `ports x N` grids.
    grid: Vec<Complex32>,
    scratch: Vec<Complex32>,
    weights: Vec<f32>,
    spread: usize,
}

impl ToneNufft {
    /// The plan for `ports` rows of `tones` tones.
    pub(crate) fn new(ports: usize, tones: usize) -> Self {
        let tones = tones.max(1);
        let n = (tones * 3).div_ceil(2).next_power_of_two().max(16);
        let half = tones / 2;
        let km = half.max(tones - 1 - half) as f64;
        let nf = n as f64;
        let a = ((nf - km).powi(2) - km * km) / (nf * nf);
        let s2 = (1.0 / EPS).ln() / (2.0 * PI * PI * a);
        let s = s2.sqrt();
        let g_hat = |nu: f64| s * (2.0 * PI).sqrt() * (-2.0 * PI * PI * s2 * nu * nu).exp();
        let amp = 1.0 / g_hat(km / nf);
        let w = (2.0 * s2 * (2.5 * amp / EPS).ln()).sqrt().ceil() as usize;
        let w = w.clamp(1, n / 2);
        let taps_e3 = (-(w as i64) + 1..=w as i64)
            .map(|j| (-(j * j) as f64 / (2.0 * s2)).exp())
            .collect();
        let deconv = (0..tones)
            .map(|k| (1.0 / g_hat((k as f64 - half as f64) / nf)) as f32)
            .collect();
        let fft = FftPlanner::<f32>::new().plan_fft_forward(n);
        let scratch = vec![Complex32::new(0.0, 0.0); fft.get_inplace_scratch_len()];
        ToneNufft {
            tones,
            ports,
            half,
            n,
            w,
            neg_inv_2s2: -1.0 / (2.0 * s2),
            inv_s2: 1.0 / s2,
            taps_e3,
            deconv,
            fft,
            grid: vec![Complex32::new(0.0, 0.0); ports * n],
            scratch,
            weights: vec![0.0; 2 * w],
            spread: 0,
        }
    }

    /// The centring shift `h`: the caller multiplies path `r`'s coefficients by
    /// `exp(-j 2 pi h x_r)` so that tone `k` is centred frequency `k - h`.
    pub(crate) fn centre(&self) -> usize {
        self.half
    }

    /// Grid cells `N` and taps per path `2 W`.
    #[cfg(test)]
    pub(crate) fn shape(&self) -> (usize, usize) {
        (self.n, 2 * self.w)
    }

    /// Spread one path at `x` (cycles of the tone spacing, any real) with
    /// per-port coefficients `c` (`ports` long, the centring shift included).
    pub(crate) fn spread(&mut self, x: f64, c: &[Complex32]) {
        debug_assert_eq!(c.len(), self.ports);
        let p = x.rem_euclid(1.0) * self.n as f64;
        let m0 = p.floor();
        let d = p - m0;
        // g(j - d) = exp(-d^2 / 2s^2) exp(j d / s^2) exp(-j^2 / 2s^2), j = -W+1 ..= W.
        let e1 = (d * d * self.neg_inv_2s2).exp();
        let e2 = (d * self.inv_s2).exp();
        let mut e2j = e1 * (d * self.inv_s2 * (1.0 - self.w as f64)).exp();
        for (wt, &e3) in self.weights.iter_mut().zip(&self.taps_e3) {
            *wt = (e2j * e3) as f32;
            e2j *= e2;
        }
        let mask = self.n - 1;
        let start = (m0 as i64 - self.w as i64 + 1).rem_euclid(self.n as i64) as usize;
        for (row, &cp) in self.grid.chunks_exact_mut(self.n).zip(c) {
            if start + 2 * self.w <= self.n {
                let cells = &mut row[start..start + 2 * self.w];
                for (g, &wt) in cells.iter_mut().zip(&self.weights) {
                    *g += cp * wt;
                }
            } else {
                for (j, &wt) in self.weights.iter().enumerate() {
                    row[(start + j) & mask] += cp * wt;
                }
            }
        }
        self.spread += 1;
    }

    /// Add the spread paths' tones to `acc_re`, `acc_im` (`ports x tones`) and
    /// clear the grid for the next occasion.
    pub(crate) fn finish(&mut self, acc_re: &mut [f32], acc_im: &mut [f32]) {
        if self.spread == 0 {
            return;
        }
        self.fft
            .process_with_scratch(&mut self.grid, &mut self.scratch);
        let (n, t) = (self.n, self.tones);
        let rows = acc_re.chunks_exact_mut(t).zip(acc_im.chunks_exact_mut(t));
        for (row, (ar, ai)) in self.grid.chunks_exact(n).zip(rows) {
            // Tones k < h are centred frequencies -h..0, at the grid's top end.
            let neg = self.half;
            let (lo_r, hi_r) = ar.split_at_mut(neg);
            let (lo_i, hi_i) = ai.split_at_mut(neg);
            let (dlo, dhi) = self.deconv.split_at(neg);
            for (((r, i), &dk), g) in lo_r.iter_mut().zip(lo_i).zip(dlo).zip(&row[n - neg..]) {
                *r += g.re * dk;
                *i += g.im * dk;
            }
            for (((r, i), &dk), g) in hi_r.iter_mut().zip(hi_i).zip(dhi).zip(&row[..t - neg]) {
                *r += g.re * dk;
                *i += g.im * dk;
            }
        }
        self.grid.fill(Complex32::new(0.0, 0.0));
        self.spread = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_complex::Complex64;

    /// Pseudo-random but fixed paths: positions anywhere on the circle and
    /// bunched (the scene's echoes sit within a few hundredths of a cycle).
    fn paths(n: usize, ports: usize, seed: u64) -> Vec<(f64, Vec<Complex32>)> {
        let mut s = seed;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|i| {
                let x = if i % 2 == 0 {
                    next()
                } else {
                    0.03 + 0.01 * next()
                } - 0.5;
                let c = (0..ports)
                    .map(|_| {
                        let z = Complex64::from_polar(0.1 + next(), 2.0 * PI * next());
                        Complex32::new(z.re as f32, z.im as f32)
                    })
                    .collect();
                (x, c)
            })
            .collect()
    }

    fn direct(paths: &[(f64, Vec<Complex32>)], ports: usize, tones: usize) -> Vec<Complex64> {
        let h = (tones / 2) as f64;
        let mut out = vec![Complex64::new(0.0, 0.0); ports * tones];
        for (x, c) in paths {
            for (p, cp) in c.iter().enumerate() {
                let cp = Complex64::new(cp.re as f64, cp.im as f64);
                for k in 0..tones {
                    let ph = -2.0 * PI * (k as f64 - h) * x;
                    out[p * tones + k] += cp * Complex64::from_polar(1.0, ph);
                }
            }
        }
        out
    }

    #[test]
    fn gridding_matches_the_direct_sum_to_its_stated_tolerance() {
        for (ports, tones, rays) in [(8, 624, 200), (2, 63, 5), (1, 1, 3), (4, 17, 40)] {
            let ps = paths(rays, ports, tones as u64);
            let mut nu = ToneNufft::new(ports, tones);
            let (mut ar, mut ai) = (vec![0.0f32; ports * tones], vec![0.0f32; ports * tones]);
            for (x, c) in &ps {
                nu.spread(*x, c);
            }
            nu.finish(&mut ar, &mut ai);
            let want = direct(&ps, ports, tones);
            for p in 0..ports {
                let scale: f64 = ps.iter().map(|(_, c)| c[p].norm() as f64).sum();
                let worst = (0..tones)
                    .map(|k| {
                        let i = p * tones + k;
                        (Complex64::new(ar[i] as f64, ai[i] as f64) - want[i]).norm()
                    })
                    .fold(0.0, f64::max);
                assert!(
                    worst < 1e-5 * scale,
                    "{ports}x{tones}, {rays} paths: port {p} error {worst} of {scale}"
                );
            }
            // The grid is clear for the next occasion: a second pass adds the same.
            for (x, c) in &ps {
                nu.spread(*x, c);
            }
            let (mut br, mut bi) = (vec![0.0f32; ports * tones], vec![0.0f32; ports * tones]);
            nu.finish(&mut br, &mut bi);
            assert_eq!(ar, br);
            assert_eq!(ai, bi);
        }
    }

    #[test]
    fn plan_of_the_paper_shape() {
        // 624 tones: N = 1024 cells, 2 W taps from the stated budget.
        let nu = ToneNufft::new(8, 624);
        let (n, taps) = nu.shape();
        assert_eq!(n, 1024);
        assert!((12..=20).contains(&taps), "{taps} taps");
        assert_eq!(nu.centre(), 312);
    }

    #[test]
    fn no_paths_add_nothing() {
        let mut nu = ToneNufft::new(2, 10);
        let (mut ar, mut ai) = (vec![1.0f32; 20], vec![2.0f32; 20]);
        nu.finish(&mut ar, &mut ai);
        assert!(ar.iter().all(|&v| v == 1.0) && ai.iter().all(|&v| v == 2.0));
    }
}

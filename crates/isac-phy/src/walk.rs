//! Range-walk compensation in the range-Doppler formation
//! (`detector.range_walk = "keystone"`, off by default; docs/phy.md,
//! "Range walk").
//!
//! Within a CPI a target of bistatic range rate `v` moves `v u_n T` from its
//! range at the CPI's reference time (`u_n = n - (N - 1) / 2`, the mean of
//! the occasion times, the time every report states), so its echo in the
//! range profile of occasion `n` sits `v u_n T / range_bin_m` bins off. The
//! unfocused map sums the occasions at fixed range bins, so a fast echo
//! smears and loses peak S/N. Here every Doppler row `d` and fold hypothesis
//! `m` sums the occasions along the echo's own track instead:
//!
//! ```text
//! Y_m[d][c] = sum_n w_n e^{-j 2 pi n d / N_d} y_n(c + (m a + b_d) u_n)
//!           ~ DFT_n{ w_n y_n(c + m a u_n) }[d] + b_d DFT_n{ w_n u_n y'_n(c + m a u_n) }[d]
//! ```
//!
//! with `y_n` the range profile of occasion `n` demodulated by the tone
//! grid's centre (`y_n(c) = x_n(c) e^{-j pi (K - 1) c / N_r}`, so its phase
//! is the centre tone's whatever the shift and the echo's Doppler stays at
//! the band centre), `a = lambda / range_bin_m` the walk per occasion of one
//! fold (`I T`, `I = lambda / T` the range-rate interval), `b_d = v_d T /
//! range_bin_m` the walk per occasion of row `d`'s range rate inside the
//! interval. This is the keystone (per tone, slow time rescaled by
//! `f_c / (f_c + f_k)` about the reference time): the walk of row `d`'s
//! folded rate, removed to first order by the derivative term, plus the
//! residual walk `m I` per fold a keystone of aliased samples leaves, removed
//! exactly by a 4-point Lagrange shift of the profiles (the range profile is
//! oversampled `N_r / K` = 6.6 times, so the interpolation error is below
//! -55 dB). The derivative is a 5-point central difference of the
//! demodulated profile (band `+- pi K / N_r` = 0.48 rad/bin, gain error
//! 0.2 % at the band edge). Per cell the hypothesis with the most port-summed
//! power is kept (the folds the PHY is configured for,
//! `detector.range_walk_folds`); the per-port values (angles, hover) are the
//! fold-0 hypothesis's, whose port phases are the focused ones' (the walk is
//! common to the ports).

use crate::bins::signed_bin;
use num_complex::Complex32;
use rustfft::Fft;
use std::sync::Arc;

/// One fold hypothesis: per occasion, the integer column offset and the
/// 4-point Lagrange weights of the shift `m a u_n` (taps at offsets
/// `-1, 0, 1, 2` from the integer part).
struct Hypothesis {
    shift: Vec<(i64, [f32; 4])>,
    /// True for `m = 0` (no shift: a copy).
    identity: bool,
}

/// The planned compensation: hypotheses, windows and buffers.
pub(crate) struct RangeWalk {
    hyps: Vec<Hypothesis>,
    /// Doppler window `w_n`.
    window: Vec<f32>,
    /// Derivative window `w_n u_n`.
    window_u: Vec<f32>,
    /// Per Doppler row, `b_d` (bins per occasion).
    b: Vec<f32>,
    /// `K - 1` and `N_r` of the demodulation phase `pi (K - 1) c / N_r`.
    tones_m1: u64,
    range_size: u64,
    /// Demodulation phasors per map column, for `demod_start`.
    demod: Vec<Complex32>,
    demod_start: Option<usize>,
    occasions: usize,
    map_cols: usize,
    doppler_size: usize,
    fft: Arc<dyn Fft<f32>>,
    fft_scratch: Vec<Complex32>,
    /// The demodulated profiles of one port, `occasions x map_cols`.
    y: Vec<Complex32>,
    /// One shifted row and its derivative.
    row: Vec<Complex32>,
    drow: Vec<Complex32>,
    /// Doppler inputs of the base and derivative terms, `map_cols x N_d`.
    base: Vec<Complex32>,
    deriv: Vec<Complex32>,
    /// Port-summed power per hypothesis, each `map_cols x N_d` column-major.
    power: Vec<Vec<f32>>,
}

/// Lagrange weights at fraction `t` in `[0, 1)` for taps `-1, 0, 1, 2`.
fn lagrange4(t: f64) -> [f32; 4] {
    [
        (-t * (t - 1.0) * (t - 2.0) / 6.0) as f32,
        ((t + 1.0) * (t - 1.0) * (t - 2.0) / 2.0) as f32,
        (-(t + 1.0) * t * (t - 2.0) / 2.0) as f32,
        ((t + 1.0) * t * (t - 1.0) / 6.0) as f32,
    ]
}

/// The fold hypotheses in the order they are tried: `0, -1, 1, ..., -M, M`.
pub(crate) fn fold_order(folds: usize) -> Vec<i64> {
    let mut v = vec![0i64];
    for k in 1..=folds as i64 {
        v.push(-k);
        v.push(k);
    }
    v
}

/// What the compensation is planned from.
pub(crate) struct WalkPlan<'a> {
    pub folds: usize,
    pub occasions: usize,
    pub tones: usize,
    pub range_size: usize,
    pub map_cols: usize,
    pub doppler_size: usize,
    /// Walk per occasion of one fold, bins (`lambda / range_bin_m`).
    pub fold_bins_per_occasion: f64,
    /// Range-rate bin times `T / range_bin_m`: `b_d = -signed_bin(d)` times this.
    pub row_bins_per_occasion: f64,
    pub window: &'a [f32],
    pub fft: Arc<dyn Fft<f32>>,
}

impl RangeWalk {
    pub(crate) fn new(p: WalkPlan<'_>) -> RangeWalk {
        let occ = p.occasions;
        let centre = 0.5 * (occ as f64 - 1.0);
        let hyps = fold_order(p.folds)
            .into_iter()
            .map(|m| {
                let shift = (0..occ)
                    .map(|n| {
                        let s = m as f64 * p.fold_bins_per_occasion * (n as f64 - centre);
                        let i = s.floor();
                        (i as i64, lagrange4(s - i))
                    })
                    .collect();
                Hypothesis {
                    shift,
                    identity: m == 0,
                }
            })
            .collect::<Vec<_>>();
        let zero = Complex32::new(0.0, 0.0);
        let nd = p.doppler_size;
        let cells = p.map_cols * nd;
        RangeWalk {
            window: p.window.to_vec(),
            window_u: p
                .window
                .iter()
                .enumerate()
                .map(|(n, &w)| w * (n as f64 - centre) as f32)
                .collect(),
            b: (0..nd)
                .map(|d| (-(signed_bin(d, nd) as f64) * p.row_bins_per_occasion) as f32)
                .collect(),
            tones_m1: (p.tones as u64).saturating_sub(1),
            range_size: p.range_size as u64,
            demod: vec![zero; p.map_cols],
            demod_start: None,
            occasions: occ,
            map_cols: p.map_cols,
            doppler_size: nd,
            fft_scratch: vec![zero; p.fft.get_inplace_scratch_len()],
            fft: p.fft,
            y: vec![zero; occ * p.map_cols],
            row: vec![zero; p.map_cols],
            drow: vec![zero; p.map_cols],
            base: vec![zero; cells],
            deriv: vec![zero; cells],
            power: (0..hyps.len()).map(|_| vec![0.0; cells]).collect(),
            hyps,
        }
    }

    /// Number of fold hypotheses tried per cell.
    pub(crate) fn hypotheses(&self) -> usize {
        self.hyps.len()
    }

    /// Zero the per-hypothesis power sums (a new CPI, or the gate moved).
    pub(crate) fn reset(&mut self) {
        for p in &mut self.power {
            p.fill(0.0);
        }
    }

    fn prepare_demod(&mut self, start: usize) {
        if self.demod_start == Some(start) {
            return;
        }
        // Phase -pi (K - 1) c / N_r, reduced mod 2 N_r in integers.
        let two_n = 2 * self.range_size;
        for (j, z) in self.demod.iter_mut().enumerate() {
            let c = (start as u64 + j as u64) % two_n;
            let r = (self.tones_m1 * c) % two_n;
            let ph = -std::f64::consts::PI * r as f64 / self.range_size as f64;
            *z = Complex32::new(ph.cos() as f32, ph.sin() as f32);
        }
        self.demod_start = Some(start);
    }

    /// One port: `range_out` is its `occasions x map_cols` range profiles
    /// with column 0 at FFT bin `start`; adds its share to every
    /// hypothesis's power and writes the fold-0 hypothesis's Doppler values
    /// to `dop` (`map_cols x N_d`, column-major as the plain map's).
    pub(crate) fn port(&mut self, range_out: &[Complex32], start: usize, dop: &mut [Complex32]) {
        self.prepare_demod(start);
        let (m, nd, occ) = (self.map_cols, self.doppler_size, self.occasions);
        for n in 0..occ {
            let (src, dst) = (
                &range_out[n * m..(n + 1) * m],
                &mut self.y[n * m..(n + 1) * m],
            );
            for ((d, &x), &e) in dst.iter_mut().zip(src).zip(&self.demod) {
                *d = x * e;
            }
        }
        let zero = Complex32::new(0.0, 0.0);
        for h in 0..self.hyps.len() {
            for n in 0..occ {
                let y = &self.y[n * m..(n + 1) * m];
                let hyp = &self.hyps[h];
                if hyp.identity {
                    self.row.copy_from_slice(y);
                } else {
                    shift_row(y, hyp.shift[n], &mut self.row);
                }
                derivative(&self.row, &mut self.drow);
                let (w, wu) = (self.window[n], self.window_u[n]);
                for c in 0..m {
                    self.base[c * nd + n] = self.row[c] * w;
                    self.deriv[c * nd + n] = self.drow[c] * wu;
                }
            }
            for c in 0..m {
                self.base[c * nd + occ..(c + 1) * nd].fill(zero);
                self.deriv[c * nd + occ..(c + 1) * nd].fill(zero);
            }
            self.fft
                .process_with_scratch(&mut self.base, &mut self.fft_scratch);
            self.fft
                .process_with_scratch(&mut self.deriv, &mut self.fft_scratch);
            let power = &mut self.power[h];
            for c in 0..m {
                let (bz, dz) = (
                    &mut self.base[c * nd..(c + 1) * nd],
                    &self.deriv[c * nd..(c + 1) * nd],
                );
                let acc = &mut power[c * nd..(c + 1) * nd];
                for d in 0..nd {
                    let z = bz[d] + dz[d] * self.b[d];
                    bz[d] = z;
                    acc[d] += z.norm_sqr();
                }
            }
            if h == 0 {
                dop.copy_from_slice(&self.base);
            }
        }
    }

    /// `acc[i] = max_h power_h[i]`, the focused map (column-major).
    pub(crate) fn finish(&self, acc: &mut [f32]) {
        acc.copy_from_slice(&self.power[0]);
        for p in &self.power[1..] {
            for (a, &v) in acc.iter_mut().zip(p) {
                if v > *a {
                    *a = v;
                }
            }
        }
    }
}

/// `out[c] = sum_j L_j y[c + i + j]`, `j = -1..=2`, zero outside the row.
fn shift_row(y: &[Complex32], (i, w): (i64, [f32; 4]), out: &mut [Complex32]) {
    let m = y.len() as i64;
    for (c, o) in out.iter_mut().enumerate() {
        let base = c as i64 + i - 1;
        let mut z = Complex32::new(0.0, 0.0);
        if base >= 0 && base + 3 < m {
            let s = &y[base as usize..base as usize + 4];
            z = s[0] * w[0] + s[1] * w[1] + s[2] * w[2] + s[3] * w[3];
        } else {
            for (j, &wj) in w.iter().enumerate() {
                let k = base + j as i64;
                if (0..m).contains(&k) {
                    z += y[k as usize] * wj;
                }
            }
        }
        *o = z;
    }
}

/// 5-point central difference per column, zero within 2 of the ends.
fn derivative(y: &[Complex32], out: &mut [Complex32]) {
    let m = y.len();
    let zero = Complex32::new(0.0, 0.0);
    if m < 5 {
        out.fill(zero);
        return;
    }
    out[..2].fill(zero);
    out[m - 2..].fill(zero);
    for c in 2..m - 2 {
        out[c] = ((y[c + 1] - y[c - 1]) * 8.0 - (y[c + 2] - y[c - 2])) * (1.0 / 12.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lagrange_weights_interpolate_a_cubic_exactly() {
        let f = |x: f64| 0.3 * x * x * x - x * x + 2.0 * x - 1.0;
        for t in [0.0, 0.25, 0.5, 0.9] {
            let w = lagrange4(t);
            let got: f64 = (0..4).map(|j| w[j] as f64 * f(j as f64 - 1.0)).sum();
            assert!((got - f(t)).abs() < 1e-5, "t {t}: {got} vs {}", f(t));
        }
        assert_eq!(lagrange4(0.0), [0.0, 1.0, 0.0, 0.0]);
    }

    #[test]
    fn fold_order_starts_at_the_reported_fold() {
        assert_eq!(fold_order(0), vec![0]);
        assert_eq!(fold_order(2), vec![0, -1, 1, -2, 2]);
    }

    #[test]
    fn derivative_of_a_band_limited_tone_is_within_a_fraction_of_a_percent() {
        let w = 0.45f64;
        let y: Vec<Complex32> = (0..32)
            .map(|c| {
                let p = w * c as f64;
                Complex32::new(p.cos() as f32, p.sin() as f32)
            })
            .collect();
        let mut d = vec![Complex32::new(0.0, 0.0); 32];
        derivative(&y, &mut d);
        for c in 2..30 {
            let want = Complex32::new(0.0, w as f32) * y[c];
            assert!((d[c] - want).norm() < 2e-3 * w as f32, "{c}");
        }
    }
}

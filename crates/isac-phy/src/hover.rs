//! The hover detector (`detector.hover`, off by default): a target whose body
//! sits in the zero-Doppler notch, found from the energy its rotors spread
//! over the Doppler bins outside the notch.
//!
//! Per map column (range bin) `c` the statistic is the port- and
//! Doppler-summed power outside the notch,
//!
//! ```text
//! S_c = sum_{d outside the notch} sum_p |X_p(d, c)|^2
//! ```
//!
//! Under white noise of per-cell variance `s^2` each port's Doppler profile
//! is a Hermitian form `x^H A x` of the occasions' i.i.d. complex Gaussian
//! samples, `A = W F_D^H F_D W` (`W` the Doppler window, `F_D` the DFT rows
//! kept). Its eigenvalues `l_i` give `E S = P s^2 sum l` and
//! `var S = P s^4 sum l^2`, `sum l = |D| sum_n w_n^2` and
//! `sum l^2 = sum_{d, d'} |sum_n w_n^2 exp(j 2 pi (d - d') n / N)|^2`, so `S`
//! is Gamma of shape `K = P (sum l)^2 / sum l^2` (two-moment match; exact when
//! the bins are independent, `K = P |D|` for a rectangular window and
//! `N = occasions`).
//!
//! The noise level comes from a cell-averaging CFAR over range: the mean `Y`
//! of `S` over `detector.cfar_train_range` cells each side outside
//! `detector.cfar_guard_range` guard cells. The range bins are correlated (a
//! zero-padded range transform): with `rho(k) = |sum_t v_t^2 exp(j 2 pi t k / N_r)|^2
//! / (sum_t v_t^2)^2` (`v` the range window) `var Y = var S sum_{i,j} rho(i - j) / M^2`
//! over the `M` training cells, so `Y` is matched to a Gamma of shape
//! `K M_e`, `M_e = M^2 / sum_{i,j} rho(i - j)` effective cells. With the cell
//! under test independent of its training cells (the guard spans the range
//! response's main lobe), `G = M_e Y` (in units of the noise scale) is
//! `Gamma(K M_e)`, `G / (S + G)` is `Beta(K M_e, K)` and
//!
//! ```text
//! P(S > alpha Y) = I_{1 / (1 + alpha / M_e)}(K M_e, K)
//! ```
//!
//! (regularized incomplete beta), solved for `alpha` at the nominal
//! `detector.pfa` per range cell. A crossing is reported when it is the
//! largest crossing within the guard either side and either no ordinary
//! detection of the CPI lies within the guard in range, or three or more
//! lie within half a range cell and 10 degrees of its angles (a comb of
//! aliased blade flashes: their rates are aliases, not the body's, and the
//! hover report replaces them). One or two ordinary detections there are a
//! moving echo, already reported with its range rate.
//!
//! The detection carries `hover = true`, range rate 0 (the body is only known
//! to be inside the notch: uniform over `+- notch_halfwidth_mps` has standard
//! deviation `notch / sqrt(3)`, below the detector's reported range-rate
//! sigma, so a tracker that reads the rate with that sigma stays honest),
//! sub-bin range from a log-parabola on `S`, interferometric angles from the
//! neighbour products summed over every Doppler bin outside the notch, and as
//! `snr_db` the S/N one line holding the whole excess would have in the
//! ordinary detections' convention, `(S / Y - 1) |D| / 3` (`|D|` the kept bins).

use isac_types::special::{gamma_p, inc_beta, ln_gamma};
use isac_types::Detection;
use num_complex::{Complex32, Complex64};
use std::f64::consts::PI;

/// `((multiplier, Gamma shape K, effective training cells), (cells tested,
/// crossings))` of [`crate::PhyStage::hover_stats`].
pub type HoverStats = ((f64, f64, f64), (usize, usize));

/// Energy of one Hann-windowed line summed over the Doppler bins, in units
/// of its peak cell: `N_fft sum w^2 / (sum w)^2` = 128 x 24 / 32^2 = 3 for
/// 64 occasions on 128 bins (more when the line falls between bins).
const LINE_ENERGY: f64 = 3.0;

/// This many ordinary detections from the hover cell's source (range within
/// half a resolution cell, angles within [`COMB_DEG`]) are a comb of aliased
/// blade flashes, which one hover report replaces.
const COMB_LINES: usize = 3;

/// Angle agreement of a comb line with the hover cell, degrees.
const COMB_DEG: f64 = 10.0;

/// The hover detector's plan and working memory.
pub(crate) struct Hover {
    /// Threshold multiplier on the training mean.
    pub(crate) alpha: f64,
    /// Gamma shape of the cell statistic under noise.
    pub(crate) shape: f64,
    /// Effective independent training cells.
    pub(crate) effective_train: f64,
    guard: usize,
    train: usize,
    kept_bins: usize,
    stat: Vec<f64>,
    prefix: Vec<f64>,
    crossing: Vec<bool>,
    noise: Vec<f64>,
    /// Range cells tested in the last CPI.
    pub(crate) cells_tested: usize,
    /// Threshold crossings in the last CPI (before clustering and suppression).
    pub(crate) crossers: usize,
}

/// What [`Hover::detect`] reads of the stage.
pub(crate) struct HoverInput<'a> {
    pub power: &'a [f32],
    pub dop: &'a [Complex32],
    pub row_enabled: &'a [bool],
    pub map_cols: usize,
    pub doppler_size: usize,
    pub ports: usize,
    pub rows: usize,
    pub columns: usize,
    pub spacing_wavelengths: f64,
    pub cut: std::ops::Range<usize>,
    pub map_start: i64,
    pub direct_bin: f64,
    pub range_bin_m: f64,
    pub range_resolution_m: f64,
    pub range_size: usize,
}

/// Gamma shape `K` of one port's out-of-notch Doppler energy under white
/// noise, times `ports`.
pub fn noise_shape(doppler_window: &[f32], enabled: &[bool], ports: usize) -> f64 {
    let nd = enabled.len();
    let w2: Vec<f64> = doppler_window.iter().map(|&w| (w as f64).powi(2)).collect();
    let kept: Vec<usize> = (0..nd).filter(|&d| enabled[d]).collect();
    // K(delta) = sum_n w_n^2 exp(j 2 pi delta n / N), for delta in 0..nd.
    let kern: Vec<f64> = (0..nd)
        .map(|delta| {
            let mut s = Complex64::new(0.0, 0.0);
            for (n, &w) in w2.iter().enumerate() {
                s += Complex64::from_polar(w, 2.0 * PI * (delta * n % nd) as f64 / nd as f64);
            }
            s.norm_sqr()
        })
        .collect();
    let tr = kept.len() as f64 * w2.iter().sum::<f64>();
    let mut tr2 = 0.0;
    for &a in &kept {
        for &b in &kept {
            tr2 += kern[(a + nd - b) % nd];
        }
    }
    if tr2 > 0.0 {
        ports as f64 * tr * tr / tr2
    } else {
        0.0
    }
}

/// Effective independent cells among `train` consecutive-per-side training
/// cells (two blocks of `train` cells, `2 guard + 1` apart) of a range map
/// with window `range_window` over the tones and an `nr`-point transform.
pub fn effective_training_cells(
    range_window: &[f32],
    nr: usize,
    guard: usize,
    train: usize,
) -> f64 {
    let v2: Vec<f64> = range_window.iter().map(|&w| (w as f64).powi(2)).collect();
    let norm = v2.iter().sum::<f64>().powi(2);
    let span = 2 * (guard + train) + 1;
    let rho: Vec<f64> = (0..span)
        .map(|k| {
            let mut s = Complex64::new(0.0, 0.0);
            for (t, &w) in v2.iter().enumerate() {
                s += Complex64::from_polar(w, 2.0 * PI * ((t * k) % nr) as f64 / nr as f64);
            }
            s.norm_sqr() / norm
        })
        .collect();
    let cells: Vec<usize> = (0..train).chain(train + 2 * guard + 1..span).collect();
    let mut sum = 0.0;
    for &i in &cells {
        for &j in &cells {
            sum += rho[i.abs_diff(j)];
        }
    }
    let m = cells.len() as f64;
    m * m / sum
}

/// `P(S > alpha Y)` for the cell statistic of Gamma shape `k` and a
/// training mean of `m_e` effective cells (the module's Beta form).
pub fn false_alarm_probability(alpha: f64, k: f64, m_e: f64) -> f64 {
    inc_beta(k * m_e, k, 1.0 / (1.0 + alpha / m_e))
}

/// The multiplier `alpha` with [`false_alarm_probability`] equal to `pfa`.
pub fn multiplier(pfa: f64, k: f64, m_e: f64) -> f64 {
    solve_multiplier(pfa, |a| false_alarm_probability(a, k, m_e))
}

/// The `alpha >= 1` at which the decreasing `pfa_of(alpha)` equals `pfa`:
/// doubling to a bracket, then 64 halvings (enough to close any bracket
/// below 2^11 to adjacent floats, where it then stays).
fn solve_multiplier(pfa: f64, pfa_of: impl Fn(f64) -> f64) -> f64 {
    let (mut lo, mut hi) = (1.0, 2.0);
    while pfa_of(hi) > pfa {
        hi *= 2.0;
    }
    for _ in 0..64 {
        let mid = 0.5 * (lo + hi);
        if pfa_of(mid) > pfa {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Cumulants `(k1, k2, k3)` of one CPI's out-of-notch energy of a noise-only
/// range cell, summed over `ports`, in units of one occasion's noise power:
/// `k_r = ports (r - 1)! tr(A^r)` for the Hermitian form `A` of the module docs.
pub fn noise_cumulants(doppler_window: &[f32], enabled: &[bool], ports: usize) -> (f64, f64, f64) {
    let nd = enabled.len();
    let w2: Vec<f64> = doppler_window.iter().map(|&w| (w as f64).powi(2)).collect();
    let kept: Vec<usize> = (0..nd).filter(|&d| enabled[d]).collect();
    let kern: Vec<Complex64> = (0..nd)
        .map(|delta| {
            w2.iter()
                .enumerate()
                .map(|(n, &w)| {
                    Complex64::from_polar(w, 2.0 * PI * (delta * n % nd) as f64 / nd as f64)
                })
                .sum()
        })
        .collect();
    let k = |a: usize, b: usize| kern[(a + nd - b) % nd];
    let tr1 = kept.len() as f64 * kern[0].re;
    let (mut tr2, mut tr3) = (0.0, Complex64::new(0.0, 0.0));
    for &a in &kept {
        for &b in &kept {
            let kab = k(a, b);
            tr2 += kab.norm_sqr();
            let mut inner = Complex64::new(0.0, 0.0);
            for &c in &kept {
                inner += k(b, c) * k(c, a);
            }
            tr3 += kab * inner;
        }
    }
    let p = ports as f64;
    (p * tr1, p * tr2, 2.0 * p * tr3.re)
}

/// `P(S > alpha Y)` with the cell statistic `S` a shifted Gamma matched to
/// its three cumulants `(k1, k2, k3)` and the training mean `Y` a Gamma of
/// mean `k1` and variance `k2 / m_e`, by quadrature over `Y`.
pub fn false_alarm_probability_3(alpha: f64, cumulants: (f64, f64, f64), m_e: f64) -> f64 {
    let (k1, k2, k3) = cumulants;
    let skew = k3 / k2.powf(1.5);
    let shape = 4.0 / (skew * skew);
    let scale = (k2 / shape).sqrt();
    let shift = k1 - shape * scale;
    let (ya, yt) = (k1 * k1 * m_e / k2, k2 / (k1 * m_e));
    let sd = (k2 / m_e).sqrt();
    let (lo, hi) = ((k1 - 10.0 * sd).max(1e-9 * k1), k1 + 10.0 * sd);
    let n = 800;
    let h = (hi - lo) / n as f64;
    let ln_norm = ln_gamma(ya) + ya * yt.ln();
    let mut sum = 0.0;
    for i in 0..=n {
        let y = lo + h * i as f64;
        let pdf = ((ya - 1.0) * y.ln() - y / yt - ln_norm).exp();
        let x = (alpha * y - shift) / scale;
        let tail = if x <= 0.0 {
            1.0
        } else {
            1.0 - gamma_p(shape, x)
        };
        let wgt = if i == 0 || i == n {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        sum += wgt * pdf * tail;
    }
    sum * h / 3.0
}

/// The multiplier with [`false_alarm_probability_3`] equal to `pfa`.
pub fn multiplier_3(pfa: f64, cumulants: (f64, f64, f64), m_e: f64) -> f64 {
    solve_multiplier(pfa, |a| false_alarm_probability_3(a, cumulants, m_e))
}

impl Hover {
    /// Plan for the stage's windows, notch and CFAR range window.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        pfa: f64,
        doppler_window: &[f32],
        row_enabled: &[bool],
        ports: usize,
        range_window: &[f32],
        range_fft_size: usize,
        guard: usize,
        train: usize,
        map_cols: usize,
    ) -> Hover {
        let shape = noise_shape(doppler_window, row_enabled, ports);
        let effective_train = effective_training_cells(range_window, range_fft_size, guard, train);
        let cumulants = noise_cumulants(doppler_window, row_enabled, ports);
        Hover {
            alpha: multiplier_3(pfa, cumulants, effective_train),
            shape,
            effective_train,
            guard,
            train,
            kept_bins: row_enabled.iter().filter(|&&e| e).count(),
            stat: vec![0.0; map_cols],
            prefix: vec![0.0; map_cols + 1],
            crossing: vec![false; map_cols],
            noise: vec![0.0; map_cols],
            cells_tested: 0,
            crossers: 0,
        }
    }

    /// Test every gate column; append the hover detections to `out` (which
    /// holds the CPI's ordinary detections, used for the suppression).
    pub(crate) fn detect(&mut self, x: &HoverInput, out: &mut Vec<Detection>) {
        let m = x.map_cols;
        self.stat.fill(0.0);
        for (d, _) in x.row_enabled.iter().enumerate().filter(|(_, &e)| e) {
            for (s, &p) in self.stat.iter_mut().zip(&x.power[d * m..(d + 1) * m]) {
                *s += p as f64;
            }
        }
        self.prefix[0] = 0.0;
        for c in 0..m {
            self.prefix[c + 1] = self.prefix[c] + self.stat[c];
        }
        let (g, t) = (self.guard, self.train);
        let train_mean = |prefix: &[f64], c: usize| -> Option<f64> {
            let lo = c.checked_sub(g + t)?;
            let hi = c + g + t + 1;
            if hi > m {
                return None;
            }
            let left = prefix[c - g] - prefix[lo];
            let right = prefix[hi] - prefix[c + g + 1];
            Some((left + right) / (2 * t) as f64)
        };
        self.crossing.fill(false);
        self.cells_tested = 0;
        self.crossers = 0;
        let noise = &mut self.noise;
        noise.resize(m, 0.0);
        for c in x.cut.clone() {
            let Some(y) = train_mean(&self.prefix, c) else {
                continue;
            };
            self.cells_tested += 1;
            noise[c] = y;
            if y > 0.0 && self.stat[c] > self.alpha * y {
                self.crossing[c] = true;
                self.crossers += 1;
            }
        }
        let ordinary = out.len();
        for c in x.cut.clone() {
            if !self.crossing[c] {
                continue;
            }
            let lo = c.saturating_sub(g);
            let hi = (c + g + 1).min(m);
            // The largest crossing within the guard (ties: the nearest the direct path).
            let (sc, crossing) = (self.stat[c], &self.crossing);
            let peak = (lo..hi).all(|j| {
                j == c || !crossing[j] || self.stat[j] < sc || (self.stat[j] == sc && j > c)
            });
            if !peak {
                continue;
            }
            let (l, r) = (
                self.stat[c.saturating_sub(1)],
                self.stat[(c + 1).min(m - 1)],
            );
            let dr =
                isac_dsp::interp::log_parabolic_offset(l as f32, self.stat[c] as f32, r as f32);
            let abs_bin = x.map_start + c as i64;
            let excess_range_m = (abs_bin as f64 + dr - x.direct_bin) * x.range_bin_m;
            let y = self.noise[c];
            let (az, el) = self.angles(x, c);
            // The ordinary detections in the guard: none, or a comb of
            // COMB_LINES or more from this source (within half a range
            // cell and COMB_DEG of its angles), the aliased blade flashes.
            // One or two are a moving echo, already reported with its rate.
            let near = |d: &Detection| {
                (d.excess_range_m - excess_range_m).abs() <= g as f64 * x.range_bin_m
            };
            let same_source = |d: &Detection| {
                (d.excess_range_m - excess_range_m).abs() <= 0.5 * x.range_resolution_m
                    && (d.azimuth_deg - az.to_degrees()).abs() <= COMB_DEG
                    && (d.elevation_deg - el.to_degrees()).abs() <= COMB_DEG
            };
            let nearby = out[..ordinary]
                .iter()
                .filter(|d| !d.hover && near(d))
                .count();
            let comb = out[..ordinary]
                .iter()
                .filter(|d| !d.hover && same_source(d))
                .count();
            if nearby > 0 && comb < COMB_LINES {
                continue;
            }
            for d in out[..ordinary].iter_mut() {
                if same_source(d) {
                    d.hover = true;
                    d.doppler_bin = u32::MAX;
                }
            }

            out.push(Detection {
                excess_range_m,
                range_rate_mps: 0.0,
                azimuth_deg: az.to_degrees(),
                elevation_deg: el.to_degrees(),
                // The S/N one line holding the whole excess would have
                // (the ordinary detections' convention): excess over
                // LINE_ENERGY times the mean noise of one kept bin.
                snr_db: 10.0
                    * ((self.stat[c] / y - 1.0) * self.kept_bins as f64 / LINE_ENERGY)
                        .max(1e-3)
                        .log10(),
                power_db: 10.0 * self.stat[c].log10(),
                range_bin: abs_bin.rem_euclid(x.range_size as i64) as u32,
                doppler_bin: 0,
                resolution: None,
                hover: true,
                unfolded: None,
            });
        }
        // Drop the ordinary detections a hover report replaced (marked above).
        let mut i = 0;
        out.retain(|d| {
            i += 1;
            i > ordinary || !(d.hover && d.doppler_bin == u32::MAX)
        });
    }

    /// Interferometric cone angle and elevation of column `c` from the
    /// neighbour products summed over every Doppler bin outside the notch.
    fn angles(&self, x: &HoverInput, c: usize) -> (f64, f64) {
        let (m, nd, cols, rows) = (x.map_cols, x.doppler_size, x.columns, x.rows);
        let at = |p: usize, d: usize| {
            let z = x.dop[(p * m + c) * nd + d];
            Complex64::new(z.re as f64, z.im as f64)
        };
        let (mut az, mut el) = (Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0));
        for d in (0..nd).filter(|&d| x.row_enabled[d]) {
            for r in 0..rows {
                for k in 0..cols {
                    let p = r * cols + k;
                    if k + 1 < cols {
                        az += at(p + 1, d) * at(p, d).conj();
                    }
                    if r + 1 < rows {
                        el += at(p + cols, d) * at(p, d).conj();
                    }
                }
            }
        }
        let step = |s: Complex64| {
            (s.arg() / (2.0 * PI * x.spacing_wavelengths))
                .clamp(-1.0, 1.0)
                .asin()
        };
        debug_assert_eq!(x.ports, rows * cols);
        (step(az), step(el))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn independent_bins_give_the_bin_count_and_the_f_test() {
        // Rectangular window, N = occasions: the kept bins are independent.
        let n = 16;
        let w = vec![1.0f32; n];
        let enabled: Vec<bool> = (0..n).map(|d| d % 4 != 0).collect();
        let k = noise_shape(&w, &enabled, 3);
        assert!((k - 3.0 * 12.0).abs() < 1e-9, "{k}");
        // One effective cell and shape 1: S / Y is F(2, 2), P = 1 / (1 + alpha).
        let p = false_alarm_probability(9.0, 1.0, 1.0);
        assert!((p - 0.1).abs() < 1e-12, "{p}");
        let a = multiplier(1e-4, 1.0, 1.0);
        assert!((a - 9999.0).abs() < 1e-6 * 9999.0, "{a}");
        // Independent bins: the cumulants of Gamma(36): 36, 36, 72 (unit scale
        // here is N = 16 per bin), and the shifted Gamma is the Gamma itself.
        let (k1, k2, k3) = noise_cumulants(&w, &enabled, 3);
        assert!((k1 / 16.0 - 36.0).abs() < 1e-9 && (k2 / 256.0 - 36.0).abs() < 1e-9);
        assert!((k3 / 4096.0 - 72.0).abs() < 1e-6, "{k3}");
        let (k, m_e) = (36.0, 4.0);
        for alpha in [1.2, 1.5] {
            let two = false_alarm_probability(alpha, k, m_e);
            let three = false_alarm_probability_3(alpha, (k, k, 2.0 * k), m_e);
            assert!(
                (three / two - 1.0).abs() < 1e-3,
                "{alpha}: {two} vs {three}"
            );
        }
    }

    #[test]
    fn a_rectangular_range_window_on_the_natural_grid_has_independent_cells() {
        let w = vec![1.0f32; 64];
        let m_e = effective_training_cells(&w, 64, 3, 5);
        assert!((m_e - 10.0).abs() < 1e-9, "{m_e}");
        // Zero padded 4x: neighbours correlate, fewer effective cells.
        let m4 = effective_training_cells(&w, 256, 3, 5);
        assert!(m4 < 6.0 && m4 > 2.0, "{m4}");
    }
}

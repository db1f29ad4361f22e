//! Several plane waves in one snapshot of a planar array: a deterministic
//! maximum-likelihood fit by alternating projection, with the model order
//! (1, 2 or 3 sources) chosen by a residual test against the noise level.
//!
//! Port `p = row * columns + column` of a `rows x columns` array with element
//! spacing `s` wavelengths sees a plane wave of direction cosines `(u, v)`
//! (`u = sin az` along the columns, `v = sin el` along the rows) as
//!
//! ```text
//! a_p(u, v) = exp(+j 2 pi s ((column - (C-1)/2) u + (row - (R-1)/2) v))
//! ```
//!
//! (the phase centre in the middle, `|a_p| = 1`). For `K` sources with
//! steering matrix `A = [a(u_1, v_1) .. a(u_K, v_K)]` the snapshot is
//! `x = A s + n` and the ML fit minimises the residual energy
//! `r_K = ||x - A s||^2 = ||P_A^perp x||^2` over the directions (the
//! amplitudes are the least-squares `s = (A^H A)^-1 A^H x`).
//!
//! Alternating projection: source `k` is placed at the maximum of
//! `|b^H y|^2 / ||b||^2`, `b = P_B^perp a(u, v)`, `y = P_B^perp x`, with `B`
//! the other sources' steering vectors, first on a grid over the visible disc
//! `u^2 + v^2 <= 1` (four points per Rayleigh width `1 / (N s)` of each
//! direction), then by a shrinking pattern search. A new source is started
//! by the same step against all current ones (orthogonal matching pursuit)
//! and every source is re-placed in turn, three sweeps.
//!
//! Order selection: with `sigma^2` the per-port noise power, the order grows
//! from `K` to `K + 1` only if (a) `r_K / sigma^2` exceeds the `1 - p` point
//! of `Gamma(ports - K, 1)` (the residual is not noise), (b) `r_K` exceeds
//! `mismatch * ||x||^2` (it is not the array model's own error on a strong
//! echo), and (c) every source of the `K + 1` fit carries at least
//! `min_source_power` (each would cross the detection threshold on its own)
//! and the added source explains `r_K - r_{K+1}` beyond the `1 - p` point of
//! `Gamma(3, 1)` times `sigma^2` (its amplitude and two angles are not fitting
//! noise). After the alternating sweeps a joint pattern search moves every
//! direction on the residual (close sources are coupled).
//! At low S/N (a) fails and the fit stays at one source.
//!
//! Cost per snapshot: about `3 * orders * sweeps * grid * ports * K` complex
//! multiply-adds (a few tens of thousands for the 2 x 4 array).

use crate::gamma::gamma_q;
use num_complex::{Complex32, Complex64};
use std::f64::consts::PI;

/// Largest model order fitted.
pub const MAX_SOURCES: usize = 3;
/// Alternating-projection sweeps after each order's initial placement.
const SWEEPS: usize = 4;
/// Pattern-search halvings after a grid search.
const REFINE_STEPS: usize = 10;

/// One plane wave of a fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Source {
    /// Direction cosine along the columns (`sin` azimuth).
    pub u: f64,
    /// Direction cosine along the rows (`sin` elevation).
    pub v: f64,
    /// Least-squares complex amplitude (per port).
    pub amplitude: Complex64,
}

/// The selected fit of one snapshot.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// The sources, strongest first.
    pub sources: Vec<Source>,
    /// Residual energy `||x - A s||^2` of the selected order.
    pub residual: f64,
    /// Snapshot energy `||x||^2`.
    pub energy: f64,
}

/// What the order test compares against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrderTest {
    /// Per-port noise power `sigma^2`.
    pub noise_per_port: f64,
    /// Smallest power `ports * |s_k|^2` an added source may carry.
    pub min_source_power: f64,
}

/// The steering grid and working memory of fits on one array.
pub struct ArrayFitter {
    rows: usize,
    columns: usize,
    spacing: f64,
    /// Grid directions `(u, v)` inside the visible disc.
    grid: Vec<(f64, f64)>,
    /// Steering vectors of the grid, `grid.len() x ports`.
    grid_vectors: Vec<Complex64>,
    grid_step: (f64, f64),
    /// Residual thresholds `r_K / sigma^2`, index `K - 1`.
    noise_quantile: [f64; MAX_SOURCES],
    /// Residual reduction `(r_K - r_{K+1}) / sigma^2` an added source must explain.
    step_quantile: f64,
    mismatch: f64,
}

/// `a(u, v)` of a `rows x columns` array into `out`.
pub fn steering(rows: usize, columns: usize, spacing: f64, u: f64, v: f64, out: &mut [Complex64]) {
    assert_eq!(out.len(), rows * columns, "steering: output length");
    let (cr, cc) = ((rows as f64 - 1.0) / 2.0, (columns as f64 - 1.0) / 2.0);
    for r in 0..rows {
        for c in 0..columns {
            let ph = 2.0 * PI * spacing * ((c as f64 - cc) * u + (r as f64 - cr) * v);
            out[r * columns + c] = Complex64::from_polar(1.0, ph);
        }
    }
}

fn dot(a: &[Complex64], b: &[Complex64]) -> Complex64 {
    // a^H b
    a.iter().zip(b).map(|(x, y)| x.conj() * y).sum()
}

fn norm_sqr(a: &[Complex64]) -> f64 {
    a.iter().map(|z| z.norm_sqr()).sum()
}

/// Orthonormal basis of a few steering vectors (modified Gram-Schmidt).
struct Basis {
    q: Vec<Vec<Complex64>>,
}

impl Basis {
    fn of(vectors: &[&[Complex64]]) -> Basis {
        let mut q: Vec<Vec<Complex64>> = Vec::with_capacity(vectors.len());
        for v in vectors {
            let mut w = v.to_vec();
            for b in &q {
                let c = dot(b, &w);
                for (x, y) in w.iter_mut().zip(b) {
                    *x -= c * y;
                }
            }
            let n = norm_sqr(&w).sqrt();
            if n > 1e-9 {
                w.iter_mut().for_each(|x| *x /= n);
                q.push(w);
            }
        }
        Basis { q }
    }

    /// `P^perp x` in place.
    fn project_out(&self, x: &mut [Complex64]) {
        for b in &self.q {
            let c = dot(b, x);
            for (z, y) in x.iter_mut().zip(b) {
                *z -= c * y;
            }
        }
    }

    /// `|b^H y|^2 / ||b||^2` with `b = P^perp a`, `y` already projected.
    fn score(&self, a: &[Complex64], y: &[Complex64]) -> f64 {
        let mut num = dot(a, y);
        let mut den = norm_sqr(a);
        // y is orthogonal to the basis, so a^H y = (P^perp a)^H y.
        for b in &self.q {
            den -= dot(b, a).norm_sqr();
        }
        if den <= 1e-9 * norm_sqr(a) {
            return 0.0;
        }
        num = num.conj();
        num.norm_sqr() / den
    }
}

/// Least-squares amplitudes of `x` on the columns `a` (Gaussian elimination
/// with partial pivoting on the `K x K` normal equations).
fn amplitudes(a: &[Vec<Complex64>], x: &[Complex64]) -> Vec<Complex64> {
    let k = a.len();
    let mut m = vec![vec![Complex64::new(0.0, 0.0); k + 1]; k];
    for i in 0..k {
        for j in 0..k {
            m[i][j] = dot(&a[i], &a[j]);
        }
        m[i][k] = dot(&a[i], x);
    }
    for col in 0..k {
        let piv = (col..k)
            .max_by(|&p, &q| m[p][col].norm().total_cmp(&m[q][col].norm()))
            .unwrap_or(col);
        m.swap(col, piv);
        let d = m[col][col];
        if d.norm() < 1e-12 {
            continue;
        }
        let pivot_row = m[col].clone();
        for (row, line) in m.iter_mut().enumerate() {
            if row != col {
                let f = line[col] / d;
                for (x, &t) in line[col..].iter_mut().zip(&pivot_row[col..]) {
                    *x -= f * t;
                }
            }
        }
    }
    (0..k)
        .map(|i| {
            if m[i][i].norm() < 1e-12 {
                Complex64::new(0.0, 0.0)
            } else {
                m[i][k] / m[i][i]
            }
        })
        .collect()
}

impl ArrayFitter {
    /// Plan fits on a `rows x columns` array of spacing `spacing` wavelengths.
    /// `tail` is the order test's false-split probability per step (e.g. 1e-3)
    /// and `mismatch` the array model's relative error floor (e.g. 3e-3).
    ///
    /// # Panics
    /// If the array is empty, or `tail` is not in (0, 1).
    pub fn new(rows: usize, columns: usize, spacing: f64, tail: f64, mismatch: f64) -> Self {
        assert!(rows * columns > 0, "ArrayFitter: empty array");
        assert!(tail > 0.0 && tail < 1.0, "ArrayFitter: tail {tail}");
        let ports = rows * columns;
        // Four points per Rayleigh width 1 / (N s) of direction cosine.
        let points = |n: usize| -> usize {
            if n < 2 {
                1
            } else {
                ((2.0 * 4.0 * n as f64 * spacing).ceil() as usize).max(8)
            }
        };
        let (nu, nv) = (points(columns), points(rows));
        let axis = |n: usize| -> Vec<f64> {
            if n == 1 {
                vec![0.0]
            } else {
                (0..n)
                    .map(|i| -1.0 + 2.0 * i as f64 / (n - 1) as f64)
                    .collect()
            }
        };
        let (au, av) = (axis(nu), axis(nv));
        let mut grid = Vec::new();
        for &v in &av {
            for &u in &au {
                if u * u + v * v <= 1.0 + 1e-12 {
                    grid.push((u, v));
                }
            }
        }
        let mut grid_vectors = vec![Complex64::new(0.0, 0.0); grid.len() * ports];
        for (g, &(u, v)) in grid.iter().enumerate() {
            steering(
                rows,
                columns,
                spacing,
                u,
                v,
                &mut grid_vectors[g * ports..(g + 1) * ports],
            );
        }
        let step = |n: usize| if n > 1 { 2.0 / (n - 1) as f64 } else { 0.0 };
        let mut noise_quantile = [0.0; MAX_SOURCES];
        for (k, q) in noise_quantile.iter_mut().enumerate() {
            let dof = ports.saturating_sub(k + 1).max(1) as u32;
            *q = gamma_quantile_upper(dof, tail);
        }
        ArrayFitter {
            rows,
            columns,
            spacing,
            grid,
            grid_vectors,
            grid_step: (step(nu), step(nv)),
            noise_quantile,
            step_quantile: gamma_quantile_upper(3, tail),
            mismatch,
        }
    }

    /// Ports of the array.
    pub fn ports(&self) -> usize {
        self.rows * self.columns
    }

    /// Grid directions searched per placement.
    pub fn grid_len(&self) -> usize {
        self.grid.len()
    }

    fn steer(&self, u: f64, v: f64) -> Vec<Complex64> {
        let mut a = vec![Complex64::new(0.0, 0.0); self.ports()];
        steering(self.rows, self.columns, self.spacing, u, v, &mut a);
        a
    }

    /// Place one source against the fixed `others`: grid, then pattern search.
    fn place(&self, x: &[Complex64], others: &[(f64, f64)]) -> (f64, f64) {
        let ports = self.ports();
        let vecs: Vec<Vec<Complex64>> = others.iter().map(|&(u, v)| self.steer(u, v)).collect();
        let refs: Vec<&[Complex64]> = vecs.iter().map(|v| v.as_slice()).collect();
        let basis = Basis::of(&refs);
        let mut y = x.to_vec();
        basis.project_out(&mut y);
        let (mut best, mut best_s) = ((0.0, 0.0), f64::NEG_INFINITY);
        for (g, &dir) in self.grid.iter().enumerate() {
            let s = basis.score(&self.grid_vectors[g * ports..(g + 1) * ports], &y);
            if s > best_s {
                best_s = s;
                best = dir;
            }
        }
        let (mut su, mut sv) = (self.grid_step.0 / 2.0, self.grid_step.1 / 2.0);
        for _ in 0..REFINE_STEPS {
            let mut moved = true;
            while moved {
                moved = false;
                for (du, dv) in [(su, 0.0), (-su, 0.0), (0.0, sv), (0.0, -sv)] {
                    if du == 0.0 && dv == 0.0 {
                        continue;
                    }
                    let (u, v) = (best.0 + du, best.1 + dv);
                    if u * u + v * v > 1.0 {
                        continue;
                    }
                    let s = basis.score(&self.steer(u, v), &y);
                    if s > best_s {
                        best_s = s;
                        best = (u, v);
                        moved = true;
                    }
                }
            }
            su /= 2.0;
            sv /= 2.0;
        }
        best
    }

    /// Residual energy of `x` after the least-squares fit on `dirs`.
    fn residual_of(&self, x: &[Complex64], dirs: &[(f64, f64)]) -> f64 {
        let vecs: Vec<Vec<Complex64>> = dirs.iter().map(|&(u, v)| self.steer(u, v)).collect();
        let refs: Vec<&[Complex64]> = vecs.iter().map(|v| v.as_slice()).collect();
        let mut y = x.to_vec();
        Basis::of(&refs).project_out(&mut y);
        norm_sqr(&y)
    }

    /// Joint pattern search of every direction on the residual (close
    /// sources are coupled, which one-at-a-time placement resolves slowly).
    fn refine_jointly(&self, x: &[Complex64], dirs: &mut [(f64, f64)]) {
        let mut best = self.residual_of(x, dirs);
        let (mut su, mut sv) = (self.grid_step.0 / 4.0, self.grid_step.1 / 4.0);
        for _ in 0..REFINE_STEPS {
            let mut moved = true;
            let mut rounds = 0;
            while moved && rounds < 50 {
                moved = false;
                rounds += 1;
                for i in 0..dirs.len() {
                    for (du, dv) in [(su, 0.0), (-su, 0.0), (0.0, sv), (0.0, -sv)] {
                        if du == 0.0 && dv == 0.0 {
                            continue;
                        }
                        let old = dirs[i];
                        let (u, v) = (old.0 + du, old.1 + dv);
                        if u * u + v * v > 1.0 {
                            continue;
                        }
                        dirs[i] = (u, v);
                        let r = self.residual_of(x, dirs);
                        if r < best {
                            best = r;
                            moved = true;
                        } else {
                            dirs[i] = old;
                        }
                    }
                }
            }
            su /= 2.0;
            sv /= 2.0;
        }
    }

    /// Fit exactly `k` sources (OMP start from `start`, then alternating
    /// projection); returns directions, amplitudes and the residual.
    fn fit_order(&self, x: &[Complex64], start: &[(f64, f64)], k: usize) -> (Vec<Source>, f64) {
        let mut dirs: Vec<(f64, f64)> = start.to_vec();
        while dirs.len() < k {
            let d = self.place(x, &dirs);
            dirs.push(d);
        }
        if k > 1 {
            for _ in 0..SWEEPS {
                for i in 0..k {
                    let others: Vec<(f64, f64)> = dirs
                        .iter()
                        .enumerate()
                        .filter(|&(j, _)| j != i)
                        .map(|(_, &d)| d)
                        .collect();
                    dirs[i] = self.place(x, &others);
                }
            }
        }
        if k > 1 {
            self.refine_jointly(x, &mut dirs);
        }
        let a: Vec<Vec<Complex64>> = dirs.iter().map(|&(u, v)| self.steer(u, v)).collect();
        let s = amplitudes(&a, x);
        let mut r = x.to_vec();
        for (col, &amp) in a.iter().zip(&s) {
            for (z, y) in r.iter_mut().zip(col) {
                *z -= amp * y;
            }
        }
        let mut sources: Vec<Source> = dirs
            .iter()
            .zip(&s)
            .map(|(&(u, v), &amplitude)| Source { u, v, amplitude })
            .collect();
        sources.sort_by(|p, q| q.amplitude.norm_sqr().total_cmp(&p.amplitude.norm_sqr()));
        (sources, norm_sqr(&r))
    }

    /// Least-squares amplitudes of snapshot `x` on the fixed directions `dirs`.
    ///
    /// # Panics
    /// If `x.len()` is not the array's port count.
    pub fn amplitudes(&self, dirs: &[(f64, f64)], x: &[Complex32]) -> Vec<Complex64> {
        assert_eq!(
            x.len(),
            self.ports(),
            "ArrayFitter::amplitudes: snapshot length"
        );
        let x: Vec<Complex64> = x
            .iter()
            .map(|z| Complex64::new(z.re as f64, z.im as f64))
            .collect();
        let a: Vec<Vec<Complex64>> = dirs.iter().map(|&(u, v)| self.steer(u, v)).collect();
        amplitudes(&a, &x)
    }

    /// The steering vector `a(u, v)` of this array.
    pub fn steering_vector(&self, u: f64, v: f64) -> Vec<Complex64> {
        self.steer(u, v)
    }

    /// Fit one snapshot (`ports` values) with the order test `test`
    /// (module doc); at most `max_sources` (1 ..= [`MAX_SOURCES`]) sources.
    ///
    /// # Panics
    /// If `x.len()` is not the array's port count.
    pub fn fit(&self, x: &[Complex32], test: OrderTest, max_sources: usize) -> Fit {
        assert_eq!(x.len(), self.ports(), "ArrayFitter::fit: snapshot length");
        let x: Vec<Complex64> = x
            .iter()
            .map(|z| Complex64::new(z.re as f64, z.im as f64))
            .collect();
        let energy = norm_sqr(&x);
        let ports = self.ports() as f64;
        let max_k = max_sources.clamp(1, MAX_SOURCES).min(self.ports());
        let (mut best, mut best_r) = self.fit_order(&x, &[], 1);
        for k in 1..max_k {
            let noise_like = best_r <= self.noise_quantile[k - 1] * test.noise_per_port;
            let model_like = best_r <= self.mismatch * energy;
            if noise_like || model_like {
                break;
            }
            let start: Vec<(f64, f64)> = best.iter().map(|s| (s.u, s.v)).collect();
            let (next, next_r) = self.fit_order(&x, &start, k + 1);
            let weakest = next
                .iter()
                .map(|s| ports * s.amplitude.norm_sqr())
                .fold(f64::INFINITY, f64::min);
            let explained = best_r - next_r;
            if weakest < test.min_source_power
                || explained < self.step_quantile * test.noise_per_port
            {
                break;
            }
            best = next;
            best_r = next_r;
        }
        Fit {
            sources: best,
            residual: best_r,
            energy,
        }
    }
}

/// `x` with `Q(shape, x) = tail` (bisection on the upper regularized gamma).
fn gamma_quantile_upper(shape: u32, tail: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, shape as f64 + 10.0);
    while gamma_q(shape, hi) > tail {
        hi *= 2.0;
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if gamma_q(shape, mid) > tail {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests;

//! A grid of beams on a `rows x columns` planar array: the zero-padded 2-D
//! spatial DFT of one port snapshot, for detection in the angle domain.
//!
//! Ports are `p = row * columns + col` with the steering convention of
//! [`crate::arrayfit::steering`],
//! `a_p(u, v) = exp(+j 2 pi s ((col - (C-1)/2) u + (row - (R-1)/2) v))`,
//! `u = sin az`, `v = sin el`, `s` the spacing in wavelengths. Beam `(j, i)`
//! of a `B_v x B_u` grid (`B_u = o C`, `B_v = o R`, oversampling `o`) looks
//! at `u_i = i' / (B_u s)`, `v_j = j' / (B_v s)` with `i', j'` the signed
//! DFT indices, and its power is
//!
//! ```text
//! B_ij = |a(u_i, v_j)^H x|^2 / P
//! ```
//!
//! in per-port units: in spatially white noise of per-port power `sigma^2`
//! every beam is `Exp(sigma^2)`, the beams of the `o = 1` grid are
//! independent (the DFT is unitary), and an echo of per-port amplitude `A`
//! on a grid direction gives `P |A|^2`, the full array gain over one port.
//! By Cauchy-Schwarz `B_ij <= ||x||^2`, the port power sum: a cheap power-sum
//! screen at the beam threshold never loses a beam crossing.
//!
//! Separable: per row a `C -> B_u` DFT, then per `u` an `R -> B_v` DFT,
//! `R B_u C + B_u B_v R` complex multiply-adds (128 for the 2 x 4 array at
//! `o = 2`, 32 beams).

use num_complex::Complex32;

/// The beam grid and its DFT tables.
#[derive(Debug, Clone)]
pub struct BeamGrid {
    rows: usize,
    columns: usize,
    spacing: f64,
    bu: usize,
    bv: usize,
    /// `e^{-j 2 pi (c - cc) i' / B_u}`, `B_u x C`.
    tu: Vec<Complex32>,
    /// `e^{-j 2 pi (r - cr) j' / B_v}`, `B_v x R`.
    tv: Vec<Complex32>,
    y: Vec<Complex32>,
    out: Vec<f32>,
}

fn signed(i: usize, n: usize) -> i64 {
    if i < n.div_ceil(2) {
        i as i64
    } else {
        i as i64 - n as i64
    }
}

fn table(n_out: usize, n_in: usize) -> Vec<Complex32> {
    let centre = (n_in as f64 - 1.0) / 2.0;
    let mut t = Vec::with_capacity(n_out * n_in);
    for i in 0..n_out {
        let f = signed(i, n_out) as f64 / n_out as f64;
        for c in 0..n_in {
            let ph = -2.0 * std::f64::consts::PI * (c as f64 - centre) * f;
            t.push(Complex32::new(ph.cos() as f32, ph.sin() as f32));
        }
    }
    t
}

impl BeamGrid {
    /// The grid of a `rows x columns` array at `spacing` wavelengths,
    /// oversampled `oversample` times in each direction.
    ///
    /// # Panics
    /// If a dimension or `oversample` is 0, or `spacing` is not positive.
    pub fn new(rows: usize, columns: usize, spacing: f64, oversample: usize) -> Self {
        assert!(rows > 0 && columns > 0 && oversample > 0, "BeamGrid: empty");
        assert!(spacing > 0.0, "BeamGrid: spacing {spacing}");
        let (bu, bv) = (oversample * columns, oversample * rows);
        BeamGrid {
            rows,
            columns,
            spacing,
            bu,
            bv,
            tu: table(bu, columns),
            tv: table(bv, rows),
            y: vec![Complex32::new(0.0, 0.0); rows * bu],
            out: vec![0.0; bu * bv],
        }
    }

    /// Number of beams `B_u B_v`.
    pub fn beams(&self) -> usize {
        self.bu * self.bv
    }

    /// `(B_v, B_u)`: beam `(j, i)` is index `j B_u + i`.
    pub fn shape(&self) -> (usize, usize) {
        (self.bv, self.bu)
    }

    /// Whether this is the 2 x 4 array's grid oversampled twice, whose
    /// beams [`best_powers_2x4`] computes many cells at a time.
    pub fn is_2x4(&self) -> bool {
        (self.rows, self.columns, self.bu, self.bv) == (2, 4, 8, 4)
    }

    /// Ports `R C`.
    pub fn ports(&self) -> usize {
        self.rows * self.columns
    }

    /// Every beam's power of snapshot `x` into `out` (`B_v x B_u`, row-major).
    ///
    /// # Panics
    /// If `x` is not `ports()` long or `out` not `beams()` long.
    pub fn powers_into(&mut self, x: &[Complex32], out: &mut [f32]) {
        let (r_n, c_n, bu, bv) = (self.rows, self.columns, self.bu, self.bv);
        assert_eq!(x.len(), r_n * c_n, "BeamGrid: snapshot length");
        assert_eq!(out.len(), bu * bv, "BeamGrid: output length");
        if (r_n, c_n, bu, bv) == (2, 4, 8, 4) {
            powers_2x4(x, out);
            return;
        }
        for r in 0..r_n {
            let xr = &x[r * c_n..(r + 1) * c_n];
            for i in 0..bu {
                let t = &self.tu[i * c_n..(i + 1) * c_n];
                let mut acc = Complex32::new(0.0, 0.0);
                for (a, b) in t.iter().zip(xr) {
                    acc += a * b;
                }
                self.y[r * bu + i] = acc;
            }
        }
        let scale = 1.0 / (r_n * c_n) as f32;
        for j in 0..bv {
            let t = &self.tv[j * r_n..(j + 1) * r_n];
            for i in 0..bu {
                let mut acc = Complex32::new(0.0, 0.0);
                for (r, a) in t.iter().enumerate() {
                    acc += a * self.y[r * bu + i];
                }
                out[j * bu + i] = acc.norm_sqr() * scale;
            }
        }
    }

    /// Every beam's power of `x`, in the grid's own buffer.
    pub fn powers(&mut self, x: &[Complex32]) -> &[f32] {
        let mut out = std::mem::take(&mut self.out);
        self.powers_into(x, &mut out);
        self.out = out;
        &self.out
    }

    /// The best beam's power of `x`.
    pub fn max_power(&mut self, x: &[Complex32]) -> f32 {
        self.powers(x).iter().copied().fold(0.0, f32::max)
    }

    /// The beams of `powers` above `threshold` that are local maxima of the
    /// grid (8 cyclic neighbours: the spatial DFT is periodic; ties go to
    /// the lower index), strongest first, into `out` as `(beam, power)`.
    pub fn peaks(&self, powers: &[f32], threshold: f32, out: &mut Vec<(usize, f32)>) {
        out.clear();
        let (bu, bv) = (self.bu, self.bv);
        for j in 0..bv {
            for i in 0..bu {
                let b = j * bu + i;
                let p = powers[b];
                if p <= threshold {
                    continue;
                }
                let mut peak = true;
                'n: for dj in [bv - 1, 0, 1] {
                    for di in [bu - 1, 0, 1] {
                        let n = ((j + dj) % bv) * bu + (i + di) % bu;
                        if n == b {
                            continue;
                        }
                        let q = powers[n];
                        if q > p || (q == p && n < b) {
                            peak = false;
                            break 'n;
                        }
                    }
                }
                if peak {
                    out.push((b, p));
                }
            }
        }
        out.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    }

    /// Direction cosines `(u, v)` of beam `b`, refined by a log-parabolic
    /// fit over its neighbours along each axis of `powers`.
    pub fn direction(&self, powers: &[f32], b: usize) -> (f64, f64) {
        let (bu, bv) = (self.bu, self.bv);
        let (j, i) = (b / bu, b % bu);
        let p0 = powers[b];
        let du = crate::interp::log_parabolic_offset(
            powers[j * bu + (i + bu - 1) % bu],
            p0,
            powers[j * bu + (i + 1) % bu],
        );
        let dv = crate::interp::log_parabolic_offset(
            powers[((j + bv - 1) % bv) * bu + i],
            p0,
            powers[((j + 1) % bv) * bu + i],
        );
        let u = (signed(i, bu) as f64 + du) / (bu as f64 * self.spacing);
        let v = (signed(j, bv) as f64 + dv) / (bv as f64 * self.spacing);
        (u, v)
    }
}

/// The 2 x 4 array on the `o = 2` grid by butterflies: per row an 8-point
/// DFT of 4 samples (a 4-point DFT of the samples and of the samples times
/// `W^n`), then a 4-point DFT of 2 rows (additions only). The grid's
/// centring phases are common to a beam's terms, so powers are unchanged.
fn powers_2x4(x: &[Complex32], out: &mut [f32]) {
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let w1 = Complex32::new(h, -h);
    let w3 = Complex32::new(-h, -h);
    let mj = |z: Complex32| Complex32::new(z.im, -z.re);
    let row = |x: &[Complex32]| -> [Complex32; 8] {
        let dft4 = |a: Complex32, b: Complex32, c: Complex32, d: Complex32| {
            let (s02, d02, s13, d13) = (a + c, a - c, b + d, b - d);
            [s02 + s13, d02 + mj(d13), s02 - s13, d02 - mj(d13)]
        };
        let e = dft4(x[0], x[1], x[2], x[3]);
        let o = dft4(x[0], x[1] * w1, mj(x[2]), x[3] * w3);
        [e[0], o[0], e[1], o[1], e[2], o[2], e[3], o[3]]
    };
    let y0 = row(&x[..4]);
    let y1 = row(&x[4..8]);
    let scale = 1.0 / 8.0;
    for i in 0..8 {
        let (a, b) = (y0[i], y1[i]);
        out[i] = (a + b).norm_sqr() * scale;
        out[8 + i] = (a + mj(b)).norm_sqr() * scale;
        out[16 + i] = (a - b).norm_sqr() * scale;
        out[24 + i] = (a - mj(b)).norm_sqr() * scale;
    }
}

/// Cells computed side by side by [`best_powers_2x4`].
const CELLS: usize = 16;

crate::multiversion! {
    /// The best beam's power of the 2 x 4 grid for each of `out.len()`
    /// cells, cell `i`'s snapshot being `ports[p][i]` for the 8 ports:
    /// [`powers_2x4`]'s operations and then the maximum from 0, on 16 cells
    /// at once lane by lane (so its bits, and those of
    /// [`BeamGrid::max_power`]).
    ///
    /// # Panics
    /// If a port slice is shorter than `out`.
    pub fn best_powers_2x4 / best_powers_2x4_baseline(ports: [&[Complex32]; 8], out: &mut [f32]) {
        let n = out.len();
        assert!(ports.iter().all(|p| p.len() >= n), "best_powers_2x4: port slice too short");
        let h = std::f32::consts::FRAC_1_SQRT_2;
        let mut i0 = 0;
        while i0 < n {
            let w = CELLS.min(n - i0);
            // Structure of arrays: re and im of each port's 16 cells.
            let mut xr = [[0f32; CELLS]; 8];
            let mut xi = [[0f32; CELLS]; 8];
            for p in 0..8 {
                for l in 0..w {
                    let z = ports[p][i0 + l];
                    xr[p][l] = z.re;
                    xi[p][l] = z.im;
                }
            }
            let mut best = [0f32; CELLS];
            // Each row's 8 column beams (re, im), in powers_2x4's order.
            let row = |r: usize| -> ([[f32; CELLS]; 8], [[f32; CELLS]; 8]) {
                let (a, b, c, d) = (4 * r, 4 * r + 1, 4 * r + 2, 4 * r + 3);
                let mut yr = [[0f32; CELLS]; 8];
                let mut yi = [[0f32; CELLS]; 8];
                for l in 0..CELLS {
                    // dft4(a, b, c, d) with mj(z) = (z.im, -z.re).
                    let dft4 = |ar: f32, ai: f32, br: f32, bi: f32, cr: f32, ci: f32, dr: f32, di: f32| {
                        let (s02r, s02i) = (ar + cr, ai + ci);
                        let (d02r, d02i) = (ar - cr, ai - ci);
                        let (s13r, s13i) = (br + dr, bi + di);
                        let (d13r, d13i) = (br - dr, bi - di);
                        // mj(d13) = (d13i, -d13r)
                        [
                            (s02r + s13r, s02i + s13i),
                            (d02r + d13i, d02i + -d13r),
                            (s02r - s13r, s02i - s13i),
                            (d02r - d13i, d02i - -d13r),
                        ]
                    };
                    let e = dft4(
                        xr[a][l], xi[a][l], xr[b][l], xi[b][l], xr[c][l], xi[c][l], xr[d][l], xi[d][l],
                    );
                    // x[1] * w1, w1 = (h, -h); x[3] * w3, w3 = (-h, -h): Complex32 products.
                    let (b1r, b1i) = (xr[b][l] * h - xi[b][l] * -h, xr[b][l] * -h + xi[b][l] * h);
                    let (d3r, d3i) = (xr[d][l] * -h - xi[d][l] * -h, xr[d][l] * -h + xi[d][l] * -h);
                    // mj(x[2]) = (x2.im, -x2.re)
                    let o = dft4(xr[a][l], xi[a][l], b1r, b1i, xi[c][l], -xr[c][l], d3r, d3i);
                    for q in 0..4 {
                        yr[2 * q][l] = e[q].0;
                        yi[2 * q][l] = e[q].1;
                        yr[2 * q + 1][l] = o[q].0;
                        yi[2 * q + 1][l] = o[q].1;
                    }
                }
                (yr, yi)
            };
            let (y0r, y0i) = row(0);
            let (y1r, y1i) = row(1);
            let scale = 1.0 / 8.0;
            let norm = |re: f32, im: f32| (re * re + im * im) * scale;
            for i in 0..8 {
                for l in 0..CELLS {
                    let (ar, ai, br, bi) = (y0r[i][l], y0i[i][l], y1r[i][l], y1i[i][l]);
                    // Beams i, 8 + i, 16 + i, 24 + i of powers_2x4.
                    let p0 = norm(ar + br, ai + bi);
                    let p1 = norm(ar + bi, ai + -br);
                    let p2 = norm(ar - br, ai - bi);
                    let p3 = norm(ar - bi, ai - -br);
                    best[l] = best[l].max(p0).max(p1).max(p2).max(p3);
                }
            }
            out[i0..i0 + w].copy_from_slice(&best[..w]);
            i0 += w;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arrayfit::steering;
    use num_complex::Complex64;

    fn snapshot(rows: usize, cols: usize, s: f64, u: f64, v: f64) -> Vec<Complex32> {
        let mut a = vec![Complex64::new(0.0, 0.0); rows * cols];
        steering(rows, cols, s, u, v, &mut a);
        a.iter()
            .map(|z| Complex32::new(z.re as f32, z.im as f32))
            .collect()
    }

    #[test]
    fn best_powers_side_by_side_are_max_power_bit_for_bit() {
        let mut g = BeamGrid::new(2, 4, 0.5, 2);
        assert!(g.is_2x4());
        // 37 cells: two whole groups of 16 and a part group; a NaN and zeros.
        let n = 37;
        let ports: Vec<Vec<Complex32>> = (0..8)
            .map(|p| {
                (0..n)
                    .map(|i| {
                        let t = (i * 8 + p) as f32;
                        Complex32::new((t * 0.37).sin() * 3.0, (t * 0.91).cos())
                    })
                    .collect()
            })
            .collect();
        let mut ports = ports;
        ports[3][5] = Complex32::new(f32::NAN, 0.0);
        for port in ports.iter_mut() {
            port[9] = Complex32::new(0.0, 0.0);
        }
        let refs: [&[Complex32]; 8] = std::array::from_fn(|p| ports[p].as_slice());
        let (mut a, mut b) = (vec![0f32; n], vec![0f32; n]);
        best_powers_2x4(refs, &mut a);
        best_powers_2x4_baseline(refs, &mut b);
        for i in 0..n {
            let x: Vec<Complex32> = (0..8).map(|p| ports[p][i]).collect();
            let want = g.max_power(&x);
            assert_eq!(a[i].to_bits(), want.to_bits(), "cell {i}");
            assert_eq!(b[i].to_bits(), want.to_bits(), "cell {i}, baseline");
        }
    }

    #[test]
    fn a_grid_direction_gets_the_full_array_gain_and_the_power_sum_bounds_every_beam() {
        for (rows, cols, s) in [(2, 4, 0.5), (3, 5, 0.45), (4, 4, 0.5)] {
            let mut g = BeamGrid::new(rows, cols, s, 2);
            let (bv, bu) = g.shape();
            // Beam (1, 2) of the grid.
            let (u, v) = (2.0 / (bu as f64 * s), 1.0 / (bv as f64 * s));
            let x = snapshot(rows, cols, s, u, v);
            let p: Vec<f32> = g.powers(&x).to_vec();
            let ports = (rows * cols) as f32;
            assert!((p[bu + 2] - ports).abs() < 1e-4 * ports, "{p:?}");
            let sum: f32 = x.iter().map(|z| z.norm_sqr()).sum();
            assert!(p.iter().all(|&b| b <= sum * (1.0 + 1e-5)));
            let mut peaks = Vec::new();
            g.peaks(&p, 0.5 * ports, &mut peaks);
            assert_eq!(peaks.len(), 1);
            assert_eq!(peaks[0].0, bu + 2);
            let (fu, fv) = g.direction(&p, peaks[0].0);
            assert!((fu - u).abs() < 1e-3 && (fv - v).abs() < 1e-3);
        }
    }

    #[test]
    fn the_2x4_butterflies_match_the_tables() {
        let mut g = BeamGrid::new(2, 4, 0.5, 2);
        let x: Vec<Complex32> = (0..8)
            .map(|i| Complex32::new((i as f32 * 0.7).sin(), (i as f32 * 1.3).cos()))
            .collect();
        let mut fast = vec![0.0; 32];
        powers_2x4(&x, &mut fast);
        // The tables' path, forced by a grid the butterflies do not cover.
        let mut slow = [0.0f32; 32];
        let c = 4usize;
        for (j, sj) in slow.chunks_exact_mut(8).enumerate() {
            for (i, o) in sj.iter_mut().enumerate() {
                let mut acc = Complex32::new(0.0, 0.0);
                for (p, xp) in x.iter().enumerate() {
                    let (pr, pc) = (p / c, p % c);
                    let ph = -2.0
                        * std::f64::consts::PI
                        * ((pc as f64 - 1.5) * signed(i, 8) as f64 / 8.0
                            + (pr as f64 - 0.5) * signed(j, 4) as f64 / 4.0);
                    acc += Complex32::new(ph.cos() as f32, ph.sin() as f32) * xp;
                }
                *o = acc.norm_sqr() / 8.0;
            }
        }
        let got: Vec<f32> = g.powers(&x).to_vec();
        for b in 0..32 {
            assert!(
                (fast[b] - slow[b]).abs() < 1e-5,
                "beam {b}: {} vs {}",
                fast[b],
                slow[b]
            );
            assert_eq!(got[b], fast[b]);
        }
    }

    #[test]
    fn refined_directions_follow_an_off_grid_source() {
        let mut g = BeamGrid::new(2, 4, 0.5, 2);
        for (u, v) in [(0.1, 0.05), (-0.33, 0.2), (0.6, -0.4)] {
            let x = snapshot(2, 4, 0.5, u, v);
            let p: Vec<f32> = g.powers(&x).to_vec();
            let mut peaks = Vec::new();
            g.peaks(&p, 0.0, &mut peaks);
            let (fu, fv) = g.direction(&p, peaks[0].0);
            assert!((fu - u).abs() < 0.05, "u {u}: {fu}");
            assert!((fv - v).abs() < 0.12, "v {v}: {fv}");
        }
    }
}

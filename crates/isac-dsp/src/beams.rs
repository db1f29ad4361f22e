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

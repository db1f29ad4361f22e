//! Clutter deflation: remove the leading `K_c` slow-time (left-singular)
//! directions of one port's `occasions x tones` matrix by power iteration.
//!
//! The direct path and the static ground return are constant over slow time,
//! so in a flat line-of-sight scene they span the dominant left singular
//! direction of `H` (64 x 624). Deflating rank `K_c` replaces `H` by
//! `(I - U U^H) H` with `U = [u_1 .. u_Kc]` orthonormal, which we keep in the
//! factored form `H - sum_c u_c w_c^T`, `w_c = u_c^H H_{c-1}`: the caller
//! subtracts it while copying rows into the range transform, so the frame is
//! never rewritten.
//!
//! Each direction is found by power iteration `u <- H_{c-1} H_{c-1}^H u`,
//! started from the strongest column of `H_{c-1}` (for a static-dominated
//! matrix that column already is the constant direction, so one or two steps
//! converge). Iteration stops after `max_iterations` or when
//! `1 - |<u_prev, u>|^2 < tolerance`. Only the current CPI is used: there is no
//! memory across CPIs.

use num_complex::{Complex32, Complex64};

/// A strided complex matrix view: row `r` is
/// `data[r * row_stride .. r * row_stride + cols]`.
#[derive(Clone, Copy)]
pub struct MatrixView<'a> {
    /// Backing storage.
    pub data: &'a [Complex32],
    /// Number of rows (slow time).
    pub rows: usize,
    /// Number of columns (tones).
    pub cols: usize,
    /// Distance between row starts, in elements (`>= cols`).
    pub row_stride: usize,
}

impl MatrixView<'_> {
    #[inline]
    fn row(&self, r: usize) -> &[Complex32] {
        let o = r * self.row_stride;
        &self.data[o..o + self.cols]
    }
}

/// Plan and working memory of a rank-`K_c` deflation of `rows x cols` matrices.
pub struct Deflator {
    rows: usize,
    cols: usize,
    rank: usize,
    max_iterations: usize,
    tolerance: f64,
    /// `u_c`, `rank x rows`.
    u: Vec<Complex32>,
    /// `w_c`, `rank x cols`.
    w: Vec<Complex32>,
    tmp_rows: Vec<Complex32>,
    tmp_cols: Vec<Complex32>,
    iterations_used: Vec<usize>,
    energy: Vec<f64>,
    /// Column energies of `H` for [`Deflator::compute`].
    column_energy: Vec<f64>,
    /// Slow-time projection of each direction (`None`: the singular vector as found).
    lowpass: Option<crate::slowtime::LowpassPlan>,
    lowpass_scratch: Vec<Complex64>,
}

/// `energy[k] += |row[k]|^2` in f64 (the deflation's column energies, one
/// row at a time; rows are added in order).
#[inline]
pub fn accumulate_energy(energy: &mut [f64], row: &[Complex32]) {
    for (a, x) in energy.iter_mut().zip(row) {
        *a += x.norm_sqr() as f64;
    }
}

crate::multiversion! {
    /// One occasion's share of the direct-path mean and the deflation's column
    /// energies in one pass: `mean[i] += block[i]` and
    /// `energy[i] += |block[i]|^2` (f64), the operations of the separate loops.
    pub fn accumulate_mean_energy / accumulate_mean_energy_baseline(
        mean: &mut [Complex32],
        energy: &mut [f64],
        block: &[Complex32],
    ) {
        for ((a, e), &z) in mean.iter_mut().zip(energy.iter_mut()).zip(block) {
            *a += z;
            *e += z.norm_sqr() as f64;
        }
    }
}

crate::multiversion! {
    /// `out += w * s` elementwise (one direction's share of a deflated row).
    fn axpy / axpy_baseline(out: &mut [Complex32], w: &[Complex32], s: Complex32) {
        for (o, x) in out.iter_mut().zip(w) {
            o.re += x.re * s.re - x.im * s.im;
            o.im += x.re * s.im + x.im * s.re;
        }
    }
}

crate::multiversion! {
    /// `out = (row + w * s) * premul` elementwise: [`axpy`]'s operations on a
    /// copy of `row`, then `Complex32`'s product with `premul` (a rank-1
    /// deflated row times the range transform's input factor, in one pass).
    fn axpy_mul / axpy_mul_baseline(
        out: &mut [Complex32],
        row: &[Complex32],
        w: &[Complex32],
        s: Complex32,
        premul: &[Complex32],
    ) {
        for (((o, r), x), p) in out.iter_mut().zip(row).zip(w).zip(premul) {
            let re = r.re + (x.re * s.re - x.im * s.im);
            let im = r.im + (x.re * s.im + x.im * s.re);
            *o = Complex32::new(re, im) * p;
        }
    }
}

/// `sum_k a[k] * b[k]` (no conjugation), accumulated in f32 with 4 lanes
/// (lane `i` sums the elements `4j + i`, then the lanes are added in order).
#[inline]
fn dot(a: &[Complex32], b: &[Complex32]) -> Complex32 {
    #[cfg(target_arch = "x86_64")]
    {
        sse2::dot(a, b)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        dot_scalar(a, b)
    }
}

/// The reference of [`dot`]: the SSE2 path computes exactly this, lane by lane.
#[cfg_attr(target_arch = "x86_64", allow(dead_code))]
#[inline]
fn dot_scalar(a: &[Complex32], b: &[Complex32]) -> Complex32 {
    let mut re = [0f32; 4];
    let mut im = [0f32; 4];
    let mut ca = a.chunks_exact(4);
    let mut cb = b.chunks_exact(4);
    for (x, y) in (&mut ca).zip(&mut cb) {
        for i in 0..4 {
            re[i] += x[i].re * y[i].re - x[i].im * y[i].im;
            im[i] += x[i].re * y[i].im + x[i].im * y[i].re;
        }
    }
    let mut s = Complex32::new(re.iter().sum(), im.iter().sum());
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        s += x * y;
    }
    s
}

/// SSE2 form of the power iteration's row dot product (the compiler does not
/// vectorize this interleaved complex reduction well; it was ~10 % of a run's
/// instructions). SSE2 is part of every x86_64 target, so no runtime check is
/// needed. Each lane performs the scalar reference's operations in the same
/// order, so the results are bit-identical (tested below).
#[cfg(target_arch = "x86_64")]
mod sse2 {
    // SAFETY (every `unsafe` block below): SSE2 is enabled on every x86_64
    // target, so the intrinsics are available; pointer loads and stores stay
    // inside the slices, as each block's comment says.
    use num_complex::Complex32;
    use std::arch::x86_64::*;

    /// Load 4 interleaved complex values as (re x4, im x4).
    #[inline(always)]
    fn load4(x: &[Complex32]) -> (__m128, __m128) {
        assert!(x.len() >= 4);
        // SAFETY: `x` holds at least 4 `Complex32` = 8 contiguous f32
        // (`Complex32` is `repr(C)` {re, im}); unaligned loads.
        unsafe {
            let p = x.as_ptr() as *const f32;
            let (lo, hi) = (_mm_loadu_ps(p), _mm_loadu_ps(p.add(4)));
            (
                _mm_shuffle_ps::<0b10_00_10_00>(lo, hi),
                _mm_shuffle_ps::<0b11_01_11_01>(lo, hi),
            )
        }
    }

    #[inline(always)]
    fn lanes(v: __m128) -> [f32; 4] {
        let mut out = [0f32; 4];
        // SAFETY: `out` is 4 f32; unaligned store.
        unsafe { _mm_storeu_ps(out.as_mut_ptr(), v) };
        out
    }

    pub(super) fn dot(a: &[Complex32], b: &[Complex32]) -> Complex32 {
        let n = a.len().min(b.len()) / 4 * 4;
        // SAFETY: arithmetic intrinsics only (loads go through `load4`).
        let (re, im) = unsafe {
            let (mut re, mut im) = (_mm_setzero_ps(), _mm_setzero_ps());
            for j in (0..n).step_by(4) {
                let (xr, xi) = load4(&a[j..j + 4]);
                let (yr, yi) = load4(&b[j..j + 4]);
                re = _mm_add_ps(re, _mm_sub_ps(_mm_mul_ps(xr, yr), _mm_mul_ps(xi, yi)));
                im = _mm_add_ps(im, _mm_add_ps(_mm_mul_ps(xr, yi), _mm_mul_ps(xi, yr)));
            }
            (re, im)
        };
        let mut s = Complex32::new(lanes(re).iter().sum(), lanes(im).iter().sum());
        for (x, y) in a[n..].iter().zip(&b[n..]) {
            s += x * y;
        }
        s
    }
}

/// `(dot(a0, b), dot(a1, b))` in one pass: two rows against the same vector.
/// With AVX2 the two rows ride in the two 128-bit halves of one register, each
/// half doing the SSE2 path's operations in its order, so the bits are [`dot`]'s.
#[inline]
fn dot2(a0: &[Complex32], a1: &[Complex32], b: &[Complex32]) -> (Complex32, Complex32) {
    #[cfg(target_arch = "x86_64")]
    if crate::simd::has_avx2() {
        // SAFETY: the CPU has AVX2 (checked just above).
        return unsafe { avx2::dot2(a0, a1, b) };
    }
    (dot(a0, b), dot(a1, b))
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use num_complex::Complex32;
    use std::arch::x86_64::*;

    /// See [`super::dot2`].
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn dot2(
        a0: &[Complex32],
        a1: &[Complex32],
        b: &[Complex32],
    ) -> (Complex32, Complex32) {
        let len = a0.len().min(a1.len()).min(b.len());
        let n = len / 4 * 4;
        let (p0, p1, pb) = (
            a0.as_ptr() as *const f32,
            a1.as_ptr() as *const f32,
            b.as_ptr() as *const f32,
        );
        let mut re = _mm256_setzero_ps();
        let mut im = _mm256_setzero_ps();
        for j in (0..n).step_by(4) {
            // SAFETY: elements j..j+4 of all three slices exist (j + 4 <= n <=
            // every length); `Complex32` is `repr(C)` {re, im}; unaligned loads.
            unsafe {
                let lo = _mm256_loadu2_m128(p1.add(2 * j), p0.add(2 * j));
                let hi = _mm256_loadu2_m128(p1.add(2 * j + 4), p0.add(2 * j + 4));
                let xr = _mm256_shuffle_ps::<0b10_00_10_00>(lo, hi);
                let xi = _mm256_shuffle_ps::<0b11_01_11_01>(lo, hi);
                let blo = _mm_loadu_ps(pb.add(2 * j));
                let bhi = _mm_loadu_ps(pb.add(2 * j + 4));
                let yr = _mm_shuffle_ps::<0b10_00_10_00>(blo, bhi);
                let yi = _mm_shuffle_ps::<0b11_01_11_01>(blo, bhi);
                let yr = _mm256_set_m128(yr, yr);
                let yi = _mm256_set_m128(yi, yi);
                re = _mm256_add_ps(
                    re,
                    _mm256_sub_ps(_mm256_mul_ps(xr, yr), _mm256_mul_ps(xi, yi)),
                );
                im = _mm256_add_ps(
                    im,
                    _mm256_add_ps(_mm256_mul_ps(xr, yi), _mm256_mul_ps(xi, yr)),
                );
            }
        }
        let mut lr = [0f32; 8];
        let mut li = [0f32; 8];
        // SAFETY: both arrays are 8 f32; unaligned stores.
        unsafe {
            _mm256_storeu_ps(lr.as_mut_ptr(), re);
            _mm256_storeu_ps(li.as_mut_ptr(), im);
        }
        let mut s0 = Complex32::new(lr[..4].iter().sum(), li[..4].iter().sum());
        let mut s1 = Complex32::new(lr[4..].iter().sum(), li[4..].iter().sum());
        for ((x0, x1), y) in a0[n..len].iter().zip(&a1[n..len]).zip(&b[n..len]) {
            s0 += x0 * y;
            s1 += x1 * y;
        }
        (s0, s1)
    }
}

/// `dot(a_q, b)` for the four rows `a`: four rows against the same vector,
/// with AVX-512 one row per 128-bit quarter of a register, each quarter
/// doing the SSE2 path's operations in its order (so [`dot`]'s bits).
/// `None` without AVX-512.
#[inline]
fn dot4(a: [&[Complex32]; 4], b: &[Complex32]) -> Option<[Complex32; 4]> {
    #[cfg(target_arch = "x86_64")]
    if crate::simd::has_avx512() {
        // SAFETY: the CPU has AVX-512 F (checked just above).
        return Some(unsafe { avx512::dot4(a, b) });
    }
    let _ = (a, b);
    None
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use num_complex::Complex32;
    use std::arch::x86_64::*;

    /// See [`super::dot4`].
    ///
    /// # Safety
    /// The CPU must have AVX-512 F.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn dot4(a: [&[Complex32]; 4], b: &[Complex32]) -> [Complex32; 4] {
        let len = a.iter().map(|r| r.len()).min().unwrap_or(0).min(b.len());
        let n = len / 4 * 4;
        let p = a.map(|r| r.as_ptr() as *const f32);
        let pb = b.as_ptr() as *const f32;
        let mut re = _mm512_setzero_ps();
        let mut im = _mm512_setzero_ps();
        for j in (0..n).step_by(4) {
            // SAFETY: elements j..j+4 of every row and of `b` exist (j + 4 <=
            // n <= every length); `Complex32` is `repr(C)` {re, im};
            // unaligned loads.
            unsafe {
                let quad = |o: usize| {
                    let v = _mm512_castps128_ps512(_mm_loadu_ps(p[0].add(o)));
                    let v = _mm512_insertf32x4::<1>(v, _mm_loadu_ps(p[1].add(o)));
                    let v = _mm512_insertf32x4::<2>(v, _mm_loadu_ps(p[2].add(o)));
                    _mm512_insertf32x4::<3>(v, _mm_loadu_ps(p[3].add(o)))
                };
                let (lo, hi) = (quad(2 * j), quad(2 * j + 4));
                let xr = _mm512_shuffle_ps::<0b10_00_10_00>(lo, hi);
                let xi = _mm512_shuffle_ps::<0b11_01_11_01>(lo, hi);
                let blo = _mm_loadu_ps(pb.add(2 * j));
                let bhi = _mm_loadu_ps(pb.add(2 * j + 4));
                let yr = _mm512_broadcast_f32x4(_mm_shuffle_ps::<0b10_00_10_00>(blo, bhi));
                let yi = _mm512_broadcast_f32x4(_mm_shuffle_ps::<0b11_01_11_01>(blo, bhi));
                re = _mm512_add_ps(
                    re,
                    _mm512_sub_ps(_mm512_mul_ps(xr, yr), _mm512_mul_ps(xi, yi)),
                );
                im = _mm512_add_ps(
                    im,
                    _mm512_add_ps(_mm512_mul_ps(xr, yi), _mm512_mul_ps(xi, yr)),
                );
            }
        }
        let mut lr = [0f32; 16];
        let mut li = [0f32; 16];
        // SAFETY: both arrays are 16 f32; unaligned stores.
        unsafe {
            _mm512_storeu_ps(lr.as_mut_ptr(), re);
            _mm512_storeu_ps(li.as_mut_ptr(), im);
        }
        let mut out = [Complex32::new(0.0, 0.0); 4];
        for (q, o) in out.iter_mut().enumerate() {
            let mut s = Complex32::new(
                lr[4 * q..4 * q + 4].iter().sum(),
                li[4 * q..4 * q + 4].iter().sum(),
            );
            for (x, y) in a[q][n..len].iter().zip(&b[n..len]) {
                s += x * y;
            }
            *o = s;
        }
        out
    }
}

impl Deflator {
    /// Plan a deflation of `rank` directions of `rows x cols` matrices.
    ///
    /// # Panics
    /// If `rank > rows` or `max_iterations == 0`.
    pub fn new(
        rows: usize,
        cols: usize,
        rank: usize,
        max_iterations: usize,
        tolerance: f64,
    ) -> Self {
        assert!(rank <= rows, "Deflator: rank {rank} exceeds {rows} rows");
        assert!(max_iterations > 0, "Deflator: needs at least one iteration");
        Deflator {
            rows,
            cols,
            rank,
            max_iterations,
            tolerance,
            u: vec![Complex32::new(0.0, 0.0); rank * rows],
            w: vec![Complex32::new(0.0, 0.0); rank * cols],
            tmp_rows: vec![Complex32::new(0.0, 0.0); rows],
            tmp_cols: vec![Complex32::new(0.0, 0.0); cols],
            iterations_used: vec![0; rank],
            energy: vec![0.0; cols],
            column_energy: vec![0.0; cols],
            lowpass: None,
            lowpass_scratch: Vec::new(),
        }
    }

    /// Restrict every direction to the slow-time DFT bins `|k| <= bins`
    /// ([`crate::slowtime::lowpass`]), so no echo outside them leaks into the
    /// static estimate; `None` (the default) keeps the singular vectors.
    pub fn set_slow_time_lowpass(&mut self, bins: Option<usize>) {
        self.lowpass = bins.map(|b| crate::slowtime::LowpassPlan::new(self.rows, b));
    }

    /// Deflation rank `K_c`.
    pub fn rank(&self) -> usize {
        self.rank
    }

    /// Slow-time direction `c` of the last [`Deflator::compute`] (`rows` long, unit norm).
    pub fn u(&self, c: usize) -> &[Complex32] {
        &self.u[c * self.rows..(c + 1) * self.rows]
    }

    /// Tone coefficients `w_c = u_c^H H_{c-1}` of the last compute (`cols` long).
    pub fn w(&self, c: usize) -> &[Complex32] {
        &self.w[c * self.cols..(c + 1) * self.cols]
    }

    /// Power-iteration steps each direction took in the last compute.
    pub fn iterations_used(&self) -> &[usize] {
        &self.iterations_used
    }

    /// `tmp_rows = H_c tmp_cols` for the matrix deflated by the first `c` directions.
    fn apply(&mut self, h: &MatrixView, c: usize) {
        let mut r = 0;
        while r + 3 < self.rows {
            let rows = [h.row(r), h.row(r + 1), h.row(r + 2), h.row(r + 3)];
            let Some(d) = dot4(rows, &self.tmp_cols) else {
                break;
            };
            self.tmp_rows[r..r + 4].copy_from_slice(&d);
            r += 4;
        }
        while r + 1 < self.rows {
            let (d0, d1) = dot2(h.row(r), h.row(r + 1), &self.tmp_cols);
            self.tmp_rows[r] = d0;
            self.tmp_rows[r + 1] = d1;
            r += 2;
        }
        if r < self.rows {
            self.tmp_rows[r] = dot(h.row(r), &self.tmp_cols);
        }
        for d in 0..c {
            let s = dot(&self.w[d * self.cols..(d + 1) * self.cols], &self.tmp_cols);
            for r in 0..self.rows {
                let ur = self.u[d * self.rows + r];
                self.tmp_rows[r] -= ur * s;
            }
        }
    }

    /// `v = H_{c}^H u` where `u` is `self.tmp_rows`, written into `self.tmp_cols`.
    fn apply_adjoint(&mut self, h: &MatrixView, c: usize) {
        crate::cplx::conj_combine(|r| h.row(r), &self.tmp_rows, &mut self.tmp_cols);
        for d in 0..c {
            // subtract conj(w_d) * (u_d^H u)
            let ud = &self.u[d * self.rows..(d + 1) * self.rows];
            let mut p = Complex32::new(0.0, 0.0);
            for (a, b) in ud.iter().zip(&self.tmp_rows) {
                p += a.conj() * b;
            }
            let wd = &self.w[d * self.cols..(d + 1) * self.cols];
            for (y, x) in self.tmp_cols.iter_mut().zip(wd) {
                *y -= x.conj() * p;
            }
        }
    }

    fn normalize_rows(&mut self) -> f64 {
        let n: f64 = self
            .tmp_rows
            .iter()
            .map(|z| z.norm_sqr() as f64)
            .sum::<f64>()
            .sqrt();
        if n > 0.0 {
            let s = (1.0 / n) as f32;
            for z in self.tmp_rows.iter_mut() {
                *z *= s;
            }
        }
        n
    }

    /// Find the `rank` directions of `h` and their tone coefficients.
    ///
    /// # Panics
    /// If `h` is not `rows x cols`.
    pub fn compute(&mut self, h: &MatrixView) {
        assert_eq!(h.rows, self.rows, "Deflator::compute: rows");
        assert_eq!(h.cols, self.cols, "Deflator::compute: cols");
        let mut energy = std::mem::take(&mut self.column_energy);
        energy.fill(0.0);
        for r in 0..h.rows {
            accumulate_energy(&mut energy, h.row(r));
        }
        self.compute_with_energy(h, &energy);
        self.column_energy = energy;
    }

    /// [`Deflator::compute`] given the column energies of `h`,
    /// `column_energy[k] = sum_r |H[r,k]|^2` accumulated row by row from zero
    /// in f64 ([`accumulate_energy`]; a caller that already passes over the
    /// frame folds them into that pass). Same bits as `compute`.
    ///
    /// # Panics
    /// If `h` is not `rows x cols` or `column_energy` is not `cols` long.
    pub fn compute_with_energy(&mut self, h: &MatrixView, column_energy: &[f64]) {
        assert_eq!(h.rows, self.rows, "Deflator::compute: rows");
        assert_eq!(h.cols, self.cols, "Deflator::compute: cols");
        assert_eq!(
            column_energy.len(),
            self.cols,
            "Deflator::compute_with_energy: energies"
        );
        for c in 0..self.rank {
            // Start: strongest column of H_{c-1}.
            let mut best = (0usize, -1.0f64);
            {
                let energy = &mut self.energy;
                energy.copy_from_slice(column_energy);
                for d in 0..c {
                    // |H_{c-1}[:,k]|^2 = |H[:,k]|^2 - sum_d |w_d[k]|^2 (orthonormal u_d).
                    for (e, x) in energy
                        .iter_mut()
                        .zip(&self.w[d * self.cols..(d + 1) * self.cols])
                    {
                        *e -= x.norm_sqr() as f64;
                    }
                }
                for (k, &e) in energy.iter().enumerate() {
                    if e > best.1 {
                        best = (k, e);
                    }
                }
            }
            for r in 0..self.rows {
                self.tmp_rows[r] = h.row(r)[best.0];
            }
            for d in 0..c {
                let ud = &self.u[d * self.rows..(d + 1) * self.rows];
                let wk = self.w[d * self.cols + best.0];
                for (t, &x) in self.tmp_rows.iter_mut().zip(ud) {
                    *t -= x * wk;
                }
            }
            if self.normalize_rows() == 0.0 {
                self.tmp_rows.fill(Complex32::new(0.0, 0.0));
                self.tmp_rows[c] = Complex32::new(1.0, 0.0);
            }
            let mut used = 0;
            for _ in 0..self.max_iterations {
                used += 1;
                self.u[c * self.rows..(c + 1) * self.rows].copy_from_slice(&self.tmp_rows);
                self.apply_adjoint(h, c);
                self.apply(h, c);
                if self.normalize_rows() == 0.0 {
                    break;
                }
                let prev = &self.u[c * self.rows..(c + 1) * self.rows];
                let mut ov = Complex64::new(0.0, 0.0);
                for (a, b) in prev.iter().zip(&self.tmp_rows) {
                    let p = a.conj() * b;
                    ov += Complex64::new(p.re as f64, p.im as f64);
                }
                if 1.0 - ov.norm_sqr() < self.tolerance {
                    break;
                }
            }
            self.iterations_used[c] = used;
            if let Some(plan) = self.lowpass.as_mut() {
                plan.apply(&mut self.tmp_rows, &mut self.lowpass_scratch);
                // Re-orthogonalize against the earlier directions, then normalize.
                for d in 0..c {
                    let ud = &self.u[d * self.rows..(d + 1) * self.rows];
                    let p: Complex32 = ud
                        .iter()
                        .zip(&self.tmp_rows)
                        .map(|(a, b)| a.conj() * b)
                        .sum();
                    for (t, a) in self.tmp_rows.iter_mut().zip(ud) {
                        *t -= a * p;
                    }
                }
                if self.normalize_rows() == 0.0 {
                    self.tmp_rows.fill(Complex32::new(0.0, 0.0));
                    self.tmp_rows[0] = Complex32::new(1.0, 0.0);
                }
            }
            self.u[c * self.rows..(c + 1) * self.rows].copy_from_slice(&self.tmp_rows);
            // w_c[k] = sum_r conj(u_c[r]) H_{c-1}[r, k] = conj(H_{c-1}^H u_c)[k].
            self.apply_adjoint(h, c);
            for (wk, v) in self.w[c * self.cols..(c + 1) * self.cols]
                .iter_mut()
                .zip(&self.tmp_cols)
            {
                *wk = v.conj();
            }
        }
    }

    /// Row `r` of the deflated matrix, `H[r,:] - sum_c u_c[r] w_c`, into `out`.
    ///
    /// # Panics
    /// If `row` or `out` is not `cols` long, or `r >= rows`.
    pub fn deflate_row(&self, r: usize, row: &[Complex32], out: &mut [Complex32]) {
        assert_eq!(row.len(), self.cols, "Deflator::deflate_row: row length");
        assert_eq!(out.len(), self.cols, "Deflator::deflate_row: out length");
        out.copy_from_slice(row);
        for c in 0..self.rank {
            let s = -self.u[c * self.rows + r];
            axpy(out, &self.w[c * self.cols..(c + 1) * self.cols], s);
        }
    }

    /// `out = deflated row r * premul` elementwise: [`Deflator::deflate_row`]
    /// followed by the product with `premul`, the same operations (so the
    /// same bits), in one pass for rank 1.
    ///
    /// # Panics
    /// If `row`, `premul` or `out` is not `cols` long, or `r >= rows`.
    pub fn deflate_row_times(
        &self,
        r: usize,
        row: &[Complex32],
        premul: &[Complex32],
        out: &mut [Complex32],
    ) {
        assert_eq!(row.len(), self.cols, "Deflator::deflate_row: row length");
        assert_eq!(out.len(), self.cols, "Deflator::deflate_row: out length");
        assert_eq!(premul.len(), self.cols, "Deflator::deflate_row: premul");
        if self.rank == 1 {
            axpy_mul(out, row, &self.w[..self.cols], -self.u[r], premul);
            return;
        }
        self.deflate_row(r, row, out);
        crate::cplx::mul_in_place(out, premul);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn avx2_and_baseline_axpy_agree_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        let g = Normal::new(0.0f32, 3.0).unwrap();
        let mut c = || Complex32::new(g.sample(&mut rng), g.sample(&mut rng));
        let a: Vec<Complex32> = (0..625).map(|_| c()).collect();
        let y0: Vec<Complex32> = (0..625).map(|_| c()).collect();
        let s = c();
        let bits = |v: &[Complex32]| {
            v.iter()
                .map(|z| (z.re.to_bits(), z.im.to_bits()))
                .collect::<Vec<_>>()
        };
        let (mut x, mut y) = (y0.clone(), y0.clone());
        axpy(&mut x, &a, s);
        axpy_baseline(&mut y, &a, s);
        assert_eq!(bits(&x), bits(&y));
        assert_eq!(x[4].im, y0[4].im + (a[4].re * s.im + a[4].im * s.re));
    }

    #[test]
    fn deflate_row_times_is_deflate_row_then_the_product() {
        let mut rng = ChaCha8Rng::seed_from_u64(13);
        let g = Normal::new(0.0f32, 3.0).unwrap();
        let mut c = || Complex32::new(g.sample(&mut rng), g.sample(&mut rng));
        let (rows, cols) = (8, 37);
        let h: Vec<Complex32> = (0..rows * cols).map(|_| c()).collect();
        let premul: Vec<Complex32> = (0..cols).map(|_| c()).collect();
        let view = MatrixView {
            data: &h,
            rows,
            cols,
            row_stride: cols,
        };
        let bits = |v: &[Complex32]| {
            v.iter()
                .map(|z| (z.re.to_bits(), z.im.to_bits()))
                .collect::<Vec<_>>()
        };
        for rank in 0..3 {
            let mut d = Deflator::new(rows, cols, rank, 4, 1e-9);
            d.compute(&view);
            let mut want = vec![Complex32::new(0.0, 0.0); cols];
            let mut got = want.clone();
            for r in 0..rows {
                let row = &h[r * cols..(r + 1) * cols];
                d.deflate_row(r, row, &mut want);
                for (a, p) in want.iter_mut().zip(&premul) {
                    *a *= p;
                }
                d.deflate_row_times(r, row, &premul, &mut got);
                assert_eq!(bits(&got), bits(&want), "rank {rank} row {r}");
            }
        }
        let (row, w) = (&h[..cols], &h[cols..2 * cols]);
        let s = c();
        let (mut a, mut b) = (vec![Complex32::new(0.0, 0.0); cols], vec![]);
        b.resize(cols, Complex32::new(0.0, 0.0));
        axpy_mul(&mut a, row, w, s, &premul);
        axpy_mul_baseline(&mut b, row, w, s, &premul);
        assert_eq!(bits(&a), bits(&b));
    }

    #[test]
    fn compute_with_energy_is_compute() {
        let mut rng = ChaCha8Rng::seed_from_u64(14);
        let g = Normal::new(0.0f32, 1.0).unwrap();
        let (rows, cols, stride) = (16, 40, 90);
        let h: Vec<Complex32> = (0..rows * stride)
            .map(|i| {
                let s = 5.0 * (i % 7) as f32;
                Complex32::new(s + g.sample(&mut rng), g.sample(&mut rng))
            })
            .collect();
        let view = MatrixView {
            data: &h,
            rows,
            cols,
            row_stride: stride,
        };
        let mut energy = vec![0.0f64; cols];
        let mut mean = vec![Complex32::new(0.0, 0.0); cols];
        let (mut e2, mut m2) = (energy.clone(), mean.clone());
        for r in 0..rows {
            accumulate_mean_energy(&mut mean, &mut energy, view.row(r));
            accumulate_mean_energy_baseline(&mut m2, &mut e2, view.row(r));
        }
        assert_eq!(energy, e2);
        assert_eq!(mean, m2);
        for rank in 1..3 {
            let mut a = Deflator::new(rows, cols, rank, 6, 1e-9);
            let mut b = Deflator::new(rows, cols, rank, 6, 1e-9);
            a.set_slow_time_lowpass(Some(2));
            b.set_slow_time_lowpass(Some(2));
            a.compute(&view);
            b.compute_with_energy(&view, &energy);
            for c in 0..rank {
                assert_eq!(a.u(c), b.u(c));
                assert_eq!(a.w(c), b.w(c));
            }
        }
    }

    #[test]
    fn vector_dot_is_bit_identical_to_the_scalar_reference() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let g = Normal::new(0.0f32, 3.0).unwrap();
        let mut c = || Complex32::new(g.sample(&mut rng), g.sample(&mut rng));
        for len in [0usize, 1, 3, 4, 5, 7, 8, 63, 624, 625] {
            let a: Vec<Complex32> = (0..len).map(|_| c()).collect();
            let b: Vec<Complex32> = (0..len).map(|_| c()).collect();
            let (d, r) = (dot(&a, &b), dot_scalar(&a, &b));
            let a1: Vec<Complex32> = a.iter().rev().copied().collect();
            let (p0, p1) = dot2(&a, &a1, &b);
            let r1 = dot_scalar(&a1, &b);
            let a2: Vec<Complex32> = a.iter().map(|z| z * 0.7).collect();
            let a3: Vec<Complex32> = a1.iter().map(|z| z.conj()).collect();
            if let Some(q) = dot4([&a, &a1, &a2, &a3], &b) {
                let want = [r, r1, dot_scalar(&a2, &b), dot_scalar(&a3, &b)];
                for (g, w) in q.iter().zip(&want) {
                    assert_eq!(
                        (g.re.to_bits(), g.im.to_bits()),
                        (w.re.to_bits(), w.im.to_bits()),
                        "dot4, len {len}"
                    );
                }
            }
            assert_eq!(
                [p0.re, p0.im, p1.re, p1.im].map(f32::to_bits),
                [r.re, r.im, r1.re, r1.im].map(f32::to_bits),
                "dot2, len {len}"
            );
            assert_eq!(
                (d.re.to_bits(), d.im.to_bits()),
                (r.re.to_bits(), r.im.to_bits()),
                "dot, len {len}"
            );
        }
    }
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};
    use std::f64::consts::PI;

    fn tone(ph: f64) -> Complex32 {
        Complex32::new(ph.cos() as f32, ph.sin() as f32)
    }

    /// Energy of the deflated matrix projected on a unit rank-1 pattern `s[r] g[k]`.
    fn residual_on(
        d: &Deflator,
        h: &[Complex32],
        rows: usize,
        cols: usize,
        s: &[Complex32],
        g: &[Complex32],
    ) -> f64 {
        let mut out = vec![Complex32::new(0.0, 0.0); cols];
        let mut acc = Complex64::new(0.0, 0.0);
        for r in 0..rows {
            d.deflate_row(r, &h[r * cols..(r + 1) * cols], &mut out);
            for k in 0..cols {
                let p = out[k] * (s[r] * g[k]).conj();
                acc += Complex64::new(p.re as f64, p.im as f64);
            }
        }
        acc.norm_sqr()
    }

    #[test]
    fn removes_a_static_component_exactly() {
        let (rows, cols) = (64, 624);
        // Static: g[k] varies over tones, constant over slow time.
        let h: Vec<Complex32> = (0..rows)
            .flat_map(|_| (0..cols).map(|k| tone(-2.0 * PI * k as f64 * 106.8 / 4096.0) * 1000.0))
            .collect();
        let view = MatrixView {
            data: &h,
            rows,
            cols,
            row_stride: cols,
        };
        let mut d = Deflator::new(rows, cols, 1, 8, 1e-10);
        d.compute(&view);
        let mut out = vec![Complex32::new(0.0, 0.0); cols];
        let total: f64 = h.iter().map(|z| z.norm_sqr() as f64).sum();
        let mut resid = 0.0;
        for r in 0..rows {
            d.deflate_row(r, &h[r * cols..(r + 1) * cols], &mut out);
            resid += out.iter().map(|z| z.norm_sqr() as f64).sum::<f64>();
        }
        // f32 arithmetic: residual at the single-precision floor.
        assert!(resid / total < 1e-11, "residual {:e}", resid / total);
        // The direction is the constant one, and it converged at once.
        let u0 = d.u(0);
        let want = 1.0 / (rows as f32).sqrt();
        assert!(u0.iter().all(|z| (z.norm() - want).abs() < 1e-5));
        assert!(d.iterations_used()[0] <= 2);
    }

    #[test]
    fn rank_two_cancels_the_target_rank_one_keeps_it() {
        let (rows, cols, stride) = (64, 624, 624 * 2);
        let mut rng = ChaCha8Rng::seed_from_u64(42);
        let noise = Normal::new(0.0f32, 0.01).unwrap();
        let s: Vec<Complex32> = (0..rows)
            .map(|r| tone(2.0 * PI * 0.17 * r as f64) * (1.0 / 8.0))
            .collect();
        let g: Vec<Complex32> = (0..cols)
            .map(|k| tone(-2.0 * PI * k as f64 * 160.0 / 4096.0) * (1.0 / (cols as f32).sqrt()))
            .collect();
        // Strided storage (as one port of a CpiFrame); the other half is garbage.
        let mut h = vec![Complex32::new(7.0, 7.0); rows * stride];
        for r in 0..rows {
            for k in 0..cols {
                let direct = tone(-2.0 * PI * k as f64 * 106.8 / 4096.0) * 100.0;
                let target = s[r] * g[k] * 200.0; // energy 200^2, well under the direct path's
                let n = Complex32::new(noise.sample(&mut rng), noise.sample(&mut rng));
                h[r * stride + k] = direct + target + n;
            }
        }
        let view = MatrixView {
            data: &h,
            rows,
            cols,
            row_stride: stride,
        };
        let compact: Vec<Complex32> = (0..rows)
            .flat_map(|r| h[r * stride..r * stride + cols].iter().copied())
            .collect();
        let before = {
            let mut d0 = Deflator::new(rows, cols, 0, 1, 1e-10);
            d0.compute(&view);
            residual_on(&d0, &compact, rows, cols, &s, &g)
        };
        assert!(
            (before.sqrt() - 200.0).abs() < 3.0,
            "target amplitude {}",
            before.sqrt()
        );
        let mut d1 = Deflator::new(rows, cols, 1, 8, 1e-10);
        d1.compute(&view);
        let k1 = residual_on(&d1, &compact, rows, cols, &s, &g);
        let mut d2 = Deflator::new(rows, cols, 2, 30, 1e-12);
        d2.compute(&view);
        let k2 = residual_on(&d2, &compact, rows, cols, &s, &g);
        // K_c = 1 keeps the target (within 0.5 dB), K_c = 2 cancels it (> 40 dB down).
        assert!(k1 / before > 0.89, "K=1 kept {:.3}", k1 / before);
        assert!(k2 / before < 1e-4, "K=2 kept {:e}", k2 / before);
    }
}

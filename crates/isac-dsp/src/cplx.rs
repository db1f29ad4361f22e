//! Interleaved-complex AVX2 and AVX-512 kernels that keep the scalar reference's bits.
//!
//! The compiler vectorizes `Complex32` loops by splitting real and imaginary
//! parts with shuffles and permutes, which then bound the loop. These kernels
//! work on the interleaved layout instead: a register holds four complex
//! values `[re, im, ..]`, one in-lane swap gives `[im, re, ..]`, and two
//! multiplies and one add per register form the product. Every lane does the
//! scalar formula's multiplications and its one addition or subtraction (IEEE
//! addition commutes, and `a + (-b)` is `a - b`), so the results are the
//! scalar reference's bit for bit (tested below).

use num_complex::Complex32;

/// `out[k] = sum_r conj(rows(r)[k]) * s[r]`, rows added in order from zero,
/// each term `(x.re s.re + x.im s.im, x.re s.im - x.im s.re)` as the scalar
/// `acc += conj(x) * s` computes it (the power iteration's `H^H u`).
///
/// # Panics
/// If a row `rows(r)`, `r < s.len()`, is shorter than `out`.
pub fn conj_combine<'a>(
    rows: impl Fn(usize) -> &'a [Complex32],
    s: &[Complex32],
    out: &mut [Complex32],
) {
    for r in 0..s.len() {
        assert!(
            rows(r).len() >= out.len(),
            "conj_combine: row {r} shorter than the output"
        );
    }
    #[cfg(target_arch = "x86_64")]
    if crate::simd::has_avx512() {
        // SAFETY: the CPU has AVX-512 F and DQ (checked just above); row lengths checked.
        unsafe { avx512::conj_combine(&rows, s, out) };
        return;
    }
    #[cfg(target_arch = "x86_64")]
    if crate::simd::has_avx2() {
        // SAFETY: the CPU has AVX2 (checked just above); row lengths checked.
        unsafe { avx2::conj_combine(&rows, s, out) };
        return;
    }
    conj_combine_scalar(&rows, s, out, 0);
}

/// The scalar reference of [`conj_combine`] from column `from` on.
fn conj_combine_scalar<'a>(
    rows: &impl Fn(usize) -> &'a [Complex32],
    s: &[Complex32],
    out: &mut [Complex32],
    from: usize,
) {
    let out = &mut out[from..];
    out.fill(Complex32::new(0.0, 0.0));
    for (r, &s) in s.iter().enumerate() {
        for (y, x) in out.iter_mut().zip(&rows(r)[from..]) {
            y.re += x.re * s.re + x.im * s.im;
            y.im += x.re * s.im - x.im * s.re;
        }
    }
}

/// `out[i] = a[i] * b[i]` over the shortest of the three, each product
/// `(a.re b.re - a.im b.im, a.re b.im + a.im b.re)` as `Complex32`'s `*`.
pub fn mul_into(out: &mut [Complex32], a: &[Complex32], b: &[Complex32]) {
    let n = out.len().min(a.len()).min(b.len());
    let (out, a, b) = (&mut out[..n], &a[..n], &b[..n]);
    let mut done = 0;
    #[cfg(target_arch = "x86_64")]
    if crate::simd::has_avx512() {
        // SAFETY: the CPU has AVX-512 F (checked just above); all three are `n` long.
        done = unsafe { avx512::mul(out.as_mut_ptr(), a.as_ptr(), b.as_ptr(), n) };
    } else if crate::simd::has_avx2() {
        // SAFETY: the CPU has AVX2 (checked just above); all three are `n` long.
        done = unsafe { avx2::mul(out.as_mut_ptr(), a.as_ptr(), b.as_ptr(), n) };
    }
    for ((o, &x), &y) in out[done..].iter_mut().zip(&a[done..]).zip(&b[done..]) {
        *o = x * y;
    }
}

crate::multiversion! {
    /// `acc[i] += v[i]` over the shorter of the two (element-wise, so the
    /// same bits on every build), 8 or 16 values a register wide.
    pub fn add_assign / add_assign_baseline(acc: &mut [Complex32], v: &[Complex32]) {
        for (a, v) in acc.iter_mut().zip(v) {
            a.re += v.re;
            a.im += v.im;
        }
    }
}

/// `a[i] *= b[i]` over the shorter of the two (the products of [`mul_into`]).
pub fn mul_in_place(a: &mut [Complex32], b: &[Complex32]) {
    let n = a.len().min(b.len());
    let (a, b) = (&mut a[..n], &b[..n]);
    let mut done = 0;
    #[cfg(target_arch = "x86_64")]
    if crate::simd::has_avx512() {
        let p = a.as_mut_ptr();
        // SAFETY: the CPU has AVX-512 F (checked just above); both are `n`
        // long, and each register is loaded before the same place is stored.
        done = unsafe { avx512::mul(p, p, b.as_ptr(), n) };
    } else if crate::simd::has_avx2() {
        let p = a.as_mut_ptr();
        // SAFETY: the CPU has AVX2 (checked just above); both are `n` long, and
        // each register is loaded before the same place is stored.
        done = unsafe { avx2::mul(p, p, b.as_ptr(), n) };
    }
    for (x, &y) in a[done..].iter_mut().zip(&b[done..]) {
        *x *= y;
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use num_complex::Complex32;
    use std::arch::x86_64::*;

    /// Complex values per register (`[re, im] x 4`).
    const PER: usize = 4;
    /// Registers of the output carried through all rows at once.
    const GROUP: usize = 8;

    /// `acc[g] += conj(x) * s` for the `G` registers at `p`, with `a = [s.re,
    /// -s.re, ..]` and `b = [s.im, ..]`: `x * a + swap(x) * b`.
    #[inline(always)]
    unsafe fn step<const G: usize>(acc: &mut [__m256; G], p: *const f32, a: __m256, b: __m256) {
        for (g, acc) in acc.iter_mut().enumerate() {
            // SAFETY (caller): `p` points at `G * PER` complex values.
            let x = unsafe { _mm256_loadu_ps(p.add(2 * PER * g)) };
            let sw = _mm256_permute_ps::<0b10_11_00_01>(x);
            let t = _mm256_add_ps(_mm256_mul_ps(x, a), _mm256_mul_ps(sw, b));
            *acc = _mm256_add_ps(*acc, t);
        }
    }

    /// One output block of `G` registers from column `k0`, over every row.
    #[inline(always)]
    unsafe fn block<'a, const G: usize>(
        rows: &impl Fn(usize) -> &'a [Complex32],
        s: &[Complex32],
        out: &mut [Complex32],
        k0: usize,
    ) {
        let sign = _mm256_setr_ps(0.0, -0.0, 0.0, -0.0, 0.0, -0.0, 0.0, -0.0);
        let mut acc = [_mm256_setzero_ps(); G];
        for (r, s) in s.iter().enumerate() {
            let a = _mm256_xor_ps(_mm256_set1_ps(s.re), sign);
            let b = _mm256_set1_ps(s.im);
            // SAFETY: every row is at least `out.len()` long (checked by the
            // caller) and `k0 + G * PER <= out.len()`.
            unsafe { step::<G>(&mut acc, (rows(r).as_ptr() as *const f32).add(2 * k0), a, b) };
        }
        let o = out.as_mut_ptr() as *mut f32;
        for (g, acc) in acc.iter().enumerate() {
            // SAFETY: as above, inside `out`.
            unsafe { _mm256_storeu_ps(o.add(2 * (k0 + PER * g)), *acc) };
        }
    }

    /// `out[i] = a[i] * b[i]` for the first `n / 4 * 4` values (returned); `out`
    /// may be `a`. Per lane: `addsub(a * dup(b.re), swap(a) * dup(b.im))`.
    ///
    /// # Safety
    /// The CPU must have AVX2, and the three pointers must be valid for `n`
    /// complex values (`out` for writes).
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn mul(
        out: *mut Complex32,
        a: *const Complex32,
        b: *const Complex32,
        n: usize,
    ) -> usize {
        let done = n / PER * PER;
        let (o, a, b) = (out as *mut f32, a as *const f32, b as *const f32);
        for i in (0..done).step_by(PER) {
            // SAFETY: `i + PER <= n` (caller's bounds).
            unsafe {
                let x = _mm256_loadu_ps(a.add(2 * i));
                let y = _mm256_loadu_ps(b.add(2 * i));
                let t1 = _mm256_mul_ps(x, _mm256_moveldup_ps(y));
                let t2 =
                    _mm256_mul_ps(_mm256_permute_ps::<0b10_11_00_01>(x), _mm256_movehdup_ps(y));
                _mm256_storeu_ps(o.add(2 * i), _mm256_addsub_ps(t1, t2));
            }
        }
        done
    }

    /// See [`super::conj_combine`].
    ///
    /// # Safety
    /// The CPU must have AVX2, and every row must be at least `out.len()` long.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn conj_combine<'a>(
        rows: &impl Fn(usize) -> &'a [Complex32],
        s: &[Complex32],
        out: &mut [Complex32],
    ) {
        let n = out.len();
        let grouped = n / (GROUP * PER) * (GROUP * PER);
        let singles = n / PER * PER;
        for k0 in (0..grouped).step_by(GROUP * PER) {
            // SAFETY: `k0 + GROUP * PER <= n`; row lengths from the caller.
            unsafe { block::<GROUP>(rows, s, out, k0) };
        }
        for k0 in (grouped..singles).step_by(PER) {
            // SAFETY: `k0 + PER <= n`.
            unsafe { block::<1>(rows, s, out, k0) };
        }
        super::conj_combine_scalar(rows, s, out, singles);
    }
}

/// The AVX2 kernels' schemes with 512-bit registers (eight complex values
/// each); the same operations per lane, so the same bits.
#[cfg(target_arch = "x86_64")]
mod avx512 {
    use num_complex::Complex32;
    use std::arch::x86_64::*;

    /// Complex values per register (`[re, im] x 8`).
    const PER: usize = 8;
    /// Registers of the output carried through all rows at once.
    const GROUP: usize = 8;

    /// One output block of `G` registers from column `k0`, over every row:
    /// `acc += x * a + swap(x) * b` with `a = [s.re, -s.re, ..]`, `b = [s.im, ..]`.
    #[inline(always)]
    unsafe fn block<'a, const G: usize>(
        rows: &impl Fn(usize) -> &'a [Complex32],
        s: &[Complex32],
        out: &mut [Complex32],
        k0: usize,
    ) {
        let sign = _mm512_castsi512_ps(_mm512_set1_epi64(i64::MIN));
        let mut acc = [_mm512_setzero_ps(); G];
        for (r, s) in s.iter().enumerate() {
            let a = _mm512_xor_ps(_mm512_set1_ps(s.re), sign);
            let b = _mm512_set1_ps(s.im);
            let p = rows(r).as_ptr() as *const f32;
            for (g, acc) in acc.iter_mut().enumerate() {
                // SAFETY: every row is at least `out.len()` long (checked by
                // the caller) and `k0 + G * PER <= out.len()`.
                let x = unsafe { _mm512_loadu_ps(p.add(2 * (k0 + PER * g))) };
                let sw = _mm512_permute_ps::<0b10_11_00_01>(x);
                let t = _mm512_add_ps(_mm512_mul_ps(x, a), _mm512_mul_ps(sw, b));
                *acc = _mm512_add_ps(*acc, t);
            }
        }
        let o = out.as_mut_ptr() as *mut f32;
        for (g, acc) in acc.iter().enumerate() {
            // SAFETY: as above, inside `out`.
            unsafe { _mm512_storeu_ps(o.add(2 * (k0 + PER * g)), *acc) };
        }
    }

    /// `out[i] = a[i] * b[i]` for the first `n / 8 * 8` values (returned);
    /// `out` may be `a`. Per lane the AVX2 kernel's `addsub`: the difference
    /// in the real lanes, the sum in the imaginary ones.
    ///
    /// # Safety
    /// The CPU must have AVX-512 F, and the three pointers must be valid for
    /// `n` complex values (`out` for writes).
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn mul(
        out: *mut Complex32,
        a: *const Complex32,
        b: *const Complex32,
        n: usize,
    ) -> usize {
        let done = n / PER * PER;
        let (o, a, b) = (out as *mut f32, a as *const f32, b as *const f32);
        for i in (0..done).step_by(PER) {
            // SAFETY: `i + PER <= n` (caller's bounds).
            unsafe {
                let x = _mm512_loadu_ps(a.add(2 * i));
                let y = _mm512_loadu_ps(b.add(2 * i));
                let t1 = _mm512_mul_ps(x, _mm512_moveldup_ps(y));
                let t2 =
                    _mm512_mul_ps(_mm512_permute_ps::<0b10_11_00_01>(x), _mm512_movehdup_ps(y));
                let z = _mm512_mask_add_ps(_mm512_sub_ps(t1, t2), 0xAAAA, t1, t2);
                _mm512_storeu_ps(o.add(2 * i), z);
            }
        }
        done
    }

    /// See [`super::conj_combine`].
    ///
    /// # Safety
    /// The CPU must have AVX-512 F and DQ, and every row must be at least
    /// `out.len()` long.
    #[target_feature(enable = "avx512f,avx512dq")]
    pub(super) unsafe fn conj_combine<'a>(
        rows: &impl Fn(usize) -> &'a [Complex32],
        s: &[Complex32],
        out: &mut [Complex32],
    ) {
        let n = out.len();
        let grouped = n / (GROUP * PER) * (GROUP * PER);
        let singles = n / PER * PER;
        for k0 in (0..grouped).step_by(GROUP * PER) {
            // SAFETY: `k0 + GROUP * PER <= n`; row lengths from the caller.
            unsafe { block::<GROUP>(rows, s, out, k0) };
        }
        for k0 in (grouped..singles).step_by(PER) {
            // SAFETY: `k0 + PER <= n`.
            unsafe { block::<1>(rows, s, out, k0) };
        }
        super::conj_combine_scalar(rows, s, out, singles);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    #[test]
    fn products_are_complex32_multiplication_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let g = Normal::new(0.0f32, 3.0).unwrap();
        let mut c = || Complex32::new(g.sample(&mut rng), g.sample(&mut rng));
        let bits = |v: &[Complex32]| {
            v.iter()
                .map(|z| (z.re.to_bits(), z.im.to_bits()))
                .collect::<Vec<_>>()
        };
        for n in [0usize, 1, 3, 4, 5, 303, 1024] {
            let mut a: Vec<Complex32> = (0..n).map(|_| c()).collect();
            // Signed zeros and infinities take the scalar formula's path too.
            if n >= 4 {
                a[1] = Complex32::new(-0.0, 0.0);
                a[2] = Complex32::new(f32::INFINITY, 1.0);
            }
            let b: Vec<Complex32> = (0..n + 2).map(|_| c()).collect();
            let want: Vec<Complex32> = a.iter().zip(&b).map(|(&x, &y)| x * y).collect();
            let mut got = vec![Complex32::new(7.0, 7.0); n];
            mul_into(&mut got, &a, &b);
            assert_eq!(bits(&got), bits(&want), "mul_into, {n}");
            let mut inplace = a.clone();
            mul_in_place(&mut inplace, &b);
            assert_eq!(bits(&inplace), bits(&want), "mul_in_place, {n}");
        }
    }

    #[test]
    fn conj_combine_is_the_scalar_accumulation_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let g = Normal::new(0.0f32, 3.0).unwrap();
        let mut c = || Complex32::new(g.sample(&mut rng), g.sample(&mut rng));
        for (rows, cols, stride) in [
            (64usize, 624usize, 4992usize),
            (3, 7, 9),
            (5, 37, 40),
            (1, 4, 4),
            (2, 0, 3),
        ] {
            let data: Vec<Complex32> = (0..rows * stride).map(|_| c()).collect();
            let s: Vec<Complex32> = (0..rows).map(|_| c()).collect();
            let row = |r: usize| &data[r * stride..r * stride + cols];
            let mut got = vec![Complex32::new(9.0, 9.0); cols];
            conj_combine(row, &s, &mut got);
            let mut want = vec![Complex32::new(0.0, 0.0); cols];
            for (r, &s) in s.iter().enumerate() {
                for (y, x) in want.iter_mut().zip(row(r)) {
                    y.re += x.re * s.re + x.im * s.im;
                    y.im += x.re * s.im - x.im * s.re;
                }
            }
            let bits = |v: &[Complex32]| {
                v.iter()
                    .map(|z| (z.re.to_bits(), z.im.to_bits()))
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(&got), bits(&want), "{rows} x {cols}");
            if cols > 0 {
                let k = cols - 1;
                let z =
                    (0..rows).fold(Complex32::new(0.0, 0.0), |a, r| a + row(r)[k].conj() * s[r]);
                assert!(
                    (got[k] - z).norm() <= 1e-4 * (1.0 + z.norm()),
                    "{rows} x {cols}"
                );
            }
        }
    }
    /// Each SIMD body the CPU can run, called directly (the dispatch takes
    /// only the widest), against the scalar formulas bit for bit.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn every_simd_build_is_the_scalar_reference_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let g = Normal::new(0.0f32, 3.0).unwrap();
        let mut c = || Complex32::new(g.sample(&mut rng), g.sample(&mut rng));
        let bits = |v: &[Complex32]| {
            v.iter()
                .map(|z| (z.re.to_bits(), z.im.to_bits()))
                .collect::<Vec<_>>()
        };
        let (rows, cols) = (5usize, 8 * 64 + 8 * 3 + 5);
        let data: Vec<Complex32> = (0..rows * cols).map(|_| c()).collect();
        let s: Vec<Complex32> = (0..rows).map(|_| c()).collect();
        let b: Vec<Complex32> = (0..cols).map(|_| c()).collect();
        let row = |r: usize| &data[r * cols..(r + 1) * cols];
        let mut want = vec![Complex32::new(0.0, 0.0); cols];
        conj_combine_scalar(&row, &s, &mut want, 0);
        let prod: Vec<Complex32> = row(0).iter().zip(&b).map(|(&x, &y)| x * y).collect();
        type Body = unsafe fn(*mut Complex32, *const Complex32, *const Complex32, usize) -> usize;
        let check = |name: &str, mul: Body, got: Vec<Complex32>| {
            assert_eq!(bits(&got), bits(&want), "{name} conj_combine");
            let mut p = vec![Complex32::new(0.0, 0.0); cols];
            // SAFETY: the caller checked the CPU; all three are `cols` long.
            let done = unsafe { mul(p.as_mut_ptr(), row(0).as_ptr(), b.as_ptr(), cols) };
            assert_eq!(bits(&p[..done]), bits(&prod[..done]), "{name} mul");
            assert!(done >= cols - 8, "{name}: {done} of {cols}");
        };
        if std::arch::is_x86_feature_detected!("avx2") {
            let mut got = vec![Complex32::new(9.0, 9.0); cols];
            // SAFETY: the CPU has AVX2; every row is `cols` long.
            unsafe { avx2::conj_combine(&row, &s, &mut got) };
            check("avx2", avx2::mul, got);
        }
        if std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512dq")
        {
            let mut got = vec![Complex32::new(9.0, 9.0); cols];
            // SAFETY: the CPU has AVX-512 F and DQ; every row is `cols` long.
            unsafe { avx512::conj_combine(&row, &s, &mut got) };
            check("avx512", avx512::mul, got);
        }
    }

    #[test]
    fn sums_are_the_scalar_sums_on_every_build() {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let g = Normal::new(0.0f32, 3.0).unwrap();
        let mut c = || Complex32::new(g.sample(&mut rng), g.sample(&mut rng));
        let v: Vec<Complex32> = (0..627).map(|_| c()).collect();
        let acc: Vec<Complex32> = (0..625).map(|_| c()).collect();
        let (mut a, mut b) = (acc.clone(), acc.clone());
        add_assign(&mut a, &v);
        add_assign_baseline(&mut b, &v);
        for ((x, y), (s, w)) in a.iter().zip(&b).zip(acc.iter().zip(&v)) {
            let want = s + w;
            assert_eq!(
                (x.re.to_bits(), x.im.to_bits()),
                (want.re.to_bits(), want.im.to_bits())
            );
            assert_eq!(
                (x.re.to_bits(), x.im.to_bits()),
                (y.re.to_bits(), y.im.to_bits())
            );
        }
    }
}

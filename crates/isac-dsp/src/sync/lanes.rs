//! The sync's side-by-side kernels: correction phasors of several
//! occasions advanced in parallel lanes, the fit's weights, and the
//! derotation's four chains in one AVX-512 register. Each does the scalar
//! code's operations in its order, so the results are its bits (tested in
//! the parent module).

use super::ToneGrid;
use num_complex::{Complex32, Complex64};

/// Occasions whose phasors [`phasors_many`] advances side by side, one per
/// `f64` lane of an AVX-512 register.
pub(super) const LANES: usize = 8;

crate::multiversion! {
    /// The recurrence of [`super::phasors`] for [`LANES`] occasions at once: lane
    /// `j` starts at `start[j]` and advances by `step[j]`; `out` receives the
    /// first `rows` lanes' `tones`-long rows one after another. Every lane
    /// does the scalar complex product's operations in its order (Rust does
    /// not contract them into an FMA), so each row is [`super::phasors`]' bit for bit.
    pub(super) fn phasor_lanes / phasor_lanes_baseline(
        start: [[f64; LANES]; 2],
        step: [[f64; LANES]; 2],
        rows: usize,
        tones: usize,
        out: &mut [Complex32],
    ) {
        let [mut re, mut im] = start;
        let [sr, si] = step;
        for k in 0..tones {
            for j in 0..rows {
                out[j * tones + k] = Complex32::new(re[j] as f32, im[j] as f32);
            }
            for j in 0..LANES {
                let (a, b) = (re[j] * sr[j] - im[j] * si[j], re[j] * si[j] + im[j] * sr[j]);
                re[j] = a;
                im[j] = b;
            }
        }
    }
}

/// [`super::phasors`] of every occasion of `offsets` (timing s, phase rad), rows of
/// `tones` one after another in `out` (`offsets.len() x tones`), the same
/// bits; the occasions' recurrences run side by side, [`LANES`] at a time,
/// instead of one long chain of dependent multiplies each.
///
/// # Panics
/// If `out` is not `offsets.len() x tones` long.
pub fn phasors_many(grid: ToneGrid, offsets: &[(f64, f64)], tones: usize, out: &mut [Complex32]) {
    assert_eq!(out.len(), offsets.len() * tones, "phasors_many: shape");
    for (chunk, dst) in offsets
        .chunks(LANES)
        .zip(out.chunks_mut(LANES * tones.max(1)))
    {
        let (mut start, mut step) = ([[1.0; LANES], [0.0; LANES]], [[1.0; LANES], [0.0; LANES]]);
        for (j, &(delta_s, phi_rad)) in chunk.iter().enumerate() {
            let (rot, st) = super::phasor_start_step(grid, delta_s, phi_rad);
            (start[0][j], start[1][j]) = (rot.re, rot.im);
            (step[0][j], step[1][j]) = (st.re, st.im);
        }
        phasor_lanes(start, step, chunk.len(), tones, dst);
    }
}

crate::multiversion! {
    /// `out[k] = |z[k]|` (`sqrt(re^2 + im^2)`) over the shorter of the two.
    pub(super) fn magnitudes / magnitudes_baseline(z: &[Complex64], out: &mut [f64]) {
        for (o, v) in out.iter_mut().zip(z) {
            *o = v.norm_sqr().sqrt();
        }
    }
}

#[cfg(target_arch = "x86_64")]
pub(super) mod avx512 {
    use num_complex::Complex64;
    use std::arch::x86_64::*;

    /// `x * y` on four interleaved complex values: per lane the scalar
    /// product's multiplications, its difference in the real lanes and its
    /// (commuted) sum in the imaginary ones.
    #[inline(always)]
    unsafe fn cmul(x: __m512d, y: __m512d) -> __m512d {
        let t1 = _mm512_mul_pd(x, _mm512_movedup_pd(y));
        let t2 = _mm512_mul_pd(
            _mm512_permute_pd::<0b0101_0101>(x),
            _mm512_permute_pd::<0b1111_1111>(y),
        );
        _mm512_mask_add_pd(_mm512_sub_pd(t1, t2), 0xAA, t1, t2)
    }

    /// The four chains of [`super::super::derotate_sums`] over the first
    /// `z.len() / 4 * 4` values (returned), `rot`, `sum` and `mom` carried in
    /// and out.
    ///
    /// # Safety
    /// The CPU must have AVX-512 F.
    #[target_feature(enable = "avx512f")]
    pub(in crate::sync) unsafe fn derotate_chains(
        z: &mut [Complex64],
        rot: &mut [Complex64; 4],
        s4: Complex64,
        sum: &mut [Complex64; 4],
        mom: &mut [Complex64; 4],
    ) -> usize {
        let done = z.len() / 4 * 4;
        // SAFETY: each array is four `Complex64`, i.e. eight `f64`, and `z`
        // holds `done` values from its start.
        unsafe {
            let load = |a: &[Complex64; 4]| _mm512_loadu_pd(a.as_ptr() as *const f64);
            let (mut r, mut su, mut mo) = (load(rot), load(sum), load(mom));
            let step = _mm512_set_pd(s4.im, s4.re, s4.im, s4.re, s4.im, s4.re, s4.im, s4.re);
            let mut idx = _mm512_set_pd(3.0, 3.0, 2.0, 2.0, 1.0, 1.0, 0.0, 0.0);
            let four = _mm512_set1_pd(4.0);
            let p = z.as_mut_ptr() as *mut f64;
            for k in (0..done).step_by(4) {
                let x = cmul(_mm512_loadu_pd(p.add(2 * k)), r);
                _mm512_storeu_pd(p.add(2 * k), x);
                r = cmul(r, step);
                su = _mm512_add_pd(su, x);
                mo = _mm512_add_pd(mo, _mm512_mul_pd(x, idx));
                idx = _mm512_add_pd(idx, four);
            }
            let store = |a: &mut [Complex64; 4], v| _mm512_storeu_pd(a.as_mut_ptr() as *mut f64, v);
            store(rot, r);
            store(sum, su);
            store(mom, mo);
        }
        done
    }
}

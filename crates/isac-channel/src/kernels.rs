//! The synthesis' inner loops as free functions over split real / imaginary
//! `f32` rows, each built twice by [`isac_dsp::multiversion!`] (baseline and
//! AVX2, the same bits: element-wise arithmetic, no reduction, no FMA).

use num_complex::{Complex32, Complex64};

/// Tones per block of the tone-phasor recurrence (16 exact phasors, then one
/// multiply per tone).
const BLOCK: usize = 16;

/// Blocks between exact re-anchors of the recurrence (every 128 tones: no drift).
const ANCHOR_BLOCKS: usize = 8;

isac_dsp::multiversion! {
    /// Tone phasors `exp(j (phase0_rad + k step_rad))` of one path into `tr`, `ti`:
    /// the `BLOCK` phasors of the first block's tones (powers of one exact
    /// step phasor, in f64: within 2e-15 of exact, far below the f32 they are
    /// written as) times each block's base phasor, re-anchored exactly every
    /// `ANCHOR_BLOCKS` blocks. Two sines and cosines per anchor and one for
    /// the step, not one per tone of a block.
    pub(crate) fn tone_phasors / tone_phasors_baseline(
        phase0_rad: f64,
        step_rad: f64,
        tr: &mut [f32],
        ti: &mut [f32],
    ) {
        let step = Complex64::from_polar(1.0, step_rad);
        let mut pw = [Complex64::new(1.0, 0.0); BLOCK];
        for i in 1..BLOCK {
            pw[i] = pw[i - 1] * step;
        }
        let block_step = pw[BLOCK - 1] * step;
        // Anchored exactly at block 0 (and every `ANCHOR_BLOCKS` after).
        let mut base = Complex64::new(1.0, 0.0);
        for (bi, (tr, ti)) in tr.chunks_mut(BLOCK).zip(ti.chunks_mut(BLOCK)).enumerate() {
            if bi % ANCHOR_BLOCKS == 0 {
                let ph = phase0_rad + step_rad * (bi * BLOCK) as f64;
                base = Complex64::from_polar(1.0, ph);
            }
            for ((r, i), w) in tr.iter_mut().zip(ti.iter_mut()).zip(&pw) {
                let z = base * w;
                *r = z.re as f32;
                *i = z.im as f32;
            }
            base *= block_step;
        }
    }
}

isac_dsp::multiversion! {
    /// `acc[p] += steer[p] * tone` for every port row `p` of `acc_re`, `acc_im`
    /// (rows `tones` long, `tones = tr.len()`): one path at a time, the
    /// reference of [`accumulate_rays`].
    #[cfg(test)]
    pub(crate) fn accumulate_ports / accumulate_ports_baseline(
        steer: &[Complex32],
        tr: &[f32],
        ti: &[f32],
        acc_re: &mut [f32],
        acc_im: &mut [f32],
    ) {
        let t = tr.len();
        let rows = acc_re.chunks_mut(t).zip(acc_im.chunks_mut(t));
        for (s, (ar, ai)) in steer.iter().zip(rows) {
            let (sr, si) = (s.re, s.im);
            for ((a, b), (&xr, &xi)) in ar.iter_mut().zip(ai.iter_mut()).zip(tr.iter().zip(ti)) {
                *a += sr * xr - si * xi;
                *b += sr * xi + si * xr;
            }
        }
    }
}

/// Tones per register block of [`accumulate_rays_baseline`].
const LANES: usize = 8;

/// [`accumulate_rays`] in plain Rust, one register block at a time: the
/// path without AVX2, and the reference of the AVX2 kernel. The same
/// operations per element as [`accumulate_ports`] ray after ray, but each
/// block of `LANES` tones of a port row stays in registers over all rays
/// (`steer` is `rays x ports`, `tr`/`ti` are `rays x tones`, `acc_*` are
/// `ports x tones`, `tones = acc_re.len() / ports`).
pub(crate) fn accumulate_rays_baseline(
    steer: &[Complex32],
    ports: usize,
    tr: &[f32],
    ti: &[f32],
    acc_re: &mut [f32],
    acc_im: &mut [f32],
) {
    let t = acc_re.len() / ports;
    let rays = steer.len() / ports;
    let blocks = t / LANES * LANES;
    let rows = acc_re.chunks_exact_mut(t).zip(acc_im.chunks_exact_mut(t));
    for (p, (ar, ai)) in rows.enumerate() {
        for k0 in (0..blocks).step_by(LANES) {
            let mut a: [f32; LANES] = ar[k0..k0 + LANES].try_into().expect("block");
            let mut b: [f32; LANES] = ai[k0..k0 + LANES].try_into().expect("block");
            for r in 0..rays {
                let s = steer[r * ports + p];
                let xr = &tr[r * t + k0..r * t + k0 + LANES];
                let xi = &ti[r * t + k0..r * t + k0 + LANES];
                for l in 0..LANES {
                    a[l] += s.re * xr[l] - s.im * xi[l];
                    b[l] += s.re * xi[l] + s.im * xr[l];
                }
            }
            ar[k0..k0 + LANES].copy_from_slice(&a);
            ai[k0..k0 + LANES].copy_from_slice(&b);
        }
        accumulate_tones(steer, ports, p, blocks, tr, ti, ar, ai);
    }
}

/// Tones `from..` of port row `p` (`ar`, `ai`), tone by tone, rays in order:
/// the tail after the register blocks, in both builds.
#[allow(clippy::too_many_arguments)]
fn accumulate_tones(
    steer: &[Complex32],
    ports: usize,
    p: usize,
    from: usize,
    tr: &[f32],
    ti: &[f32],
    ar: &mut [f32],
    ai: &mut [f32],
) {
    let t = ar.len();
    for k in from..t {
        for r in 0..steer.len() / ports {
            let s = steer[r * ports + p];
            let (xr, xi) = (tr[r * t + k], ti[r * t + k]);
            ar[k] += s.re * xr - s.im * xi;
            ai[k] += s.re * xi + s.im * xr;
        }
    }
}

/// `acc[p] += sum_r steer[r][p] * tone[r]`, rays added in order, with the same
/// operations per element as [`accumulate_ports`] ray after ray (so the same
/// bits as [`accumulate_rays_baseline`]). On AVX2 four 8-tone blocks of a port
/// row stay in registers over all rays: the additions over rays are one
/// dependency chain per block, and four chains keep the adder busy where one
/// waits on its own latency (the compiler does not find this from plain Rust).
pub(crate) fn accumulate_rays(
    steer: &[Complex32],
    ports: usize,
    tr: &[f32],
    ti: &[f32],
    acc_re: &mut [f32],
    acc_im: &mut [f32],
) {
    #[cfg(target_arch = "x86_64")]
    if isac_dsp::simd::has_avx512() {
        // SAFETY: the CPU has AVX-512 F (checked just above).
        unsafe { avx512::accumulate_rays(steer, ports, tr, ti, acc_re, acc_im) };
        return;
    }
    #[cfg(target_arch = "x86_64")]
    if isac_dsp::simd::has_avx2() {
        // SAFETY: the CPU has AVX2 (checked just above).
        unsafe { avx2::accumulate_rays(steer, ports, tr, ti, acc_re, acc_im) };
        return;
    }
    accumulate_rays_baseline(steer, ports, tr, ti, acc_re, acc_im);
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use num_complex::Complex32;
    use std::arch::x86_64::*;

    /// The AVX-512 body of [`super::accumulate_rays`]: the AVX2 body's
    /// scheme with 16-tone blocks, four of them carried through the rays
    /// together, then single 16-tone blocks, then the tones left one by one
    /// (the same operations per element, so the same bits).
    ///
    /// # Safety
    /// The CPU must have AVX-512 F.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn accumulate_rays(
        steer: &[Complex32],
        ports: usize,
        tr: &[f32],
        ti: &[f32],
        acc_re: &mut [f32],
        acc_im: &mut [f32],
    ) {
        let t = acc_re.len() / ports;
        let rays = steer.len() / ports;
        assert!(acc_im.len() >= ports * t && tr.len() >= rays * t && ti.len() >= rays * t);
        let grouped = t / 64 * 64;
        let blocked = t / 16 * 16;
        for p in 0..ports {
            let (ar, ai) = (
                acc_re.as_mut_ptr().add(p * t),
                acc_im.as_mut_ptr().add(p * t),
            );
            // SAFETY (both loops): `k0 + 16 * G <= t` within row `p` of
            // `acc_*` and row `r` of `tr` / `ti`.
            for k0 in (0..grouped).step_by(64) {
                tile::<4>(steer, ports, p, rays, t, k0, tr, ti, ar, ai);
            }
            for k0 in (grouped..blocked).step_by(16) {
                tile::<1>(steer, ports, p, rays, t, k0, tr, ti, ar, ai);
            }
            let (ar, ai) = (
                &mut acc_re[p * t..(p + 1) * t],
                &mut acc_im[p * t..(p + 1) * t],
            );
            super::accumulate_tones(steer, ports, p, blocked, tr, ti, ar, ai);
        }
    }

    /// Tones `k0 .. k0 + 16 G` of port row `p`, `G` 16-tone blocks in registers.
    ///
    /// # Safety
    /// The CPU must have AVX-512 F; `k0 + 16 G <= t`, `ar` / `ai` point at
    /// row `p` of the accumulators, and `tr` / `ti` hold `rays` rows of `t`.
    #[target_feature(enable = "avx512f")]
    #[allow(clippy::too_many_arguments)]
    #[inline]
    unsafe fn tile<const G: usize>(
        steer: &[Complex32],
        ports: usize,
        p: usize,
        rays: usize,
        t: usize,
        k0: usize,
        tr: &[f32],
        ti: &[f32],
        ar: *mut f32,
        ai: *mut f32,
    ) {
        let mut a = [_mm512_setzero_ps(); G];
        let mut b = [_mm512_setzero_ps(); G];
        for g in 0..G {
            a[g] = _mm512_loadu_ps(ar.add(k0 + 16 * g));
            b[g] = _mm512_loadu_ps(ai.add(k0 + 16 * g));
        }
        for r in 0..rays {
            let s = steer[r * ports + p];
            let (sr, si) = (_mm512_set1_ps(s.re), _mm512_set1_ps(s.im));
            let (xr, xi) = (tr.as_ptr().add(r * t + k0), ti.as_ptr().add(r * t + k0));
            for g in 0..G {
                let x = _mm512_loadu_ps(xr.add(16 * g));
                let y = _mm512_loadu_ps(xi.add(16 * g));
                let re = _mm512_sub_ps(_mm512_mul_ps(sr, x), _mm512_mul_ps(si, y));
                let im = _mm512_add_ps(_mm512_mul_ps(sr, y), _mm512_mul_ps(si, x));
                a[g] = _mm512_add_ps(a[g], re);
                b[g] = _mm512_add_ps(b[g], im);
            }
        }
        for g in 0..G {
            _mm512_storeu_ps(ar.add(k0 + 16 * g), a[g]);
            _mm512_storeu_ps(ai.add(k0 + 16 * g), b[g]);
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use num_complex::Complex32;
    use std::arch::x86_64::*;

    /// 8-tone blocks carried through the rays together.
    const GROUP: usize = 4;

    /// The AVX2 body of [`super::accumulate_rays`] (same shapes; the slices
    /// are checked here once, so the loads below stay in bounds).
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn accumulate_rays(
        steer: &[Complex32],
        ports: usize,
        tr: &[f32],
        ti: &[f32],
        acc_re: &mut [f32],
        acc_im: &mut [f32],
    ) {
        let t = acc_re.len() / ports;
        let rays = steer.len() / ports;
        assert!(acc_im.len() >= ports * t && tr.len() >= rays * t && ti.len() >= rays * t);
        let grouped = t / (8 * GROUP) * (8 * GROUP);
        for p in 0..ports {
            let (ar, ai) = (
                acc_re.as_mut_ptr().add(p * t),
                acc_im.as_mut_ptr().add(p * t),
            );
            for k0 in (0..grouped).step_by(8 * GROUP) {
                // SAFETY: `k0 + 32 <= t` within row `p` of `acc_*` and row `r` of `tr`/`ti`.
                let mut a = [_mm256_setzero_ps(); GROUP];
                let mut b = [_mm256_setzero_ps(); GROUP];
                for g in 0..GROUP {
                    a[g] = _mm256_loadu_ps(ar.add(k0 + 8 * g));
                    b[g] = _mm256_loadu_ps(ai.add(k0 + 8 * g));
                }
                for r in 0..rays {
                    let s = steer[r * ports + p];
                    let (sr, si) = (_mm256_set1_ps(s.re), _mm256_set1_ps(s.im));
                    let (xr, xi) = (tr.as_ptr().add(r * t + k0), ti.as_ptr().add(r * t + k0));
                    for g in 0..GROUP {
                        let x = _mm256_loadu_ps(xr.add(8 * g));
                        let y = _mm256_loadu_ps(xi.add(8 * g));
                        let re = _mm256_sub_ps(_mm256_mul_ps(sr, x), _mm256_mul_ps(si, y));
                        let im = _mm256_add_ps(_mm256_mul_ps(sr, y), _mm256_mul_ps(si, x));
                        a[g] = _mm256_add_ps(a[g], re);
                        b[g] = _mm256_add_ps(b[g], im);
                    }
                }
                for g in 0..GROUP {
                    _mm256_storeu_ps(ar.add(k0 + 8 * g), a[g]);
                    _mm256_storeu_ps(ai.add(k0 + 8 * g), b[g]);
                }
            }
            let (ar, ai) = (
                &mut acc_re[p * t..(p + 1) * t],
                &mut acc_im[p * t..(p + 1) * t],
            );
            super::accumulate_tones(steer, ports, p, grouped, tr, ti, ar, ai);
        }
    }
}

isac_dsp::multiversion! {
    /// `out = input * ramp`, tone by tone, for every row (`ramp.0.len()` tones)
    /// of the split inputs; `ramp` is (real, imaginary).
    pub(crate) fn rotate_rows / rotate_rows_baseline(
        ramp: (&[f32], &[f32]),
        in_re: &[f32],
        in_im: &[f32],
        out_re: &mut [f32],
        out_im: &mut [f32],
    ) {
        let (zr, zi) = ramp;
        let t = zr.len();
        let rows = in_re.chunks(t).zip(in_im.chunks(t));
        for ((r_in, i_in), (r_out, i_out)) in rows.zip(out_re.chunks_mut(t).zip(out_im.chunks_mut(t))) {
            for (((&zr, &zi), (&a, &b)), (or, oi)) in zr
                .iter()
                .zip(zi)
                .zip(r_in.iter().zip(i_in))
                .zip(r_out.iter_mut().zip(i_out.iter_mut()))
            {
                *or = a * zr - b * zi;
                *oi = a * zi + b * zr;
            }
        }
    }
}

isac_dsp::multiversion! {
    /// In place `acc *= ramp`, tone by tone, for every row (`ramp.0.len()`
    /// tones); `ramp` is (real, imaginary), as for [`rotate_rows`].
    pub(crate) fn rotate_rows_in_place / rotate_rows_in_place_baseline(
        ramp: (&[f32], &[f32]),
        re: &mut [f32],
        im: &mut [f32],
    ) {
        let (zr, zi) = ramp;
        let t = zr.len();
        for (re, im) in re.chunks_mut(t).zip(im.chunks_mut(t)) {
            for ((a, b), (&zr, &zi)) in re.iter_mut().zip(im.iter_mut()).zip(zr.iter().zip(zi)) {
                let (x, y) = (*a, *b);
                *a = x * zr - y * zi;
                *b = x * zi + y * zr;
            }
        }
    }
}

isac_dsp::multiversion! {
    /// `out[k] = (re[k] + sigma w[2k], im[k] + sigma w[2k + 1])`: one port's
    /// occasion with its noise, interleaved into the frame.
    pub(crate) fn write_noisy / write_noisy_baseline(
        re: &[f32],
        im: &[f32],
        sigma: f32,
        normals: &[f32],
        out: &mut [Complex32],
    ) {
        for (((o, &a), &b), w) in out.iter_mut().zip(re).zip(im).zip(normals.chunks_exact(2)) {
            *o = Complex32::new(a + sigma * w[0], b + sigma * w[1]);
        }
    }
}

isac_dsp::multiversion! {
    /// `out[k] = (re[k], im[k])`: one port's occasion interleaved into the frame.
    pub(crate) fn write_clean / write_clean_baseline(re: &[f32], im: &[f32], out: &mut [Complex32]) {
        for ((o, &a), &b) in out.iter_mut().zip(re).zip(im) {
            *o = Complex32::new(a, b);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bits(v: &[f32]) -> Vec<u32> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    fn cbits(v: &[Complex32]) -> Vec<(u32, u32)> {
        v.iter().map(|z| (z.re.to_bits(), z.im.to_bits())).collect()
    }

    fn row(n: usize, seed: f32) -> Vec<f32> {
        (0..n)
            .map(|i| (i as f32 * seed).sin() * (1.0 + seed))
            .collect()
    }

    const T: usize = 624;

    #[test]
    fn tone_phasors_builds_agree_and_match_the_exact_phasor() {
        let step = -2.0 * std::f64::consts::PI * 60e3 * 2.1e-7;
        let (mut a, mut b) = (vec![0.0; T], vec![0.0; T]);
        let (mut c, mut d) = (vec![0.0; T], vec![0.0; T]);
        tone_phasors(0.7, step, &mut a, &mut b);
        tone_phasors_baseline(0.7, step, &mut c, &mut d);
        assert_eq!((bits(&a), bits(&b)), (bits(&c), bits(&d)));
        // Every tone, for this step and for one near the Nyquist edge.
        for step in [step, 3.1] {
            tone_phasors(0.7, step, &mut a, &mut b);
            for k in 0..T {
                let z = Complex64::from_polar(1.0, 0.7 + step * k as f64);
                assert!((a[k] as f64 - z.re).abs() < 1e-6 && (b[k] as f64 - z.im).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn port_and_row_kernels_builds_agree_bit_for_bit() {
        let ports = 8;
        let steer: Vec<Complex32> = (0..ports)
            .map(|p| Complex32::new((p as f32).cos(), (p as f32 * 0.3).sin()))
            .collect();
        let (tr, ti) = (row(T, 0.11), row(T, 0.29));
        let (mut ar, mut ai) = (row(ports * T, 0.013), row(ports * T, 0.017));
        let (mut br, mut bi) = (ar.clone(), ai.clone());
        accumulate_ports(&steer, &tr, &ti, &mut ar, &mut ai);
        accumulate_ports_baseline(&steer, &tr, &ti, &mut br, &mut bi);
        assert_eq!((bits(&ar), bits(&ai)), (bits(&br), bits(&bi)));
        let before = row(ports * T, 0.013)[3 * T + 5];
        assert_eq!(
            br[3 * T + 5],
            before + (steer[3].re * tr[5] - steer[3].im * ti[5])
        );

        // Three rays at once, blocked, against ray after ray (T, T + 3,
        // T + 40 and 64 + 48 + 7 tones: single blocks after the AVX2 or
        // AVX-512 groups, a tone-by-tone remainder, and both).
        for t in [T, T + 3, T + 40, 64 + 48 + 7] {
            let rays = 3;
            let st: Vec<Complex32> = (0..rays * ports)
                .map(|i| Complex32::new((i as f32 * 0.7).cos(), (i as f32 * 0.9).sin()))
                .collect();
            let (xr, xi) = (row(rays * t, 0.21), row(rays * t, 0.43));
            let (mut cr, mut ci) = (row(ports * t, 0.05), row(ports * t, 0.06));
            let (mut dr, mut di) = (cr.clone(), ci.clone());
            let (mut er, mut ei) = (cr.clone(), ci.clone());
            accumulate_rays(&st, ports, &xr, &xi, &mut cr, &mut ci);
            accumulate_rays_baseline(&st, ports, &xr, &xi, &mut er, &mut ei);
            for r in 0..rays {
                let (rr, ri) = (&xr[r * t..(r + 1) * t], &xi[r * t..(r + 1) * t]);
                accumulate_ports(&st[r * ports..(r + 1) * ports], rr, ri, &mut dr, &mut di);
            }
            assert_eq!((bits(&cr), bits(&ci)), (bits(&dr), bits(&di)), "{t} tones");
            assert_eq!((bits(&cr), bits(&ci)), (bits(&er), bits(&ei)), "{t} tones");
            // The AVX2 body too where the dispatch takes the AVX-512 one.
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                let (mut fr, mut fi) = (row(ports * t, 0.05), row(ports * t, 0.06));
                // SAFETY: the CPU has AVX2 (checked just above).
                unsafe { avx2::accumulate_rays(&st, ports, &xr, &xi, &mut fr, &mut fi) };
                assert_eq!((bits(&fr), bits(&fi)), (bits(&er), bits(&ei)), "{t} tones");
            }
        }

        let (zr, zi): (Vec<f32>, Vec<f32>) =
            (0..T).map(|k| ((k as f32).cos(), (k as f32).sin())).unzip();
        let (mut or, mut oi) = (vec![0.0; ports * T], vec![0.0; ports * T]);
        let (mut pr, mut pi) = (vec![0.0; ports * T], vec![0.0; ports * T]);
        rotate_rows((&zr, &zi), &ar, &ai, &mut or, &mut oi);
        rotate_rows_baseline((&zr, &zi), &ar, &ai, &mut pr, &mut pi);
        assert_eq!((bits(&or), bits(&oi)), (bits(&pr), bits(&pi)));
        rotate_rows_in_place((&zr, &zi), &mut ar, &mut ai);
        rotate_rows_in_place_baseline((&zr, &zi), &mut br, &mut bi);
        assert_eq!((bits(&ar), bits(&ai)), (bits(&br), bits(&bi)));
        assert_eq!((bits(&ar), bits(&ai)), (bits(&or), bits(&oi)));

        let w = row(2 * T, 0.7);
        let mut x = vec![Complex32::new(0.0, 0.0); T];
        let mut y = x.clone();
        write_noisy(&ar[..T], &ai[..T], 0.25, &w, &mut x);
        write_noisy_baseline(&ar[..T], &ai[..T], 0.25, &w, &mut y);
        assert_eq!(cbits(&x), cbits(&y));
        assert_eq!(
            x[7],
            Complex32::new(ar[7] + 0.25 * w[14], ai[7] + 0.25 * w[15])
        );
        write_clean(&ar[..T], &ai[..T], &mut x);
        write_clean_baseline(&ar[..T], &ai[..T], &mut y);
        assert_eq!(cbits(&x), cbits(&y));
        assert_eq!(x[9], Complex32::new(ar[9], ai[9]));
    }
}

//! Per-occasion timing and common-phase estimation against a reference
//! (the receiver synchronising each SRS occasion to the direct path).
//!
//! A timing offset `delta` multiplies tone `k` (baseband frequency
//! `f_k = f_0 + k df`) by `e^{-j 2 pi f_k delta}`; a carrier-frequency offset
//! adds a phase `phi` common to every tone and port of the occasion. Against
//! a reference `R[p][k]` dominated by the static direct path,
//! `z[k] = sum_p H[p][k] conj(R[p][k])` then has a linear phase in `k`:
//!
//! ```text
//! delta = -arg( sum_k z[k+1] conj(z[k]) ) / (2 pi df)      (|delta| < 1 / (2 df))
//! phi   =  arg( sum_k z[k] e^{+j 2 pi f_k delta} )
//! ```
//!
//! and [`correct`] multiplies the occasion by `e^{+j 2 pi f_k delta - j phi}`.
//! Static paths become identical across occasions again; moving echoes keep
//! their Doppler, because only what is common to all paths is removed.

use num_complex::{Complex32, Complex64};
use std::f64::consts::PI;

mod lanes;

pub use lanes::phasors_many;
use lanes::{magnitudes, LANES};

/// Uniform tone grid: `f_k = first_hz + k * spacing_hz`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToneGrid {
    /// Baseband frequency of tone 0, Hz.
    pub first_hz: f64,
    /// Spacing between tones, Hz.
    pub spacing_hz: f64,
}

/// Timing offset (s) and common phase (rad) of one occasion against `reference`.
/// Both are `ports x tones` with tones fastest; `z` is caller scratch of `tones` values
/// (the port products' scratch is allocated per call; [`OccasionSync`] holds its own).
///
/// The lag-1 slope above is only a coarse start (its error is amplified
/// `tones / 2` times at the band edges); it is refined by up to three weighted
/// least-squares fits of a line to the residual phase of `z[k]`, linearised
/// about the centred phase (`|y| ph ~ Im y`, no arctangent per tone), which
/// reach the efficient `sqrt(12 / (K^3 SNR))` slope precision at 10 dB per
/// tone (tested); below about 8 dB per tone the coarse start breaks down.
///
/// # Panics
/// If the lengths differ or are not a multiple of `tones`, `tones < 2`, or `z` is not `tones` long.
pub fn estimate(
    occasion: &[Complex32],
    reference: &[Complex32],
    tones: usize,
    grid: ToneGrid,
    z: &mut [Complex64],
) -> (f64, f64) {
    assert_eq!(
        occasion.len(),
        reference.len(),
        "sync::estimate: lengths differ"
    );
    assert!(
        tones >= 2 && occasion.len().is_multiple_of(tones),
        "sync::estimate: shape"
    );
    assert_eq!(z.len(), tones, "sync::estimate: scratch length");
    let conj: Vec<Complex32> = reference.iter().map(|r| r.conj()).collect();
    let (mut row, mut acc) = (
        vec![Complex32::new(0.0, 0.0); tones],
        vec![Complex32::new(0.0, 0.0); tones],
    );
    port_sum(occasion, &conj, &mut row, &mut acc, z);
    fit(z, grid, &mut vec![0.0; tones])
}

/// `z[k] = sum_p occasion[p][k] conj_reference[p][k]` (the reference held
/// conjugated, so each port's products are one vector multiply,
/// [`crate::cplx`]), the ports summed in `f32` in `acc` and widened once;
/// `row` is one port's scratch. All three are `tones` long.
fn port_sum(
    occasion: &[Complex32],
    conj_reference: &[Complex32],
    row: &mut [Complex32],
    acc: &mut [Complex32],
    z: &mut [Complex64],
) {
    let tones = z.len();
    acc.fill(Complex32::new(0.0, 0.0));
    for (h, r) in occasion
        .chunks_exact(tones)
        .zip(conj_reference.chunks_exact(tones))
    {
        crate::cplx::mul_into(row, h, r);
        crate::cplx::add_assign(acc, row);
    }
    for (z, a) in z.iter_mut().zip(acc.iter()) {
        *z = Complex64::new(a.re as f64, a.im as f64);
    }
}

/// Timing offset (s) and common phase (rad) from the tone products `z`
/// ([`estimate`]); `z` is left derotated by the timing found (to within the
/// last, sub-microradian, step).
/// `weights` is scratch of `z.len()` values.
fn fit(z: &mut [Complex64], grid: ToneGrid, weights: &mut [f64]) -> (f64, f64) {
    // The fit's weights are `|z_k|`, which no rotation below changes, so
    // their sums are taken once, beside the coarse lag-1 slope; the square
    // roots (correctly rounded on every build) are taken side by side first.
    magnitudes(z, weights);
    let mut slope = Complex64::new(0.0, 0.0);
    let (mut sw, mut sk, mut skk) = (0.0, 0.0, 0.0);
    for (k, (zk, &w)) in z.iter().zip(weights.iter()).enumerate() {
        let kf = k as f64;
        sw += w;
        sk += w * kf;
        skk += w * kf * kf;
        if k > 0 {
            slope += zk * z[k - 1].conj();
        }
    }
    let den = sw * skk - sk * sk;
    let mut delta = -slope.arg() / (2.0 * PI * grid.spacing_hz);
    // `z` is derotated in place by the slope found so far, so each
    // refinement reads the residual phase directly and rotates by its own
    // increment only; each rotation returns the two sums the next fit needs.
    let (mut centre, mut moment) = derotate_sums(z, 2.0 * PI * grid.spacing_hz * delta);
    for _ in 0..3 {
        if den <= 0.0 {
            break;
        }
        // Residual phase `ph_k` centred on the mean direction `c`, weighted
        // `|y_k|` with `y_k = z_k c`, the fit linearised about it:
        // `|y_k| ph_k ~ Im y_k` (no arctangent per tone). Then
        // `sum_k Im y_k = Im(c centre) = 0` and `sum_k k Im y_k = Im(c moment)`,
        // so the weighted line's slope is `sw Im(c moment) / den`.
        let c = centre.conj() / centre.norm_sqr().sqrt().max(f64::MIN_POSITIVE);
        let b = sw * (c * moment).im / den;
        delta -= b / (2.0 * PI * grid.spacing_hz);
        // Converged: the step turns the band edge by under a microradian
        // (the linearised fit's error falls as the cube of the residual
        // phase), so the rotation and the refinements after it change
        // nothing that matters.
        if (b * z.len() as f64).abs() < 1e-6 {
            break;
        }
        (centre, moment) = derotate_sums(z, -b);
    }
    let acc = centre * Complex64::from_polar(1.0, 2.0 * PI * grid.first_hz * delta);
    (delta, acc.arg())
}

/// `z[k] *= e^{j step k}`, returning `sum_k z[k]` and `sum_k k z[k]` after
/// it; the phasor is advanced in four interleaved chains (each by
/// `e^{4 j step}`) so that successive multiplies do not wait on each other.
/// With AVX-512 the four chains are the four complex lanes of one register,
/// each doing the scalar chain's operations (the same bits, tested).
fn derotate_sums(z: &mut [Complex64], step: f64) -> (Complex64, Complex64) {
    derotate_sums_on(z, step, true)
}

/// [`derotate_sums`], its chains in one AVX-512 register when `simd` and
/// the CPU has AVX-512 F, else scalar (the tests compare the two).
#[cfg_attr(not(target_arch = "x86_64"), allow(unused_variables))]
fn derotate_sums_on(z: &mut [Complex64], step: f64, simd: bool) -> (Complex64, Complex64) {
    let zero = Complex64::new(0.0, 0.0);
    let s4 = Complex64::from_polar(1.0, 4.0 * step);
    let mut rot = [0.0, 1.0, 2.0, 3.0].map(|k| Complex64::from_polar(1.0, k * step));
    let (mut sum, mut mom) = ([zero; 4], [zero; 4]);
    let mut base = 0.0;
    let mut done = 0;
    #[cfg(target_arch = "x86_64")]
    if simd && crate::simd::has_avx512() {
        // SAFETY: the CPU has AVX-512 F (checked just above).
        done = unsafe { lanes::avx512::derotate_chains(z, &mut rot, s4, &mut sum, &mut mom) };
        base = done as f64;
    }
    let mut chunks = z[done..].chunks_exact_mut(4);
    for ch in &mut chunks {
        for (j, (zk, r)) in ch.iter_mut().zip(rot.iter_mut()).enumerate() {
            *zk *= *r;
            *r *= s4;
            sum[j] += *zk;
            mom[j] += *zk * (base + j as f64);
        }
        base += 4.0;
    }
    for (j, (zk, r)) in chunks.into_remainder().iter_mut().zip(rot).enumerate() {
        *zk *= r;
        sum[j] += *zk;
        mom[j] += *zk * (base + j as f64);
    }
    (sum.iter().sum(), mom.iter().sum())
}

/// Multiply every port of `occasion` (`ports x tones`) by `e^{+j 2 pi f_k delta - j phi}`
/// in place ([`OccasionSync`] does the same while copying a CPI out).
///
/// # Panics
/// If the length is not a multiple of `tones`.
pub fn correct(
    occasion: &mut [Complex32],
    tones: usize,
    grid: ToneGrid,
    delta_s: f64,
    phi_rad: f64,
) {
    assert!(
        tones > 0 && occasion.len().is_multiple_of(tones),
        "sync::correct: shape"
    );
    let mut phasor = vec![Complex32::new(0.0, 0.0); tones];
    phasors(grid, delta_s, phi_rad, &mut phasor);
    for row in occasion.chunks_exact_mut(tones) {
        crate::cplx::mul_in_place(row, &phasor);
    }
}

/// `out[k] = e^{+j 2 pi f_k delta - j phi}`, the correction of one occasion
/// per tone (the phasor advanced in `f64`, rounded once per tone).
pub fn phasors(grid: ToneGrid, delta_s: f64, phi_rad: f64, out: &mut [Complex32]) {
    let (mut rot, step) = phasor_start_step(grid, delta_s, phi_rad);
    for o in out.iter_mut() {
        *o = Complex32::new(rot.re as f32, rot.im as f32);
        rot *= step;
    }
}

/// The correction phasor at tone 0, `e^{+j 2 pi f_0 delta - j phi}`, and its
/// step from tone to tone, `e^{+j 2 pi df delta}`.
fn phasor_start_step(grid: ToneGrid, delta_s: f64, phi_rad: f64) -> (Complex64, Complex64) {
    (
        Complex64::from_polar(1.0, 2.0 * PI * grid.first_hz * delta_s - phi_rad),
        Complex64::from_polar(1.0, 2.0 * PI * grid.spacing_hz * delta_s),
    )
}

/// `dst = src` times `phasor` on every port row (`ports x tones`, tones fastest).
///
/// # Panics
/// If `src` and `dst` differ in length or it is not a multiple of `phasor`'s.
pub fn apply(src: &[Complex32], dst: &mut [Complex32], phasor: &[Complex32]) {
    assert_eq!(src.len(), dst.len(), "sync::apply: lengths differ");
    assert!(
        !phasor.is_empty() && src.len().is_multiple_of(phasor.len()),
        "sync::apply: shape"
    );
    for (s, d) in src
        .chunks_exact(phasor.len())
        .zip(dst.chunks_exact_mut(phasor.len()))
    {
        crate::cplx::mul_into(d, s, phasor);
    }
}

/// Two-pass per-occasion synchronisation of a CPI (`occasions x ports x
/// tones`, tones fastest): each occasion's timing and phase against
/// occasion 0, then against the mean of the occasions so corrected, both
/// estimated on every port (the port sum against the reference points a beam
/// at the direct path, so an echo from another direction moves the estimate
/// less than on a few ports); each occasion is then
/// corrected once, by the sum of its two offsets, as it is copied out.
/// The input is read twice and written once; no corrected copy is kept.
/// The occasions go [`LANES`] at a time, so their correction phasors are
/// formed side by side ([`phasors_many`]) while the block is in cache; the
/// first pass's phasors are kept for the second.
#[derive(Debug, Clone)]
pub struct OccasionSync {
    occasions: usize,
    ports: usize,
    tones: usize,
    grid: ToneGrid,
    reference: Vec<Complex32>,
    mean: Vec<Complex32>,
    offsets: Vec<(f64, f64)>,
    /// The first pass's correction of every occasion (`occasions x tones`).
    first: Vec<Complex32>,
    /// One block's final corrections (`LANES x tones`).
    block: Vec<Complex32>,
    /// One port's products, and their sum over ports.
    row: Vec<Complex32>,
    acc: Vec<Complex32>,
    z: Vec<Complex64>,
    /// The fit's weights `|z_k|`.
    weights: Vec<f64>,
}

impl OccasionSync {
    /// The plan of one CPI shape.
    ///
    /// # Panics
    /// If a dimension is zero or `tones < 2`.
    pub fn new(occasions: usize, ports: usize, tones: usize, grid: ToneGrid) -> OccasionSync {
        assert!(
            occasions > 0 && ports > 0 && tones >= 2,
            "OccasionSync: shape"
        );
        let m = ports * tones;
        let zero = Complex32::new(0.0, 0.0);
        OccasionSync {
            occasions,
            ports,
            tones,
            grid,
            reference: vec![zero; m],
            mean: vec![zero; m],
            offsets: vec![(0.0, 0.0); occasions],
            first: vec![zero; occasions * tones],
            block: vec![zero; LANES * tones],
            row: vec![zero; tones],
            acc: vec![zero; tones],
            z: vec![Complex64::new(0.0, 0.0); tones],
            weights: vec![0.0; tones],
        }
    }

    /// Write `input` synchronised into `out`; returns each occasion's
    /// timing offset (s) and phase (rad) removed.
    ///
    /// # Panics
    /// If either is not `occasions x ports x tones` long.
    pub fn run(&mut self, input: &[Complex32], out: &mut [Complex32]) -> &[(f64, f64)] {
        let (tones, block) = (self.tones, self.ports * self.tones);
        let n = self.occasions * block;
        assert!(
            input.len() == n && out.len() == n,
            "OccasionSync::run: shape"
        );
        // The references are held conjugated, so each port's products are one
        // vector multiply ([`crate::cplx`]); their scale does not matter (the
        // fit reads only the phase of `z`), so the mean is a plain sum.
        for (r, h) in self.reference.iter_mut().zip(&input[..block]) {
            *r = h.conj();
        }
        self.mean.fill(Complex32::new(0.0, 0.0));
        for (b, occs) in input.chunks(LANES * block).enumerate() {
            let (k0, count) = (b * LANES, occs.len() / block);
            for (j, occ) in occs.chunks_exact(block).enumerate() {
                self.form_z(occ, false);
                self.offsets[k0 + j] = fit(&mut self.z, self.grid, &mut self.weights);
            }
            let first = &mut self.first[k0 * tones..(k0 + count) * tones];
            phasors_many(self.grid, &self.offsets[k0..k0 + count], tones, first);
            // The sum of the occasions corrected by the first pass, in
            // occasion order, while the block is in cache (no corrected copy
            // is kept).
            for (occ, phasor) in occs.chunks_exact(block).zip(first.chunks_exact(tones)) {
                for (a, h) in self
                    .mean
                    .chunks_exact_mut(tones)
                    .zip(occ.chunks_exact(tones))
                {
                    crate::cplx::mul_into(&mut self.row, h, phasor);
                    crate::cplx::add_assign(a, &self.row);
                }
            }
        }
        for r in self.mean.iter_mut() {
            *r = r.conj();
        }
        for (b, (occs, dsts)) in input
            .chunks(LANES * block)
            .zip(out.chunks_mut(LANES * block))
            .enumerate()
        {
            let (k0, count) = (b * LANES, occs.len() / block);
            for (j, occ) in occs.chunks_exact(block).enumerate() {
                // Against the mean, the first pass's correction `c[k]` of this
                // occasion factors out of the port sum: `z[k] = c[k] sum_p
                // H[p][k] conj(mean[p][k])`.
                let k = k0 + j;
                let (d1, p1) = self.offsets[k];
                self.form_z(occ, true);
                let c = &self.first[k * tones..(k + 1) * tones];
                for (zk, c) in self.z.iter_mut().zip(c) {
                    *zk *= Complex64::new(c.re as f64, c.im as f64);
                }
                let (d2, p2) = fit(&mut self.z, self.grid, &mut self.weights);
                self.offsets[k] = (d1 + d2, p1 + p2);
            }
            let phasors = &mut self.block[..count * tones];
            phasors_many(self.grid, &self.offsets[k0..k0 + count], tones, phasors);
            for ((occ, dst), phasor) in occs
                .chunks_exact(block)
                .zip(dsts.chunks_exact_mut(block))
                .zip(phasors.chunks_exact(tones))
            {
                apply(occ, dst, phasor);
            }
        }
        &self.offsets
    }

    /// [`port_sum`] of `occ` against the conjugated reference (the mean when
    /// `against_mean`).
    fn form_z(&mut self, occ: &[Complex32], against_mean: bool) {
        let reference = if against_mean {
            &self.mean
        } else {
            &self.reference
        };
        port_sum(occ, reference, &mut self.row, &mut self.acc, &mut self.z);
    }
}

#[cfg(test)]
mod tests {
    use super::lanes::{magnitudes_baseline, phasor_lanes, phasor_lanes_baseline};
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The tone grid of the tests (624 tones of 60 kHz).
    const GRID: ToneGrid = ToneGrid {
        first_hz: -18.69e6,
        spacing_hz: 60e3,
    };

    /// One occasion of a direct path at 434.6 ns on `ports` ports, each with
    /// its own phase (`ports x tones` on [`GRID`]).
    fn direct_path(ports: usize, tones: usize) -> Vec<Complex32> {
        let tau = 434.6e-9;
        (0..ports)
            .flat_map(|p| {
                (0..tones).map(move |k| {
                    let f = GRID.first_hz + k as f64 * GRID.spacing_hz;
                    let ph = -2.0 * PI * f * tau + 0.4 * p as f64;
                    Complex32::new(ph.cos() as f32, ph.sin() as f32)
                })
            })
            .collect()
    }

    #[test]
    fn the_timing_estimate_is_efficient_at_10_db_per_tone() {
        // One port, unit reference, complex noise of variance 1 / rho per
        // tone: the phase noise is 1 / (2 rho), and a line fit over K tones
        // has a slope variance of 12 / K^3 times it.
        let (tones, rho, trials) = (624usize, 10.0f64, 400usize);
        let grid = ToneGrid {
            first_hz: -18.69e6,
            spacing_hz: 60e3,
        };
        let reference = vec![Complex32::new(1.0, 0.0); tones];
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let sigma = (0.5 / rho).sqrt();
        let delta = 3e-9;
        let mut z = vec![Complex64::new(0.0, 0.0); tones];
        let mut sq = 0.0;
        for _ in 0..trials {
            let mut occ = reference.clone();
            correct(&mut occ, tones, grid, -delta, 0.0);
            for v in occ.iter_mut() {
                let (a, b): (f64, f64) = (rng.gen(), rng.gen());
                let r = sigma * (-2.0 * (1.0 - a).ln()).sqrt();
                let th = 2.0 * PI * b;
                *v += Complex32::new((r * th.cos()) as f32, (r * th.sin()) as f32);
            }
            let (d, _) = estimate(&occ, &reference, tones, grid, &mut z);
            sq += (d - delta).powi(2);
        }
        let std = (sq / trials as f64).sqrt();
        let k = tones as f64;
        let bound = (6.0 / (rho * k * k * k)).sqrt() / (2.0 * PI * grid.spacing_hz);
        let ratio = std / bound;
        eprintln!("std / bound {ratio}");
        assert!((0.85..1.15).contains(&ratio), "std / bound {ratio}");
    }

    #[test]
    fn derotation_equals_the_phasor_of_each_tone_and_returns_its_sums() {
        let step = 0.0123;
        for n in [1usize, 4, 7, 624] {
            let mut z: Vec<Complex64> = (0..n)
                .map(|k| Complex64::new(1.0 + k as f64, -0.5))
                .collect();
            let want: Vec<Complex64> = z
                .iter()
                .enumerate()
                .map(|(k, v)| v * Complex64::from_polar(1.0, step * k as f64))
                .collect();
            let (sum, moment) = derotate_sums(&mut z, step);
            for (a, b) in z.iter().zip(&want) {
                assert!((a - b).norm() < 1e-9 * b.norm(), "{n}: {a} {b}");
            }
            let want_sum: Complex64 = want.iter().sum();
            let want_moment: Complex64 = want.iter().enumerate().map(|(k, v)| v * k as f64).sum();
            assert!(
                (sum - want_sum).norm() < 1e-9 * (1.0 + want_sum.norm()),
                "{n}"
            );
            assert!(
                (moment - want_moment).norm() < 1e-9 * (1.0 + want_moment.norm()),
                "{n}"
            );
        }
    }

    #[test]
    fn recovers_and_removes_timing_and_phase() {
        let tones = 624;
        let grid = GRID;
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let reference = direct_path(8, tones);
        let (delta, phi) = (37e-9, -2.1);
        let mut occ = reference.clone();
        correct(&mut occ, tones, grid, -delta, -phi); // impose e^{-j 2 pi f delta + j phi}
        for z in occ.iter_mut() {
            *z += Complex32::new(rng.gen_range(-0.01..0.01), rng.gen_range(-0.01..0.01));
        }
        let mut z = vec![Complex64::new(0.0, 0.0); tones];
        let (d, p) = estimate(&occ, &reference, tones, grid, &mut z);
        assert!((d - delta).abs() < 2e-12, "delta {d}");
        let dp = (p - phi + PI).rem_euclid(2.0 * PI) - PI;
        assert!(dp.abs() < 1e-3, "phi {p}");
        correct(&mut occ, tones, grid, d, p);
        let err: f32 = occ
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f32::max);
        assert!(err < 0.03, "max error {err}");
    }

    #[test]
    fn a_cpi_with_wandering_timing_and_phase_is_made_static() {
        // Occasions of one static direct path on 8 ports, each with its own
        // timing offset and phase; after the sync every occasion equals
        // occasion 0's (up to the common offset the reference carries).
        let (occasions, ports, tones) = (16, 8, 624);
        let grid = GRID;
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let base = direct_path(ports, tones);
        let offsets: Vec<(f64, f64)> = (0..occasions)
            .map(|n| {
                if n == 0 {
                    (0.0, 0.0)
                } else {
                    (rng.gen_range(-5e-9..5e-9), rng.gen_range(-PI..PI))
                }
            })
            .collect();
        let mut input = Vec::with_capacity(occasions * ports * tones);
        for &(d, p) in &offsets {
            let mut occ = base.clone();
            correct(&mut occ, tones, grid, -d, -p);
            input.extend(occ);
        }
        let mut out = vec![Complex32::new(0.0, 0.0); input.len()];
        let mut sync = OccasionSync::new(occasions, ports, tones, grid);
        let removed = sync.run(&input, &mut out).to_vec();
        for (n, (&(d, _), &(want, _))) in removed.iter().zip(&offsets).enumerate() {
            assert!(
                (d - want).abs() < 1e-12,
                "occasion {n}: delta {d} want {want}"
            );
        }
        let err = out
            .chunks_exact(ports * tones)
            .flat_map(|occ| occ.iter().zip(&base).map(|(a, b)| (a - b).norm()))
            .fold(0.0f32, f32::max);
        assert!(err < 1e-3, "max error {err}");
    }

    /// The pre-blocking sequential two-pass sync, written out from the
    /// module's pieces: [`OccasionSync::run`] must give its bits.
    fn sequential_run(
        input: &[Complex32],
        occasions: usize,
        ports: usize,
        tones: usize,
        grid: ToneGrid,
    ) -> (Vec<Complex32>, Vec<(f64, f64)>) {
        let block = ports * tones;
        let zero = Complex32::new(0.0, 0.0);
        let (mut row, mut acc) = (vec![zero; tones], vec![zero; tones]);
        let mut z = vec![Complex64::new(0.0, 0.0); tones];
        let mut phasor = vec![zero; tones];
        let reference: Vec<Complex32> = input[..block].iter().map(|h| h.conj()).collect();
        let mut mean = vec![zero; block];
        let mut offsets = vec![(0.0, 0.0); occasions];
        for (k, occ) in input.chunks_exact(block).enumerate() {
            port_sum(occ, &reference, &mut row, &mut acc, &mut z);
            offsets[k] = fit(&mut z, grid, &mut vec![0.0; tones]);
            phasors(grid, offsets[k].0, offsets[k].1, &mut phasor);
            for (a, h) in mean.chunks_exact_mut(tones).zip(occ.chunks_exact(tones)) {
                crate::cplx::mul_into(&mut row, h, &phasor);
                for (a, v) in a.iter_mut().zip(&row) {
                    *a += v;
                }
            }
        }
        for r in mean.iter_mut() {
            *r = r.conj();
        }
        let mut out = vec![zero; input.len()];
        for (k, (occ, dst)) in input
            .chunks_exact(block)
            .zip(out.chunks_exact_mut(block))
            .enumerate()
        {
            let (d1, p1) = offsets[k];
            phasors(grid, d1, p1, &mut phasor);
            port_sum(occ, &mean, &mut row, &mut acc, &mut z);
            for (zk, c) in z.iter_mut().zip(&phasor) {
                *zk *= Complex64::new(c.re as f64, c.im as f64);
            }
            let (d2, p2) = fit(&mut z, grid, &mut vec![0.0; tones]);
            offsets[k] = (d1 + d2, p1 + p2);
            phasors(grid, d1 + d2, p1 + p2, &mut phasor);
            apply(occ, dst, &phasor);
        }
        (out, offsets)
    }

    #[test]
    fn phasors_side_by_side_are_each_occasions_own_bits() {
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        let tones = 624;
        for count in [1usize, 7, 8, 13] {
            let offsets: Vec<(f64, f64)> = (0..count)
                .map(|_| (rng.gen_range(-40e-9..40e-9), rng.gen_range(-PI..PI)))
                .collect();
            let mut many = vec![Complex32::new(0.0, 0.0); count * tones];
            phasors_many(GRID, &offsets, tones, &mut many);
            let mut one = vec![Complex32::new(0.0, 0.0); tones];
            for (row, &(d, p)) in many.chunks_exact(tones).zip(&offsets) {
                phasors(GRID, d, p, &mut one);
                assert!(row
                    .iter()
                    .zip(&one)
                    .all(|(a, b)| a.re.to_bits() == b.re.to_bits()
                        && a.im.to_bits() == b.im.to_bits()));
            }
        }
        // The baseline build of the lanes gives the dispatched build's bits.
        let start = [
            [0.3, -0.8, 1.0, 0.0, 0.6, -0.6, 0.1, 0.99],
            [0.9, 0.6, 0.0, 1.0, 0.8, 0.8, -0.99, 0.1],
        ];
        let step = [[0.999; LANES], [0.0447; LANES]];
        let (mut a, mut b) = (
            vec![Complex32::new(0.0, 0.0); LANES * tones],
            vec![Complex32::new(0.0, 0.0); LANES * tones],
        );
        phasor_lanes(start, step, LANES, tones, &mut a);
        phasor_lanes_baseline(start, step, LANES, tones, &mut b);
        assert!(a
            .iter()
            .zip(&b)
            .all(|(x, y)| x.re.to_bits() == y.re.to_bits() && x.im.to_bits() == y.im.to_bits()));
    }

    #[test]
    fn the_blocked_sync_gives_the_sequential_bits() {
        let (ports, tones) = (8, 624);
        let mut rng = ChaCha8Rng::seed_from_u64(23);
        let base = direct_path(ports, tones);
        for occasions in [1usize, 8, 13, 64] {
            let mut input = Vec::with_capacity(occasions * ports * tones);
            for _ in 0..occasions {
                let mut occ = base.clone();
                let (d, p) = (rng.gen_range(-5e-9..5e-9), rng.gen_range(-PI..PI));
                correct(&mut occ, tones, GRID, -d, -p);
                for v in occ.iter_mut() {
                    *v += Complex32::new(rng.gen_range(-0.3..0.3), rng.gen_range(-0.3..0.3));
                }
                input.extend(occ);
            }
            let (want, want_offsets) = sequential_run(&input, occasions, ports, tones, GRID);
            let mut out = vec![Complex32::new(0.0, 0.0); input.len()];
            let mut sync = OccasionSync::new(occasions, ports, tones, GRID);
            let got_offsets = sync.run(&input, &mut out).to_vec();
            assert_eq!(got_offsets, want_offsets, "{occasions} occasions");
            assert!(
                out.iter()
                    .zip(&want)
                    .all(|(a, b)| a.re.to_bits() == b.re.to_bits()
                        && a.im.to_bits() == b.im.to_bits()),
                "{occasions} occasions"
            );
        }
    }

    #[test]
    fn derotation_keeps_the_scalar_chains_bits() {
        let mut rng = ChaCha8Rng::seed_from_u64(29);
        for n in [1usize, 3, 4, 5, 624, 627] {
            let z: Vec<Complex64> = (0..n)
                .map(|_| Complex64::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)))
                .collect();
            let step = rng.gen_range(-0.05..0.05);
            let (mut a, mut b) = (z.clone(), z);
            let got = derotate_sums(&mut a, step);
            let want = derotate_sums_on(&mut b, step, false);
            let bits = |c: Complex64| (c.re.to_bits(), c.im.to_bits());
            assert_eq!(bits(got.0), bits(want.0), "{n}");
            assert_eq!(bits(got.1), bits(want.1), "{n}");
            assert!(a.iter().zip(&b).all(|(x, y)| bits(*x) == bits(*y)), "{n}");
        }
    }

    #[test]
    fn magnitudes_are_the_scalar_square_roots_on_every_build() {
        let mut rng = ChaCha8Rng::seed_from_u64(31);
        let z: Vec<Complex64> = (0..627)
            .map(|_| Complex64::new(rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0)))
            .collect();
        let (mut a, mut b) = (vec![0.0; z.len()], vec![0.0; z.len()]);
        magnitudes(&z, &mut a);
        magnitudes_baseline(&z, &mut b);
        for ((x, y), v) in a.iter().zip(&b).zip(&z) {
            assert_eq!(x.to_bits(), v.norm_sqr().sqrt().to_bits());
            assert_eq!(x.to_bits(), y.to_bits());
        }
    }
}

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

/// Uniform tone grid: `f_k = first_hz + k * spacing_hz`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToneGrid {
    /// Baseband frequency of tone 0, Hz.
    pub first_hz: f64,
    /// Spacing between tones, Hz.
    pub spacing_hz: f64,
}

/// Timing offset (s) and common phase (rad) of one occasion against `reference`.
/// Both are `ports x tones` with tones fastest; `z` is caller scratch of `tones` values.
///
/// The lag-1 slope above is only a coarse start (its error is amplified
/// `tones / 2` times at the band edges); it is refined by three weighted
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
    let ports = occasion.len() / tones;
    z.fill(Complex64::new(0.0, 0.0));
    for p in 0..ports {
        let (h, r) = (
            &occasion[p * tones..(p + 1) * tones],
            &reference[p * tones..(p + 1) * tones],
        );
        for ((zk, a), b) in z.iter_mut().zip(h).zip(r) {
            let v = a * b.conj();
            *zk += Complex64::new(v.re as f64, v.im as f64);
        }
    }
    let mut slope = Complex64::new(0.0, 0.0);
    for k in 1..tones {
        slope += z[k] * z[k - 1].conj();
    }
    let mut delta = -slope.arg() / (2.0 * PI * grid.spacing_hz);
    // `z` is derotated in place by the slope found so far, so each
    // refinement reads the residual phase directly and rotates by its own
    // increment only.
    derotate(z, 2.0 * PI * grid.spacing_hz * delta);
    for _ in 0..3 {
        // Residual phase, centred on its mean direction.
        let centre: Complex64 = z.iter().sum();
        let c = centre.conj() / centre.norm().max(f64::MIN_POSITIVE);
        let (mut sw, mut sk, mut skk, mut sp, mut skp) = (0.0, 0.0, 0.0, 0.0, 0.0);
        // Weights |y_k| on the phase `ph_k`: `w ph` is taken as `Im y_k`
        // (`|y| sin ph`), the fit linearised about the centred phase, which
        // is small where the weight is large; no arctangent per tone.
        for (k, zk) in z.iter().enumerate() {
            let y = zk * c;
            let (w, wph, kf) = (y.norm_sqr().sqrt(), y.im, k as f64);
            sw += w;
            sk += w * kf;
            skk += w * kf * kf;
            sp += wph;
            skp += kf * wph;
        }
        let den = sw * skk - sk * sk;
        if den <= 0.0 {
            break;
        }
        let b = (sw * skp - sk * sp) / den;
        delta -= b / (2.0 * PI * grid.spacing_hz);
        derotate(z, -b);
    }
    let acc: Complex64 = z.iter().sum();
    let acc = acc * Complex64::from_polar(1.0, 2.0 * PI * grid.first_hz * delta);
    (delta, acc.arg())
}

/// `z[k] *= e^{j step k}`, the phasor advanced in four interleaved chains
/// (each by `e^{4 j step}`) so that successive multiplies do not wait on
/// each other.
fn derotate(z: &mut [Complex64], step: f64) {
    let s4 = Complex64::from_polar(1.0, 4.0 * step);
    let mut rot = [0.0, 1.0, 2.0, 3.0].map(|k| Complex64::from_polar(1.0, k * step));
    let mut chunks = z.chunks_exact_mut(4);
    for ch in &mut chunks {
        for (zk, r) in ch.iter_mut().zip(rot.iter_mut()) {
            *zk *= *r;
            *r *= s4;
        }
    }
    for (zk, r) in chunks.into_remainder().iter_mut().zip(rot) {
        *zk *= r;
    }
}

/// Multiply every port of `occasion` (`ports x tones`) by `e^{+j 2 pi f_k delta - j phi}`.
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
    let step = Complex64::from_polar(1.0, 2.0 * PI * grid.spacing_hz * delta_s);
    let mut rot = Complex64::from_polar(1.0, 2.0 * PI * grid.first_hz * delta_s - phi_rad);
    for k in 0..tones {
        let r = Complex32::new(rot.re as f32, rot.im as f32);
        for p in 0..occasion.len() / tones {
            occasion[p * tones + k] *= r;
        }
        rot *= step;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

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
    fn derotation_equals_the_phasor_of_each_tone() {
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
            derotate(&mut z, step);
            for (a, b) in z.iter().zip(&want) {
                assert!((a - b).norm() < 1e-9 * b.norm(), "{n}: {a} {b}");
            }
        }
    }

    #[test]
    fn recovers_and_removes_timing_and_phase() {
        let (ports, tones) = (8, 624);
        let grid = ToneGrid {
            first_hz: -18.69e6,
            spacing_hz: 60e3,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        // Reference: a direct path at 434.6 ns with per-port phases.
        let tau = 434.6e-9;
        let reference: Vec<Complex32> = (0..ports)
            .flat_map(|p| {
                (0..tones).map(move |k| {
                    let f = grid.first_hz + k as f64 * grid.spacing_hz;
                    let ph = -2.0 * PI * f * tau + 0.4 * p as f64;
                    Complex32::new(ph.cos() as f32, ph.sin() as f32)
                })
            })
            .collect();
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
}

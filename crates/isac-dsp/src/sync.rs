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
/// `tones / 2` times at the band edges); it is refined by two weighted
/// least-squares fits of a line to the residual phase of `z[k]`, which reach
/// the efficient `sqrt(12 / (K^3 SNR))` slope precision.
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
    for _ in 0..2 {
        // Residual phase after removing the current slope, centred on its mean direction.
        let step = Complex64::from_polar(1.0, 2.0 * PI * grid.spacing_hz * delta);
        let mut rot = Complex64::new(1.0, 0.0);
        let mut centre = Complex64::new(0.0, 0.0);
        for zk in z.iter() {
            centre += zk * rot;
            rot *= step;
        }
        let c = centre.conj() / centre.norm().max(f64::MIN_POSITIVE);
        let (mut sw, mut sk, mut skk, mut sp, mut skp) = (0.0, 0.0, 0.0, 0.0, 0.0);
        let mut rot = Complex64::new(1.0, 0.0);
        for (k, zk) in z.iter().enumerate() {
            let y = zk * rot * c;
            rot *= step;
            let (w, ph, kf) = (y.norm(), y.arg(), k as f64);
            sw += w;
            sk += w * kf;
            skk += w * kf * kf;
            sp += w * ph;
            skp += w * kf * ph;
        }
        let den = sw * skk - sk * sk;
        if den <= 0.0 {
            break;
        }
        let b = (sw * skp - sk * sp) / den;
        delta -= b / (2.0 * PI * grid.spacing_hz);
    }
    let mut acc = Complex64::new(0.0, 0.0);
    let step = Complex64::from_polar(1.0, 2.0 * PI * grid.spacing_hz * delta);
    let mut rot = Complex64::from_polar(1.0, 2.0 * PI * grid.first_hz * delta);
    for zk in z.iter() {
        acc += zk * rot;
        rot *= step;
    }
    (delta, acc.arg())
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

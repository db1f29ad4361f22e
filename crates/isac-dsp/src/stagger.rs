//! Fold resolution from a staggered SRS pair (`waveform.stagger_offset_s`).
//!
//! Two periodic resources of period `T`, the second `d` later, give two
//! range-Doppler maps of one plan. At an echo's peak cell the second map is
//! the first times `exp(j 2 pi f_D d)` (the Doppler transform is linear and
//! the second resource's slow time is the first's shifted by `d`), so the
//! phase of `sum_p conj(X1_p) X2_p` over the ports (each port weighted by
//! its amplitude, the maximum-ratio combination of the per-port phase
//! differences) is `2 pi f_D d` plus noise: a coarse Doppler unambiguous over
//! `+-1 / (2 d)`, a coarse range rate `-lambda phi / (2 pi d)` over
//! `+-lambda / (2 d)`. The fine (folded) rate `v_f` of the peak cell is
//! exact to a small fraction of a bin but known only modulo `I = lambda / T`;
//! the fold `k = round((v_c - v_f) / I)` puts the unfolded rate
//! `v_f + k I` nearest the coarse one. The fold is right while the coarse
//! phase error stays inside `+-pi d / T` ([`wrong_fold_probability`]).

use num_complex::{Complex32, Complex64};
use std::f64::consts::PI;

/// `arg sum_p conj(first_p) second_p`, rad (`0` for all-zero input).
pub fn pair_phase(first: &[Complex32], second: &[Complex32]) -> f64 {
    let mut z = Complex64::new(0.0, 0.0);
    for (a, b) in first.iter().zip(second) {
        let (a, b) = (
            Complex64::new(a.re as f64, a.im as f64),
            Complex64::new(b.re as f64, b.im as f64),
        );
        z += a.conj() * b;
    }
    z.arg()
}

/// A fine (folded) range rate unfolded by the coarse stagger phase.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unfold {
    /// The unfolded range rate `v_f + k I`, m/s.
    pub range_rate_mps: f64,
    /// The fold `k`.
    pub fold: i32,
    /// The coarse range rate `-lambda phi / (2 pi d)`, m/s.
    pub coarse_mps: f64,
    /// `1 - |v_c - (v_f + k I)| / (I / 2)`: 1 when the coarse rate sits on
    /// the chosen fold, 0 when it is halfway to the next.
    pub margin: f64,
}

/// Unfold `fine_mps` (reported in `[-I/2, I/2)`, `I = lambda / period_s`)
/// with the pair phase `phase_rad` of resources `offset_s` apart.
pub fn unfold(
    fine_mps: f64,
    phase_rad: f64,
    wavelength_m: f64,
    period_s: f64,
    offset_s: f64,
) -> Unfold {
    let interval = wavelength_m / period_s;
    // f_D = phi / (2 pi d); the bistatic range rate is -lambda f_D.
    let coarse_mps = -wavelength_m * phase_rad / (2.0 * PI * offset_s);
    let k = ((coarse_mps - fine_mps) / interval).round();
    let range_rate_mps = fine_mps + k * interval;
    let margin = (1.0 - (coarse_mps - range_rate_mps).abs() / (0.5 * interval)).clamp(0.0, 1.0);
    Unfold {
        range_rate_mps,
        fold: k as i32,
        coarse_mps,
        margin,
    }
}

/// `P(|eta| > psi)` for the phase `eta` of `conj(a) b`, `a` and `b` one
/// phasor each in independent circular complex Gaussian noise at S/N `rho`
/// (signal power over noise power, linear), `0 <= psi <= pi` (Pawula, Rice
/// and Roberts, IEEE Trans. Commun. 1982, the equal-S/N case):
///
/// ```text
/// P(|eta| > psi) = sin(psi) / (2 pi) int_{-pi/2}^{pi/2}
///                  exp(-rho (1 - cos psi cos t)) / (1 - cos psi cos t) dt
/// ```
///
/// (`exp(-rho) / 2` at `psi = pi / 2`, DPSK's bit error rate). With the fold
/// margin `psi = pi d / T` it is the probability of a wrong fold from one port.
pub fn wrong_fold_probability(rho: f64, psi: f64) -> f64 {
    if psi <= 0.0 {
        return 1.0;
    }
    if psi >= PI {
        return 0.0;
    }
    let (s, c) = psi.sin_cos();
    let f = |t: f64| {
        let u = 1.0 - c * t.cos();
        (-rho * u).exp() / u
    };
    // Composite Simpson over [-pi/2, pi/2]; the integrand is smooth (u >= 1 - |cos psi| > 0).
    let n = 2000;
    let h = PI / n as f64;
    let mut acc = f(-PI / 2.0) + f(PI / 2.0);
    for i in 1..n {
        let t = -PI / 2.0 + i as f64 * h;
        acc += if i % 2 == 1 { 4.0 } else { 2.0 } * f(t);
    }
    (s / (2.0 * PI) * acc * h / 3.0).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    const LAMBDA: f64 = 299_792_458.0 / 3319.68e6;
    const T: f64 = 0.01;
    const D: f64 = 0.0015;

    fn phase_of_rate(v: f64) -> f64 {
        let f_d = -v / LAMBDA;
        let p = 2.0 * PI * f_d * D;
        (p + PI).rem_euclid(2.0 * PI) - PI
    }

    fn fold_into(v: f64) -> f64 {
        let i = LAMBDA / T;
        (v + i / 2.0).rem_euclid(i) - i / 2.0
    }

    #[test]
    fn noiseless_pairs_unfold_every_rate_in_the_coarse_interval() {
        let half = LAMBDA / (2.0 * D);
        let i = LAMBDA / T;
        let mut v = -0.95 * half;
        while v < 0.95 * half {
            let u = unfold(fold_into(v), phase_of_rate(v), LAMBDA, T, D);
            assert!((u.range_rate_mps - v).abs() < 1e-9, "{v} -> {u:?}");
            assert_eq!(u.fold, ((v - fold_into(v)) / i).round() as i32);
            assert!(u.margin > 0.999, "{u:?}");
            v += 0.37;
        }
    }

    #[test]
    fn closed_form_is_dpsk_at_a_right_angle() {
        for rho in [0.5, 1.0, 3.0, 8.0] {
            let p = wrong_fold_probability(rho, PI / 2.0);
            assert!((p - 0.5 * (-rho).exp()).abs() < 1e-9, "{rho}: {p}");
        }
        // Monotone in psi and rho.
        assert!(wrong_fold_probability(4.0, 0.3) > wrong_fold_probability(4.0, 0.6));
        assert!(wrong_fold_probability(4.0, 0.47) > wrong_fold_probability(8.0, 0.47));
    }

    /// A wrong fold's rate from noisy one-port pairs matches the closed form
    /// within the binomial 99.9 % interval of the draws.
    #[test]
    fn wrong_fold_rate_matches_the_closed_form() {
        let psi = PI * D / T;
        let mut rng = ChaCha8Rng::seed_from_u64(30);
        for rho_db in [12.0f64, 15.0, 18.0] {
            let rho = 10f64.powf(rho_db / 10.0);
            let sigma = (0.5 / rho).sqrt();
            let n = Normal::new(0.0, sigma).unwrap();
            let draws = 600;
            let v = 14.3;
            let want_k = ((v - fold_into(v)) / (LAMBDA / T)).round() as i32;
            let mut wrong = 0;
            for j in 0..draws {
                let th = 0.7 * j as f64;
                let s1 = Complex64::from_polar(1.0, th);
                let s2 = s1 * Complex64::from_polar(1.0, phase_of_rate(v));
                let mut c = |z: Complex64| {
                    let z = z + Complex64::new(n.sample(&mut rng), n.sample(&mut rng));
                    Complex32::new(z.re as f32, z.im as f32)
                };
                let (a, b) = (c(s1), c(s2));
                let fine = fold_into(v) + 0.0;
                let u = unfold(fine, pair_phase(&[a], &[b]), LAMBDA, T, D);
                if u.fold != want_k {
                    wrong += 1;
                }
            }
            let p = wrong_fold_probability(rho, psi);
            let sd = (p * (1.0 - p) / draws as f64).sqrt();
            let got = wrong as f64 / draws as f64;
            assert!(
                (got - p).abs() <= 3.3 * sd + 1.0 / draws as f64,
                "rho {rho_db} dB: {wrong}/{draws} wrong, closed form {p:.4}"
            );
        }
    }
}

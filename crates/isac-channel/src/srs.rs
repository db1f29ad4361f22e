//! The SRS of TS 38.211 6.4.1.4: low-PAPR base sequence, cyclic shift, comb mapping.
//!
//! * Sequence length `M_ZC = m_SRS * 12 / K_TC` (6.4.1.4.2 with `delta = log2 K_TC`):
//!   624 for 104 PRB on comb 2.
//! * Base sequence (5.2.2.1, `M_ZC >= 36`): `r_{u,v}(n) = x_q(n mod N_ZC)`,
//!   `x_q(m) = exp(-j pi q m (m+1) / N_ZC)`, `N_ZC` the largest prime below
//!   `M_ZC`, `q = floor(qbar + 1/2) + v (-1)^floor(2 qbar)`,
//!   `qbar = N_ZC (u+1) / 31`. Group and sequence hopping are off, so
//!   `u = sequence_group` and `v = 0`. Shorter lengths (`< 36`, not used by any
//!   shipped scenario) are rejected rather than half-implemented: they need the
//!   tabulated phases of 5.2.2.2.
//! * Cyclic shift (5.2.2 / 6.4.1.4.2): `r(n) = exp(j alpha n) r_{u,v}(n)` with
//!   `alpha = 2 pi n_cs / n_cs_max`, `n_cs_max` = 8 (comb 2), 12 (comb 4), 6 (comb 8).
//! * Mapping (6.4.1.4.3): sequence element `k'` goes to subcarrier
//!   `K_TC k' + k_0` with `k_0 = 12 * srs_start_prb + comb_offset`; the baseband
//!   frequency of that tone is [`SrsWaveform::tone_offset_hz`]. One SRS symbol per
//!   occasion, one occasion every `srs_period_s` (10 ms by default).
//!
//! Every element has unit modulus, so the LS estimate `Y / X` divides the
//! sequence out exactly; the frequency-domain synthesis therefore never needs
//! it, and the OFDM path ([`crate::ofdm`]) uses it to be honest.

use crate::error::ChannelError;
use crate::settings::SrsWaveform;
use num_complex::Complex64;
use std::f64::consts::PI;

/// The SRS of one occasion, with the tone mapping.
#[derive(Debug, Clone)]
pub struct SrsSequence {
    /// Sequence values `r(k')`, unit modulus, one per SRS tone.
    pub values: Vec<Complex64>,
    /// Carrier subcarrier index (0 .. 12 * carrier_prbs) of each tone.
    pub subcarriers: Vec<usize>,
    /// Zadoff-Chu prime `N_ZC`.
    pub n_zc: usize,
    /// ZC root `q`.
    pub root_q: usize,
    /// Cyclic shift `alpha`, rad.
    pub alpha_rad: f64,
}

/// Largest prime strictly below `n` (`None` when there is none).
pub fn largest_prime_below(n: usize) -> Option<usize> {
    (2..n).rev().find(|&p| is_prime(p))
}

fn is_prime(p: usize) -> bool {
    if p < 2 {
        return false;
    }
    let mut d = 2;
    while d * d <= p {
        if (p / d) * d == p {
            return false;
        }
        d += 1;
    }
    true
}

/// Maximum number of cyclic shifts for a transmission comb (Table 6.4.1.4.3-1).
pub fn max_cyclic_shifts(comb: usize) -> Option<usize> {
    match comb {
        2 => Some(8),
        4 => Some(12),
        8 => Some(6),
        _ => None,
    }
}

/// ZC root `q` for group `u`, base sequence number `v` and prime `n_zc` (5.2.2.1).
pub fn zc_root(u: usize, v: usize, n_zc: usize) -> usize {
    let qbar = n_zc as f64 * (u as f64 + 1.0) / 31.0;
    let sign = if ((2.0 * qbar).floor() as i64) % 2 == 0 {
        1i64
    } else {
        -1
    };
    let q = (qbar + 0.5).floor() as i64 + v as i64 * sign;
    q.rem_euclid(n_zc as i64) as usize
}

/// Low-PAPR sequence `r_{u,v}^{(alpha)}(n)`, `n < m_zc`, for `m_zc >= 36` (5.2.2.1).
pub fn low_papr_sequence(
    m_zc: usize,
    u: usize,
    v: usize,
    alpha_rad: f64,
) -> Result<(Vec<Complex64>, usize, usize), ChannelError> {
    if m_zc < 36 {
        return Err(ChannelError::config(
            "waveform.srs_prbs",
            format!("SRS sequence length {m_zc} < 36 needs the tabulated sequences of TS 38.211 5.2.2.2, which are not implemented"),
        ));
    }
    if u >= 30 {
        return Err(ChannelError::config(
            "waveform.sequence_group",
            "must be below 30",
        ));
    }
    // m_zc >= 36 always has a prime below it.
    let n_zc = largest_prime_below(m_zc).unwrap_or(2);
    let q = zc_root(u, v, n_zc);
    let values = (0..m_zc)
        .map(|n| {
            let m = (n % n_zc) as u64;
            // q m (m+1) mod 2 N_ZC keeps the phase argument small and exact.
            let e = (q as u64 * ((m * (m + 1)) % (2 * n_zc as u64))) % (2 * n_zc as u64);
            let zc = -PI * e as f64 / n_zc as f64;
            Complex64::from_polar(1.0, zc + alpha_rad * n as f64)
        })
        .collect();
    Ok((values, n_zc, q))
}

impl SrsSequence {
    /// The SRS of a validated waveform (single port, hopping off).
    pub fn for_waveform(w: &SrsWaveform) -> Result<Self, ChannelError> {
        let n_cs_max = max_cyclic_shifts(w.comb).ok_or_else(|| {
            ChannelError::config(
                "waveform.comb",
                format!("must be 2, 4 or 8, got {}", w.comb),
            )
        })?;
        if w.cyclic_shift >= n_cs_max {
            return Err(ChannelError::config(
                "waveform.cyclic_shift",
                format!("must be below {n_cs_max} for comb {}", w.comb),
            ));
        }
        let alpha_rad = 2.0 * PI * w.cyclic_shift as f64 / n_cs_max as f64;
        let m_zc = w.srs_tones;
        let (values, n_zc, root_q) = low_papr_sequence(m_zc, w.sequence_group, 0, alpha_rad)?;
        let k0 = 12 * w.srs_start_prb + w.comb_offset;
        let subcarriers = (0..m_zc).map(|k| k0 + w.comb * k).collect();
        Ok(SrsSequence {
            values,
            subcarriers,
            n_zc,
            root_q,
            alpha_rad,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn primes() {
        assert_eq!(largest_prime_below(624), Some(619));
        assert_eq!(largest_prime_below(36), Some(31));
        assert_eq!(largest_prime_below(72), Some(71));
        assert_eq!(largest_prime_below(2), None);
    }

    #[test]
    fn root_closed_form() {
        // u = 0: qbar = 619/31 = 19.968, q = floor(20.468) = 20.
        assert_eq!(zc_root(0, 0, 619), 20);
        // u = 29: qbar = 619 * 30 / 31 = 599.03, q = 599; v = 1 and
        // floor(2 qbar) = 1198 even -> q + 1.
        assert_eq!(zc_root(29, 0, 619), 599);
        assert_eq!(zc_root(29, 1, 619), 600);
    }

    #[test]
    fn sequence_is_unit_modulus_zc_with_ideal_periodic_autocorrelation() {
        let (r, n_zc, q) = low_papr_sequence(624, 3, 0, 0.0).unwrap();
        assert_eq!(r.len(), 624);
        assert!(r.iter().all(|z| (z.norm() - 1.0).abs() < 1e-12));
        // Direct formula at a few points.
        for m in [0usize, 1, 7, 300, 618] {
            let want = Complex64::from_polar(1.0, -PI * (q * m * (m + 1)) as f64 / n_zc as f64);
            assert!((r[m] - want).norm() < 1e-9, "m={m}");
        }
        // Cyclic extension: element N_ZC repeats element 0.
        assert!((r[n_zc] - r[0]).norm() < 1e-12);
        // The first N_ZC samples are a prime-length ZC: zero periodic
        // autocorrelation at every non-zero lag.
        for lag in [1usize, 5, 100] {
            let c: Complex64 = (0..n_zc).map(|m| r[(m + lag) % n_zc] * r[m].conj()).sum();
            assert!(c.norm() < 1e-6 * n_zc as f64, "lag {lag}: {}", c.norm());
        }
    }

    #[test]
    fn cyclic_shift_is_a_linear_phase() {
        let (r0, ..) = low_papr_sequence(624, 0, 0, 0.0).unwrap();
        let a = 2.0 * PI * 3.0 / 8.0;
        let (r3, ..) = low_papr_sequence(624, 0, 0, a).unwrap();
        for n in [0usize, 1, 100, 623] {
            assert!((r3[n] - r0[n] * Complex64::from_polar(1.0, a * n as f64)).norm() < 1e-9);
        }
    }

    #[test]
    fn short_length_is_an_error() {
        assert!(low_papr_sequence(24, 0, 0, 0.0).is_err());
    }
}

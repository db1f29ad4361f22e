//! Calibrated thermal noise and the seeded random streams.
//!
//! # Normalisation
//!
//! The frame holds the LS channel estimate `H = Y / X` with the SRS tone
//! amplitude `|X|^2 = P_tone = P_tx / N_tones` (the UE's power spread evenly
//! over its SRS tones). A path of complex amplitude `g` (`|g|^2` = received /
//! transmitted power) therefore contributes `|H| = |g|`, and the receiver's
//! thermal noise on one tone, `N_tone = k T_0 B_scs F` over that tone's
//! subcarrier bandwidth `B_scs = scs`, appears in `H` with variance
//! `N_tone / P_tone` (complex, circular). The per-tone SNR of a path is then
//! `|g|^2 P_tone / N_tone`, exactly what the link budget prints.
//!
//! # Determinism
//!
//! The noise of port `p` in CPI `k` is drawn from eight interleaved
//! xoshiro128++ generators ([`crate::stream`]) keyed by a hash of `(seed, k, p)`
//! through the Box-Muller transform of [`crate::boxmuller`], in the order
//! (occasion, tone, re/im), so it is a pure function of those three: runs that differ only in
//! targets, path switches or tracker settings see identical noise, and any CPI
//! can be synthesized on its own. Impairments and the realism effects use
//! separate ChaCha8 streams keyed by `(seed, k)` and never disturb the noise.

use isac_types::consts::{db_to_lin, BOLTZMANN_J_PER_K, NOISE_TEMPERATURE_K};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::stream::LaneRng;

/// Thermal noise power `k T_0 B F` over `bandwidth_hz` at noise figure `nf_db`, W.
pub fn noise_power_w(bandwidth_hz: f64, nf_db: f64) -> f64 {
    BOLTZMANN_J_PER_K * NOISE_TEMPERATURE_K * bandwidth_hz * db_to_lin(nf_db)
}

/// Watts to dBm.
pub fn w_to_dbm(w: f64) -> f64 {
    10.0 * (w * 1e3).log10()
}

/// dBm to watts.
pub fn dbm_to_w(dbm: f64) -> f64 {
    1e-3 * db_to_lin(dbm)
}

/// Variance of the noise in the normalised channel estimate, `N_tone / P_tone`.
pub fn estimate_noise_variance(scs_hz: f64, nf_db: f64, tx_power_dbm: f64, tones: usize) -> f64 {
    noise_power_w(scs_hz, nf_db) / (dbm_to_w(tx_power_dbm) / tones as f64)
}

fn splitmix64(x: &mut u64) -> u64 {
    *x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *x;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Domain tag of the impairment stream (never a port index).
const IMPAIRMENT_DOMAIN: u64 = u64::MAX;
/// Domain tag of the second SRS resource's impairment stream.
const SECOND_IMPAIRMENT_DOMAIN: u64 = u64::MAX - 2;
/// Domain tag of the realism stream (never a port index).
const REALISM_DOMAIN: u64 = u64::MAX - 1;

fn keyed_rng(seed: u64, cpi: u64, lane: u64) -> ChaCha8Rng {
    let mut s = seed ^ 0x6973_6163_2d63_6831; // "isac-ch1"
    let mut key = [0u8; 32];
    let words = [
        splitmix64(&mut s),
        splitmix64(&mut s) ^ cpi,
        splitmix64(&mut s) ^ lane,
        0,
    ];
    let mut state = words[0] ^ words[1].rotate_left(17) ^ words[2].rotate_left(41);
    for (i, chunk) in key.chunks_mut(8).enumerate() {
        let w = splitmix64(&mut state) ^ words[i];
        chunk.copy_from_slice(&w.to_le_bytes());
    }
    ChaCha8Rng::from_seed(key)
}

/// The noise stream of `(seed, cpi, port)`.
pub fn port_stream(seed: u64, cpi: u64, port: usize) -> LaneRng {
    salted_stream(seed ^ 0x6973_6163_2d6e_7332, cpi, port) // "isac-ns2"
}

/// The noise stream of `(seed, cpi, port)` of the second SRS resource
/// (`waveform.stagger_offset_s`): the first resource's construction under
/// its own salt, so the two resources' noise is independent and the first
/// resource's stream is the one-resource run's.
pub fn second_port_stream(seed: u64, cpi: u64, port: usize) -> LaneRng {
    salted_stream(seed ^ 0x6973_6163_2d73_7432, cpi, port) // "isac-st2"
}

/// The stream keyed by a salted seed, the CPI and the port.
fn salted_stream(mut s: u64, cpi: u64, port: usize) -> LaneRng {
    let a = splitmix64(&mut s);
    let b = splitmix64(&mut s) ^ cpi;
    let c = splitmix64(&mut s) ^ port as u64;
    // Three rounds so that every bit of cpi and port reaches every bit of the key.
    let mut k = a;
    for w in [b, c, a ^ b ^ c] {
        k ^= w;
        k = splitmix64(&mut k);
    }
    LaneRng::from_key(k)
}

/// The seed of bistatic pair `pair` (0-based UE index) of a run seeded by
/// `seed`: pair 0's is `seed` itself, so a one-UE run and pair 1 of a
/// several-UE run draw the same noise, realism and impairments bit for bit;
/// every other pair's is `seed` under a salt of its own, so each UE's
/// received symbols carry an independent thermal field and independent
/// realism and impairment draws.
pub fn pair_seed(seed: u64, pair: usize) -> u64 {
    if pair == 0 {
        return seed;
    }
    let mut s = 0x6973_6163_2d70_7231 ^ pair as u64; // "isac-pr1"
    seed ^ splitmix64(&mut s)
}

/// The realism stream of `(seed, cpi)` (fluctuation, dropouts, timing walk).
pub fn realism_rng(seed: u64, cpi: u64) -> ChaCha8Rng {
    keyed_rng(seed, cpi, REALISM_DOMAIN)
}

/// The impairment stream of `(seed, cpi)`.
pub fn impairment_rng(seed: u64, cpi: u64) -> ChaCha8Rng {
    keyed_rng(seed, cpi, IMPAIRMENT_DOMAIN)
}

/// The impairment stream of `(seed, cpi)` of the second SRS resource.
pub fn second_impairment_rng(seed: u64, cpi: u64) -> ChaCha8Rng {
    keyed_rng(seed, cpi, SECOND_IMPAIRMENT_DOMAIN)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngCore;

    #[test]
    fn pair_seeds_keep_pair_one_and_differ_per_pair() {
        assert_eq!(pair_seed(7, 0), 7);
        let seeds: Vec<u64> = (0..8).map(|k| pair_seed(7, k)).collect();
        for i in 0..8 {
            for j in 0..i {
                assert_ne!(seeds[i], seeds[j], "pairs {i} and {j}");
            }
        }
        // Distinct seeds give distinct noise: pair 2's first word is not pair 1's.
        let mut a = port_stream(pair_seed(7, 0), 3, 0);
        let mut b = port_stream(pair_seed(7, 1), 3, 0);
        assert_ne!(a.next_u32(), b.next_u32());
    }

    #[test]
    fn noise_floor_of_the_paper() {
        // -174 dBm/Hz + 10 log10(38.16 MHz) + 5 dB = -93.18 dBm.
        let dbm = w_to_dbm(noise_power_w(106.0 * 12.0 * 30e3, 5.0));
        assert!((dbm - -93.2).abs() < 0.1, "{dbm}");
        let by_hand =
            10.0 * (1.380649e-23f64 * 290.0 * 1e3).log10() + 10.0 * 38.16e6f64.log10() + 5.0;
        assert!((dbm - by_hand).abs() < 1e-9);
    }

    #[test]
    fn streams_are_pure_and_distinct() {
        let a: Vec<u64> = (0..4).map(|_| port_stream(7, 3, 2).next_u64()).collect();
        assert!(a.windows(2).all(|w| w[0] == w[1]));
        let x = port_stream(7, 3, 2).next_u64();
        assert_ne!(x, port_stream(7, 3, 1).next_u64());
        assert_ne!(x, port_stream(7, 4, 2).next_u64());
        assert_ne!(x, port_stream(8, 3, 2).next_u64());
        assert_ne!(x, impairment_rng(7, 3).next_u64());
        assert_ne!(x, realism_rng(7, 3).next_u64());
    }
}

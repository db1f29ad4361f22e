//! Staggered periodicity (`waveform.stagger_offset_s`): a second periodic
//! SRS resource of the UE with the same period `T` and a slot offset `d`
//! later (TS 38.211 sec. 6.4.1.4, TS 38.331 `SRS-Resource`
//! `periodicityAndOffset`), so every period carries a pulse pair.
//!
//! The range-Doppler map of each resource folds the range rate into
//! `+-lambda / (2 T)`; the phase of the ratio of the two maps at a peak cell
//! is `2 pi f_D d`, a coarse Doppler unambiguous over `+-1 / (2 d)`, i.e. a
//! coarse range rate over `+-lambda / (2 d)` (the bistatic range rate is
//! `-lambda f_D`). The coarse estimate picks the fold `k` of the fine
//! (folded) one; it is right while the coarse phase error stays below
//! `pi d / T` (half a fold spacing `lambda / T` in rate).

use crate::design_waveform::slot_s;
use crate::raw::RawWaveform;
use crate::srs_resource::{SrsResource, DEFAULT_SYMBOL};

/// Half-width of the coarse (stagger) estimate's unambiguous range-rate
/// interval `lambda / (2 d)`, m/s.
pub fn coarse_half_interval_mps(wavelength_m: f64, offset_s: f64) -> f64 {
    wavelength_m / (2.0 * offset_s)
}

/// The coarse phase error below which the fold comes out right, rad:
/// `pi d / T` (the coarse rate within half a fold spacing `lambda / (2 T)`).
pub fn phase_margin_rad(offset_s: f64, period_s: f64) -> f64 {
    std::f64::consts::PI * offset_s / period_s
}

/// The offset in slots when it is a whole number of them.
pub fn offset_slots(offset_s: f64, scs_hz: f64) -> Option<u32> {
    let slots = offset_s / slot_s(scs_hz);
    let k = slots.round();
    ((slots - k).abs() < 1e-6 * k.max(1.0) && k >= 1.0 && k < u32::MAX as f64).then_some(k as u32)
}

/// Check `waveform.stagger_offset_s` against the rest of the waveform:
/// `(field, message)` on error. `ofdm_time_domain` and `ues` say whether the
/// channel's OFDM path and how many UEs the scene uses (neither synthesizes
/// a second resource).
pub fn check(w: &RawWaveform, ofdm_time_domain: bool, ues: usize) -> Result<(), (String, String)> {
    let Some(d) = w.stagger_offset_s else {
        return Ok(());
    };
    let f = "waveform.stagger_offset_s".to_string();
    if !d.is_finite() || d <= 0.0 {
        return Err((f, format!("must be a positive time, s, got {d}")));
    }
    let slot = slot_s(w.scs_hz);
    let Some(d_slots) = offset_slots(d, w.scs_hz) else {
        return Err((
            f,
            format!(
                "{d} s is not a whole number of {slot} s slots at {} kHz SCS \
                 (a resource's slot offset is counted in slots)",
                w.scs_hz / 1e3
            ),
        ));
    };
    let period_slots = (w.srs_period_s / slot).round() as u32;
    if d_slots >= period_slots {
        return Err((
            f,
            format!(
                "{d_slots} slots must be below the {period_slots}-slot SRS period \
                 (waveform.srs_period_s = {} s): 0 < d < T",
                w.srs_period_s
            ),
        ));
    }
    // The two resources of the UE: same comb, shift, symbol and period, slot
    // offsets 0 and d. They meet (share a slot and symbol) iff the offsets
    // agree modulo the period, which 0 < d < T excludes; kept as the rule's
    // statement so a future per-resource period meets the same check.
    let first = SrsResource {
        comb_offset: w.comb_offset,
        cyclic_shift: w.cyclic_shift,
        symbol: DEFAULT_SYMBOL,
        periodicity_slots: period_slots,
        slot_offset: 0,
    };
    let second = SrsResource {
        slot_offset: d_slots,
        ..first
    };
    if first.meets(&second) {
        return Err((
            f,
            format!("the second resource (slot offset {d_slots}) collides with the first"),
        ));
    }
    if ofdm_time_domain {
        return Err((
            f,
            "is not synthesized by the OFDM time-domain path (channel.ofdm_time_domain = true); \
             use the frequency-domain synthesis"
                .into(),
        ));
    }
    if ues > 1 {
        return Err((
            f,
            format!(
                "is supported with one UE only; the scene has {ues} ([[ue]]): the second \
                 resource's slots are not screened against other UEs' resources"
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slots_and_intervals() {
        assert_eq!(offset_slots(0.0015, 30e3), Some(3));
        assert_eq!(offset_slots(0.0016, 30e3), None);
        let lambda = 299_792_458.0 / 3319.68e6;
        assert!((coarse_half_interval_mps(lambda, 0.0015) - 30.1).abs() < 0.05);
        assert!((phase_margin_rad(0.0015, 0.01) - 0.15 * std::f64::consts::PI).abs() < 1e-12);
    }
}

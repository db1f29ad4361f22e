//! Waveform screens: what the SRS period and the CPI do to each target's
//! range rate, in closed form.
//!
//! Convention (DESIGN.md section 2): the range rate is the bistatic sum's
//! derivative `v . (u_G + u_U)` and the Doppler is `f = -rate / lambda`. The
//! slow-time samples are one SRS period `T` apart, so the Doppler FFT sees
//! `f` modulo `1 / T`: the **unambiguous interval** of the range rate is
//! `+-lambda / (2 T)` (no factor 2 for a round trip: the rate is already the
//! sum of both legs). A CPI of `N` occasions lasts `T_cpi = N T`, giving
//! the **range-rate resolution** `lambda / T_cpi`; an echo moving at `rate`
//! **walks** `|rate| T_cpi` in excess range within one CPI, against the
//! `c / B` range cell.
//!
//! Per target, over its live CPIs:
//!
//! * it **folds** when `|rate| > lambda / (2 T)`: the detector reports the
//!   aliased rate `rate - k lambda / T`;
//! * it **walks** when `|rate| T_cpi > c / B`;
//! * it is **in the notch** when its aliased `|rate|` is below the
//!   detector's notch half-width (always, for a hover).

use crate::design_look::Look;
use crate::validate::Scenario;
use serde::Serialize;

/// The SRS periodicities of NR, slots (TS 38.331 `SRS-PeriodicityAndOffset`).
pub const NR_SRS_PERIODS_SLOTS: [u32; 17] = [
    1, 2, 4, 5, 8, 10, 16, 20, 32, 40, 64, 80, 160, 320, 640, 1280, 2560,
];

/// Unambiguous range-rate half-interval `lambda / (2 T)`, m/s.
pub fn unambiguous_range_rate_mps(wavelength_m: f64, srs_period_s: f64) -> f64 {
    wavelength_m / (2.0 * srs_period_s)
}

/// `rate` folded into `[-lambda / (2 T), lambda / (2 T))`, m/s.
pub fn fold_range_rate_mps(rate_mps: f64, half_interval_mps: f64) -> f64 {
    let span = 2.0 * half_interval_mps;
    if span > 0.0 && span.is_finite() {
        rate_mps - span * (rate_mps / span + 0.5).floor()
    } else {
        rate_mps
    }
}

/// Slot duration of a subcarrier spacing, s (1 ms at 15 kHz).
pub fn slot_s(scs_hz: f64) -> f64 {
    1e-3 * 15e3 / scs_hz
}

/// The NR periodicity `period_s` is, in slots, if it is one.
pub fn nr_period_slots(period_s: f64, scs_hz: f64) -> Option<u32> {
    let slots = period_s / slot_s(scs_hz);
    NR_SRS_PERIODS_SLOTS
        .iter()
        .copied()
        .find(|&k| (slots - k as f64).abs() < 1e-6 * k as f64)
}

/// One SRS periodicity at the scenario's occasions per CPI.
#[derive(Debug, Clone, Serialize)]
pub struct PeriodChoice {
    /// Period, slots.
    pub slots: u32,
    /// Period, s.
    pub period_s: f64,
    /// CPI length, s.
    pub cpi_s: f64,
    /// Unambiguous range-rate half-interval, m/s.
    pub unambiguous_range_rate_mps: f64,
    /// Range-rate resolution, m/s.
    pub range_rate_resolution_mps: f64,
    /// Largest |range rate| that walks at most one range cell per CPI, m/s.
    pub walk_free_range_rate_mps: f64,
    /// SRS occasions per second (the uplink cost).
    pub occasions_per_s: f64,
    /// Targets that fold somewhere in the run at this period.
    pub targets_folding: usize,
}

/// One target's waveform screens over its live CPIs.
#[derive(Debug, Clone, Serialize)]
pub struct TargetWaveform {
    /// Target name.
    pub name: String,
    /// Largest |range rate|, m/s (0 when never live).
    pub max_abs_range_rate_mps: f64,
    /// Fraction of live CPIs folded (0..1).
    pub fold_fraction: f64,
    /// Largest excess-range walk within one CPI, m.
    pub max_walk_m: f64,
    /// Fraction of live CPIs walking more than one range cell (0..1).
    pub walk_fraction: f64,
    /// Fraction of live CPIs whose aliased rate is in the notch (0..1).
    pub notch_fraction: f64,
    /// One line per screen the target fails.
    pub warnings: Vec<String>,
}

/// The waveform's intervals and every target's screens.
#[derive(Debug, Clone, Serialize)]
pub struct WaveformScreen {
    /// SRS period, s.
    pub srs_period_s: f64,
    /// The period in slots, when it is an NR periodicity.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub srs_period_slots: Option<u32>,
    /// CPI length, s.
    pub cpi_s: f64,
    /// Unambiguous range-rate half-interval, m/s.
    pub unambiguous_range_rate_mps: f64,
    /// Range-rate resolution, m/s.
    pub range_rate_resolution_mps: f64,
    /// Range cell c/B, m.
    pub range_cell_m: f64,
    /// Largest |range rate| that walks at most one range cell per CPI, m/s.
    pub walk_free_range_rate_mps: f64,
    /// Every NR periodicity at this scenario's occasions per CPI.
    pub choices: Vec<PeriodChoice>,
    /// Per-target screens.
    pub targets: Vec<TargetWaveform>,
    /// The staggered second resource (`waveform.stagger_offset_s`), when set.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stagger: Option<StaggerScreen>,
}

/// What a staggered SRS pair resolves (`crate::stagger`).
#[derive(Debug, Clone, Serialize)]
pub struct StaggerScreen {
    /// Offset of the second resource, s.
    pub offset_s: f64,
    /// The offset, slots.
    pub offset_slots: u32,
    /// Half-width of the coarse estimate's unambiguous interval
    /// `lambda / (2 d)`, m/s: folds of rates inside it are resolved.
    pub coarse_half_interval_mps: f64,
    /// Coarse phase error up to which the fold is right, `pi d / T`, rad.
    pub phase_margin_rad: f64,
}

fn pct(num: usize, den: usize) -> f64 {
    if den == 0 {
        0.0
    } else {
        num as f64 / den as f64
    }
}

/// Screen every target's looks (one per CPI, `None` where not live).
pub fn screen(s: &Scenario, looks: &[Vec<Option<Look>>]) -> WaveformScreen {
    let w = &s.waveform;
    let period_s = w.params.srs_period_s;
    let n = w.params.occasions_per_cpi as f64;
    let half = unambiguous_range_rate_mps(w.wavelength_m, period_s);
    let notch = s.detector.notch_halfwidth_mps;
    let cell = w.range_resolution_m;
    let cpi_s = w.cpi_duration_s;
    let stagger = w.params.stagger_offset_s.map(|d| StaggerScreen {
        offset_s: d,
        offset_slots: crate::stagger::offset_slots(d, w.params.scs_hz).unwrap_or(0),
        coarse_half_interval_mps: crate::stagger::coarse_half_interval_mps(w.wavelength_m, d),
        phase_margin_rad: crate::stagger::phase_margin_rad(d, period_s),
    });
    let rates: Vec<Vec<f64>> = looks
        .iter()
        .map(|ls| ls.iter().flatten().map(|l| l.range_rate_mps).collect())
        .collect();
    let targets = s
        .targets
        .iter()
        .zip(&rates)
        .map(|(t, rr)| {
            let live = rr.len();
            let max_abs = rr.iter().fold(0.0f64, |m, r| m.max(r.abs()));
            let folds = rr.iter().filter(|r| r.abs() > half).count();
            let walks = rr.iter().filter(|r| r.abs() * cpi_s > cell).count();
            let in_notch = rr
                .iter()
                .filter(|r| fold_range_rate_mps(**r, half).abs() < notch)
                .count();
            let mut warnings = Vec::new();
            if folds > 0 {
                let resolved = match &stagger {
                    Some(st) if max_abs < st.coarse_half_interval_mps => format!(
                        "; the staggered pair resolves the fold (inside its coarse \
                         +-{:.2} m/s)",
                        st.coarse_half_interval_mps
                    ),
                    Some(st) => {
                        let h = st.coarse_half_interval_mps;
                        let beyond = rr.iter().filter(|r| r.abs() >= h).count();
                        format!(
                            "; beyond the staggered pair's coarse +-{h:.2} m/s too in {:.0} % \
                             of its live CPIs: the fold is NOT resolved there",
                            100.0 * pct(beyond, live)
                        )
                    }
                    None => String::new(),
                };
                warnings.push(format!(
                    "folds: |range rate| up to {max_abs:.2} m/s is beyond the unambiguous \
                     +-{half:.2} m/s in {:.0} % of its live CPIs (reported aliased){resolved}",
                    100.0 * pct(folds, live)
                ));
            }
            if walks > 0 {
                warnings.push(format!(
                    "walks: up to {:.2} m per {cpi_s} s CPI, more than the {cell:.2} m range \
                     cell, in {:.0} % of its live CPIs",
                    max_abs * cpi_s,
                    100.0 * pct(walks, live)
                ));
            }
            if live > 0 && in_notch == live {
                warnings.push(format!(
                    "always in the notch: its aliased |range rate| stays below {notch} m/s{}",
                    if max_abs == 0.0 { " (it hovers)" } else { "" }
                ));
            } else if in_notch > 0 {
                warnings.push(format!(
                    "in the notch (aliased |range rate| < {notch} m/s) in {:.0} % of its live CPIs",
                    100.0 * pct(in_notch, live)
                ));
            }
            if in_notch > 0 && t.rotors.is_some() && !s.detector.hover {
                warnings.push(
                    "has rotors and `detector.hover` is off: in the notch only its rotors' \
                     aliased blade lines are detected, each at the line's rate, not the body's \
                     (`detector.hover = true` reports the body; docs/phy.md, \"Hover detector\")"
                        .to_string(),
                );
            }
            TargetWaveform {
                name: t.name.clone(),
                max_abs_range_rate_mps: max_abs,
                fold_fraction: pct(folds, live),
                max_walk_m: max_abs * cpi_s,
                walk_fraction: pct(walks, live),
                notch_fraction: pct(in_notch, live),
                warnings,
            }
        })
        .collect();
    let slot = slot_s(w.params.scs_hz);
    let choices = NR_SRS_PERIODS_SLOTS
        .iter()
        .map(|&k| {
            let p = k as f64 * slot;
            let h = unambiguous_range_rate_mps(w.wavelength_m, p);
            PeriodChoice {
                slots: k,
                period_s: p,
                cpi_s: n * p,
                unambiguous_range_rate_mps: h,
                range_rate_resolution_mps: w.wavelength_m / (n * p),
                walk_free_range_rate_mps: cell / (n * p),
                occasions_per_s: 1.0 / p,
                targets_folding: rates
                    .iter()
                    .filter(|rr| rr.iter().any(|r| r.abs() > h))
                    .count(),
            }
        })
        .collect();
    WaveformScreen {
        srs_period_s: period_s,
        srs_period_slots: nr_period_slots(period_s, w.params.scs_hz),
        cpi_s,
        unambiguous_range_rate_mps: half,
        range_rate_resolution_mps: w.doppler_resolution_mps,
        range_cell_m: cell,
        walk_free_range_rate_mps: cell / cpi_s,
        choices,
        targets,
        stagger,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use isac_types::consts::SPEED_OF_LIGHT_MPS;

    #[test]
    fn the_paper_waveform_is_unambiguous_to_4_52_mps() {
        let lambda = SPEED_OF_LIGHT_MPS / 3319.68e6;
        let h = unambiguous_range_rate_mps(lambda, 0.01);
        assert!((h - 4.5152).abs() < 1e-3, "{h}");
        // A Doppler of exactly the sampling rate's half is the interval's edge.
        let f_nyquist_hz = 1.0 / (2.0 * 0.01);
        assert!((h - lambda * f_nyquist_hz).abs() < 1e-12);
        assert_eq!(nr_period_slots(0.01, 30e3), Some(20));
        assert_eq!(nr_period_slots(0.003, 30e3), None);
        assert_eq!(nr_period_slots(1.28, 30e3), Some(2560));
    }

    #[test]
    fn folding_wraps_by_lambda_over_t() {
        let h = 4.5;
        assert_eq!(fold_range_rate_mps(3.0, h), 3.0);
        assert!((fold_range_rate_mps(12.0, h) - 3.0).abs() < 1e-12);
        assert!((fold_range_rate_mps(-14.0, h) - 4.0).abs() < 1e-12);
        // Twice the interval aliases to zero Doppler: into the notch.
        assert!(fold_range_rate_mps(9.0, h).abs() < 1e-12);
    }
}

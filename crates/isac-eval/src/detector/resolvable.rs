//! Which targets the detector can report at all, from the truth alone.
//!
//! A target's echo can give a detection of its own only if its cell is on the
//! processed map and is not suppressed: inside the excess-range gate, outside
//! the zero-Doppler notch (on the aliased Doppler axis), and not within the
//! non-maximum-suppression window of a stronger echo (`nms_range_bins` range
//! bins and `nms_doppler_bins` Doppler bins, the window the detector and
//! `tracker.unresolved_aware` use). The local-maximum NMS compares map cells,
//! crossing or not, so a stronger echo inside the notch still suppresses, and
//! so does one just outside the window whose main lobe reaches into it above
//! the weaker peak: the stronger echo's power at the window cell nearest to
//! it is modelled with the Hann window's response in range and in Doppler
//! (`isac_types::special::hann_power_response`, the detector's default
//! windows). Echo strength is the bistatic radar
//! equation's `sigma / (R_tx^2 R_rx^2)`, which ranks two echoes the way the
//! map does when their array gains are alike. The fraction of live CPIs in
//! which a target passes is the ceiling its availability can reach with this
//! waveform and detector, whatever the tracker does; `detection_summary.json`
//! reports it beside the availability.

use isac_types::special::hann_power_response;

/// One live target's echo as the detector's map sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Echo {
    /// Excess (bistatic minus baseline) range, m.
    pub excess_range_m: f64,
    /// Bistatic range rate (unwrapped), m/s.
    pub range_rate_mps: f64,
    /// Relative echo power, any linear unit (only compared).
    pub strength: f64,
    /// Cone azimuth at the receive array, deg (read by the array rule only).
    pub azimuth_deg: f64,
    /// Cone elevation at the receive array, deg (read by the array rule only).
    pub elevation_deg: f64,
}

/// The map's extent and suppression window, in physical units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapLimits {
    /// NMS half-window in range, m (`nms_range_bins x range_bin_m`).
    pub window_range_m: f64,
    /// NMS half-window in range rate, m/s (`nms_doppler_bins x range_rate_bin_mps`).
    pub window_range_rate_mps: f64,
    /// Unambiguous range-rate span, m/s (`doppler_fft_size x range_rate_bin_mps`);
    /// range rates are compared modulo it, as the Doppler transform folds them.
    pub span_range_rate_mps: f64,
    /// Zero-Doppler notch half-width, m/s.
    pub notch_halfwidth_mps: f64,
    /// Processed excess-range gate `[min, max]`, m.
    pub range_gate_m: [f64; 2],
    /// Range resolution `c / B`, m: the Hann response's unit in range.
    pub range_resolution_m: f64,
    /// Range-rate resolution `lambda / T_CPI`, m/s: its unit in range rate.
    pub range_rate_resolution_mps: f64,
}

impl MapLimits {
    /// True when the echo lies inside the processed excess-range gate.
    pub(crate) fn on_map(&self, e: &Echo) -> bool {
        e.excess_range_m >= self.range_gate_m[0] && e.excess_range_m <= self.range_gate_m[1]
    }

    /// True when the echo's (folded) range rate is inside the zero-Doppler notch.
    pub(crate) fn in_notch(&self, e: &Echo) -> bool {
        self.fold(e.range_rate_mps).abs() < self.notch_halfwidth_mps
    }

    /// `x` folded into `[-span/2, span/2)`.
    fn fold(&self, x: f64) -> f64 {
        let s = self.span_range_rate_mps;
        if s > 0.0 && s.is_finite() {
            x - s * (x / s + 0.5).floor()
        } else {
            x
        }
    }
}

/// Echo power of a target of `rcs_dbsm` at `r_tx_m` from the transmitter and
/// `r_rx_m` from the receiver, up to a constant.
pub fn bistatic_strength(rcs_dbsm: f64, r_tx_m: f64, r_rx_m: f64) -> f64 {
    isac_types::consts::db_to_lin(rcs_dbsm) / (r_tx_m * r_tx_m * r_rx_m * r_rx_m).max(1e-12)
}

/// True when echo `o` (index `j`) suppresses echo `e` (index `i`) under the
/// window rule: `o` is in the gate and its power at the cell of `e`'s NMS
/// window nearest to it outranks `e`'s peak (of equal power, the earlier
/// index wins).
pub(crate) fn suppresses(lim: &MapLimits, (j, o): (usize, &Echo), (i, e): (usize, &Echo)) -> bool {
    let out_r = ((o.excess_range_m - e.excess_range_m).abs() - lim.window_range_m).max(0.0);
    let out_v =
        (lim.fold(o.range_rate_mps - e.range_rate_mps).abs() - lim.window_range_rate_mps).max(0.0);
    let reach = o.strength
        * hann_power_response(out_r / lim.range_resolution_m)
        * hann_power_response(out_v / lim.range_rate_resolution_mps);
    j != i && lim.on_map(o) && (reach > e.strength || (reach == e.strength && j < i))
}

/// For each echo, whether the detector can report it: inside the gate,
/// outside the notch, and no echo inside the gate (notch or not) puts more
/// power than its peak into its NMS window (of equal power, the earlier one
/// wins).
pub fn resolvable(echoes: &[Echo], lim: &MapLimits) -> Vec<bool> {
    reportable_unless(echoes, lim, suppresses)
}

/// For each echo: inside the gate, outside the notch, and no other echo
/// `o` (index `j`) with `hides(lim, (j, o), (i, e))`.
fn reportable_unless(
    echoes: &[Echo],
    lim: &MapLimits,
    hides: impl Fn(&MapLimits, (usize, &Echo), (usize, &Echo)) -> bool,
) -> Vec<bool> {
    echoes
        .iter()
        .enumerate()
        .map(|(i, e)| {
            lim.on_map(e)
                && !lim.in_notch(e)
                && !echoes
                    .iter()
                    .enumerate()
                    .any(|(j, o)| hides(lim, (j, o), (i, e)))
        })
        .collect()
}

/// True when echo `o` (index `j`), in the gate and stronger than `e` (of
/// equal strengths, the earlier index), lies within one resolution cell of
/// `e` in range and in range rate: the two make one peak of the map.
fn shares_a_cell(lim: &MapLimits, (j, o): (usize, &Echo), (i, e): (usize, &Echo)) -> bool {
    let dr = (o.excess_range_m - e.excess_range_m).abs();
    let dv = lim.fold(o.range_rate_mps - e.range_rate_mps).abs();
    j != i
        && lim.on_map(o)
        && (o.strength > e.strength || (o.strength == e.strength && j < i))
        && dr < lim.range_resolution_m
        && dv < lim.range_rate_resolution_mps
}

/// The same question for successive cancellation (`detector.resolve =
/// "clean"`), which has no NMS window: every stronger echo is cancelled
/// before a weaker one is looked at (a stronger one in the notch too), so
/// an echo in the gate and outside the notch is reportable unless a
/// stronger echo in the gate lies within one resolution cell of it in
/// range and in range rate, where the two make one peak of the map (of
/// equal strengths, the earlier index wins). The array rule
/// ([`super::separable::resolvable_with_array`]) then gives back the
/// pairs the array separates.
pub fn resolvable_clean(echoes: &[Echo], lim: &MapLimits) -> Vec<bool> {
    reportable_unless(echoes, lim, shares_a_cell)
}

/// The lobe rule's parameters (`detector.nms_mode = "lobe"`), in physical units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LobeLimits {
    /// Range bin of the map, m: the 3 x 3 peak test's step in range.
    pub range_bin_m: f64,
    /// Range-rate bin of the map, m/s: its step in range rate.
    pub range_rate_bin_mps: f64,
    /// `10^(nms_lobe_margin_db / 10)`: how far above a stronger echo's
    /// predicted response a peak must stand.
    pub margin: f64,
}

/// The same question for the lobe rule (`isac_dsp::localmax::is_lobe_resolved`),
/// asked of a model map: every in-gate echo (notched or not) adds its
/// strength times the Hann response in range and in range rate.
///
/// Each echo climbs the model map in bin steps to its peak (a 3 x 3 maximum).
/// An echo in the gate and outside the notch is reportable when its climb
/// ends on a peak of its own (one that no stronger echo's climb also reaches;
/// of equal strengths the earlier echo owns it) and, for every other echo's
/// peak whose power at the nearest cell of this peak's NMS window outranks
/// this peak's power `v0`, `v0 > margin x` that peak's power `x` its Hann
/// response at the offset between the two peaks.
pub fn resolvable_lobe(echoes: &[Echo], lim: &MapLimits, lobe: &LobeLimits) -> Vec<bool> {
    let on_map: Vec<&Echo> = echoes.iter().filter(|e| lim.on_map(e)).collect();
    let response = |dr_m: f64, dv_mps: f64| {
        hann_power_response(dr_m / lim.range_resolution_m)
            * hann_power_response(lim.fold(dv_mps) / lim.range_rate_resolution_mps)
    };
    let power_at = |p: (f64, f64)| -> f64 {
        on_map
            .iter()
            .map(|o| o.strength * response(p.0 - o.excess_range_m, p.1 - o.range_rate_mps))
            .sum()
    };
    let (br, bv) = (lobe.range_bin_m, lobe.range_rate_bin_mps);
    // Uphill in bin steps to a 3 x 3 maximum: ((range, range rate), power).
    let climb = |e: &Echo| {
        let mut at = (e.excess_range_m, e.range_rate_mps);
        let mut v = power_at(at);
        for _ in 0..256 {
            let mut best = (at, v);
            for a in [-1.0, 0.0, 1.0] {
                for b in [-1.0, 0.0, 1.0] {
                    let q = (at.0 + a * br, at.1 + b * bv);
                    let w = power_at(q);
                    if w > best.1 {
                        best = (q, w);
                    }
                }
            }
            if best.0 == at {
                break;
            }
            (at, v) = best;
        }
        (at, v)
    };
    let peaks: Vec<Option<((f64, f64), f64)>> = echoes
        .iter()
        .map(|e| lim.on_map(e).then(|| climb(e)))
        .collect();
    let same = |a: (f64, f64), b: (f64, f64)| {
        (a.0 - b.0).abs() < 0.5 * br && lim.fold(a.1 - b.1).abs() < 0.5 * bv
    };
    echoes
        .iter()
        .enumerate()
        .map(|(i, e)| {
            let Some((m, v0)) = peaks[i] else {
                return false;
            };
            if lim.in_notch(e) {
                return false;
            }
            let owned_by_other = echoes.iter().enumerate().any(|(j, o)| {
                peaks[j].is_some_and(|(mj, _)| {
                    j != i
                        && same(m, mj)
                        && (o.strength > e.strength || (o.strength == e.strength && j < i))
                })
            });
            !owned_by_other
                && peaks.iter().enumerate().all(|(j, pj)| {
                    let Some((mj, vj)) = *pj else { return true };
                    if j == i || same(m, mj) {
                        return true;
                    }
                    let dr = mj.0 - m.0;
                    let dv = lim.fold(mj.1 - m.1);
                    // The cell of this peak's window nearest to the other peak.
                    let near = (
                        m.0 + dr.signum() * dr.abs().min(lim.window_range_m),
                        m.1 + dv.signum() * dv.abs().min(lim.window_range_rate_mps),
                    );
                    power_at(near) <= v0 || v0 > lobe.margin * vj * response(dr, dv)
                })
        })
        .collect()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The reference map: 1.22 m range bins x 14, 0.0705 m/s Doppler bins x 5,
    /// 128 Doppler bins, a 0.42 m/s notch, a [2, 150] m gate (the array
    /// rule's tests use it too).
    pub(crate) fn lim() -> MapLimits {
        MapLimits {
            window_range_m: 14.0 * 1.22,
            window_range_rate_mps: 5.0 * 0.0705,
            span_range_rate_mps: 128.0 * 0.0705,
            notch_halfwidth_mps: 0.42,
            range_gate_m: [2.0, 150.0],
            range_resolution_m: 8.0,
            range_rate_resolution_mps: 0.141,
        }
    }

    fn echo(r: f64, v: f64, s: f64) -> Echo {
        Echo {
            excess_range_m: r,
            range_rate_mps: v,
            strength: s,
            azimuth_deg: 0.0,
            elevation_deg: 0.0,
        }
    }

    #[test]
    fn cancellation_resolves_echoes_a_cell_apart_and_not_closer() {
        // The window rule merges 10 m / 0.2 m/s; cancellation does not: 10 m
        // is past the 8 m cell. At 5 m and 0.1 m/s (inside 8 m x 0.141 m/s)
        // the weaker one is lost; an echo 100 times stronger at 1.5 cells
        // (12 m) leaves the weak one reportable.
        let l = lim();
        let e = [echo(40.0, 2.0, 1.0), echo(50.0, 2.2, 3.0)];
        assert_eq!(resolvable_clean(&e, &l), vec![true, true]);
        let e = [echo(40.0, 2.0, 1.0), echo(45.0, 2.1, 3.0)];
        assert_eq!(resolvable_clean(&e, &l), vec![false, true]);
        let e = [echo(40.0, 2.0, 1.0), echo(52.0, 2.0, 100.0)];
        assert_eq!(resolvable_clean(&e, &l), vec![true, true]);
        // Equal strengths in one cell: the earlier index is the one kept.
        let e = [echo(40.0, 2.0, 1.0), echo(41.0, 2.0, 1.0)];
        assert_eq!(resolvable_clean(&e, &l), vec![true, false]);
    }

    #[test]
    fn the_weaker_of_two_echoes_in_one_window_is_suppressed() {
        // 10 m and 0.2 m/s apart: inside 17.08 m x 0.3525 m/s.
        let e = [echo(40.0, 2.0, 1.0), echo(50.0, 2.2, 3.0)];
        assert_eq!(resolvable(&e, &lim()), vec![false, true]);
    }

    #[test]
    fn echoes_a_main_lobe_apart_past_the_window_are_both_resolvable() {
        // 33.08 m apart in range: 16 m = two 8 m cells past the 17.08 m
        // window, the Hann response's first null.
        let e = [echo(40.0, 2.0, 1.0), echo(73.08, 2.0, 1e3)];
        assert_eq!(resolvable(&e, &lim()), vec![true, true]);
        // 0.6345 m/s apart: two 0.141 m/s cells past the 0.3525 m/s window.
        let e = [echo(40.0, 2.0, 1.0), echo(40.0, 2.6345, 1e3)];
        assert_eq!(resolvable(&e, &lim()), vec![true, true]);
    }

    #[test]
    fn a_stronger_main_lobe_reaching_into_the_window_suppresses() {
        // One 8 m cell past the window the response is 1/4 (-6 dB): an echo
        // 4.1x stronger suppresses, 3.9x does not.
        let e = [echo(40.0, 2.0, 1.0), echo(65.08, 2.0, 4.1)];
        assert_eq!(resolvable(&e, &lim()), vec![false, true]);
        let e = [echo(40.0, 2.0, 1.0), echo(65.08, 2.0, 3.9)];
        assert_eq!(resolvable(&e, &lim()), vec![true, true]);
    }

    #[test]
    fn range_rates_one_span_apart_fold_onto_one_cell() {
        // Span 9.024 m/s: 2.0 and 11.1 m/s differ by 0.076 m/s after folding.
        let e = [echo(40.0, 2.0, 1.0), echo(45.0, 11.1, 3.0)];
        assert_eq!(resolvable(&e, &lim()), vec![false, true]);
    }

    #[test]
    fn the_notch_hides_an_echo_that_still_suppresses() {
        // 0.3 m/s is inside the 0.42 m/s notch, and its main lobe is in the
        // 0.5 m/s echo's window; 9.0 m/s folds to -0.024 m/s.
        let e = [echo(40.0, 0.3, 9.0), echo(45.0, 0.5, 1.0)];
        assert_eq!(resolvable(&e, &lim()), vec![false, false]);
        assert_eq!(resolvable(&[echo(40.0, 9.0, 1.0)], &lim()), vec![false]);
    }

    #[test]
    fn an_echo_off_the_gate_is_hidden_and_suppresses_nothing() {
        // Beyond the 150 m gate, and below its 2 m start.
        assert_eq!(
            resolvable(&[echo(151.0, 2.0, 1.0), echo(1.0, 2.0, 1.0)], &lim()),
            vec![false, false]
        );
        let e = [echo(155.0, 2.0, 9.0), echo(145.0, 2.0, 1.0)];
        assert_eq!(resolvable(&e, &lim()), vec![false, true]);
    }

    #[test]
    fn equal_echoes_let_the_first_win() {
        let e = [echo(40.0, 2.0, 1.0), echo(41.0, 2.0, 1.0)];
        assert_eq!(resolvable(&e, &lim()), vec![true, false]);
    }

    /// 1.22 m x 0.0705 m/s bins, 3 dB.
    fn lobe() -> LobeLimits {
        LobeLimits {
            range_bin_m: 1.22,
            range_rate_bin_mps: 0.0705,
            margin: 10f64.powf(0.3),
        }
    }

    #[test]
    fn lobe_keeps_diagonal_neighbours_the_window_merges() {
        // 1.5 cells apart in range and in range rate, 2x apart in strength:
        // inside one window (local-max keeps one), but each stands far above
        // the other's response there (1.5 cells: -15.4 dB per axis).
        let e = [echo(40.0, 2.0, 1.0), echo(52.0, 2.2115, 2.0)];
        assert_eq!(resolvable(&e, &lim()), vec![false, true]);
        assert_eq!(resolvable_lobe(&e, &lim(), &lobe()), vec![true, true]);
    }

    #[test]
    fn lobe_drops_an_echo_on_a_stronger_main_lobe() {
        // Half a cell away in range, 10 dB weaker: no peak of its own.
        let e = [echo(40.0, 2.0, 10.0), echo(44.0, 2.0, 1.0)];
        assert_eq!(resolvable_lobe(&e, &lim(), &lobe()), vec![true, false]);
    }

    #[test]
    fn lobe_needs_the_margin_above_the_predicted_sidelobe() {
        // One cell apart in range, 4 dB weaker: the weaker climbs onto the
        // merged peak of the two, so only one is reported.
        let strong = echo(40.0, 2.0, 100.0);
        let e = [strong, echo(48.0, 2.0, 40.0)];
        assert_eq!(resolvable_lobe(&e, &lim(), &lobe()), vec![true, false]);
        // Two and a half cells away, past the first null: the sidelobe there
        // is below -31 dB, so an echo 20 dB weaker is a peak of its own and
        // stands above the prediction; local-max NMS (window 17.08 m) drops it.
        let e = [strong, echo(60.0, 2.0, 1.0)];
        assert!(hann_power_response(2.5) < 1e-3);
        assert_eq!(resolvable_lobe(&e, &lim(), &lobe()), vec![true, true]);
        assert_eq!(resolvable(&e, &lim()), vec![true, false]);
        // 40 dB weaker it still has a peak of its own (on the sidelobe's
        // slope) but no longer 3 dB above the predicted sidelobe.
        let e = [strong, echo(60.0, 2.0, 0.01)];
        assert_eq!(resolvable_lobe(&e, &lim(), &lobe()), vec![true, false]);
    }

    #[test]
    fn lobe_keeps_the_gate_and_notch_rules() {
        let e = [
            echo(40.0, 0.3, 9.0),
            echo(151.0, 2.0, 1.0),
            echo(80.0, 2.0, 1.0),
        ];
        assert_eq!(
            resolvable_lobe(&e, &lim(), &lobe()),
            vec![false, false, true]
        );
    }

    #[test]
    fn strength_follows_the_bistatic_radar_equation() {
        // 10 dB more RCS is 10x; twice the distance on one leg is 1/4.
        let a = bistatic_strength(-10.0, 50.0, 80.0);
        assert!((bistatic_strength(0.0, 50.0, 80.0) / a - 10.0).abs() < 1e-12);
        assert!((bistatic_strength(-10.0, 100.0, 80.0) / a - 0.25).abs() < 1e-12);
    }
}

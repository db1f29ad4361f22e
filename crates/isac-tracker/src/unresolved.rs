//! Unresolved targets (`tracker.unresolved_aware`): a track whose echo the
//! detector cannot separate from a stronger one expects no detection of its
//! own.
//!
//! The detector's non-maximum suppression keeps one peak per neighbourhood
//! of the range-Doppler map: a cell within `nms_range_bins` range bins and
//! `nms_doppler_bins` Doppler bins of a larger cell is never reported. Two
//! targets that close in excess range and range rate give one detection, at
//! the stronger echo (the paper's "NMS-merged" pairs, sec. mt:heading). For
//! the weaker track that CPI's miss is expected, exactly as in the Doppler
//! notch, and the same mechanism carries it: its effective detection
//! probability is multiplied by the probability that it is resolved,
//!
//! `P_res,i = prod_j (1 - r_j P(|dR_ij| < w_R) P(|dv_ij| < w_v))`
//!
//! over the confirmed tracks `j` with a stronger echo-strength estimate
//! (`Track::snr_db`), `r_j` their predicted existence, `dR` and `dv` the
//! difference of the two predicted measurements with the sum of their
//! state-only variances (as the notch model, the detector's own error is far
//! below the window), and `w` the suppression window of the report
//! (`range_bin_m x` its stated NMS range bins, `range_rate_bin_mps x` its
//! Doppler bins; `unresolved_range_bins` / `unresolved_range_rate_bins` for
//! a report that states none), widened with
//! `unresolved_mainlobe_reach` by the stronger echo's main-lobe reach: the
//! local-maximum NMS compares every cell of the window, so track `j` still
//! suppresses `i` from `x` resolution cells past the window while its Hann
//! response there, `(sinc x / (1 - x^2))^2`, exceeds the SNR ratio
//! `10^((snr_i - snr_j) / 10)` ([`mainlobe_reach_cells`]; per axis, so the
//! corners are counted as reached). It enters the missed
//! weight `lambda (1 - r P_D')` and so the existence update (a shadowed
//! track keeps its existence through the miss), and a track with
//! `P_res < 1/2` counts as blind for the miss rules. Detection weights are
//! unchanged: the merged detection may still be the weaker track's.
//!
//! **An array-resolving detector** (`unresolved_array`; the report's
//! detections carry `resolution`, `detector.resolve = "angle"` or
//! `"clean"`) applies no NMS window: CLEAN reports an echo one or two cells
//! from a stronger one, and the fit separates two echoes of one cell by
//! their angles. Its window is one resolution cell in excess range and in
//! range rate, and the array's Rayleigh width in sine space in azimuth and
//! in elevation (`u = sin(angle)`, `w_u = lambda / (n d)` over the report's
//! columns, resp. rows):
//!
//! `P_merged = P(|dR| < dR_res) P(|dv| < dv_res) P(|du_az| < w_az) P(|du_el| < w_el)`,
//!
//! `du` linearized from the predicted angles (`var du = cos^2(angle) var`),
//! the same state-only variances as above.

use crate::hypothesis::{Hypothesis, Observations, TrackHypotheses};
use crate::measurement::RANGE_RATE_ROW;
use crate::track::Track;
use isac_types::special::{hann_power_response, normal_cdf};
use isac_types::TrackStatus;

/// Row of the total (or excess) range in every bistatic measurement vector.
const RANGE_ROW: usize = 0;
/// Row of the azimuth (then the elevation, in 3-D) in every bistatic
/// measurement vector.
const AZIMUTH_ROW: usize = 2;

/// The detector's suppression window as the tracker models it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnresolvedModel {
    /// Half-width of the window in range bins of the report (the detector's
    /// `nms_range_bins`).
    pub range_bins: f64,
    /// Half-width of the window in range-rate bins of the report (the
    /// detector's `nms_doppler_bins`).
    pub range_rate_bins: f64,
    /// Widen the window by the stronger echo's main-lobe reach (in the
    /// report's resolution cells) when the report carries its resolution.
    pub mainlobe_reach: bool,
    /// With array-resolved reports (`Observations::array_widths`), the
    /// window is one resolution cell and the Rayleigh widths in angle
    /// (`tracker.unresolved_array`).
    pub array_window: bool,
    /// Clutter density `lambda` of the missed weight (the hypothesiser's).
    pub clutter_density: f64,
}

/// How many resolution cells past the NMS window an echo `ratio_db` above
/// a weaker one still puts more power than the weaker peak: the `x` in
/// `[0, 2]` (the main lobe; the -31 dB sidelobes are left out) where the
/// Hann response falls to `10^(-ratio_db / 10)`; 0 for a ratio of 0 dB or
/// less.
pub fn mainlobe_reach_cells(ratio_db: f64) -> f64 {
    if ratio_db.is_nan() || ratio_db <= 0.0 {
        return 0.0;
    }
    let level = isac_types::consts::db_to_lin(-ratio_db);
    let (mut lo, mut hi) = (0.0, 2.0);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if hann_power_response(mid) > level {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// `P(|x| < w)` for `x ~ N(mean, var)`; a step at zero variance.
fn probability_within(mean: f64, var: f64, w: f64) -> f64 {
    if var.is_nan() || var <= 1e-24 {
        return if mean.abs() < w { 1.0 } else { 0.0 };
    }
    let s = var.sqrt();
    (normal_cdf((w - mean) / s) - normal_cdf((-w - mean) / s)).clamp(0.0, 1.0)
}

/// Predicted sines of the angles (azimuth, and elevation in 3-D) with their
/// state-only variances, linearized (`var sin a = cos^2 a var a`).
fn angle_sines<const N: usize, const M: usize>(th: &TrackHypotheses<N, M>) -> Vec<(f64, f64)> {
    let Some(mp) = th.measurement_prediction.as_ref() else {
        return Vec::new();
    };
    (AZIMUTH_ROW..M)
        .map(|k| {
            let a = mp.mean[k];
            let var = (mp.covariance[(k, k)] - mp.noise[(k, k)]).max(0.0);
            (a.sin(), a.cos().powi(2) * var)
        })
        .collect()
}

/// Probability that two predicted angle sines `(u, var)` lie within the
/// sine-space widths `widths` (azimuth, elevation) of each other on every
/// axis the measurement has.
fn within_beamwidths(a: &[(f64, f64)], b: &[(f64, f64)], widths: (f64, f64)) -> f64 {
    a.iter()
        .zip(b)
        .zip([widths.0, widths.1])
        .map(|(((u_a, v_a), (u_b, v_b)), w)| probability_within(u_a - u_b, v_a + v_b, w))
        .product()
}

/// Predicted range and range rate with their state-only variances.
fn range_and_rate<const N: usize, const M: usize>(
    th: &TrackHypotheses<N, M>,
) -> Option<[(f64, f64); 2]> {
    let mp = th.measurement_prediction.as_ref()?;
    let at = |k: usize| {
        (
            mp.mean[k],
            (mp.covariance[(k, k)] - mp.noise[(k, k)]).max(0.0),
        )
    };
    Some([at(RANGE_ROW), at(RANGE_RATE_ROW)])
}

impl UnresolvedModel {
    /// Probability that each track's echo is resolved from every stronger
    /// confirmed track's (1 when the report carries no bin sizes).
    pub fn resolved_probabilities<const N: usize, const M: usize>(
        &self,
        tracks: &[Track<N>],
        hyps: &[TrackHypotheses<N, M>],
        obs: &Observations<M>,
    ) -> Vec<f64> {
        let mut out = vec![1.0; tracks.len()];
        let Some((range_bin_m, rate_bin_mps)) = obs.bins else {
            return out;
        };
        // An array-resolving detector: one resolution cell and the
        // beamwidths (the reach is the NMS's, not applied).
        let array = match (self.array_window, obs.array_widths, obs.resolution) {
            (true, Some(widths), Some(cell)) => Some((widths, cell)),
            _ => None,
        };
        let (w_r, w_v) = match array {
            Some((_, cell)) => cell,
            None => {
                // The report's own window when it states one, else the configured.
                let (range_bins, rate_bins) = obs
                    .nms_window_bins
                    .unwrap_or((self.range_bins, self.range_rate_bins));
                if range_bins <= 0.0 && rate_bins <= 0.0 {
                    // The window is the peak cell alone: nothing is suppressed.
                    return out;
                }
                (range_bins * range_bin_m, rate_bins * rate_bin_mps)
            }
        };
        let predicted: Vec<_> = hyps.iter().map(range_and_rate).collect();
        let sines: Vec<Vec<(f64, f64)>> = match array {
            Some(_) => hyps.iter().map(angle_sines).collect(),
            None => Vec::new(),
        };
        for (i, p_i) in out.iter_mut().enumerate() {
            let Some([(r_i, vr_i), (v_i, vv_i)]) = predicted[i] else {
                continue;
            };
            for (j, t_j) in tracks.iter().enumerate() {
                let stronger = t_j.snr_db > tracks[i].snr_db;
                if j == i || !stronger || t_j.status != TrackStatus::Confirmed {
                    continue;
                }
                let Some([(r_j, vr_j), (v_j, vv_j)]) = predicted[j] else {
                    continue;
                };
                let (reach_r, reach_v) = match (self.mainlobe_reach, obs.resolution) {
                    (true, Some((res_r, res_v))) if array.is_none() => {
                        let x = mainlobe_reach_cells(t_j.snr_db - tracks[i].snr_db);
                        (x * res_r, x * res_v)
                    }
                    _ => (0.0, 0.0),
                };
                // Two rates a multiple of the unambiguous interval apart
                // share a Doppler bin: the nearest alias of the difference.
                let dv = obs.range_rate_interval_mps.map_or(v_i - v_j, |iv| {
                    isac_types::wrap_into_interval(v_i - v_j, iv)
                });
                let mut merged = probability_within(r_i - r_j, vr_i + vr_j, w_r + reach_r)
                    * probability_within(dv, vv_i + vv_j, w_v + reach_v);
                if let Some((widths, _)) = array {
                    merged *= within_beamwidths(&sines[i], &sines[j], widths);
                }
                *p_i *= 1.0 - hyps[j].existence_prior.clamp(0.0, 1.0) * merged;
                tracing::trace!(
                    weaker = tracks[i].id,
                    stronger = t_j.id,
                    d_range_m = r_i - r_j,
                    d_rate_mps = dv,
                    sigma_range_m = (vr_i + vr_j).sqrt(),
                    sigma_rate_mps = (vv_i + vv_j).sqrt(),
                    merged,
                    "unresolved pair"
                );
            }
        }
        out
    }

    /// Fold a resolution probability `p` into one track's hypotheses: its
    /// effective detection probability and missed weight; a track more
    /// likely merged than not is marked blind.
    pub fn fold<const N: usize, const M: usize>(&self, th: &mut TrackHypotheses<N, M>, p: f64) {
        if p >= 1.0 {
            return;
        }
        th.pd_effective *= p;
        th.visibility *= p;
        if let Some(e) = th.pd_expected.as_mut() {
            *e *= p;
        }
        let missed = self.clutter_density * (1.0 - th.existence_prior * th.pd_effective);
        if let Some(Hypothesis::Missed { weight }) = th.hypotheses.first_mut() {
            *weight = missed;
        }
        th.blind |= p < 0.5;
        th.unresolved_blind |= p < 0.5;
    }

    /// [`UnresolvedModel::resolved_probabilities`] folded into every
    /// track's hypotheses.
    pub fn apply<const N: usize, const M: usize>(
        &self,
        tracks: &[Track<N>],
        hyps: &mut [TrackHypotheses<N, M>],
        obs: &Observations<M>,
    ) {
        let resolved = self.resolved_probabilities(tracks, hyps, obs);
        for (th, p) in hyps.iter_mut().zip(resolved) {
            self.fold(th, p);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_probability_is_a_step_without_uncertainty() {
        assert_eq!(probability_within(3.0, 0.0, 5.0), 1.0);
        assert_eq!(probability_within(6.0, 0.0, 5.0), 0.0);
        // Centred on the edge: half inside.
        assert!((probability_within(5.0, 4.0, 5.0) - 0.5).abs() < 1e-3);
    }

    #[test]
    fn beamwidth_probability_multiplies_the_axes() {
        // 0.3 apart in azimuth sine, inside the 2 x 4 half-wavelength UPA's
        // 0.5; the same elevation: certainly within both.
        assert_eq!(
            within_beamwidths(
                &[(0.1, 0.0), (0.4, 0.0)],
                &[(-0.2, 0.0), (0.4, 0.0)],
                (0.5, 1.0)
            ),
            1.0
        );
        // 0.7 apart: outside the azimuth width, whatever the elevation.
        assert_eq!(
            within_beamwidths(
                &[(0.35, 0.0), (0.4, 0.0)],
                &[(-0.35, 0.0), (0.4, 0.0)],
                (0.5, 1.0)
            ),
            0.0
        );
        // Centred on the azimuth edge (0.5 apart, variance 0.005 + 0.005):
        // half inside, times the elevation's 1; a 2-D track has no elevation
        // row and only the azimuth counts.
        let half = within_beamwidths(
            &[(0.25, 0.005), (0.4, 0.0)],
            &[(-0.25, 0.005), (0.4, 0.0)],
            (0.5, 1.0),
        );
        assert!((half - 0.5).abs() < 1e-12, "{half}");
        let two_d = within_beamwidths(&[(0.25, 0.005)], &[(-0.25, 0.005)], (0.5, 1.0));
        assert!((two_d - 0.5).abs() < 1e-12, "{two_d}");
    }

    #[test]
    fn mainlobe_reach_solves_the_hann_response() {
        assert_eq!(mainlobe_reach_cells(0.0), 0.0);
        assert_eq!(mainlobe_reach_cells(-3.0), 0.0);
        // 1/4 of the peak at one cell: 6.02 dB reaches one cell.
        assert!((mainlobe_reach_cells(10.0 * 4f64.log10()) - 1.0).abs() < 1e-9);
        // Half a cell out the response is 0.72051 (-1.423 dB).
        let db = -10.0 * hann_power_response(0.5).log10();
        assert!((mainlobe_reach_cells(db) - 0.5).abs() < 1e-9);
        // The main lobe ends at the first null, two cells out.
        let r60 = mainlobe_reach_cells(60.0);
        assert!(r60 < 2.0 && r60 > 1.9, "{r60}");
        assert!(mainlobe_reach_cells(20.0) < r60);
    }
}

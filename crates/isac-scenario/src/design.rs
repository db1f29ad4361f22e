//! Analytic design screens (paper sec mt:geometry, assoc:heading, eqs. elobs /
//! elaz): closed-form geometry per CPI, no simulation.
//!
//! Definitions (each evaluated at the CPI reference time of every CPI):
//!
//! * A target is **live** in a CPI when its trajectory exists at that time, and
//!   **in the notch** when its aliased `|range rate|` (folded into the
//!   unambiguous interval, see [`crate::design_waveform`]) is below
//!   `detector.notch_halfwidth_mps`.
//! * A pair is **resolvable** when the detector can split it into two cells:
//!   `|dR_a - dR_b| > c/B` (true range resolution, not the zero-padded bin) or
//!   `|v_a - v_b| > lambda / T_CPI` (true Doppler resolution).
//! * The **association distance without elevation** of a pair is
//!   `d2 = (dR/sigma_R)^2 + (dv/sigma_v)^2 + (daz/sigma_az)^2` with the tracker's
//!   measurement sigmas; with elevation `d2_el = d2 + (del/sigma_el)^2`.
//! * A pair is **elevation-decisive** when it is resolvable, `d2 < gate` (the
//!   tracker's gate cannot tell the two apart on range, rate and azimuth) and
//!   `d2_el >= gate` (adding elevation does).
//! * A pair is **array-separable** when the receive array puts it at least
//!   one Rayleigh width apart, `(du C s)^2 + (dw R s)^2 >= 1` in direction
//!   cosines (`isac_eval::detector::separable`; 2 x 4 half-wavelength UPA:
//!   `du >= 0.5`, 30 deg in azimuth at boresight), the question the
//!   array-resolving detector (`detector.resolve = angle | clean`) adds; the
//!   detection summary also asks the weaker echo to stand within 25 dB.
//! * **resolvable_fraction**: CPIs with at least two live targets in which every
//!   live pair is resolvable, over CPIs with at least two live targets.
//! * **elevation_only_fraction**: CPIs with at least two live targets in which
//!   some pair is elevation-decisive, over the same CPIs.
//! * Pair **neither_separated_fraction**: `|daz| < sigma_az` and `|del| < sigma_el`.
//! * Pair **nms_merged_fraction**: `|dR_a - dR_b| <= nms_range_bins * range_bin`
//!   and `|v_a - v_b| <= nms_doppler_bins * doppler_bin` (the stronger peak's
//!   suppression window holds the weaker one).
//! * **altitude_observable**: median elevation above `altitude_gate_sigmas x
//!   sigma_el` (eq. elobs), with the ground-range bound
//!   `r < (z - z_gNB) / tan(k sigma_el)`; the azimuth bound
//!   `r > y_max / tan(az_limit)` and the height that satisfies both (eq. elaz).

pub use crate::design_look::{looks, median, Look};
use crate::validate::Scenario;
use isac_eval::detector::{ArrayResolution, ARRAY_FLOOR_DB};
use serde::Serialize;

/// Scene-level resolution cells and the two scene fractions.
#[derive(Debug, Clone, Serialize)]
pub struct DesignReport {
    /// Scenario name.
    pub scenario: String,
    /// True range resolution c/B, m.
    pub range_resolution_m: f64,
    /// Zero-padded range bin, m (a sampling interval, not a resolution).
    pub range_bin_m: f64,
    /// Doppler (range-rate) resolution lambda/T_CPI, m/s.
    pub doppler_resolution_mps: f64,
    /// Doppler FFT bin in range rate, m/s.
    pub doppler_bin_mps: f64,
    /// Zero-Doppler notch half-width, m/s.
    pub notch_halfwidth_mps: f64,
    /// NMS range radius, m.
    pub nms_radius_m: f64,
    /// Azimuth limit used by the elevation/azimuth bound (eq. elaz), deg.
    pub azimuth_limit_deg: f64,
    /// CPIs in the run.
    pub cpis: u64,
    /// CPIs with at least two live targets.
    pub multi_target_cpis: u64,
    /// Fraction of multi-target CPIs with every live pair resolvable (0..1).
    pub resolvable_fraction: f64,
    /// Fraction of multi-target CPIs in which elevation is the deciding discriminant (0..1).
    pub elevation_only_fraction: f64,
    /// Fraction of multi-target CPIs with every live pair resolvable in
    /// range or Doppler or array-separable (0..1).
    pub resolvable_with_array_fraction: f64,
    /// Per-target screens.
    pub targets: Vec<TargetDesign>,
    /// Per-pair screens.
    pub pairs: Vec<PairDesign>,
    /// The SRS period's intervals, every NR periodicity, and per-target
    /// fold, walk and notch screens.
    pub waveform: crate::design_waveform::WaveformScreen,
    /// Each target's Cramer-Rao bounds at its expected S/N.
    pub crlb: crate::design_crlb::CrlbScreen,
    /// Per-pair and across-pair screens of a scene with several UEs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub multistatic: Option<crate::design_pairs::PairsScreen>,
}

/// Per-target screens over its live CPIs.
#[derive(Debug, Clone, Serialize)]
pub struct TargetDesign {
    /// Target name.
    pub name: String,
    /// Median altitude, m.
    #[serde(skip_serializing_if = "not_finite")]
    pub altitude_m: f64,
    /// Declared RCS, dBsm.
    #[serde(skip_serializing_if = "not_finite")]
    pub rcs_dbsm: f64,
    /// Live CPIs.
    pub live_cpis: u64,
    /// Elevation median, deg.
    #[serde(skip_serializing_if = "not_finite")]
    pub elevation_median_deg: f64,
    /// Elevation minimum, deg.
    #[serde(skip_serializing_if = "not_finite")]
    pub elevation_min_deg: f64,
    /// Elevation maximum, deg.
    #[serde(skip_serializing_if = "not_finite")]
    pub elevation_max_deg: f64,
    /// Excess range minimum, m.
    #[serde(skip_serializing_if = "not_finite")]
    pub excess_range_min_m: f64,
    /// Excess range maximum, m.
    #[serde(skip_serializing_if = "not_finite")]
    pub excess_range_max_m: f64,
    /// Range rate minimum, m/s.
    #[serde(skip_serializing_if = "not_finite")]
    pub range_rate_min_mps: f64,
    /// Range rate maximum, m/s.
    #[serde(skip_serializing_if = "not_finite")]
    pub range_rate_max_mps: f64,
    /// Cone-angle azimuth minimum, deg.
    #[serde(skip_serializing_if = "not_finite")]
    pub azimuth_min_deg: f64,
    /// Cone-angle azimuth maximum, deg.
    #[serde(skip_serializing_if = "not_finite")]
    pub azimuth_max_deg: f64,
    /// Ground-bearing minimum, deg.
    #[serde(skip_serializing_if = "not_finite")]
    pub ground_bearing_min_deg: f64,
    /// Ground-bearing maximum, deg.
    #[serde(skip_serializing_if = "not_finite")]
    pub ground_bearing_max_deg: f64,
    /// Fraction of live CPIs inside the zero-Doppler notch (0..1).
    #[serde(skip_serializing_if = "not_finite")]
    pub notch_fraction: f64,
    /// Median elevation over sigma_el.
    #[serde(skip_serializing_if = "not_finite")]
    pub elevation_to_error_ratio: f64,
    /// Median elevation exceeds k sigma_el (eq. elobs).
    pub altitude_observable: bool,
    /// Eq. elobs: largest ground range at which the elevation clears k sigma_el at this height, m.
    #[serde(skip_serializing_if = "not_finite")]
    pub ground_range_max_for_elevation_m: f64,
    /// Eq. elaz: smallest ground range keeping the excursion within the azimuth limit, m.
    #[serde(skip_serializing_if = "not_finite")]
    pub ground_range_min_for_azimuth_m: f64,
    /// Eq. elaz: lowest height at which some ground range satisfies both, m.
    #[serde(skip_serializing_if = "not_finite")]
    pub altitude_min_for_both_m: f64,
    /// Median ground range, m.
    #[serde(skip_serializing_if = "not_finite")]
    pub ground_range_median_m: f64,
}

/// Per-pair screens over CPIs where both are live.
#[derive(Debug, Clone, Serialize)]
pub struct PairDesign {
    /// First target.
    pub a: String,
    /// Second target.
    pub b: String,
    /// CPIs with both live.
    pub joint_cpis: u64,
    /// Median |azimuth difference|, deg.
    #[serde(skip_serializing_if = "not_finite")]
    pub azimuth_sep_median_deg: f64,
    /// Median |elevation difference|, deg.
    #[serde(skip_serializing_if = "not_finite")]
    pub elevation_sep_median_deg: f64,
    /// Separated by neither angle against the tracker's angle sigmas (0..1).
    #[serde(skip_serializing_if = "not_finite")]
    pub neither_separated_fraction: f64,
    /// Merged by the detector's NMS window (0..1).
    #[serde(skip_serializing_if = "not_finite")]
    pub nms_merged_fraction: f64,
    /// Resolvable in range or Doppler (0..1).
    #[serde(skip_serializing_if = "not_finite")]
    pub resolvable_fraction: f64,
    /// Elevation-decisive (0..1).
    #[serde(skip_serializing_if = "not_finite")]
    pub elevation_decisive_fraction: f64,
    /// Median separation at the array, Rayleigh widths.
    #[serde(skip_serializing_if = "not_finite")]
    pub array_separation_median_beamwidths: f64,
    /// Separated by the array (0..1).
    #[serde(skip_serializing_if = "not_finite")]
    pub array_separable_fraction: f64,
    /// Resolvable in range or Doppler, or separated by the array (0..1).
    #[serde(skip_serializing_if = "not_finite")]
    pub resolvable_with_array_fraction: f64,
}

/// The thresholds the screens use, taken from the scenario's stage configs.
#[derive(Debug, Clone, Copy)]
pub struct Cells {
    /// c/B, m.
    pub range_resolution_m: f64,
    /// lambda/T_CPI, m/s.
    pub doppler_resolution_mps: f64,
    /// Notch half-width, m/s.
    pub notch_mps: f64,
    /// Unambiguous range-rate half-interval lambda / (2 T_srs), m/s.
    pub unambiguous_mps: f64,
    /// NMS range window, m.
    pub nms_range_m: f64,
    /// NMS Doppler window, m/s.
    pub nms_rate_mps: f64,
    /// Tracker sigmas: range m, rate m/s, az deg, el deg.
    pub sigma: [f64; 4],
    /// Tracker gate (squared Mahalanobis).
    pub gate: f64,
    /// The receive array's resolution.
    pub array: ArrayResolution,
}

impl Cells {
    /// Thresholds of a scenario.
    pub fn of(s: &Scenario) -> Cells {
        let w = &s.waveform;
        let t = &s.tracker;
        Cells {
            range_resolution_m: w.range_resolution_m,
            doppler_resolution_mps: w.doppler_resolution_mps,
            notch_mps: s.detector.notch_halfwidth_mps,
            unambiguous_mps: w.range_rate_nyquist_mps,
            nms_range_m: s.detector.nms_range_bins as f64 * w.range_bin_m,
            nms_rate_mps: s.detector.nms_doppler_bins as f64 * w.doppler_bin_mps,
            sigma: [
                t.sigma_range_m,
                t.sigma_range_rate_mps,
                t.sigma_azimuth_deg,
                t.sigma_elevation_deg,
            ],
            gate: t.gate,
            array: ArrayResolution {
                rows: s.gnb.rows as u32,
                columns: s.gnb.columns as u32,
                spacing_wavelengths: s.gnb.spacing_wavelengths,
                floor_db: ARRAY_FLOOR_DB,
            },
        }
    }

    /// Separation at the array, Rayleigh widths.
    pub fn array_separation(&self, a: &Look, b: &Look) -> f64 {
        self.array.separation_beamwidths(
            (a.azimuth_deg, a.elevation_deg),
            (b.azimuth_deg, b.elevation_deg),
        )
    }

    /// At least one Rayleigh width apart at the array.
    pub fn array_separable(&self, a: &Look, b: &Look) -> bool {
        self.array_separation(a, b) >= 1.0
    }

    /// True when the aliased `|range rate|` (what the Doppler FFT sees) is
    /// inside the notch.
    pub fn in_notch(&self, l: &Look) -> bool {
        crate::design_waveform::fold_range_rate_mps(l.range_rate_mps, self.unambiguous_mps).abs()
            < self.notch_mps
    }

    /// Resolvable in range or Doppler cells.
    pub fn resolvable(&self, a: &Look, b: &Look) -> bool {
        (a.excess_range_m - b.excess_range_m).abs() > self.range_resolution_m
            || (a.range_rate_mps - b.range_rate_mps).abs() > self.doppler_resolution_mps
    }

    /// Merged by the NMS window.
    pub fn nms_merged(&self, a: &Look, b: &Look) -> bool {
        (a.excess_range_m - b.excess_range_m).abs() <= self.nms_range_m
            && (a.range_rate_mps - b.range_rate_mps).abs() <= self.nms_rate_mps
    }

    /// Squared association distance on range, rate and azimuth.
    pub fn d2_no_elevation(&self, a: &Look, b: &Look) -> f64 {
        let s = self.sigma;
        ((a.excess_range_m - b.excess_range_m) / s[0]).powi(2)
            + ((a.range_rate_mps - b.range_rate_mps) / s[1]).powi(2)
            + ((a.azimuth_deg - b.azimuth_deg) / s[2]).powi(2)
    }

    /// Elevation-decisive: resolvable, inseparable on range/rate/azimuth, separable with elevation.
    pub fn elevation_decisive(&self, a: &Look, b: &Look) -> bool {
        let d2 = self.d2_no_elevation(a, b);
        let d2e = d2 + ((a.elevation_deg - b.elevation_deg) / self.sigma[3]).powi(2);
        self.resolvable(a, b) && d2 < self.gate && d2e >= self.gate
    }

    /// Separated by neither angle (against one sigma each).
    pub fn neither_separated(&self, a: &Look, b: &Look) -> bool {
        (a.azimuth_deg - b.azimuth_deg).abs() < self.sigma[2]
            && (a.elevation_deg - b.elevation_deg).abs() < self.sigma[3]
    }
}

fn frac(num: u64, den: u64) -> f64 {
    if den == 0 {
        0.0
    } else {
        num as f64 / den as f64
    }
}

/// Undefined quantities (a target never live, a pair never live together)
/// are NaN in memory and omitted from JSON, never `null`.
fn not_finite(v: &f64) -> bool {
    !v.is_finite()
}

/// Evaluate every screen of a scenario. `azimuth_limit_deg` is eq. elaz's
/// theta_az^max.
pub fn design(s: &Scenario, azimuth_limit_deg: f64) -> DesignReport {
    let cells = Cells::of(s);
    let all = looks(s);
    let sig_el = s.tracker.sigma_elevation_deg;
    let k_el = s.tracker.altitude_gate_sigmas;
    let g = s.geometry();
    let mut targets = Vec::new();
    for (t, ls) in s.targets.iter().zip(&all) {
        let live: Vec<&Look> = ls.iter().flatten().collect();
        let col = |f: fn(&Look) -> f64| live.iter().map(|l| f(l)).collect::<Vec<f64>>();
        let el = col(|l| l.elevation_deg);
        let dr = col(|l| l.excess_range_m);
        let rr = col(|l| l.range_rate_mps);
        let az = col(|l| l.azimuth_deg);
        let gb = col(|l| l.ground_bearing_deg);
        let z = col(|l| l.position_m.z);
        let gr: Vec<f64> = live
            .iter()
            .map(|l| g.ground_range_m(l.position_m))
            .collect();
        let cross: Vec<f64> = live
            .iter()
            .map(|l| (l.position_m - g.gnb_m).dot(g.array.column_axis).abs())
            .collect();
        let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
        let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let notch = live.iter().filter(|l| cells.in_notch(l)).count() as u64;
        let el_med = median(&el);
        let alt = median(&z);
        let h = alt - g.gnb_m.z;
        let tan_el = (k_el * sig_el).to_radians().tan();
        let tan_az = azimuth_limit_deg.to_radians().tan();
        let y_max = max(&cross);
        targets.push(TargetDesign {
            name: t.name.clone(),
            altitude_m: alt,
            rcs_dbsm: t.rcs_dbsm,
            live_cpis: live.len() as u64,
            elevation_median_deg: el_med,
            elevation_min_deg: min(&el),
            elevation_max_deg: max(&el),
            excess_range_min_m: min(&dr),
            excess_range_max_m: max(&dr),
            range_rate_min_mps: min(&rr),
            range_rate_max_mps: max(&rr),
            azimuth_min_deg: min(&az),
            azimuth_max_deg: max(&az),
            ground_bearing_min_deg: min(&gb),
            ground_bearing_max_deg: max(&gb),
            notch_fraction: frac(notch, live.len() as u64),
            elevation_to_error_ratio: el_med / sig_el,
            altitude_observable: el_med > k_el * sig_el,
            ground_range_max_for_elevation_m: h / tan_el,
            ground_range_min_for_azimuth_m: y_max / tan_az,
            altitude_min_for_both_m: g.gnb_m.z + y_max * tan_el / tan_az,
            ground_range_median_m: median(&gr),
        });
    }

    let n = s.targets.len();
    let mut pairs = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            let both: Vec<(&Look, &Look)> = all[i]
                .iter()
                .zip(&all[j])
                .filter_map(|(a, b)| Some((a.as_ref()?, b.as_ref()?)))
                .collect();
            let count = |f: &dyn Fn(&Look, &Look) -> bool| {
                both.iter().filter(|(a, b)| f(a, b)).count() as u64
            };
            let m = both.len() as u64;
            let daz: Vec<f64> = both
                .iter()
                .map(|(a, b)| (a.azimuth_deg - b.azimuth_deg).abs())
                .collect();
            let del: Vec<f64> = both
                .iter()
                .map(|(a, b)| (a.elevation_deg - b.elevation_deg).abs())
                .collect();
            pairs.push(PairDesign {
                a: s.targets[i].name.clone(),
                b: s.targets[j].name.clone(),
                joint_cpis: m,
                azimuth_sep_median_deg: median(&daz),
                elevation_sep_median_deg: median(&del),
                neither_separated_fraction: frac(count(&|a, b| cells.neither_separated(a, b)), m),
                nms_merged_fraction: frac(count(&|a, b| cells.nms_merged(a, b)), m),
                resolvable_fraction: frac(count(&|a, b| cells.resolvable(a, b)), m),
                elevation_decisive_fraction: frac(count(&|a, b| cells.elevation_decisive(a, b)), m),
                array_separation_median_beamwidths: median(
                    &both
                        .iter()
                        .map(|(a, b)| cells.array_separation(a, b))
                        .collect::<Vec<_>>(),
                ),
                array_separable_fraction: frac(count(&|a, b| cells.array_separable(a, b)), m),
                resolvable_with_array_fraction: frac(
                    count(&|a, b| cells.resolvable(a, b) || cells.array_separable(a, b)),
                    m,
                ),
            });
        }
    }

    let (mut multi, mut all_res, mut el_only, mut all_arr) = (0u64, 0u64, 0u64, 0u64);
    for k in 0..s.cpi_count as usize {
        let live: Vec<&Look> = all.iter().filter_map(|ls| ls[k].as_ref()).collect();
        if live.len() < 2 {
            continue;
        }
        multi += 1;
        let mut every = true;
        let mut every_arr = true;
        let mut any_el = false;
        for a in 0..live.len() {
            for b in a + 1..live.len() {
                every &= cells.resolvable(live[a], live[b]);
                every_arr &=
                    cells.resolvable(live[a], live[b]) || cells.array_separable(live[a], live[b]);
                any_el |= cells.elevation_decisive(live[a], live[b]);
            }
        }
        all_res += every as u64;
        all_arr += every_arr as u64;
        el_only += any_el as u64;
    }

    let w = &s.waveform;
    DesignReport {
        scenario: s.name.clone(),
        range_resolution_m: w.range_resolution_m,
        range_bin_m: w.range_bin_m,
        doppler_resolution_mps: w.doppler_resolution_mps,
        doppler_bin_mps: w.doppler_bin_mps,
        notch_halfwidth_mps: s.detector.notch_halfwidth_mps,
        nms_radius_m: cells.nms_range_m,
        azimuth_limit_deg,
        cpis: s.cpi_count,
        multi_target_cpis: multi,
        resolvable_fraction: frac(all_res, multi),
        elevation_only_fraction: frac(el_only, multi),
        resolvable_with_array_fraction: frac(all_arr, multi),
        waveform: crate::design_waveform::screen(s, &all),
        crlb: crate::design_crlb::screen(s, &all),
        multistatic: crate::design_pairs::screen(s),
        targets,
        pairs,
    }
}

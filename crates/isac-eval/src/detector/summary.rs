//! The per-target detection summary `isac run` prints after the PHY stage:
//! in how many live CPIs a target has a detection of its own under a
//! one-to-one assignment (gate at the truth, in the tracker's measurement-sigma
//! units), and the median SNR and errors of those detections; beside it, in
//! how many the detector could report the target at all
//! ([`super::resolvable`]), and how often it did then.
//!
//! Inputs are plain: the targets' names and RCS, the detector's NMS facts,
//! the scoring settings, and per CPI the report with the live targets'
//! truth at its time.
//!
//! Several bistatic pairs (one report per pair per CPI, added one after the
//! other): a row's counts are fused per CPI (available when some pair has a
//! detection of its own, reportable when some pair can report it), its
//! medians pool every pair's own detections, and with two or more pairs
//! each row lists the pairs' own values ([`PairDetections`]). With one pair
//! a row is that pair's and lists no pairs.

use super::resolvable::{
    bistatic_strength, resolvable, resolvable_clean, resolvable_lobe, Echo, LobeLimits, MapLimits,
};
use super::separable::{resolvable_with_array, ArrayResolution};
use crate::{assign_detections, ScoringSettings};
use isac_types::{DetectionReport, Vec3};
use serde::Serialize;
use std::collections::BTreeMap;

/// One target's row.
#[derive(Debug, Clone, Serialize)]
pub struct TargetDetections {
    /// Target name.
    pub name: String,
    /// CPIs in which the target is live.
    pub live_cpis: u64,
    /// Fraction of live CPIs with a detection of its own.
    pub availability: f64,
    /// Fraction of live CPIs in which its echo is reportable: in the gate,
    /// outside the notch, no other echo's main lobe above its peak inside its
    /// NMS window ([`super::resolvable`]); the expected ceiling of
    /// `availability` (the radar-equation ranking of a close pair can err).
    pub resolvable: f64,
    /// Fraction of the reportable CPIs with a detection of its own (NaN,
    /// and omitted from JSON, when it is never reportable).
    #[serde(skip_serializing_if = "not_finite")]
    pub availability_when_resolvable: f64,
    /// Median SNR of its detections, dB. This and the medians below are NaN,
    /// and omitted from JSON, when the target has no detection of its own.
    #[serde(skip_serializing_if = "not_finite")]
    pub snr_db_median: f64,
    /// Median |error| in total range (after the tracker's bias correction), m.
    #[serde(skip_serializing_if = "not_finite")]
    pub range_error_median_m: f64,
    /// Median |error| in range rate, m/s.
    #[serde(skip_serializing_if = "not_finite")]
    pub range_rate_error_median_mps: f64,
    /// Median |error| in azimuth, deg.
    #[serde(skip_serializing_if = "not_finite")]
    pub azimuth_error_median_deg: f64,
    /// Median |error| in elevation, deg.
    #[serde(skip_serializing_if = "not_finite")]
    pub elevation_error_median_deg: f64,
    /// Per bistatic pair, in pair order: only with two or more pairs
    /// (omitted from JSON otherwise).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub pairs: Vec<PairDetections>,
}

/// One target's detection figures in one bistatic pair (that pair's
/// reports alone).
#[derive(Debug, Clone, Serialize)]
pub struct PairDetections {
    /// The pair: 1-based UE index.
    pub pair: u16,
    /// CPIs in which the target is live and this pair reported.
    pub live_cpis: u64,
    /// Fraction of them with a detection of its own in this pair.
    pub availability: f64,
    /// Fraction of them in which this pair could report its echo.
    pub resolvable: f64,
    /// Of the reportable CPIs, the fraction with a detection of its own
    /// (NaN, omitted from JSON, when never reportable).
    #[serde(skip_serializing_if = "not_finite")]
    pub availability_when_resolvable: f64,
    /// Median SNR of its detections in this pair, dB (NaN, omitted, without any).
    #[serde(skip_serializing_if = "not_finite")]
    pub snr_db_median: f64,
}

fn not_finite(v: &f64) -> bool {
    !v.is_finite()
}

impl TargetDetections {
    /// Why some of this row's quantities are undefined (printed as `n/a`),
    /// or `None` when every one is defined.
    pub fn not_observable_note(&self) -> Option<String> {
        let mut why = Vec::new();
        if self.live_cpis == 0 {
            why.push("never live in the run".to_string());
        } else {
            if !self.availability_when_resolvable.is_finite() {
                why.push(
                    "avail|res n/a (never reportable: outside the gate, in the notch or under \
                     another echo's lobe in every live CPI)"
                        .to_string(),
                );
            }
            if !self.snr_db_median.is_finite() {
                why.push("SNR and error medians n/a (no detection of its own)".to_string());
            }
        }
        (!why.is_empty()).then(|| format!("{}: {}", self.name, why.join("; ")))
    }
}

/// One target the summary follows.
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryTarget {
    /// Target name.
    pub name: String,
    /// Radar cross-section, dBsm (ranks echoes by the bistatic radar equation).
    pub rcs_dbsm: f64,
}

/// The detector's non-maximum-suppression rule, as the summary models it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NmsRule {
    /// Local-maximum or greedy NMS: the window rule ([`resolvable`]).
    Window,
    /// The lobe rule ([`resolvable_lobe`]) with its margin, dB.
    Lobe {
        /// `detector.nms_lobe_margin_db`.
        margin_db: f64,
    },
    /// Successive cancellation, no window ([`resolvable_clean`]).
    Clean,
}

/// What the summary needs to know of the detector, in its own units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectorFacts {
    /// NMS half-window in range bins.
    pub nms_range_bins: usize,
    /// NMS half-window in Doppler bins.
    pub nms_doppler_bins: usize,
    /// Doppler FFT size (the map's range-rate span in bins).
    pub doppler_fft_size: usize,
    /// The NMS rule.
    pub rule: NmsRule,
    /// The array model's floor, dB, when the array-resolving detector is on
    /// (`detector.resolve = angle | clean`): an echo the NMS rule merges is
    /// still reportable when the array separates it
    /// ([`super::separable`]); `None` for the range-Doppler rule alone.
    pub array_floor_db: Option<f64>,
}

/// Accumulates the summary CPI by CPI.
#[derive(Debug, Clone)]
pub struct DetectionSummary {
    acc: Vec<Acc>,
    rcs_dbsm: Vec<f64>,
    detector: DetectorFacts,
    scoring: ScoringSettings,
    /// Per pair, per target.
    pairs: BTreeMap<u16, Vec<Counts>>,
    /// The CPI being added (several pairs' reports): its index, the pairs
    /// added to it and, per target live in it, (reportable in some pair,
    /// own detection in some pair).
    current: Option<Current>,
}

/// The CPI being added.
#[derive(Debug, Clone)]
struct Current {
    cpi: u64,
    pairs: Vec<u16>,
    live: BTreeMap<usize, (bool, bool)>,
}

/// CPI counts of one target (fused, or in one pair).
#[derive(Debug, Clone, Copy, Default)]
struct Counts {
    live: u64,
    detected: u64,
    resolvable: u64,
    detected_resolvable: u64,
}

impl Counts {
    fn add(&mut self, seen: bool, own: bool) {
        self.live += 1;
        self.detected += u64::from(own);
        self.resolvable += u64::from(seen);
        self.detected_resolvable += u64::from(seen && own);
    }

    fn availability(&self) -> f64 {
        if self.live == 0 {
            0.0
        } else {
            self.detected as f64 / self.live as f64
        }
    }

    fn resolvable(&self) -> f64 {
        if self.live == 0 {
            0.0
        } else {
            self.resolvable as f64 / self.live as f64
        }
    }

    fn availability_when_resolvable(&self) -> f64 {
        if self.resolvable == 0 {
            f64::NAN
        } else {
            self.detected_resolvable as f64 / self.resolvable as f64
        }
    }
}

#[derive(Debug, Clone, Default)]
struct Acc {
    name: String,
    /// Fused per CPI (CPIs before the current one).
    counts: Counts,
    /// Every pair's own detections, pooled.
    snr: Vec<f64>,
    err: [Vec<f64>; 4],
    /// Per pair: the SNR of its own detections.
    pair_snr: BTreeMap<u16, Vec<f64>>,
}

/// The report's map and the detector's NMS window in physical units.
fn map_limits(d: &DetectorFacts, report: &DetectionReport) -> MapLimits {
    let op = &report.operating;
    MapLimits {
        window_range_m: d.nms_range_bins as f64 * op.range_bin_m,
        window_range_rate_mps: d.nms_doppler_bins as f64 * op.range_rate_bin_mps,
        span_range_rate_mps: d.doppler_fft_size as f64 * op.range_rate_bin_mps,
        notch_halfwidth_mps: op.notch_halfwidth_mps,
        range_gate_m: op.range_gate_m,
        range_resolution_m: op.range_resolution_m,
        range_rate_resolution_mps: op.range_rate_resolution_mps,
    }
}

fn median(v: &[f64]) -> f64 {
    isac_types::special::median(v).unwrap_or(f64::NAN)
}

impl DetectionSummary {
    /// Empty summary for `targets`; detections are assigned to the truth with
    /// `scoring`'s sigmas, range bias and gate (its `sigma_source` is not
    /// consulted), as the evaluation's availability does.
    pub fn new(
        targets: &[SummaryTarget],
        detector: DetectorFacts,
        scoring: ScoringSettings,
    ) -> Self {
        DetectionSummary {
            acc: targets
                .iter()
                .map(|t| Acc {
                    name: t.name.clone(),
                    ..Acc::default()
                })
                .collect(),
            rcs_dbsm: targets.iter().map(|t| t.rcs_dbsm).collect(),
            detector,
            scoring,
            pairs: BTreeMap::new(),
            current: None,
        }
    }

    /// Close the current CPI into the fused counts.
    fn flush(&mut self) {
        if let Some(c) = self.current.take() {
            for (t, (seen, own)) in c.live {
                self.acc[t].counts.add(seen, own);
            }
        }
    }

    /// Add one CPI's report with the truth at the report's time: `live[i]`
    /// is the index (into the targets given to [`DetectionSummary::new`]) of
    /// the target whose position and velocity are `states[i]`. Reports of
    /// several pairs of one CPI (`cpi` equal) come one after the other.
    /// The assignment is the evaluation's own ([`assign_detections`]), so the
    /// availability is the one `summary.json` scores.
    ///
    /// # Panics
    /// When `live` and `states` differ in length or `live` names a target
    /// the summary was not built with (a caller's bug, not bad data).
    pub fn add(&mut self, report: &DetectionReport, live: &[usize], states: &[(Vec3, Vec3)]) {
        assert_eq!(live.len(), states.len(), "one state per live target");
        let pair = crate::pair_of(report);
        // A new CPI: another index, or a pair the current one already has.
        if self
            .current
            .as_ref()
            .is_some_and(|c| c.cpi != report.cpi || c.pairs.contains(&pair))
        {
            self.flush();
        }
        let g = report.geometry;
        let sc = &self.scoring;
        let assignment = assign_detections(states, report, &sc.sigmas, sc.range_bias_m, sc.gate);
        let echoes: Vec<Echo> = live
            .iter()
            .zip(states)
            .map(|(&t, &(p, v))| Echo {
                excess_range_m: g.excess_range_m(p),
                range_rate_mps: g.range_rate_mps(p, v),
                strength: bistatic_strength(
                    self.rcs_dbsm[t],
                    (p - g.ue_m).norm(),
                    (p - g.gnb_m).norm(),
                ),
                azimuth_deg: g.azimuth_rad(p).to_degrees(),
                elevation_deg: g.elevation_rad(p).to_degrees(),
            })
            .collect();
        let lim = map_limits(&self.detector, report);
        let seen = match self.detector.rule {
            NmsRule::Lobe { margin_db } => resolvable_lobe(
                &echoes,
                &lim,
                &LobeLimits {
                    range_bin_m: report.operating.range_bin_m,
                    range_rate_bin_mps: report.operating.range_rate_bin_mps,
                    margin: isac_types::consts::db_to_lin(margin_db),
                },
            ),
            NmsRule::Window => resolvable(&echoes, &lim),
            NmsRule::Clean => resolvable_clean(&echoes, &lim),
        };
        let seen = match self.detector.array_floor_db {
            Some(floor_db) => resolvable_with_array(
                &echoes,
                &lim,
                &seen,
                &ArrayResolution::of(&report.operating.array, floor_db),
            ),
            None => seen,
        };
        let n = self.acc.len();
        let pair_counts = self
            .pairs
            .entry(pair)
            .or_insert_with(|| vec![Counts::default(); n]);
        let current = self.current.get_or_insert_with(|| Current {
            cpi: report.cpi,
            pairs: Vec::new(),
            live: BTreeMap::new(),
        });
        current.pairs.push(pair);
        for (((t, (p, v)), slot), seen) in live.iter().zip(states).zip(assignment).zip(seen) {
            pair_counts[*t].add(seen, slot.is_some());
            let fused = current.live.entry(*t).or_insert((false, false));
            fused.0 |= seen;
            fused.1 |= slot.is_some();
            let a = &mut self.acc[*t];
            if let Some(j) = slot {
                let h = g.measure(*p, *v);
                let z = report.detections[j].to_measurement(&g, sc.range_bias_m);
                a.snr.push(report.detections[j].snr_db);
                a.pair_snr
                    .entry(pair)
                    .or_default()
                    .push(report.detections[j].snr_db);
                a.err[0].push((z.total_range_m - h.total_range_m).abs());
                a.err[1].push((z.range_rate_mps - h.range_rate_mps).abs());
                a.err[2].push((z.azimuth_rad - h.azimuth_rad).abs().to_degrees());
                a.err[3].push((z.elevation_rad - h.elevation_rad).abs().to_degrees());
            }
        }
    }

    /// The rows.
    pub fn rows(&self) -> Vec<TargetDetections> {
        let mut fused: Vec<Counts> = self.acc.iter().map(|a| a.counts).collect();
        if let Some(c) = &self.current {
            for (&t, &(seen, own)) in &c.live {
                fused[t].add(seen, own);
            }
        }
        let multi = self.pairs.len() > 1;
        self.acc
            .iter()
            .zip(fused)
            .enumerate()
            .map(|(t, (a, c))| TargetDetections {
                name: a.name.clone(),
                live_cpis: c.live,
                availability: c.availability(),
                resolvable: c.resolvable(),
                availability_when_resolvable: c.availability_when_resolvable(),
                snr_db_median: median(&a.snr),
                range_error_median_m: median(&a.err[0]),
                range_rate_error_median_mps: median(&a.err[1]),
                azimuth_error_median_deg: median(&a.err[2]),
                elevation_error_median_deg: median(&a.err[3]),
                pairs: if multi {
                    self.pairs
                        .iter()
                        .map(|(&pair, counts)| {
                            let c = counts[t];
                            PairDetections {
                                pair,
                                live_cpis: c.live,
                                availability: c.availability(),
                                resolvable: c.resolvable(),
                                availability_when_resolvable: c.availability_when_resolvable(),
                                snr_db_median: a
                                    .pair_snr
                                    .get(&pair)
                                    .map_or(f64::NAN, |v| median(v)),
                            }
                        })
                        .collect()
                } else {
                    Vec::new()
                },
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use isac_types::{BistaticGeometry, Detection, DetectorOperatingData, MeasurementSigmas};

    fn geom() -> BistaticGeometry {
        BistaticGeometry::new(Vec3::new(-75.0, 0.0, 10.0), Vec3::new(55.0, 0.0, 1.5))
    }

    fn det_at(g: &BistaticGeometry, p: Vec3, v: Vec3) -> Detection {
        let m = g.measure(p, v);
        Detection {
            excess_range_m: m.total_range_m - g.baseline_m(),
            range_rate_mps: m.range_rate_mps,
            azimuth_deg: m.azimuth_rad.to_degrees(),
            elevation_deg: m.elevation_rad.to_degrees(),
            snr_db: 20.0,
            power_db: 0.0,
            range_bin: 0,
            doppler_bin: 0,
            resolution: None,
            hover: false,
            unfolded: None,
        }
    }

    fn summary(rule: NmsRule) -> DetectionSummary {
        let t = |name: &str, rcs_dbsm| SummaryTarget {
            name: name.to_string(),
            rcs_dbsm,
        };
        DetectionSummary::new(
            &[t("A", 0.0), t("B", -10.0), t("C", 0.0)],
            DetectorFacts {
                nms_range_bins: 14,
                nms_doppler_bins: 5,
                doppler_fft_size: 128,
                rule,
                array_floor_db: None,
            },
            ScoringSettings::new(MeasurementSigmas::PAPER, 0.0, 20.0),
        )
    }

    /// A and B a metre apart (one NMS window, B 10 dB weaker), C far from
    /// both; the report holds one detection, on A. A second CPI without B.
    #[test]
    fn rows_count_live_resolvable_and_own_detections() {
        let g = geom();
        let v = Vec3::new(0.0, 5.0, 0.0);
        let a = (Vec3::new(27.0, 10.0, 55.0), v);
        let b = (Vec3::new(27.0, 11.0, 55.0), v);
        let c = (Vec3::new(-20.0, -60.0, 40.0), v);
        let mut report = DetectionReport::empty(
            "gnb-1",
            0,
            0,
            0.0,
            g,
            DetectorOperatingData::paper_reference(),
        );
        report.detections.push(det_at(&g, a.0, a.1));
        for rule in [NmsRule::Window, NmsRule::Lobe { margin_db: 3.0 }] {
            let mut sum = summary(rule);
            sum.add(&report, &[0, 1, 2], &[a, b, c]);
            sum.add(&report, &[0, 2], &[a, c]);
            let rows = sum.rows();
            let by = |n: &str| rows.iter().find(|r| r.name == n).unwrap();
            let (ra, rb, rc) = (by("A"), by("B"), by("C"));
            assert_eq!((ra.live_cpis, rb.live_cpis, rc.live_cpis), (2, 1, 2));
            assert_eq!((ra.availability, ra.resolvable), (1.0, 1.0), "{rule:?}");
            assert_eq!(ra.availability_when_resolvable, 1.0);
            assert_eq!(ra.snr_db_median, 20.0);
            assert!(ra.range_error_median_m < 1e-9 && ra.elevation_error_median_deg < 1e-9);
            // B sits in A's window, weaker: never reportable, so the
            // availability of its reportable CPIs is undefined.
            assert_eq!((rb.availability, rb.resolvable), (0.0, 0.0), "{rule:?}");
            assert!(rb.availability_when_resolvable.is_nan() && rb.snr_db_median.is_nan());
            // Undefined quantities are omitted from JSON, never `null`, and
            // the printed note says why.
            let json = serde_json::to_string(rb).unwrap();
            assert!(
                !json.contains("null") && !json.contains("snr_db_median"),
                "{json}"
            );
            let note = rb.not_observable_note().unwrap();
            assert!(
                note.contains("never reportable") && note.contains("no detection"),
                "{note}"
            );
            assert_eq!(ra.not_observable_note(), None);
            // C is reportable but the report holds nothing of it.
            assert_eq!((rc.availability, rc.resolvable), (0.0, 1.0), "{rule:?}");
            assert_eq!(rc.availability_when_resolvable, 0.0);
        }
    }
}

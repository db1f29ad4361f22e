//! The per-target detection summary `isac run` prints after the PHY stage:
//! in how many live CPIs a target has a detection of its own under a
//! one-to-one assignment (gate at the truth, in the tracker's measurement-sigma
//! units), and the median SNR and errors of those detections; beside it, in
//! how many the detector could report the target at all
//! ([`crate::resolvable`]), and how often it did then.

use crate::resolvable::{
    bistatic_strength, resolvable, resolvable_lobe, Echo, LobeLimits, MapLimits,
};
use isac_eval::assign_detections;
use isac_phy::NmsMode;
use isac_scenario::Scenario;
use isac_types::DetectionReport;
use serde::Serialize;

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
    /// NMS window ([`crate::resolvable`]); the expected ceiling of
    /// `availability` (the radar-equation ranking of a close pair can err).
    pub resolvable: f64,
    /// Fraction of the reportable CPIs with a detection of its own (NaN when
    /// it is never reportable).
    pub availability_when_resolvable: f64,
    /// Median SNR of its detections, dB.
    pub snr_db_median: f64,
    /// Median |error| in total range (after the tracker's bias correction), m.
    pub range_error_median_m: f64,
    /// Median |error| in range rate, m/s.
    pub range_rate_error_median_mps: f64,
    /// Median |error| in azimuth, deg.
    pub azimuth_error_median_deg: f64,
    /// Median |error| in elevation, deg.
    pub elevation_error_median_deg: f64,
}

/// Accumulates the summary CPI by CPI.
#[derive(Debug, Clone)]
pub struct DetectionSummary {
    acc: Vec<Acc>,
}

#[derive(Debug, Clone, Default)]
struct Acc {
    name: String,
    live: u64,
    resolvable: u64,
    detected_resolvable: u64,
    snr: Vec<f64>,
    err: [Vec<f64>; 4],
}

/// The report's map and the scenario's NMS window in physical units.
fn map_limits(s: &Scenario, report: &DetectionReport) -> MapLimits {
    let op = &report.operating;
    MapLimits {
        window_range_m: s.detector.nms_range_bins as f64 * op.range_bin_m,
        window_range_rate_mps: s.detector.nms_doppler_bins as f64 * op.range_rate_bin_mps,
        span_range_rate_mps: s.waveform.doppler_fft_size as f64 * op.range_rate_bin_mps,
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
    /// Empty summary for the scenario's targets.
    pub fn new(s: &Scenario) -> Self {
        DetectionSummary {
            acc: s
                .targets
                .iter()
                .map(|t| Acc {
                    name: t.name.clone(),
                    ..Acc::default()
                })
                .collect(),
        }
    }

    /// Add one CPI's report, with the truth evaluated at the report's time.
    /// The assignment is the evaluation's own (`isac_eval::assign_detections`),
    /// so the printed availability is the one `summary.json` scores.
    pub fn add(&mut self, s: &Scenario, report: &DetectionReport) {
        let g = report.geometry;
        let tr = &s.tracker;
        let (idx, states) = s.live_states_at(report.t);
        let sigmas = crate::scoring::scoring_settings(tr).sigmas;
        let assignment = assign_detections(&states, report, &sigmas, tr.range_bias_m, tr.gate);
        let echoes: Vec<Echo> = idx
            .iter()
            .zip(&states)
            .map(|(&t, &(p, v))| Echo {
                excess_range_m: g.excess_range_m(p),
                range_rate_mps: g.range_rate_mps(p, v),
                strength: bistatic_strength(
                    s.targets[t].rcs_dbsm,
                    (p - g.ue_m).norm(),
                    (p - g.gnb_m).norm(),
                ),
            })
            .collect();
        let lim = map_limits(s, report);
        let seen = match s.detector.nms_mode {
            NmsMode::Lobe => resolvable_lobe(
                &echoes,
                &lim,
                &LobeLimits {
                    range_bin_m: report.operating.range_bin_m,
                    range_rate_bin_mps: report.operating.range_rate_bin_mps,
                    margin: isac_types::consts::db_to_lin(s.detector.nms_lobe_margin_db),
                },
            ),
            NmsMode::LocalMax | NmsMode::Greedy => resolvable(&echoes, &lim),
        };
        for (((t, (p, v)), slot), seen) in idx.iter().zip(&states).zip(assignment).zip(seen) {
            let a = &mut self.acc[*t];
            a.live += 1;
            a.resolvable += u64::from(seen);
            a.detected_resolvable += u64::from(seen && slot.is_some());
            if let Some(j) = slot {
                let h = g.measure(*p, *v);
                let z = report.detections[j].to_measurement(&g, tr.range_bias_m);
                a.snr.push(report.detections[j].snr_db);
                a.err[0].push((z.total_range_m - h.total_range_m).abs());
                a.err[1].push((z.range_rate_mps - h.range_rate_mps).abs());
                a.err[2].push((z.azimuth_rad - h.azimuth_rad).abs().to_degrees());
                a.err[3].push((z.elevation_rad - h.elevation_rad).abs().to_degrees());
            }
        }
    }

    /// The rows.
    pub fn rows(&self) -> Vec<TargetDetections> {
        self.acc
            .iter()
            .map(|a| TargetDetections {
                name: a.name.clone(),
                live_cpis: a.live,
                availability: if a.live == 0 {
                    0.0
                } else {
                    a.snr.len() as f64 / a.live as f64
                },
                resolvable: if a.live == 0 {
                    0.0
                } else {
                    a.resolvable as f64 / a.live as f64
                },
                availability_when_resolvable: if a.resolvable == 0 {
                    f64::NAN
                } else {
                    a.detected_resolvable as f64 / a.resolvable as f64
                },
                snr_db_median: median(&a.snr),
                range_error_median_m: median(&a.err[0]),
                range_rate_error_median_mps: median(&a.err[1]),
                azimuth_error_median_deg: median(&a.err[2]),
                elevation_error_median_deg: median(&a.err[3]),
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use isac_types::DetectorOperatingData;

    fn report_at(s: &Scenario, t: f64) -> DetectionReport {
        DetectionReport::empty(
            "gnb-1",
            0,
            0,
            t,
            s.geometry(),
            DetectorOperatingData::paper_reference(),
        )
    }

    /// The diagonal scene at 9.9 s, where UAV-A and UAV-B cross (the merge
    /// the tracker's unresolved-target tests build from seed 2's tracks):
    /// B inside A's NMS window, A the stronger echo (-8 against -14 dBsm);
    /// UAV-C far from both. At 2 s all three are apart.
    #[test]
    fn the_weaker_of_the_diagonal_merge_is_not_resolvable() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/paper-3uav-diagonal.toml"
        );
        let s = Scenario::load(path, &[]).unwrap();
        let mut sum = DetectionSummary::new(&s);
        sum.add(&s, &report_at(&s, 9.9));
        let rows = sum.rows();
        let by = |n: &str| rows.iter().find(|r| r.name == n).unwrap();
        assert_eq!(by("UAV-A").resolvable, 1.0);
        assert_eq!(by("UAV-B").resolvable, 0.0);
        assert_eq!(by("UAV-C").resolvable, 1.0);
        // No detections in the report: nothing is available, and the
        // availability of resolvable CPIs is 0 where defined, NaN where not.
        assert_eq!(by("UAV-A").availability_when_resolvable, 0.0);
        assert!(by("UAV-B").availability_when_resolvable.is_nan());
        sum.add(&s, &report_at(&s, 2.0));
        let rows = sum.rows();
        let b = rows.iter().find(|r| r.name == "UAV-B").unwrap();
        assert_eq!((b.live_cpis, b.resolvable), (2, 0.5));
    }
}

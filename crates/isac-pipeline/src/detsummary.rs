//! The per-target detection summary `isac run` prints after the PHY stage:
//! in how many live CPIs a target has a detection of its own under a
//! one-to-one assignment (gate at the truth, in the tracker's measurement-sigma
//! units), and the median SNR and errors of those detections.

use isac_eval::assign::gated_min_cost;
use isac_scenario::Scenario;
use isac_types::{DetectionReport, Measurement};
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
    snr: Vec<f64>,
    err: [Vec<f64>; 4],
}

fn median(v: &[f64]) -> f64 {
    isac_scenario::design::median(v)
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
    pub fn add(&mut self, s: &Scenario, report: &DetectionReport) {
        let g = report.geometry;
        let tr = &s.tracker;
        let sig = [
            tr.sigma_range_m,
            tr.sigma_range_rate_mps,
            tr.sigma_azimuth_deg.to_radians(),
            tr.sigma_elevation_deg.to_radians(),
        ];
        let live: Vec<(usize, Measurement)> = s
            .targets
            .iter()
            .enumerate()
            .filter_map(|(i, t)| {
                let (p, v) = t.trajectory.state_at(report.t)?;
                Some((i, g.measure(p, v)))
            })
            .collect();
        let zs: Vec<Measurement> = report
            .detections
            .iter()
            .map(|d| d.to_measurement(&g, tr.range_bias_m))
            .collect();
        let diff = |a: &Measurement, b: &Measurement| {
            [
                a.total_range_m - b.total_range_m,
                a.range_rate_mps - b.range_rate_mps,
                a.azimuth_rad - b.azimuth_rad,
                a.elevation_rad - b.elevation_rad,
            ]
        };
        let (rows, cols) = (live.len(), zs.len());
        let mut cost = vec![0.0; rows * cols];
        let mut ok = vec![false; rows * cols];
        for (i, (_, h)) in live.iter().enumerate() {
            for (j, z) in zs.iter().enumerate() {
                let d = diff(z, h);
                let d2: f64 = d.iter().zip(sig).map(|(e, s)| (e / s).powi(2)).sum();
                cost[i * cols + j] = d2;
                ok[i * cols + j] = d2 <= tr.gate;
            }
        }
        let assignment = gated_min_cost(&cost, &ok, rows, cols);
        for (i, (t, h)) in live.iter().enumerate() {
            let a = &mut self.acc[*t];
            a.live += 1;
            if let Some(j) = assignment[i] {
                let d = diff(&zs[j], h);
                a.snr.push(report.detections[j].snr_db);
                a.err[0].push(d[0].abs());
                a.err[1].push(d[1].abs());
                a.err[2].push(d[2].abs().to_degrees());
                a.err[3].push(d[3].abs().to_degrees());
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
                snr_db_median: median(&a.snr),
                range_error_median_m: median(&a.err[0]),
                range_rate_error_median_mps: median(&a.err[1]),
                azimuth_error_median_deg: median(&a.err[2]),
                elevation_error_median_deg: median(&a.err[3]),
            })
            .collect()
    }
}

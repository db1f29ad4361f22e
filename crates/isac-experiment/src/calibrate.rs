//! Measurement-noise calibration by the paper's own procedure (appendix
//! Observation Model): the tracker's `R` is set from the **outlier-inclusive,
//! truth-referenced residual spread** of the detector it is fed.
//!
//! Each detection is matched to the true target nearest to it in range and
//! range rate only (never in angle, so the angle residuals are not made
//! circular), normalised by the true resolution cells; a match is kept when it
//! lies within `window_cells` cells in both. Every kept residual counts
//! (outliers included, no robust trimming) and the recommended sigma is its
//! RMS, floored at the quantisation of the interpolated bins (`bin / sqrt 12`).
//! The result is written as the `--set` lines that put it in force.
//!
//! Each estimator's **efficiency** is its measured variance (of the kept
//! residuals, about their mean) over the mean Cramer-Rao bound of the same
//! detections, each at its own reported S/N and true cone angles
//! (`isac_eval::detector::crlb`): 1 is an efficient estimator, the PHY's
//! high-S/N prediction is `phy_factors`, and outliers, model error (the
//! extended target's under-read, multipath) and low-S/N detections push it up.

use anyhow::{Context, Result};
use isac_eval::detector::crlb::{crlb, phy_factors};
use isac_record::{read_reports, read_truth_csv};
use isac_scenario::Scenario;
use isac_types::Vec3;
use serde::Serialize;
use std::path::Path;

/// Residual spread and the sigmas it recommends.
#[derive(Debug, Clone, Serialize)]
pub struct Calibration {
    /// Run directories measured.
    pub runs: Vec<String>,
    /// Matched detections.
    pub residuals: usize,
    /// Detections with no true target inside the window (not used).
    pub unmatched: usize,
    /// Mean residual (bias) in excess range, m; rate m/s; azimuth deg; elevation deg.
    pub bias: [f64; 4],
    /// RMS residual, same units.
    pub rms: [f64; 4],
    /// Recommended tracker sigmas: range m, rate m/s, azimuth deg, elevation deg.
    pub sigma: [f64; 4],
    /// The sigmas the paper's chain measured (Table params), for comparison.
    pub paper_sigma: [f64; 4],
    /// `--set` overrides that put the recommendation in force.
    pub overrides: Vec<String>,
    /// Matching window, resolution cells in range and range rate.
    pub window_cells: f64,
    /// The same window in units: excess range m, range rate m/s.
    pub window: [f64; 2],
    /// Residuals inside the paper's association gate (squared Mahalanobis
    /// distance with the paper's sigmas <= `paper_gate`), of all nearest matches.
    pub in_gate_residuals: usize,
    /// The paper's gate, squared Mahalanobis distance (Table params: 20).
    pub paper_gate: f64,
    /// RMS residual inside the paper's gate, same units as `rms`.
    pub in_gate_rms: [f64; 4],
    /// The recommendation as a scenario-ready `[tracker]` block.
    pub toml_block: String,
    /// Mean Cramer-Rao bound of the kept residuals' detections (variance),
    /// same order and units squared as `rms`.
    pub crlb_variance: [f64; 4],
    /// Measured variance over `crlb_variance` (1 = efficient); absent when
    /// no residual was kept.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub efficiency: Option<[f64; 4]>,
    /// The PHY's estimators' high-S/N variance over the bound (the efficiency
    /// they would show on point echoes in white noise).
    pub phy_factors: [f64; 4],
}

/// The four estimators of a calibration, in the order of its per-estimator
/// arrays (`rms`, `bias`, ...), as tables name them.
pub const ESTIMATORS: [&str; 4] = [
    "excess range m",
    "range rate m/s",
    "azimuth deg",
    "elevation deg",
];

impl Calibration {
    /// The efficiency table: per estimator the measured spread about the
    /// bias, the mean bound's sigma, their variance ratio, and the PHY's
    /// high-S/N prediction.
    pub fn efficiency_table(&self) -> String {
        let names = ESTIMATORS;
        let mut t = format!(
            "{:<16} {:>10} {:>10} {:>11} {:>11}\n",
            "estimator", "sd", "CRLB sd", "efficiency", "PHY factor"
        );
        for (k, name) in names.iter().enumerate() {
            let sd = (self.rms[k] * self.rms[k] - self.bias[k] * self.bias[k])
                .max(0.0)
                .sqrt();
            let eff = self
                .efficiency
                .map_or("n/a".to_string(), |e| format!("{:.2}", e[k]));
            t.push_str(&format!(
                "{:<16} {:>10.4} {:>10.4} {:>11} {:>11.2}\n",
                name,
                sd,
                self.crlb_variance[k].sqrt(),
                eff,
                self.phy_factors[k]
            ));
        }
        t.push_str(
            "efficiency: measured variance over the mean Cramer-Rao bound at each detection's own \
             S/N (1 = efficient); PHY factor: what the PHY's estimators reach on a point echo in \
             white noise\n",
        );
        t
    }
}

/// Measure the residual spread of the recorded runs in `dirs` (each a run
/// directory with `truth.csv` and `detections.jsonl`), matching within
/// `window_cells` resolution cells.
pub fn calibrate(s: &Scenario, dirs: &[&Path], window_cells: f64) -> Result<Calibration> {
    // The residuals are taken against one pair's geometry and bound.
    s.single_pair("isac calibrate")?;
    let g = s.geometry();
    let w = &s.waveform;
    let (cell_r, cell_v) = (w.range_resolution_m, w.doppler_resolution_mps);
    let mut res: Vec<[f64; 4]> = Vec::new();
    let paper_sigma = [6.0, 0.89, 6.2, 9.3];
    let paper_gate = 20.0;
    let mut gated: Vec<[f64; 4]> = Vec::new();
    let mut unmatched = 0usize;
    let setup = isac_scenario::design_crlb::crlb_setup(s);
    let mut bound_sum = [0.0f64; 4];
    for dir in dirs {
        isac_record::check_complete(dir)?;
        let tpath = dir.join(isac_record::RunFile::Truth.name());
        let text = std::fs::read_to_string(&tpath)
            .with_context(|| format!("{}: cannot read", tpath.display()))?;
        let truth = read_truth_csv(&text, &tpath.display().to_string())?;
        let reports = read_reports(&dir.join(isac_record::RunFile::Detections.name()))?;
        for r in &reports {
            let live: Vec<(Vec3, Vec3)> = truth
                .iter()
                .filter(|t| (t.t - r.t).abs() < 1e-6)
                .map(|t| (t.position_m, t.velocity_mps))
                .collect();
            for d in &r.detections {
                let best = live
                    .iter()
                    .map(|(p, v)| {
                        let angles = (
                            g.azimuth_rad(*p).to_degrees(),
                            g.elevation_rad(*p).to_degrees(),
                        );
                        let e = [
                            d.excess_range_m - g.excess_range_m(*p),
                            d.range_rate_mps - g.range_rate_mps(*p, *v),
                            d.azimuth_deg - g.azimuth_rad(*p).to_degrees(),
                            d.elevation_deg - g.elevation_rad(*p).to_degrees(),
                        ];
                        let n = (e[0] / cell_r).powi(2) + (e[1] / cell_v).powi(2);
                        (n, e, angles)
                    })
                    .min_by(|a, b| a.0.total_cmp(&b.0));
                if let Some((_, e, _)) = best {
                    let d2: f64 = (0..4).map(|k| (e[k] / paper_sigma[k]).powi(2)).sum();
                    if d2 <= paper_gate {
                        gated.push(e);
                    }
                }
                match best {
                    Some((_, e, (az, el)))
                        if e[0].abs() <= window_cells * cell_r
                            && e[1].abs() <= window_cells * cell_v =>
                    {
                        res.push(e);
                        let b = crlb(&setup, d.snr_db, az, el).to_array();
                        for k in 0..4 {
                            bound_sum[k] += b[k] * b[k];
                        }
                    }
                    _ => unmatched += 1,
                }
            }
        }
    }
    let n = res.len().max(1) as f64;
    let mut bias = [0.0; 4];
    let mut rms = [0.0; 4];
    for e in &res {
        for k in 0..4 {
            bias[k] += e[k] / n;
            rms[k] += e[k] * e[k] / n;
        }
    }
    rms.iter_mut().for_each(|v| *v = v.sqrt());
    let crlb_variance = bound_sum.map(|b| b / n);
    let efficiency = (!res.is_empty())
        .then(|| std::array::from_fn(|k| (rms[k] * rms[k] - bias[k] * bias[k]) / crlb_variance[k]));
    let ng = gated.len().max(1) as f64;
    let mut in_gate_rms = [0.0; 4];
    for e in &gated {
        for k in 0..4 {
            in_gate_rms[k] += e[k] * e[k] / ng;
        }
    }
    in_gate_rms.iter_mut().for_each(|v| *v = v.sqrt());
    let floor = [
        w.range_bin_m / 12f64.sqrt(),
        w.doppler_bin_mps / 12f64.sqrt(),
        0.0,
        0.0,
    ];
    let round_up = |v: f64| {
        // Two significant digits, rounded up.
        if v <= 0.0 {
            return 0.0;
        }
        let mag = v.log10().floor() as i32 - 1;
        let up = (v / 10f64.powi(mag)).ceil();
        let decimals = (-mag).max(0) as usize;
        format!("{:.*}", decimals, up * 10f64.powi(mag))
            .parse()
            .unwrap_or(v)
    };
    let sigma: Vec<f64> = (0..4).map(|k| round_up(rms[k].max(floor[k]))).collect();
    let names = [
        "tracker.sigma_range_m",
        "tracker.sigma_range_rate_mps",
        "tracker.sigma_azimuth_deg",
        "tracker.sigma_elevation_deg",
    ];
    Ok(Calibration {
        runs: dirs.iter().map(|d| d.display().to_string()).collect(),
        residuals: res.len(),
        unmatched,
        bias,
        rms,
        sigma: [sigma[0], sigma[1], sigma[2], sigma[3]],
        paper_sigma,
        overrides: names
            .iter()
            .zip(&sigma)
            .map(|(n, v)| format!("{n}={v}"))
            .collect(),
        window_cells,
        window: [window_cells * cell_r, window_cells * cell_v],
        in_gate_residuals: gated.len(),
        paper_gate,
        in_gate_rms,
        toml_block: format!(
            "[tracker]\n# isac calibrate, {} residuals within {} cells ({:.2} m, {:.3} m/s), outlier-inclusive\n{}\n",
            res.len(),
            window_cells,
            window_cells * cell_r,
            window_cells * cell_v,
            names
                .iter()
                .zip(&sigma)
                .map(|(n, v)| format!("{} = {v}", n.trim_start_matches("tracker.")))
                .collect::<Vec<_>>()
                .join("\n")
        ),
        crlb_variance,
        efficiency,
        phy_factors: phy_factors(&setup),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use isac_record::{write_report_line, write_truth_csv};
    use isac_types::{Detection, DetectionReport, TruthSample};

    fn setup(s: &Scenario) -> isac_eval::detector::crlb::CrlbSetup {
        isac_scenario::design_crlb::crlb_setup(s)
    }

    /// Residuals of +-e around the truth give bias 0 and RMS e exactly; a
    /// detection far from every target is counted as unmatched.
    #[test]
    fn rms_of_symmetric_residuals() {
        let path = format!(
            "{}/../../scenarios/single-target-ideal.toml",
            env!("CARGO_MANIFEST_DIR")
        );
        let s = Scenario::load(&path, &isac_scenario::Overrides::default()).unwrap();
        let g = s.geometry();
        let dir = tempfile::tempdir().unwrap();
        let mut truth = Vec::new();
        let mut lines = Vec::new();
        for k in 0..4u64 {
            let t = s.cpi_time_s(k);
            let (p, v) = s.targets[0].trajectory.state_at(t).unwrap();
            truth.push(TruthSample {
                t,
                target: "UAV-A".into(),
                position_m: p,
                velocity_mps: v,
            });
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            let det = |dr: f64| Detection {
                excess_range_m: g.excess_range_m(p) + dr,
                range_rate_mps: g.range_rate_mps(p, v) + sign * 0.01,
                azimuth_deg: g.azimuth_rad(p).to_degrees() + sign * 0.5,
                elevation_deg: g.elevation_rad(p).to_degrees() - sign * 2.0,
                snr_db: 20.0,
                power_db: 0.0,
                range_bin: 0,
                doppler_bin: 0,
                resolution: None,
                hover: false,
                unfolded: None,
            };
            let r = DetectionReport {
                schema_version: isac_types::DETECTION_SCHEMA_VERSION,
                node_id: "gnb-1".to_string(),
                sequence: k,
                cpi: k,
                t,
                detections: vec![det(sign * 1.5), det(300.0)],
                crossers: 2,
                dropped: 0,
                geometry: g,
                pair: None,
                operating: isac_types::DetectorOperatingData::paper_reference(),
                wall_s: None,
            };
            write_report_line(&mut lines, &r).unwrap();
        }
        std::fs::write(dir.path().join("detections.jsonl"), &lines).unwrap();
        let f = std::fs::File::create(dir.path().join("truth.csv")).unwrap();
        write_truth_csv(f, &truth).unwrap();
        let c = calibrate(&s, &[dir.path()], 2.0).unwrap();
        assert_eq!(c.residuals, 4);
        assert_eq!(c.unmatched, 4);
        let want = [1.5, 0.01, 0.5, 2.0];
        for (k, w) in want.iter().enumerate() {
            assert!(c.bias[k].abs() < 1e-6, "bias {k}: {}", c.bias[k]);
            assert!((c.rms[k] - w).abs() < 1e-6, "rms {k}: {}", c.rms[k]);
        }
        // Range rate is floored at the Doppler bin / sqrt(12) = 0.0204 -> 0.021.
        assert_eq!(c.sigma, [1.5, 0.021, 0.5, 2.0]);
        assert_eq!(c.overrides[0], "tracker.sigma_range_m=1.5");
        // Every kept detection reports 20 dB: the range and rate bounds are
        // the closed form's at 20 dB, and the efficiency is the variance
        // (bias 0) over them.
        let b = crlb(&setup(&s), 20.0, 0.0, 0.0);
        assert!((c.crlb_variance[0] / (b.range_m * b.range_m) - 1.0).abs() < 1e-9);
        assert!((c.crlb_variance[1] / (b.range_rate_mps * b.range_rate_mps) - 1.0).abs() < 1e-9);
        let eff = c.efficiency.unwrap();
        for (k, w) in want.iter().enumerate() {
            assert!((eff[k] - w * w / c.crlb_variance[k]).abs() < 1e-6 * eff[k]);
        }
        assert!(c.efficiency_table().contains("efficiency"));
    }
}

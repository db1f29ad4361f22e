//! Availability family (the failure chain, from detections alone):
//! availability with and without elevation, served fraction and contention.
//! Counters only.
//!
//! Several bistatic pairs (one report per pair per CPI): each pair is scored
//! on its own report as a single pair would be ([`crate::PairSummary`]); the
//! run's own availability is fused (a target-CPI is available when at least
//! one pair has it available), its contention fused
//! ([`crate::availability::fused_contested`]: two targets share a nearest
//! detection in some pair and no pair separates them), and the covered
//! target-CPIs' errors are split by how many pairs had the target available
//! ([`crate::PairCountAccuracy`]). With one pair every value is that pair's,
//! and the multistatic block is absent.
//!
//! Sigmas: [`ScoringSettings::sigmas_for`] — by default the settings' own
//! sigmas (the pipeline fills them with the tracker's assumed sigmas, which
//! is how every published number was scored), or with
//! `sigma_source = report` each report's `operating.sigmas`, the detector's
//! own characterization, so that retuning only the tracker cannot move
//! "detector-side" availability.

use super::{per_target, position, ratio, slot, Mean};
use crate::availability::{availability_frame, fused_contested, AvailabilityFrame};
use crate::config::EvalConfig;
use crate::incremental::{pair_of, CpiFrameView, MetricGenerator, TargetIndex};
use crate::settings::ScoringSettings;
use crate::summary::{MultistaticSummary, PairCountAccuracy, PairSummary, PairTargetSummary};
use isac_types::Vec3;
use std::collections::BTreeMap;

#[derive(Debug, Clone, Default)]
struct Acc {
    den: u64,
    avail: u64,
    avail_no_el: u64,
    served: u64,
}

/// Contention counters: CPIs with two or more targets, contested CPIs
/// with and without elevation.
#[derive(Debug, Clone, Default)]
struct Contention {
    frames: u64,
    contested: u64,
    contested_no_el: u64,
}

impl Contention {
    fn add(&mut self, c: Option<bool>, c0: Option<bool>) {
        if let (Some(c), Some(c0)) = (c, c0) {
            self.frames += 1;
            self.contested += u64::from(c);
            self.contested_no_el += u64::from(c0);
        }
    }
}

/// One pair's counters.
#[derive(Debug, Clone, Default)]
struct PairAcc {
    reports: u64,
    contention: Contention,
    acc: Vec<Acc>,
}

/// Squared errors of covered target-CPIs by pairs available (0, 1, 2, 3+).
#[derive(Debug, Clone, Default)]
struct Bucket {
    pos_sq: Mean,
    hor_sq: Mean,
}

const BUCKETS: [&str; 4] = ["0", "1", "2", "3+"];

/// Availability and contention counters.
#[derive(Debug, Clone)]
pub struct AvailabilityGenerator {
    scoring: ScoringSettings,
    gate: f64,
    acc: Vec<Acc>,
    contention: Contention,
    reports: u64,
    pairs: BTreeMap<u16, PairAcc>,
    buckets: [Bucket; 4],
}

/// Per-target availability values.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetAvailability {
    /// CPIs with an own gating detection over CPIs present with a report.
    pub availability: Option<f64>,
    /// Same, elevation left out.
    pub availability_no_elevation: Option<f64>,
    /// Of the available CPIs, the covered fraction.
    pub served_fraction: Option<f64>,
}

/// The availability part of the summary.
#[derive(Debug, Clone, PartialEq)]
pub struct AvailabilityPart {
    /// Contested CPIs over CPIs with two or more targets and a report.
    pub contested_fraction: Option<f64>,
    /// Same, elevation left out.
    pub contested_fraction_no_elevation: Option<f64>,
    /// CPIs with two or more targets and a report.
    pub contention_frames: u64,
    /// Detection reports seen.
    pub detection_reports: u64,
    /// Per target, in target-index order.
    pub per_target: Vec<TargetAvailability>,
    /// Per pair and fused, with two or more pairs seen.
    pub multistatic: Option<MultistaticSummary>,
}

impl AvailabilityGenerator {
    /// Gate: `config.availability_gate`, else `scoring.gate`.
    pub fn new(config: &EvalConfig, scoring: &ScoringSettings) -> Self {
        AvailabilityGenerator {
            scoring: *scoring,
            gate: config.availability_gate.unwrap_or(scoring.gate),
            acc: Vec::new(),
            contention: Contention::default(),
            reports: 0,
            pairs: BTreeMap::new(),
            buckets: Default::default(),
        }
    }
}

impl MetricGenerator for AvailabilityGenerator {
    type Part = AvailabilityPart;

    fn observe(&mut self, cpi: &CpiFrameView<'_>) {
        if cpi.reports.is_empty() {
            return;
        }
        self.reports += cpi.reports.len() as u64;
        let states: Vec<(Vec3, Vec3)> = cpi
            .truth
            .iter()
            .map(|s| (s.position_m, s.velocity_mps))
            .collect();
        let frames: Vec<AvailabilityFrame> = cpi
            .reports
            .iter()
            .map(|report| {
                let sigmas = self.scoring.sigmas_for(report);
                availability_frame(
                    &states,
                    report,
                    &sigmas,
                    self.scoring.range_bias_m,
                    self.gate,
                )
            })
            .collect();
        for (report, av) in cpi.reports.iter().zip(&frames) {
            let p = self.pairs.entry(pair_of(report)).or_default();
            p.reports += 1;
            p.contention.add(av.contested, av.contested_no_elevation);
            for (a, &ti) in cpi.targets.iter().enumerate() {
                let t = slot(&mut p.acc, ti);
                t.den += 1;
                t.avail += u64::from(av.available[a]);
                t.avail_no_el += u64::from(av.available_no_elevation[a]);
            }
        }
        let nearest: Vec<&[Option<usize>]> = frames.iter().map(|f| &f.nearest[..]).collect();
        let nearest0: Vec<&[Option<usize>]> =
            frames.iter().map(|f| &f.nearest_no_elevation[..]).collect();
        self.contention
            .add(fused_contested(&nearest), fused_contested(&nearest0));
        for (a, (&ti, s)) in cpi.targets.iter().zip(cpi.truth).enumerate() {
            let in_pairs = frames.iter().filter(|f| f.available[a]).count();
            let available = in_pairs > 0;
            let t = slot(&mut self.acc, ti);
            t.den += 1;
            t.avail += u64::from(available);
            t.avail_no_el += u64::from(frames.iter().any(|f| f.available_no_elevation[a]));
            t.served += u64::from(available && cpi.matching.covered[a]);
            if let (true, Some(j)) = (cpi.matching.covered[a], cpi.matching.attribution[a]) {
                let e = position(cpi.tracks[j]) - s.position_m;
                let b = &mut self.buckets[in_pairs.min(3)];
                b.pos_sq.push(e.norm().powi(2));
                b.hor_sq.push(e.norm_xy().powi(2));
            }
        }
    }

    fn snapshot(&self, targets: &TargetIndex) -> AvailabilityPart {
        AvailabilityPart {
            contested_fraction: ratio(self.contention.contested, self.contention.frames),
            contested_fraction_no_elevation: ratio(
                self.contention.contested_no_el,
                self.contention.frames,
            ),
            contention_frames: self.contention.frames,
            detection_reports: self.reports,
            per_target: per_target(&self.acc, targets.len(), |t| TargetAvailability {
                availability: ratio(t.avail, t.den),
                availability_no_elevation: ratio(t.avail_no_el, t.den),
                served_fraction: ratio(t.served, t.avail),
            }),
            multistatic: (self.pairs.len() > 1).then(|| self.multistatic(targets)),
        }
    }
}

/// Pooled `num / den` over targets, in name order.
fn pooled(acc: &[Acc], targets: &TargetIndex, f: fn(&Acc) -> u64) -> Option<f64> {
    let sum = |g: fn(&Acc) -> u64| {
        targets
            .sorted()
            .map(|i| acc.get(i).map_or(0, g))
            .sum::<u64>()
    };
    ratio(sum(f), sum(|t| t.den))
}

impl AvailabilityGenerator {
    fn multistatic(&self, targets: &TargetIndex) -> MultistaticSummary {
        let pairs = self
            .pairs
            .iter()
            .map(|(k, p)| {
                let per = targets
                    .sorted()
                    .map(|i| {
                        let t = p.acc.get(i).cloned().unwrap_or_default();
                        let v = PairTargetSummary {
                            availability: ratio(t.avail, t.den),
                            availability_no_elevation: ratio(t.avail_no_el, t.den),
                        };
                        (targets.name(i).to_string(), v)
                    })
                    .collect();
                let summary = PairSummary {
                    availability: pooled(&p.acc, targets, |t| t.avail),
                    availability_no_elevation: pooled(&p.acc, targets, |t| t.avail_no_el),
                    contested_fraction: ratio(p.contention.contested, p.contention.frames),
                    contested_fraction_no_elevation: ratio(
                        p.contention.contested_no_el,
                        p.contention.frames,
                    ),
                    contention_frames: p.contention.frames,
                    detection_reports: p.reports,
                    targets: per,
                };
                (k.to_string(), summary)
            })
            .collect();
        let rmse_by_pairs = BUCKETS
            .iter()
            .zip(&self.buckets)
            .map(|(k, b)| {
                let v = PairCountAccuracy {
                    samples: b.pos_sq.n,
                    position_rmse_m: b.pos_sq.rms(),
                    horizontal_rmse_m: b.hor_sq.rms(),
                };
                (k.to_string(), v)
            })
            .collect();
        MultistaticSummary {
            pairs,
            availability: pooled(&self.acc, targets, |t| t.avail),
            availability_no_elevation: pooled(&self.acc, targets, |t| t.avail_no_el),
            rmse_by_pairs,
        }
    }
}

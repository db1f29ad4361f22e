//! Incremental scoring: the [`MetricGenerator`] trait, the per-CPI view every
//! generator reads, and [`IncrementalScorer`], which runs the shared per-CPI
//! matching once and feeds every generator, so a live run can show its
//! metrics as they evolve ([`IncrementalScorer::snapshot`]) and the batch
//! [`crate::score`] is the same scorer driven over recorded frames.

use crate::assign::gated_min_cost;
use crate::config::EvalConfig;
use crate::error::{record_err, EvalError};
use crate::gospa::{distance_m, gospa_frame_assigned, switch_count, with_switching, GospaFrame};
use crate::metrics::{
    per_cpi_row, position, AccuracyGenerator, AltitudeGenerator, AvailabilityGenerator,
    ConsistencyGenerator, CoverageGenerator, GospaGenerator, IdentityGenerator, PerCpiRow,
    TrackQualityGenerator,
};
use crate::settings::ScoringSettings;
use crate::summary::{Counts, Summary, TargetSummary};
use isac_types::{BistaticGeometry, DetectionReport, TrackRecord, TrackStatus, TruthSample};
use std::collections::BTreeMap;

/// A metric family that is fed one CPI at a time.
pub trait MetricGenerator {
    /// Its part of the summary.
    type Part;
    /// Take one CPI (frames arrive in increasing time).
    fn observe(&mut self, cpi: &CpiFrameView<'_>);
    /// The part over the CPIs seen so far, without consuming the generator.
    fn snapshot(&self, targets: &TargetIndex) -> Self::Part;
    /// The final part.
    fn finish(self, targets: &TargetIndex) -> Self::Part
    where
        Self: Sized,
    {
        self.snapshot(targets)
    }
}

/// One CPI as a live caller hands it to [`IncrementalScorer::observe`].
#[derive(Debug, Clone, Copy)]
pub struct CpiInput<'a> {
    /// CPI reference time, seconds (the records' own `t` is not read).
    pub t: f64,
    /// Truth samples of this CPI (any order; one per target).
    pub truth: &'a [TruthSample],
    /// Published track records of this CPI (any order, tentative ones included:
    /// they are counted and, unless `include_tentative`, left out).
    pub tracks: &'a [TrackRecord],
    /// This CPI's detection report, if any (a single-pair run; a
    /// multistatic caller hands every pair's report to
    /// [`IncrementalScorer::observe_pairs`]).
    pub report: Option<&'a DetectionReport>,
}

/// One CPI of a multistatic run: every bistatic pair's report of the CPI
/// ([`IncrementalScorer::observe_pairs`]).
#[derive(Debug, Clone, Copy)]
pub struct CpiPairsInput<'a> {
    /// CPI reference time, seconds (the records' own `t` is not read).
    pub t: f64,
    /// Truth samples of this CPI (any order; one per target).
    pub truth: &'a [TruthSample],
    /// Published track records of this CPI (the fused set; any order,
    /// tentative ones included).
    pub tracks: &'a [TrackRecord],
    /// The CPI's detection reports, at most one per pair (any order; scored
    /// in pair order).
    pub reports: &'a [&'a DetectionReport],
}

/// The bistatic pair a report belongs to: its `pair`, 1 when absent (a
/// single-pair scene).
pub fn pair_of(report: &DetectionReport) -> u16 {
    report.pair.unwrap_or(1)
}

/// Target names in order of first appearance; a target index points here.
#[derive(Debug, Clone, Default)]
pub struct TargetIndex {
    names: Vec<String>,
    index: BTreeMap<String, usize>,
}

impl TargetIndex {
    /// Number of targets seen.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Whether no target has been seen.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// Name of target `i`.
    pub fn name(&self, i: usize) -> &str {
        &self.names[i]
    }

    /// Target indices in name order (the order every pooled value is summed in).
    pub fn sorted(&self) -> impl Iterator<Item = usize> + '_ {
        self.index.values().copied()
    }

    fn get_or_insert(&mut self, name: &str) -> usize {
        if let Some(&i) = self.index.get(name) {
            return i;
        }
        let i = self.names.len();
        self.names.push(name.to_string());
        self.index.insert(name.to_string(), i);
        i
    }
}

/// The matching of one CPI that every generator shares (docs/metrics.md,
/// "Per-frame matching"); matrices are `truth x track`, row-major.
#[derive(Debug, Clone)]
pub struct CpiMatching {
    /// Truth-to-track distances under the configured mode, m.
    pub dist_m: Vec<f64>,
    /// Per truth, the track attributed to it (assignment radius).
    pub attribution: Vec<Option<usize>>,
    /// Per truth, whether its attributed track is inside the scoring gate.
    pub covered: Vec<bool>,
    /// Per truth, whether its attribution is nearest-consistent.
    pub nearest_consistent: Vec<bool>,
    /// GOSPA of the CPI.
    pub gospa: GospaFrame,
    /// Per truth, the track GOSPA localises it to (`d < c`).
    pub gospa_assignment: Vec<Option<usize>>,
    /// GOSPA assignment switches since the previous CPI (full 1, half 1/2).
    pub gospa_switches: f64,
    /// Switching component, m.
    pub gospa_switching_m: f64,
    /// GOSPA with the switching penalty, m.
    pub gospa_with_switching_m: f64,
}

/// One CPI as every generator sees it.
#[derive(Debug, Clone, Copy)]
pub struct CpiFrameView<'a> {
    /// Frame number, from 0.
    pub index: u64,
    /// CPI reference time, seconds.
    pub t: f64,
    /// Per truth sample, its target index ([`TargetIndex`]).
    pub targets: &'a [usize],
    /// Truth samples, in target-name order.
    pub truth: &'a [&'a TruthSample],
    /// Scored track records, in id order.
    pub tracks: &'a [&'a TrackRecord],
    /// This CPI's detection reports, one per bistatic pair, in pair order
    /// (empty without a report; one in a single-pair run).
    pub reports: &'a [&'a DetectionReport],
    /// Published records of the CPI, tentative ones included.
    pub live_tracks: usize,
    /// Confirmed records of the CPI.
    pub confirmed_tracks: usize,
    /// The shared matching.
    pub matching: &'a CpiMatching,
}

impl CpiFrameView<'_> {
    /// Distance of truth `a` to track `j`, m.
    pub fn dist_m(&self, a: usize, j: usize) -> f64 {
        self.matching.dist_m[a * self.tracks.len() + j]
    }
}

/// Every generator of `summary.json`, fed CPI by CPI.
#[derive(Debug, Clone)]
pub struct IncrementalScorer {
    config: EvalConfig,
    targets: TargetIndex,
    frames: u64,
    last_t: Option<f64>,
    tentative_ignored: u64,
    prev_gospa: Vec<(usize, Option<u64>)>,
    gospa: GospaGenerator,
    identity: IdentityGenerator,
    coverage: CoverageGenerator,
    accuracy: AccuracyGenerator,
    availability: AvailabilityGenerator,
    altitude: AltitudeGenerator,
    consistency: ConsistencyGenerator,
    quality: TrackQualityGenerator,
}

impl IncrementalScorer {
    /// A scorer for one run; errors name the first bad config or settings field.
    pub fn new(
        config: &EvalConfig,
        scoring: &ScoringSettings,
        geometry: &BistaticGeometry,
    ) -> Result<Self, EvalError> {
        config.validate()?;
        scoring.validate()?;
        Ok(IncrementalScorer {
            config: config.clone(),
            targets: TargetIndex::default(),
            frames: 0,
            last_t: None,
            tentative_ignored: 0,
            prev_gospa: Vec::new(),
            gospa: GospaGenerator::default(),
            identity: IdentityGenerator::new(config),
            coverage: CoverageGenerator::new(config),
            accuracy: AccuracyGenerator::new(geometry),
            availability: AvailabilityGenerator::new(config, scoring),
            altitude: AltitudeGenerator::default(),
            consistency: ConsistencyGenerator::default(),
            quality: TrackQualityGenerator::new(config),
        })
    }

    /// Frames observed so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Score one CPI and return its row of `metrics_per_cpi.csv`. CPIs must
    /// come in increasing time; errors name the CPI and the record.
    pub fn observe(&mut self, cpi: &CpiInput<'_>) -> Result<PerCpiRow, EvalError> {
        self.observe_pairs(&CpiPairsInput {
            t: cpi.t,
            truth: cpi.truth,
            tracks: cpi.tracks,
            reports: cpi.report.as_slice(),
        })
    }

    /// [`IncrementalScorer::observe`] for a multistatic CPI: every pair's
    /// report of the CPI at once (two reports of one pair are refused).
    pub fn observe_pairs(&mut self, cpi: &CpiPairsInput<'_>) -> Result<PerCpiRow, EvalError> {
        let n = self.frames;
        if !cpi.t.is_finite() || self.last_t.is_some_and(|last| cpi.t <= last) {
            return Err(record_err(
                format!("cpi {n}"),
                "t",
                format!(
                    "must be finite and later than the previous CPI ({:?}), got {}",
                    self.last_t, cpi.t
                ),
            ));
        }
        let mut truth: Vec<&TruthSample> = Vec::with_capacity(cpi.truth.len());
        for (k, s) in cpi.truth.iter().enumerate() {
            if !s.position_m.is_finite() || !s.velocity_mps.is_finite() {
                return Err(record_err(
                    format!("cpi {n} truth[{k}] ({})", s.target),
                    "position_m/velocity_mps",
                    "must be finite",
                ));
            }
            if truth.iter().any(|o| o.target == s.target) {
                return Err(EvalError::Duplicate {
                    record: format!("cpi {n} truth[{k}]"),
                    message: format!("target {} twice in one CPI", s.target),
                });
            }
            truth.push(s);
        }
        let mut tracks: Vec<&TrackRecord> = Vec::with_capacity(cpi.tracks.len());
        let mut tentative = 0;
        for (k, r) in cpi.tracks.iter().enumerate() {
            if r.state.iter().any(|v| !v.is_finite()) {
                return Err(record_err(
                    format!("cpi {n} tracks[{k}] (id {})", r.id),
                    "state",
                    "must be finite",
                ));
            }
            if r.status == TrackStatus::Tentative && !self.config.include_tentative {
                tentative += 1;
                continue;
            }
            if tracks.iter().any(|o| o.id == r.id) {
                return Err(EvalError::Duplicate {
                    record: format!("cpi {n} tracks[{k}]"),
                    message: format!("track id {} twice in one CPI", r.id),
                });
            }
            tracks.push(r);
        }
        let mut reports: Vec<&DetectionReport> = cpi.reports.to_vec();
        reports.sort_by_key(|r| pair_of(r));
        if let Some(w) = reports.windows(2).find(|w| pair_of(w[0]) == pair_of(w[1])) {
            return Err(EvalError::Duplicate {
                record: format!("cpi {n} reports"),
                message: format!("two detection reports of pair {} in one CPI", pair_of(w[0])),
            });
        }
        truth.sort_by(|a, b| a.target.cmp(&b.target));
        tracks.sort_by_key(|r| r.id);
        Ok(self.observe_sorted(cpi.t, &truth, &tracks, &reports, tentative))
    }

    /// One validated CPI: truth sorted by target name, scored tracks by id.
    pub(crate) fn observe_sorted(
        &mut self,
        t: f64,
        truth: &[&TruthSample],
        tracks: &[&TrackRecord],
        reports: &[&DetectionReport],
        tentative: usize,
    ) -> PerCpiRow {
        let targets: Vec<usize> = truth
            .iter()
            .map(|s| self.targets.get_or_insert(&s.target))
            .collect();
        let matching = self.matching(&targets, truth, tracks);
        let view = CpiFrameView {
            index: self.frames,
            t,
            targets: &targets,
            truth,
            tracks,
            reports,
            live_tracks: tracks.len() + tentative,
            confirmed_tracks: tracks
                .iter()
                .filter(|r| r.status == TrackStatus::Confirmed)
                .count(),
            matching: &matching,
        };
        self.gospa.observe(&view);
        self.identity.observe(&view);
        self.coverage.observe(&view);
        self.accuracy.observe(&view);
        self.availability.observe(&view);
        self.altitude.observe(&view);
        self.consistency.observe(&view);
        self.quality.observe(&view);
        let row = per_cpi_row(&view);
        self.frames += 1;
        self.last_t = Some(t);
        self.tentative_ignored += tentative as u64;
        row
    }

    /// Count tentative records that belong to no frame (batch grouping only).
    pub(crate) fn count_tentative(&mut self, n: usize) {
        self.tentative_ignored += n as u64;
    }

    fn matching(
        &mut self,
        targets: &[usize],
        truth: &[&TruthSample],
        tracks: &[&TrackRecord],
    ) -> CpiMatching {
        let (n, m) = (truth.len(), tracks.len());
        let mode = self.config.distance;
        let dist: Vec<f64> = truth
            .iter()
            .flat_map(|s| {
                tracks
                    .iter()
                    .map(move |r| distance_m(s.position_m, position(r), mode))
            })
            .collect();
        let (gospa, gospa_assignment) = gospa_frame_assigned(&dist, n, m, &self.config.gospa);
        let current: Vec<(usize, Option<u64>)> = targets
            .iter()
            .zip(&gospa_assignment)
            .map(|(&ti, j)| (ti, j.map(|j| tracks[j].id)))
            .collect();
        let gospa_switches = switch_count(&self.prev_gospa, &current);
        self.prev_gospa = current;
        let (gospa_switching_m, gospa_with_switching_m) =
            with_switching(&gospa, gospa_switches, &self.config.gospa);
        let feasible: Vec<bool> = dist
            .iter()
            .map(|&d| d <= self.config.assignment_radius_m)
            .collect();
        let attribution = gated_min_cost(&dist, &feasible, n, m);
        let gate = self.config.scoring_gate_m;
        let covered = (0..n)
            .map(|a| attribution[a].is_some_and(|j| dist[a * m + j] <= gate))
            .collect();
        let nearest_consistent = (0..n)
            .map(|a| {
                attribution[a].is_some_and(|j| {
                    let nearest = (0..n)
                        .map(|i| dist[i * m + j])
                        .fold(f64::INFINITY, f64::min);
                    dist[a * m + j] <= nearest
                })
            })
            .collect();
        CpiMatching {
            dist_m: dist,
            attribution,
            covered,
            nearest_consistent,
            gospa,
            gospa_assignment,
            gospa_switches,
            gospa_switching_m,
            gospa_with_switching_m,
        }
    }

    /// The summary over the CPIs seen so far (for a live dashboard); the
    /// scorer keeps going.
    pub fn snapshot(&self) -> Summary {
        let ti = &self.targets;
        let gospa = self.gospa.snapshot(ti);
        let id = self.identity.snapshot(ti);
        let cov = self.coverage.snapshot(ti);
        let acc = self.accuracy.snapshot(ti);
        let av = self.availability.snapshot(ti);
        let alt = self.altitude.snapshot(ti);
        let nees = self.consistency.snapshot(ti);
        let q = self.quality.snapshot(ti);
        let targets = ti
            .sorted()
            .map(|i| {
                let (idt, c, a, v, h, tq) = (
                    &id.per_target[i],
                    &cov.per_target[i],
                    &acc.per_target[i],
                    &av.per_target[i],
                    &alt.per_target[i],
                    &q.per_target[i],
                );
                let summary = TargetSummary {
                    availability: v.availability,
                    coverage: c.coverage,
                    served_fraction: v.served_fraction,
                    identifiers: idt.identifiers,
                    range_rmse_m: a.range_rmse_m,
                    cross_range_rmse_m: a.cross_range_rmse_m,
                    position_rmse_m: a.position_rmse_m,
                    altitude_bias_m: h.bias_m,
                    altitude_sd_m: h.sd_m,
                    altitude_within_1sigma: h.within_1sigma,
                    altitude_withheld_fraction: h.withheld_fraction,
                    altitude_rmse_m: h.rmse_m,
                    availability_no_elevation: v.availability_no_elevation,
                    continuity: c.continuity,
                    coverage_ungated: c.coverage_ungated,
                    primary_identity: idt.primary_identity,
                    primary_identity_rmse_m: idt.primary_identity_rmse_m,
                    identity_switches: idt.identity_switches,
                    fragmentations: c.fragmentations,
                    frames_present: c.frames_present,
                    establishment_cpis: tq.establishment_cpis,
                    establishment_latency_s: tq.establishment_latency_s,
                    breaks: tq.breaks,
                    break_cpis: tq.break_cpis,
                    redundant_cpis: tq.redundant_cpis,
                    range_rate_unfolded_fraction: c.range_rate_unfolded_fraction,
                };
                (ti.name(i).to_string(), summary)
            })
            .collect();
        Summary {
            gospa,
            idf1: id.idf1,
            idp: id.idp,
            idr: id.idr,
            identifiers_per_target: id.identifiers_per_target,
            identity_switches: id.identity_switches,
            fragmentations: cov.fragmentations,
            mostly_tracked: cov.mostly_tracked,
            partly_tracked: cov.partly_tracked,
            mostly_lost: cov.mostly_lost,
            coverage: cov.coverage,
            primary_identity_rmse_m: id.primary_identity_rmse_m,
            horizontal_rmse_m: acc.horizontal_rmse_m,
            contested_fraction: av.contested_fraction,
            contested_fraction_no_elevation: av.contested_fraction_no_elevation,
            targets,
            coverage_ungated: cov.coverage_ungated,
            horizontal_rmse_ungated_m: acc.horizontal_rmse_ungated_m,
            altitude_rmse_m: alt.rmse_m,
            continuity: cov.continuity,
            nees: nees.nees,
            nees_position: nees.nees_position,
            nis: None,
            coverage_ceiling: None,
            counts: Counts {
                frames: self.frames,
                truth_samples: id.truth_samples,
                track_records: id.track_records,
                tentative_ignored: self.tentative_ignored,
                detection_reports: av.detection_reports,
                track_ids: id.track_ids,
                contention_frames: av.contention_frames,
            },
            track_quality: q.summary,
            range_rate_unfolded_fraction: cov.range_rate_unfolded_fraction,
            multistatic: av.multistatic,
        }
    }

    /// The final summary.
    pub fn finish(self) -> Summary {
        self.snapshot()
    }
}

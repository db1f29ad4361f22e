//! Scoring of one run: frames -> per-frame matching -> per-target accumulators
//! -> [`Summary`]. Definitions are in docs/metrics.md; each step here names the
//! metric it feeds.

use crate::assign::{gated_min_cost, min_cost};
use crate::availability::{availability_frame, MeasurementSigmas};
use crate::config::EvalConfig;
use crate::consistency::{record_nees, summarize};
use crate::error::EvalError;
use crate::frames::Frames;
use crate::gospa::{distance_m, gospa_frame};
use crate::stats::{mean, sd};
use crate::summary::{Counts, GospaSummary, Summary, TargetSummary};
use isac_scenario::TrackerConfig;
use isac_types::{
    AltitudeSource, BistaticGeometry, DetectionReport, TrackRecord, TruthSample, Vec3,
};
use std::collections::{BTreeMap, BTreeSet};

/// Everything one run recorded, as plain slices.
#[derive(Debug, Clone, Copy)]
pub struct RunData<'a> {
    /// Ground truth, one sample per target per CPI (`t` = CPI reference time).
    pub truth: &'a [TruthSample],
    /// Published track records to score (already filtered by any TTL / poll rule).
    pub tracks: &'a [TrackRecord],
    /// Per-CPI detection reports (for availability and contention; may be empty).
    pub detections: &'a [DetectionReport],
    /// The bistatic pair, for the range / cross-range split.
    pub geometry: &'a BistaticGeometry,
    /// Tracker settings in force: measurement sigmas, gate and range bias.
    pub tracker: &'a TrackerConfig,
}

#[derive(Default)]
struct TargetAcc {
    present: u64,
    gated: u64,
    attributed: u64,
    nc: u64,
    id_counts: BTreeMap<u64, u64>,
    last_id: Option<u64>,
    switches: u64,
    tracked_before: bool,
    in_gap: bool,
    fragments: u64,
    pos_sq: Vec<f64>,
    range_sq: Vec<f64>,
    cross_sq: Vec<f64>,
    avail_den: u64,
    avail: u64,
    avail_no_el: u64,
    served: u64,
    alt_err: Vec<f64>,
    alt_within: u64,
    alt_withheld: u64,
    alt_records: u64,
}

fn ratio(num: u64, den: u64) -> Option<f64> {
    (den > 0).then(|| num as f64 / den as f64)
}

fn rms(sq: &[f64]) -> Option<f64> {
    mean(sq).map(f64::sqrt)
}

fn position(r: &TrackRecord) -> Vec3 {
    Vec3::new(r.state[0], r.state[1], r.state[2])
}

/// Horizontal unit vector along which the bistatic range grows at `p`
/// (the bisector of the gNB and UE directions), falling back to the ground
/// direction from the gNB where the bisector is vertical.
fn range_axis(g: &BistaticGeometry, p: Vec3) -> Option<(f64, f64)> {
    let b = (p - g.gnb_m).unit() + (p - g.ue_m).unit();
    let (x, y) = if b.norm_xy() > 1e-9 {
        (b.x, b.y)
    } else {
        let d = p - g.gnb_m;
        (d.x, d.y)
    };
    let n = x.hypot(y);
    (n > 1e-9).then(|| (x / n, y / n))
}

/// Score one run. Errors name the first record or config field that cannot be scored.
pub fn score(data: &RunData, config: &EvalConfig) -> Result<Summary, EvalError> {
    config.validate()?;
    let frames = Frames::build(data.truth, data.tracks, data.detections, config)?;
    let nt = frames.targets.len();
    let mut acc: Vec<TargetAcc> = (0..nt).map(|_| TargetAcc::default()).collect();
    let sigmas = MeasurementSigmas::from_tracker(data.tracker);
    let det_gate = config.availability_gate.unwrap_or(data.tracker.gate);
    let gate = config.scoring_gate_m;
    let mode = config.distance;

    let (mut g_tot, mut g_loc, mut g_mis, mut g_fal) = (vec![], vec![], vec![], vec![]);
    let (mut n_false, mut n_missed) = (vec![], vec![]);
    let (mut gated_sq, mut attributed_sq) = (vec![], vec![]);
    let (mut contested, mut contested_no_el, mut contention_frames) = (0u64, 0u64, 0u64);
    let mut co_occur: BTreeMap<(usize, u64), u64> = BTreeMap::new();
    let (mut nees6, mut nees3, mut rejected6, mut rejected3) = (vec![], vec![], 0usize, 0usize);
    let mut track_ids = BTreeSet::new();
    let mut track_records = 0u64;

    for f in &frames.frames {
        let truths: Vec<&TruthSample> = f.truth.iter().map(|&(_, k)| &data.truth[k]).collect();
        let recs: Vec<&TrackRecord> = f.tracks.iter().map(|&k| &data.tracks[k]).collect();
        let (n, m) = (truths.len(), recs.len());
        track_records += m as u64;
        track_ids.extend(recs.iter().map(|r| r.id));
        let dist: Vec<f64> = truths
            .iter()
            .flat_map(|s| {
                recs.iter()
                    .map(move |r| distance_m(s.position_m, position(r), mode))
            })
            .collect();

        // GOSPA.
        let g = gospa_frame(&dist, n, m, &config.gospa);
        g_tot.push(g.total_m);
        g_loc.push(g.localisation_m);
        g_mis.push(g.missed_m);
        g_fal.push(g.false_m);
        n_false.push(g.false_tracks as f64);
        n_missed.push(g.missed as f64);

        // IDF1 co-occurrence inside the scoring gate.
        for (a, &(ti, _)) in f.truth.iter().enumerate() {
            for (j, r) in recs.iter().enumerate() {
                if dist[a * m + j] <= gate {
                    *co_occur.entry((ti, r.id)).or_default() += 1;
                }
            }
        }

        // Attribution: per-CPI one-to-one assignment within the assignment radius.
        let feasible: Vec<bool> = dist
            .iter()
            .map(|&d| d <= config.assignment_radius_m)
            .collect();
        let attribution = gated_min_cost(&dist, &feasible, n, m);

        // Availability and contention from this CPI's detection report.
        let avail = f.report.map(|k| {
            let states: Vec<(Vec3, Vec3)> = truths
                .iter()
                .map(|s| (s.position_m, s.velocity_mps))
                .collect();
            availability_frame(
                &states,
                &data.detections[k],
                &sigmas,
                data.tracker.range_bias_m,
                det_gate,
            )
        });
        if let Some(a) = &avail {
            if let (Some(c), Some(c0)) = (a.contested, a.contested_no_elevation) {
                contention_frames += 1;
                contested += u64::from(c);
                contested_no_el += u64::from(c0);
            }
        }

        for (a, &(ti, _)) in f.truth.iter().enumerate() {
            let t = &mut acc[ti];
            let s = truths[a];
            t.present += 1;
            let pair = attribution[a].map(|j| (j, dist[a * m + j]));
            let covered = matches!(pair, Some((_, d)) if d <= gate);
            if let Some(av) = &avail {
                t.avail_den += 1;
                t.avail += u64::from(av.available[a]);
                t.avail_no_el += u64::from(av.available_no_elevation[a]);
                t.served += u64::from(av.available[a] && covered);
            }
            // Fragmentation: a covered -> uncovered -> covered cycle counts once.
            if covered {
                t.gated += 1;
                if t.in_gap {
                    t.fragments += 1;
                    t.in_gap = false;
                }
                t.tracked_before = true;
            } else if t.tracked_before {
                t.in_gap = true;
            }
            let Some((j, d)) = pair else { continue };
            let r = recs[j];
            t.attributed += 1;
            attributed_sq.push(d * d);
            if covered {
                gated_sq.push(d * d);
            }
            *t.id_counts.entry(r.id).or_default() += 1;
            if t.last_id.is_some_and(|last| last != r.id) {
                t.switches += 1;
            }
            t.last_id = Some(r.id);
            // Nearest-consistent: the attributed target is also the track's nearest.
            let nearest = (0..n)
                .map(|i| dist[i * m + j])
                .fold(f64::INFINITY, f64::min);
            if d > nearest {
                continue;
            }
            t.nc += 1;
            t.pos_sq.push(d * d);
            if let Some((ux, uy)) = range_axis(data.geometry, s.position_m) {
                let e = position(r) - s.position_m;
                t.range_sq.push((e.x * ux + e.y * uy).powi(2));
                t.cross_sq.push((-e.x * uy + e.y * ux).powi(2));
            }
            t.alt_records += 1;
            match r.altitude_source {
                AltitudeSource::Measured => {
                    let e = r.state[2] - s.position_m.z;
                    t.alt_err.push(e);
                    let sigma = r.covariance[2][2].max(0.0).sqrt();
                    t.alt_within += u64::from(e.abs() <= sigma);
                }
                AltitudeSource::Withheld => t.alt_withheld += 1,
                AltitudeSource::Prior => {}
            }
            if !r.coasted && r.altitude_source != AltitudeSource::Prior {
                match record_nees(r, s, &[0, 1, 2, 3, 4, 5]) {
                    Some(v) => nees6.push(v),
                    None => rejected6 += 1,
                }
                match record_nees(r, s, &[0, 1, 2]) {
                    Some(v) => nees3.push(v),
                    None => rejected3 += 1,
                }
            }
        }
    }

    // Primary identity: most-attributed id; its error over every co-existing frame.
    let primary: Vec<Option<u64>> = acc
        .iter()
        .map(|t| {
            t.id_counts
                .iter()
                .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)))
                .map(|(id, _)| *id)
        })
        .collect();
    let mut primary_sq: Vec<Vec<f64>> = vec![vec![]; nt];
    for f in &frames.frames {
        for &(ti, k) in &f.truth {
            let Some(pid) = primary[ti] else { continue };
            if let Some(&j) = f.tracks.iter().find(|&&j| data.tracks[j].id == pid) {
                let d = distance_m(data.truth[k].position_m, position(&data.tracks[j]), mode);
                primary_sq[ti].push(d * d);
            }
        }
    }

    // IDF1: best global one-to-one target <-> track-id assignment of gated co-occurrences.
    let ids: Vec<u64> = track_ids.iter().copied().collect();
    let cost: Vec<f64> = (0..nt)
        .flat_map(|ti| {
            let co = &co_occur;
            ids.iter()
                .map(move |id| -(*co.get(&(ti, *id)).unwrap_or(&0) as f64))
        })
        .collect();
    let idtp: f64 = min_cost(&cost, nt, ids.len())
        .iter()
        .enumerate()
        .filter_map(|(ti, j)| j.map(|j| -cost[ti * ids.len() + j]))
        .sum();
    let truth_samples: u64 = acc.iter().map(|t| t.present).sum();
    let idp = (track_records > 0).then(|| idtp / track_records as f64);
    let idr = (truth_samples > 0).then(|| idtp / truth_samples as f64);
    let idf1 = (truth_samples + track_records > 0)
        .then(|| 2.0 * idtp / (truth_samples + track_records) as f64);

    let mut targets = BTreeMap::new();
    let (mut mt, mut pt, mut ml) = (0, 0, 0);
    let mut ident = vec![];
    let mut alt_sq = vec![];
    for (ti, t) in acc.iter().enumerate() {
        let cov = ratio(t.gated, t.present);
        if let Some(c) = cov {
            if c >= config.mostly_tracked_ratio {
                mt += 1;
            } else if c < config.mostly_lost_ratio {
                ml += 1;
            } else {
                pt += 1;
            }
        }
        if !t.id_counts.is_empty() {
            ident.push(t.id_counts.len() as f64);
        }
        alt_sq.extend(t.alt_err.iter().map(|e| e * e));
        let measured = t.alt_err.len() as u64;
        targets.insert(
            frames.targets[ti].clone(),
            TargetSummary {
                availability: ratio(t.avail, t.avail_den),
                coverage: cov,
                served_fraction: ratio(t.served, t.avail),
                identifiers: t.id_counts.len() as u64,
                range_rmse_m: rms(&t.range_sq),
                cross_range_rmse_m: rms(&t.cross_sq),
                position_rmse_m: rms(&t.pos_sq),
                altitude_bias_m: mean(&t.alt_err),
                altitude_sd_m: sd(&t.alt_err),
                altitude_within_1sigma: ratio(t.alt_within, measured),
                altitude_withheld_fraction: ratio(t.alt_withheld, t.alt_records),
                altitude_rmse_m: rms(&t.alt_err.iter().map(|e| e * e).collect::<Vec<_>>()),
                availability_no_elevation: ratio(t.avail_no_el, t.avail_den),
                continuity: ratio(t.nc, t.present),
                coverage_ungated: ratio(t.attributed, t.present),
                primary_identity: primary[ti],
                primary_identity_rmse_m: rms(&primary_sq[ti]),
                identity_switches: t.switches,
                fragmentations: t.fragments,
                frames_present: t.present,
            },
        );
    }
    let all_primary: Vec<f64> = primary_sq.concat();
    Ok(Summary {
        gospa: GospaSummary {
            mean_m: mean(&g_tot),
            localisation_m: mean(&g_loc),
            missed_m: mean(&g_mis),
            false_m: mean(&g_fal),
            false_tracks_per_frame: mean(&n_false),
            missed_targets_per_frame: mean(&n_missed),
        },
        idf1,
        idp,
        idr,
        identifiers_per_target: mean(&ident),
        identity_switches: acc.iter().map(|t| t.switches).sum(),
        fragmentations: acc.iter().map(|t| t.fragments).sum(),
        mostly_tracked: mt,
        partly_tracked: pt,
        mostly_lost: ml,
        coverage: ratio(acc.iter().map(|t| t.gated).sum(), truth_samples),
        primary_identity_rmse_m: rms(&all_primary),
        horizontal_rmse_m: rms(&gated_sq),
        contested_fraction: ratio(contested, contention_frames),
        contested_fraction_no_elevation: ratio(contested_no_el, contention_frames),
        targets,
        coverage_ungated: ratio(acc.iter().map(|t| t.attributed).sum(), truth_samples),
        horizontal_rmse_ungated_m: rms(&attributed_sq),
        altitude_rmse_m: rms(&alt_sq),
        continuity: ratio(acc.iter().map(|t| t.nc).sum(), truth_samples),
        nees: summarize(&nees6, 6, rejected6),
        nees_position: summarize(&nees3, 3, rejected3),
        nis: None,
        coverage_ceiling: None,
        counts: Counts {
            frames: frames.frames.len() as u64,
            truth_samples,
            track_records,
            tentative_ignored: frames.tentative_ignored as u64,
            detection_reports: data.detections.len() as u64,
            track_ids: ids.len() as u64,
            contention_frames,
        },
    })
}

//! [`Lifecycle`]: the parts and the track list every multi-target tracker
//! shares (the [`crate::multi::ScanTracker`] holds it beside its scan step:
//! single-scan in [`crate::multi`], MHT in [`crate::mht`]): reading a
//! report, folding an association into a track, confirmation, births,
//! deletions and publication.

use crate::associate::Association;
use crate::config::{AltitudeFloorDirection, TrackerConfig, MAX_FOLD_HYPOTHESES};
use crate::confirmer::Confirmer;
use crate::deleter::{CoastLimits, Deleter};
use crate::hypothesis::{expected_pd, Hypothesis, Hypothesiser, Observations, TrackHypotheses};
use crate::imm_update::update_modes;
use crate::initiator::{floor_altitude, Initiator};
use crate::measurement::{BistaticModel, Sigmas, RANGE_RATE_ROW};
use crate::motion::Predictor;
use crate::noise::SensorNoise;
use crate::state::{reduce_mixture, GaussianState};
use crate::track::Track;
use crate::unresolved::UnresolvedModel;
use crate::updater::Updater;
use crate::volume::{Exit, VolumeSettings};
use isac_types::{
    AltitudeSource, BistaticGeometry, DetectionReport, PdCurve, TrackRecord, TrackStatus,
};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Track-management settings the composition applies itself (the coasting
/// horizons are the deleter's, [`Deleter::coast_limits`]; confirmation is the
/// confirmer's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Management {
    /// Weight of a new SNR in the running fingerprint average.
    pub snr_alpha: f64,
    /// Floor the altitude variance after every update, in this direction
    /// (`None` = off).
    pub altitude_floor: Option<AltitudeFloorDirection>,
    /// Altitude gate threshold on the measured elevation, rad (`None` = off).
    pub altitude_gate_rad: Option<f64>,
    /// Tentative tracks may not use detections inside a confirmed track's gate.
    pub incumbent_priority: bool,
    /// `confirmer.expected_pd = "learned"`: weight of each visible CPI's
    /// outcome in `Track::pd_estimate` (`None` = not learned).
    pub pd_learning_weight: Option<f64>,
    /// Fold hypotheses each side at birth (`tracker.fold_hypotheses`, 0 = off).
    pub fold_hypotheses: u32,
    /// Fold hypotheses up to this range rate, m/s
    /// (`tracker.fold_max_range_rate_mps`, 0 = off; read when
    /// `fold_hypotheses` is 0).
    pub fold_max_range_rate_mps: f64,
}

impl Management {
    /// The folds `k` a birth whose report states the interval and whose
    /// detection reads `rate_mps` spawns (`[0]`: one birth).
    pub fn fold_indices(&self, rate_mps: f64, interval_mps: Option<f64>) -> Vec<i64> {
        match interval_mps {
            Some(i) if i.is_finite() && i > 0.0 && rate_mps.is_finite() => fold_indices(
                rate_mps,
                i,
                self.fold_hypotheses,
                self.fold_max_range_rate_mps,
            ),
            _ => vec![0],
        }
    }
}

/// The folds of one birth, the reported one first, then `-1, 1, -2, 2, ...`:
/// `n` each side when `n > 0`; otherwise every `k` with
/// `|rate + k I| <= max_rate_mps` (at most [`MAX_FOLD_HYPOTHESES`] each
/// side; `max_rate_mps` 0 = none). The reported fold is always kept.
pub fn fold_indices(rate_mps: f64, interval_mps: f64, n: u32, max_rate_mps: f64) -> Vec<i64> {
    let mut out = vec![0];
    let inside = |k: i64| n > 0 || (rate_mps + k as f64 * interval_mps).abs() <= max_rate_mps;
    let reach = if n > 0 { n } else { MAX_FOLD_HYPOTHESES };
    if n == 0 && max_rate_mps <= 0.0 {
        return out;
    }
    for k in 1..=i64::from(reach) {
        out.extend([-k, k].into_iter().filter(|&k| inside(k)));
    }
    out
}

/// A fold hypothesis confirms only when its scan-likelihood history beats
/// every live sibling's by this log ratio; otherwise its confirmation waits
/// for the range history to tell the folds apart. 0: the best-scoring
/// sibling at its confirmation (ln 100 was measured first: on fast-2uav it
/// held the right fold's confirmation back until a miss could delete it,
/// coverage 81.9 % against 88.3 % at 0; on paper-3uav it cost 3.3 points of
/// coverage, every seed, docs/tracker.md "Folded range rate").
pub const FOLD_CONFIRM_LOG_RATIO: f64 = 0.0;

/// An undecided fold group keeps a member the miss rules would end while
/// the group lives (another member survives them) and the member's score
/// is within this log ratio (ln 10) of the group's best (the reported-fold
/// member: within [`FOLD_SIBLING_CONFIRM_LOG_RATIO`]); a member further
/// behind is deleted, whatever its existence. ln 100 was measured too: on
/// swarm-50 (N = 3) its GOSPA localisation part rose 37.43 -> 38.83 m
/// (p 0.012; 38.22 m, p 0.29, at ln 10) and identifiers per target 4.09 ->
/// 4.32 (4.29 at ln 10); docs/tracker.md, "Folded range rate".
pub const FOLD_KEEP_LOG_RATIO: f64 = 2.3;

/// A member on another fold than the reported one confirms only when the
/// live reported-fold member's score is behind its own by this log ratio
/// (ln 100): a slow target's wrong fold that gated another target's
/// detection does not confirm beside its right fold. At 0 (the best
/// member confirms) paper-3uav-diagonal lost IDF1 0.971 -> 0.921 at N = 3.
pub const FOLD_SIBLING_CONFIRM_LOG_RATIO: f64 = 4.6;

/// Counters of one tracker run (fields in the order `summary.json` writes
/// them: by name).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct StepCounts {
    /// Track-CPIs whose miss the Doppler blind zone excused.
    pub blind_misses: u64,
    /// Tracks born.
    pub born: u64,
    /// Tracks that reached confirmation.
    pub confirmed: u64,
    /// Tracks deleted (for every reason, the three below included).
    pub deleted: u64,
    /// Tracks deleted because their prediction went below the ground plane.
    pub deleted_below_ground: u64,
    /// Tracks deleted because their prediction left the declared box.
    pub deleted_outside_box: u64,
    /// Tracks deleted because their prediction left the detector's range gate.
    pub deleted_outside_range_gate: u64,
    /// JPDA clusters that exceeded the event budget (per track).
    pub inexact_associations: u64,
    /// MHT: track-CPIs whose children exceeded `tracker.mht_max_branches`
    /// (the lowest-scoring were dropped).
    pub mht_branch_limited: u64,
    /// MHT: cluster-CPIs whose global-hypothesis search reached
    /// `tracker.mht_max_search_nodes` (the best hypothesis found so far was
    /// used; its tracks are also counted in `inexact_associations`).
    pub mht_search_limited: u64,
    /// Track-report pairs whose innovation covariance was not positive definite.
    pub not_positive_definite: u64,
    /// Confirmed track-reports withheld from publication because the
    /// track's existence fell below `confirmer.publish_existence`.
    #[serde(default)]
    pub withheld_low_existence: u64,
    /// Fold hypotheses (`tracker.fold_hypotheses`): extra tracks born at
    /// another fold of a detection's range rate (absent when none).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub fold_births: u64,
    /// Fold hypotheses deleted because a sibling confirmed (absent when none).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub fold_siblings_pruned: u64,
    /// Confirmations of a fold hypothesis deferred because the range history
    /// did not yet tell it from a live sibling (absent when none).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub fold_confirmations_deferred: u64,
    /// Member-CPIs of an undecided fold group kept alive through a deletion
    /// the miss rules would have made (absent when none).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub fold_members_kept: u64,
    /// Fold hypotheses deleted because their score fell behind the group's
    /// best by [`FOLD_KEEP_LOG_RATIO`] (absent when none).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub fold_members_behind: u64,
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

/// Run counters: the `tracker` block of `summary.json` (fields in the
/// order the file writes them: by name).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TrackerStats {
    /// Detections received.
    pub detections: u64,
    /// Detections dropped for a non-finite field.
    pub detections_dropped: u64,
    /// Reports processed.
    pub reports: u64,
    /// Track counters.
    pub tracks: StepCounts,
}

/// How a report becomes a measurement model and observations: the
/// configuration the model reads, the range-bias correction and the
/// per-detection noise model.
pub struct ReportReader {
    /// The configuration the measurement model is built from.
    pub config: TrackerConfig,
    /// Per-detection noise (`None` = the constant `R` of `sigma_*`).
    pub noise: Option<SensorNoise>,
}

impl ReportReader {
    /// The measurement model of one report: the config's constant sigmas,
    /// or with the sensor noise model the detector's characterized floor
    /// (used by the altitude floor and any detection without sigmas of its
    /// own).
    pub fn model<const N: usize, const M: usize, O: BistaticModel<N, M>>(
        &self,
        report: &DetectionReport,
    ) -> O {
        let model = O::new(report.geometry, &self.config)
            .with_range_rate_interval(report.operating.range_rate_interval_mps);
        match &self.noise {
            Some(n) => model.with_sigmas(Sigmas::from(n.floor(&report.operating))),
            None => model,
        }
    }

    /// Convert a report's detections with `model`, dropping (and counting)
    /// non-finite ones.
    pub fn observations<const N: usize, const M: usize, O: BistaticModel<N, M>>(
        &self,
        model: &O,
        report: &DetectionReport,
        stats: &mut TrackerStats,
    ) -> Observations<M> {
        let mut obs = Observations {
            notch_halfwidth_mps: Some(report.operating.notch_halfwidth_mps),
            bins: Some((
                report.operating.range_bin_m,
                report.operating.range_rate_bin_mps,
            )),
            resolution: Some((
                report.operating.range_resolution_m,
                report.operating.range_rate_resolution_mps,
            )),
            range_gate_m: Some(report.operating.range_gate_m),
            array_widths: array_widths(report),
            range_rate_interval_mps: report.operating.range_rate_interval_mps,
            nms_window_bins: report
                .operating
                .nms
                .map(|n| (f64::from(n.range_bins), f64::from(n.doppler_bins))),
            ..Observations::default()
        };
        for d in &report.detections {
            stats.detections += 1;
            let finite = [
                d.excess_range_m,
                d.range_rate_mps,
                d.azimuth_deg,
                d.elevation_deg,
                d.snr_db,
            ]
            .iter()
            .all(|v| v.is_finite());
            if !finite {
                stats.detections_dropped += 1;
                continue;
            }
            let m = d.to_measurement(&report.geometry, self.config.range_bias_m);
            obs.measurements.push(model.measurement(&m));
            obs.snr_db.push(d.snr_db);
            obs.elevation_rad.push(m.elevation_rad);
            obs.hover.push(d.hover);
            obs.resolved_folds
                .push(d.unfolded.filter(|u| u.is_resolved()).map(|u| u.fold));
            if let Some(n) = &self.noise {
                let mut s = n.sigmas(&report.operating, d.snr_db, d.azimuth_deg, d.elevation_deg);
                if d.hover {
                    // A hover detection's rate 0 stands for "inside the
                    // notch": uniform over +-halfwidth, sigma halfwidth / sqrt 3.
                    let inside = report.operating.notch_halfwidth_mps / 3f64.sqrt();
                    s.range_rate_mps = s.range_rate_mps.max(inside);
                }
                obs.sigmas.push(s);
            }
        }
        obs
    }
}

/// The array's sine-space Rayleigh widths `(azimuth, elevation)` of a
/// report whose detections the array resolved (any carries `resolution`);
/// `None` otherwise or for an array description without a usable aperture.
pub fn array_widths(report: &DetectionReport) -> Option<(f64, f64)> {
    if !report.detections.iter().any(|d| d.resolution.is_some()) {
        return None;
    }
    let a = report.operating.array;
    let width = |n: u32| a.wavelength_m / (f64::from(n) * a.spacing_m);
    let (az, el) = (width(a.columns), width(a.rows));
    (az.is_finite() && el.is_finite() && az > 0.0 && el > 0.0).then_some((az, el))
}

/// The shared parts and state of a multi-target tracker.
pub struct Lifecycle<const N: usize, const M: usize, O: BistaticModel<N, M>> {
    /// Report to model and observations.
    pub reader: ReportReader,
    /// Motion model (also used to publish predictions).
    pub predictor: Arc<dyn Predictor<N>>,
    /// Measurement update.
    pub updater: Arc<dyn Updater<N, M>>,
    /// Gating and hypothesis weights.
    pub hypothesiser: Box<dyn Hypothesiser<N, M>>,
    /// Unresolved-target model (`tracker.unresolved_aware`; `None` = off).
    pub unresolved: Option<UnresolvedModel>,
    /// Births.
    pub initiator: Box<dyn Initiator<N, M, O>>,
    /// Confirmation (M-of-N or existence).
    pub confirmer: Box<dyn Confirmer<N>>,
    /// Deaths.
    pub deleter: Box<dyn Deleter<N>>,
    /// Fingerprint, altitude and priority rules.
    pub management: Management,
    /// Where a track may be (the deleter removes those that leave it).
    pub volume: VolumeSettings,
    /// Confirmed tracks below this existence are not published (0 = off).
    pub publish_existence: f64,
    /// The curve a born track's `pd_estimate` starts from, at its birth
    /// S/N (`confirmer.expected_pd = "learned"`; `None` = not learned).
    pub birth_pd: Option<PdCurve>,
    /// The geometry and range gate of the latest report (the volume's
    /// range gate between reports).
    pub last_geometry: Option<(BistaticGeometry, [f64; 2])>,
    /// Live tracks.
    pub tracks: Vec<Track<N>>,
    /// Last identifier issued (identifiers start at 1 and never repeat).
    pub last_id: u64,
    /// Track counters.
    pub counts: StepCounts,
    /// Report counters (`tracks` filled in by [`Lifecycle::stats`]).
    pub report_stats: TrackerStats,
    /// The model of the latest report (for time-driven coast-bridging).
    pub last_model: Option<O>,
}

impl<const N: usize, const M: usize, O: BistaticModel<N, M>> Lifecycle<N, M, O> {
    /// Count the report and read it: its model and observations.
    pub fn read(&mut self, report: &DetectionReport) -> (O, Observations<M>) {
        self.report_stats.reports += 1;
        self.last_geometry = Some((report.geometry, report.operating.range_gate_m));
        let model: O = self.reader.model(report);
        let obs = self
            .reader
            .observations(&model, report, &mut self.report_stats);
        (model, obs)
    }

    /// Counters so far.
    pub fn stats(&self) -> TrackerStats {
        TrackerStats {
            tracks: self.counts,
            ..self.report_stats
        }
    }

    /// Publish after a report at `t_s` whose model is `model` (kept for
    /// coast-bridging).
    pub fn publish_report(&mut self, model: O, t_s: f64) -> Vec<TrackRecord> {
        let records = self.publish(&model, t_s, false);
        self.counts.withheld_low_existence +=
            self.tracks.iter().filter(|t| self.withheld(t)).count() as u64;
        self.last_model = Some(model);
        records
    }

    /// Time-driven coast-bridging at `t_s`: empty before the first report.
    pub fn publish_bridged(&self, t_s: f64) -> Vec<TrackRecord> {
        match &self.last_model {
            Some(m) => self.publish(m, t_s, true),
            None => Vec::new(),
        }
    }

    /// Fold association `a` over hypotheses `th` into track `i` (see
    /// [`absorb`]) and count what it changed.
    pub(crate) fn fold(
        &mut self,
        i: usize,
        th: &TrackHypotheses<N, M>,
        a: &Association,
        model: &O,
        obs: &Observations<M>,
        t_s: f64,
    ) {
        let parts = FoldParts {
            updater: self.updater.as_ref(),
            management: &self.management,
            confirmer: self.confirmer.as_ref(),
            coast: self.deleter.coast_limits(),
        };
        let track = &mut self.tracks[i];
        let was = track.status;
        if track.fold_group.is_some() {
            // The scan likelihood of this fold hypothesis, up to the factor
            // every sibling shares (they see the same report).
            let total: f64 = th.hypotheses.iter().map(Hypothesis::weight).sum();
            track.fold_score += total.max(f64::MIN_POSITIVE).ln();
        }
        absorb(track, th, a, model, obs, parts);
        if was != track.status {
            self.counts.confirmed += 1;
            tracing::debug!(
                t_s,
                track = track.id,
                age_cpis = track.age_cpis,
                "track confirmed"
            );
        }
        if !track.hit_last_step {
            tracing::debug!(
                t_s,
                track = track.id,
                status = track.status.as_str(),
                misses = track.consecutive_misses,
                blind = track.blind_last_step,
                existence = track.existence,
                pd_estimate = track.pd_estimate,
                expected_misses = track.expected_misses,
                "track coasted"
            );
        }
        self.counts.not_positive_definite += u64::from(th.measurement_prediction.is_none());
        self.counts.inexact_associations += u64::from(!a.exact);
        self.counts.blind_misses += u64::from(track.blind_last_step);
    }

    /// Births from what the tracks left unexplained, then deletions.
    pub(crate) fn birth_and_death(
        &mut self,
        model: &O,
        obs: &Observations<M>,
        used: &[bool],
        explained: &[f64],
        hyps: &[TrackHypotheses<N, M>],
        t_s: f64,
    ) {
        self.resolve_folds(t_s);
        for b in self
            .initiator
            .initiate(model, obs, used, explained, hyps, t_s)
        {
            let (snr, el) = (obs.snr_db[b.detection], obs.elevation_rad[b.detection]);
            let (ks, states) = match stated_fold(obs, b.detection) {
                // The detector resolved the fold (staggered periodicity):
                // one birth, on it.
                Some((k, i)) => (vec![k], vec![fold_state_at(model, &b.state, k, i)]),
                None => {
                    let rate = obs.measurements[b.detection][RANGE_RATE_ROW];
                    let ks = self
                        .management
                        .fold_indices(rate, obs.range_rate_interval_mps);
                    let states = match obs.range_rate_interval_mps {
                        Some(i) if ks.len() > 1 => fold_states_at(model, &b.state, &ks, i),
                        _ => vec![b.state],
                    };
                    (ks, states)
                }
            };
            let group = (states.len() > 1).then_some(self.last_id + 1);
            self.counts.fold_births += states.len().saturating_sub(1) as u64;
            for (state, &k) in states.into_iter().zip(&ks) {
                self.last_id += 1;
                self.counts.born += 1;
                tracing::debug!(
                    t_s,
                    track = self.last_id,
                    detection = b.detection,
                    snr_db = snr,
                    existence = b.existence,
                    fold = k,
                    "track born"
                );
                let mut born = Track::born(self.last_id, state, snr, el);
                born.modes = self.predictor.initial_modes(&born.state);
                born.existence = b.existence;
                born.fold_group = group;
                born.fold_k = k;
                if let Some(c) = &self.birth_pd {
                    born.pd_estimate = expected_pd(c, snr, 1.0);
                }
                self.tracks.push(born);
            }
        }
        let exits: Vec<Option<Exit>> = if self.volume.delete_on_exit {
            self.tracks
                .iter()
                .map(|t| self.exit(model, t, t_s))
                .collect()
        } else {
            Vec::new()
        };
        let doomed = self
            .deleter
            .delete_tracks(&self.tracks, &exits, self.confirmer.as_ref(), t_s);
        for e in exits
            .iter()
            .zip(&doomed)
            .filter_map(|(e, d)| e.filter(|_| *d))
        {
            match e {
                Exit::Ground => self.counts.deleted_below_ground += 1,
                Exit::Box => self.counts.deleted_outside_box += 1,
                Exit::RangeGate => self.counts.deleted_outside_range_gate += 1,
            }
        }
        for (i, t) in self.tracks.iter().enumerate().filter(|(i, _)| doomed[*i]) {
            // The deleter's rules (deleter.rs): a track that left the volume;
            // else a track hit this CPI can only be a duplicate; otherwise
            // misses ended it (or, tentative, it can no longer pass M-of-N).
            let reason = match (exits.get(i).copied().flatten(), t.hit_last_step, t.status) {
                (Some(Exit::Ground), ..) => "prediction below the ground plane",
                (Some(Exit::Box), ..) => "prediction outside the declared volume",
                (Some(Exit::RangeGate), ..) => "prediction outside the detector's range gate",
                (None, true, _) => "duplicate of an older track",
                (None, false, TrackStatus::Tentative) => {
                    "tentative: misses, failed M-of-N, or existence below its threshold"
                }
                (None, false, TrackStatus::Confirmed) => {
                    "confirmed: misses past the coast limit, existence below its threshold, or expected misses"
                }
            };
            tracing::debug!(
                t_s,
                track = t.id,
                misses = t.consecutive_misses,
                since_hit_s = t_s - t.last_hit_t_s,
                existence = t.existence,
                reason,
                "track deleted"
            );
        }
        let mut doomed = doomed;
        self.keep_undecided_folds(&mut doomed, &exits, t_s);
        for (d, t) in doomed.iter_mut().zip(&self.tracks) {
            if t.fold_superseded && !*d {
                *d = true;
                tracing::debug!(
                    t_s,
                    track = t.id,
                    reason = "fold hypothesis: a sibling confirmed",
                    "track deleted"
                );
            }
        }
        let mut flags = doomed.iter();
        self.tracks
            .retain(|_| !flags.next().copied().unwrap_or(false));
        self.counts.deleted += doomed.iter().filter(|d| **d).count() as u64;
    }

    /// Fold groups still undecided (two or more live members): the group
    /// lives while any member survives the deleter (its existence is its
    /// best member's); then a tentative member the miss rules would end
    /// (not one that left the volume or duplicates another) is kept while
    /// its score is within [`FOLD_KEEP_LOG_RATIO`] of the group's best (the
    /// reported-fold member within [`FOLD_SIBLING_CONFIRM_LOG_RATIO`]), and
    /// a member further behind is deleted.
    fn keep_undecided_folds(&mut self, doomed: &mut [bool], exits: &[Option<Exit>], t_s: f64) {
        let keep = FOLD_KEEP_LOG_RATIO;
        for members in self.shared_fold_groups() {
            let best = members
                .iter()
                .map(|&i| self.tracks[i].fold_score)
                .fold(f64::NEG_INFINITY, f64::max);
            let alive = members.iter().any(|&i| !doomed[i]);
            for &i in &members {
                let t = &self.tracks[i];
                // The reported fold is kept as long as a sibling could not
                // confirm over it.
                let margin = if t.fold_k == 0 {
                    FOLD_SIBLING_CONFIRM_LOG_RATIO
                } else {
                    keep
                };
                let behind = t.fold_score < best - margin;
                let missed_out = doomed[i]
                    && !t.hit_last_step
                    && exits.get(i).copied().flatten().is_none()
                    && t.status == TrackStatus::Tentative;
                if behind && !doomed[i] {
                    doomed[i] = true;
                    self.counts.fold_members_behind += 1;
                    tracing::debug!(
                        t_s,
                        track = t.id,
                        score = t.fold_score,
                        best,
                        reason = "fold hypothesis: behind the group's best",
                        "track deleted"
                    );
                } else if missed_out && alive && !behind {
                    doomed[i] = false;
                    self.counts.fold_members_kept += 1;
                    tracing::debug!(
                        t_s,
                        track = t.id,
                        score = t.fold_score,
                        best,
                        "fold hypothesis kept"
                    );
                }
            }
        }
    }

    /// The fold groups of the live tracks with two or more members, in
    /// ascending group order, each as its members' indices (ascending).
    fn shared_fold_groups(&self) -> Vec<Vec<usize>> {
        let mut groups: Vec<u64> = self.tracks.iter().filter_map(|t| t.fold_group).collect();
        groups.sort_unstable();
        groups.dedup();
        groups
            .into_iter()
            .map(|g| {
                (0..self.tracks.len())
                    .filter(|&i| self.tracks[i].fold_group == Some(g))
                    .collect::<Vec<usize>>()
            })
            .filter(|m| m.len() >= 2)
            .collect()
    }

    /// Mutually exclusive fold hypotheses: in each fold group with a
    /// confirmed member and another live one (a confirmation of this CPI),
    /// the best-scoring confirmed member keeps its confirmation when its
    /// scan-likelihood history beats every other live member's by
    /// [`FOLD_CONFIRM_LOG_RATIO`] and, off the reported fold, the live
    /// reported-fold member's by [`FOLD_SIBLING_CONFIRM_LOG_RATIO`]; its
    /// siblings are then marked for deletion. Otherwise the group's
    /// confirmations wait (back to tentative).
    fn resolve_folds(&mut self, t_s: f64) {
        let sibling_margin = FOLD_SIBLING_CONFIRM_LOG_RATIO;
        for members in self.shared_fold_groups() {
            let best = members
                .iter()
                .copied()
                .filter(|&i| self.tracks[i].status == TrackStatus::Confirmed)
                .max_by(|&a, &b| {
                    self.tracks[a]
                        .fold_score
                        .total_cmp(&self.tracks[b].fold_score)
                        .then(b.cmp(&a))
                });
            let Some(best) = best else { continue };
            let score = self.tracks[best].fold_score;
            let reported_ahead = self.tracks[best].fold_k != 0
                && members.iter().any(|&i| {
                    self.tracks[i].fold_k == 0 && self.tracks[i].fold_score + sibling_margin > score
                });
            let dominant = !reported_ahead
                && members
                    .iter()
                    .filter(|&&i| i != best)
                    .all(|&i| score >= self.tracks[i].fold_score + FOLD_CONFIRM_LOG_RATIO);
            for &i in &members {
                let t = &mut self.tracks[i];
                if dominant {
                    if i != best {
                        t.fold_superseded = true;
                        self.counts.fold_siblings_pruned += 1;
                        if t.status == TrackStatus::Confirmed {
                            t.status = TrackStatus::Tentative;
                            self.counts.confirmed -= 1;
                        }
                    }
                } else if t.status == TrackStatus::Confirmed {
                    t.status = TrackStatus::Tentative;
                    self.counts.confirmed -= 1;
                    self.counts.fold_confirmations_deferred += 1;
                    tracing::debug!(t_s, track = t.id, "fold hypothesis: confirmation deferred");
                }
            }
            if dominant {
                self.tracks[best].fold_group = None;
            }
        }
    }

    /// Where track `t`'s prediction at `t_s` is outside the volume, if it is
    /// (the range gate from the latest report).
    fn exit(&self, model: &O, t: &Track<N>, t_s: f64) -> Option<Exit> {
        let pred = self.predictor.predict_track(t, t_s.max(t.state.t_s));
        let p = model.position(&pred.mean);
        let (_, covariance) = model.publish(&pred);
        let gate = self
            .last_geometry
            .map(|(g, gate)| (g.excess_range_m(p), gate));
        self.volume.exit(
            p.to_array(),
            [0, 1, 2].map(|i| covariance[i][i].max(0.0).sqrt()),
            gate.map_or(0.0, |(r, _)| r),
            gate.map(|(_, g)| g),
        )
    }

    /// Whether confirmed track `t` is withheld from publication: its
    /// existence fell below `confirmer.publish_existence` since its last hit.
    fn withheld(&self, t: &Track<N>) -> bool {
        t.status == TrackStatus::Confirmed && t.existence < self.publish_existence
    }

    /// Records of every live track at `t_s`: predictions read from the filter
    /// state, which is never advanced by publication; a confirmed track whose
    /// existence is below `publish_existence` is withheld. With `bridging_only`,
    /// only confirmed tracks inside the coast-bridging horizon, all flagged coasted.
    pub fn publish(&self, model: &O, t_s: f64, bridging_only: bool) -> Vec<TrackRecord> {
        let mut out = Vec::with_capacity(self.tracks.len());
        let coast = self.deleter.coast_limits();
        for t in self.tracks.iter().filter(|t| !self.withheld(t)) {
            let coasted = bridging_only || !t.hit_last_step;
            if bridging_only {
                let since_hit_s = t_s - t.last_hit_t_s;
                let inside = coast.bridged(since_hit_s)
                    || (t.blind_last_step && coast.blind_excused(since_hit_s));
                if t.status != TrackStatus::Confirmed || !inside {
                    continue;
                }
                // Between reports nothing deletes: a bridged prediction
                // outside the volume is withheld.
                if self.volume.delete_on_exit && self.exit(model, t, t_s).is_some() {
                    continue;
                }
            }
            let pred = self.predictor.predict_track(t, t_s.max(t.state.t_s));
            let (state, covariance) = model.publish(&pred);
            let altitude_source = if !model.estimates_altitude() {
                AltitudeSource::Prior
            } else {
                match self.management.altitude_gate_rad {
                    Some(g) if t.last_elevation_rad.abs() <= g => AltitudeSource::Withheld,
                    _ => AltitudeSource::Measured,
                }
            };
            out.push(TrackRecord {
                t: t_s,
                id: t.id,
                state,
                covariance,
                status: t.status,
                coasted,
                altitude_source,
                last_snr_db: t.last_snr_db,
            });
        }
        out
    }
}

/// Incumbent priority: drop tentative tracks' hypotheses on detections that
/// a confirmed track gates, so a track born from clutter cannot walk onto a
/// confirmed target and become its duplicate (the association-time analogue
/// of birth inhibition).
pub(crate) fn yield_to_confirmed<const N: usize, const M: usize>(
    tracks: &[Track<N>],
    hyps: &mut [TrackHypotheses<N, M>],
    detections: usize,
) {
    let mut claimed = vec![false; detections];
    for (t, th) in tracks.iter().zip(hyps.iter()) {
        if t.status == TrackStatus::Confirmed {
            for j in th.hypotheses.iter().filter_map(|h| h.detection()) {
                claimed[j] = true;
            }
        }
    }
    for (t, th) in tracks.iter().zip(hyps.iter_mut()) {
        if t.status == TrackStatus::Tentative {
            th.drop_claimed(&claimed);
        }
    }
}

/// The parts [`absorb`] folds with.
#[derive(Clone, Copy)]
struct FoldParts<'a, const N: usize, const M: usize> {
    pub updater: &'a dyn Updater<N, M>,
    pub management: &'a Management,
    pub confirmer: &'a dyn Confirmer<N>,
    pub coast: CoastLimits,
}

/// Fold one association into a track: the weighted mixture of the missed
/// (prediction) and detection (EKF update) posteriors, reduced to one
/// Gaussian. With no detection weight the posterior is left untouched. A
/// confirmed track's miss while blind (and within the blind-coast cap) is
/// recorded as excused; the confirmer then decides the status.
fn absorb<const N: usize, const M: usize, O: BistaticModel<N, M>>(
    track: &mut Track<N>,
    th: &TrackHypotheses<N, M>,
    a: &Association,
    model: &O,
    obs: &Observations<M>,
    parts: FoldParts<'_, N, M>,
) {
    let FoldParts {
        updater,
        management: mgmt,
        confirmer,
        coast,
    } = parts;
    let mut components: Vec<(f64, GaussianState<N>)> = Vec::with_capacity(th.hypotheses.len());
    let mut detected = 0.0;
    let mut best: Option<(f64, usize)> = None;
    for (k, (h, &w)) in th.hypotheses.iter().zip(&a.weights).enumerate() {
        if w <= 0.0 {
            continue;
        }
        match (h, &th.measurement_prediction) {
            (Hypothesis::Missed { .. }, _) => components.push((w, th.prediction.clone())),
            (
                Hypothesis::Detection {
                    detection,
                    residual,
                    ..
                },
                Some(_),
            ) => {
                let Some(mp) = th.prediction_for(k) else {
                    continue;
                };
                components.push((w, updater.update(&th.prediction, mp, residual, model)));
                detected += w;
                match best {
                    Some((bw, _)) if bw >= w => {}
                    _ => best = Some((w, *detection)),
                }
            }
            (Hypothesis::Detection { .. }, None) => {}
        }
    }
    if detected > 0.0 {
        let modes = update_modes(th, a, updater, model, obs);
        let mut post = match &modes {
            Some(m) => reduce_mixture(m),
            None => reduce_mixture(&components),
        };
        if let Some(direction) = mgmt.altitude_floor {
            floor_altitude(model, &mut post, direction, obs.array_widths.is_some());
        }
        track.state = post;
        if let Some(mut m) = modes {
            if let Some(direction) = mgmt.altitude_floor {
                for (_, s) in &mut m {
                    floor_altitude(model, s, direction, obs.array_widths.is_some());
                }
            }
            track.modes = m;
        }
    }
    let hit = detected >= 0.5;
    if let (true, Some((_, j))) = (hit, best) {
        track.absorb_snr(obs.snr_db[j], mgmt.snr_alpha);
        track.last_elevation_rad = obs.elevation_rad[j];
        track.last_hit_t_s = th.prediction.t_s;
    }
    let excused = th.blind
        && track.status == TrackStatus::Confirmed
        && coast.blind_excused(th.prediction.t_s - track.last_hit_t_s);
    // Under `expected_pd` a blind miss keeps the existence only where the
    // deleter excuses it: a confirmed track, inside the blind-coast cap
    // since its last hit. Past the cap the miss counts at the track's
    // expected P_D, so a track coasting "blind" on a growing range-rate
    // sigma does not hold its existence (and its publication) indefinitely;
    // a tentative track's miss near the notch (static clutter sits there)
    // is judged by its P_D P_out P_res, not excused (an unresolved one is).
    let blind = th.blind
        && (track.status == TrackStatus::Confirmed || th.unresolved_blind)
        && coast
            .blind_coast_max_s
            .is_none_or(|c| th.prediction.t_s - track.last_hit_t_s <= c);
    track.record_outcome(hit, excused, confirmer.window_cpis());
    track.scanned_t_s = th.prediction.t_s;
    if hit {
        track.expected_misses = 0;
    } else if th.detection_expected_given(blind) {
        track.expected_misses += 1;
    }
    if let Some(w) = mgmt.pd_learning_weight {
        let visible = if th.blind { 0.0 } else { th.visibility };
        track.learn_pd(hit, visible, w);
    }
    confirmer.confirm(
        track,
        th.posterior_existence_given(a.weights.first().copied().unwrap_or(1.0), blind),
    );
}

/// The fold hypotheses of one birth: `state` with its range rate moved by
/// `k I`, `k = 0, -1, 1, ..., -n, n` (the reported fold first); see
/// [`fold_states_at`].
pub fn fold_states<const N: usize, const M: usize, O: BistaticModel<N, M>>(
    model: &O,
    state: &GaussianState<N>,
    n: i64,
    interval_mps: f64,
) -> Vec<GaussianState<N>> {
    let ks: Vec<i64> = std::iter::once(0)
        .chain((1..=n).flat_map(|k| [-k, k]))
        .collect();
    fold_states_at(model, state, &ks, interval_mps)
}

/// `state` with its range rate moved by `k I` for each `k` of `ks`. The
/// shift is the minimum-norm horizontal velocity change along the
/// range-rate gradient, `dv = g k I / |g|^2` with `g` the `vx, vy` columns
/// of the range-rate row of the Jacobian (`u_G + u_U`), so position,
/// covariance and every other measured quantity are the birth's and `h_v`
/// moves by exactly `k I`. A gradient without a horizontal part gives the
/// birth alone.
pub fn fold_states_at<const N: usize, const M: usize, O: BistaticModel<N, M>>(
    model: &O,
    state: &GaussianState<N>,
    ks: &[i64],
    interval_mps: f64,
) -> Vec<GaussianState<N>> {
    let h = model.jacobian(&state.mean);
    let first_velocity = N / 2;
    // The horizontal velocity columns (vx, vy): the 3-D state's vz is not
    // moved, a fast UAV flies level.
    let horizontal = first_velocity..first_velocity + 2;
    let g2: f64 = horizontal
        .clone()
        .map(|c| h[(RANGE_RATE_ROW, c)].powi(2))
        .sum();
    if !(g2.is_finite() && g2 > 1e-6) {
        return vec![state.clone()];
    }
    ks.iter()
        .map(|&k| {
            let mut s = state.clone();
            if k != 0 {
                let shift = k as f64 * interval_mps / g2;
                for c in horizontal.clone() {
                    s.mean[c] += h[(RANGE_RATE_ROW, c)] * shift;
                }
            }
            s
        })
        .collect()
}

/// The fold detection `j`'s report states resolved, with the report's
/// interval: `None` when it states none (one SRS resource) or no interval.
fn stated_fold<const M: usize>(obs: &Observations<M>, j: usize) -> Option<(i64, f64)> {
    let k = (*obs.resolved_folds.get(j)?)?;
    let i = obs
        .range_rate_interval_mps
        .filter(|i| i.is_finite() && *i > 0.0)?;
    Some((i64::from(k), i))
}

/// The birth `state` moved to fold `k` (`h_v` up by `k I`), by
/// [`fold_states_at`]'s shift.
fn fold_state_at<const N: usize, const M: usize, O: BistaticModel<N, M>>(
    model: &O,
    state: &GaussianState<N>,
    k: i64,
    interval_mps: f64,
) -> GaussianState<N> {
    fold_states_at(model, state, &[k], interval_mps)
        .into_iter()
        .next()
        .unwrap_or_else(|| state.clone())
}

#[cfg(test)]
mod fold_tests {
    use super::*;
    use crate::measurement::Bistatic3d;
    use crate::state::{Matrix, Vector};

    fn life() -> Lifecycle<6, 4, Bistatic3d> {
        let cfg = TrackerConfig {
            fold_hypotheses: 1,
            ..TrackerConfig::default()
        };
        crate::tracker::lifecycle::<6, 4, Bistatic3d>(&cfg, true)
    }

    /// Three siblings of group 1 with the given scan-likelihood scores, the
    /// first confirmed this CPI, plus a lone track of its own.
    fn siblings(scores: [f64; 3]) -> Lifecycle<6, 4, Bistatic3d> {
        let mut l = life();
        let s = GaussianState {
            mean: Vector::<6>::zeros(),
            covariance: Matrix::<6, 6>::identity(),
            t_s: 0.0,
        };
        for (k, score) in scores.iter().enumerate() {
            let mut t = Track::born(k as u64 + 1, s.clone(), 20.0, 0.1);
            t.fold_group = Some(1);
            t.fold_score = *score;
            l.tracks.push(t);
        }
        // Far from the siblings (not their duplicate).
        let mut far = s;
        far.mean[0] = 100.0;
        l.tracks.push(Track::born(4, far, 20.0, 0.1));
        l.tracks[0].status = TrackStatus::Confirmed;
        l.tracks[3].status = TrackStatus::Confirmed;
        l.counts.confirmed = 2;
        l
    }

    #[test]
    fn a_confirmation_waits_until_the_range_history_tells_the_folds_apart() {
        // A tentative sibling's history is better (-1 > -5): track 1 waits.
        let mut l = siblings([-5.0, -1.0, -20.0]);
        l.resolve_folds(0.0);
        let status: Vec<_> = l.tracks.iter().map(|t| t.status).collect();
        assert_eq!(
            status,
            [
                TrackStatus::Tentative,
                TrackStatus::Tentative,
                TrackStatus::Tentative,
                TrackStatus::Confirmed
            ]
        );
        assert_eq!(l.counts.confirmed, 1);
        assert_eq!(l.counts.fold_confirmations_deferred, 1);
        assert!(l.tracks.iter().all(|t| !t.fold_superseded));
    }

    #[test]
    fn the_confirmed_fold_deletes_its_siblings() {
        // -1.0 beats -5.7 and -20: track 1 keeps its confirmation.
        let mut l = siblings([-1.0, -5.7, -20.0]);
        l.resolve_folds(0.0);
        assert_eq!(l.tracks[0].status, TrackStatus::Confirmed);
        assert_eq!(l.tracks[0].fold_group, None);
        let superseded: Vec<_> = l.tracks.iter().map(|t| t.fold_superseded).collect();
        assert_eq!(superseded, [false, true, true, false]);
        assert_eq!(l.counts.fold_siblings_pruned, 2);
        assert_eq!(l.counts.confirmed, 2);
        // The deletion step removes exactly the two siblings.
        let model = Bistatic3d::new(crate::synth::paper_geometry(), &TrackerConfig::default());
        let obs = Observations::<4>::default();
        l.birth_and_death(&model, &obs, &[], &[], &[], 0.0);
        let ids: Vec<u64> = l.tracks.iter().map(|t| t.id).collect();
        assert_eq!(ids, [1, 4]);
    }

    #[test]
    fn a_stated_fold_is_the_one_birth_moved_by_k_intervals() {
        use crate::measurement::MeasurementModel;
        let model = Bistatic3d::new(crate::synth::paper_geometry(), &TrackerConfig::default());
        let mut mean = Vector::<6>::zeros();
        mean[0] = 20.0;
        mean[1] = -30.0;
        mean[2] = 50.0;
        mean[3] = 3.0;
        mean[4] = 11.0;
        let s = GaussianState {
            mean,
            covariance: Matrix::<6, 6>::identity(),
            t_s: 0.0,
        };
        let i = 9.03;
        let obs = Observations::<4> {
            resolved_folds: vec![None, Some(2), Some(-3)],
            range_rate_interval_mps: Some(i),
            ..Observations::default()
        };
        assert_eq!(stated_fold(&obs, 0), None);
        assert_eq!(stated_fold(&obs, 5), None);
        for (j, k) in [(1usize, 2i64), (2, -3)] {
            assert_eq!(stated_fold(&obs, j), Some((k, i)));
            let moved = fold_state_at(&model, &s, k, i);
            let dv = model.function(&moved.mean)[1] - model.function(&s.mean)[1];
            assert!((dv - k as f64 * i).abs() < 1e-6, "k {k}: {dv}");
            assert_eq!(moved.covariance, s.covariance);
        }
        // No interval stated: no fold.
        let none = Observations::<4> {
            resolved_folds: vec![Some(2)],
            ..Observations::default()
        };
        assert_eq!(stated_fold(&none, 0), None);
    }

    #[test]
    fn two_confirmed_siblings_keep_the_better_one() {
        // Both confirmed this CPI: the better-scoring one (track 2) wins.
        let mut l = siblings([-10.0, -1.0, -20.0]);
        l.tracks[1].status = TrackStatus::Confirmed;
        l.counts.confirmed = 3;
        l.resolve_folds(0.0);
        let status: Vec<_> = l.tracks.iter().map(|t| t.status).collect();
        assert_eq!(
            status,
            [
                TrackStatus::Tentative,
                TrackStatus::Confirmed,
                TrackStatus::Tentative,
                TrackStatus::Confirmed
            ]
        );
        assert_eq!(l.counts.confirmed, 2);
        assert!(l.tracks[0].fold_superseded && l.tracks[2].fold_superseded);
    }
}

#[cfg(test)]
mod fold_group_tests {
    use super::*;
    use crate::measurement::Bistatic3d;
    use crate::state::{Matrix, Vector};

    /// lambda / T at 3319.68 MHz and 10 ms.
    const I10: f64 = 299_792_458.0 / 3_319.68e6 / 0.01;

    #[test]
    fn the_folds_follow_the_reported_interval() {
        // |2 + k 9.03| <= 40 for k = -4..=4 (38.12 at +4; 43.15 at -5).
        assert_eq!(
            fold_indices(2.0, I10, 0, 40.0),
            [0, -1, 1, -2, 2, -3, 3, -4, 4]
        );
        // 4 + 4 I = 40.12 > 40: +4 is out, -4 (32.12) in.
        assert_eq!(
            fold_indices(4.0, I10, 0, 40.0),
            [0, -1, 1, -2, 2, -3, 3, -4]
        );
        // A 5 ms period doubles the interval: 2 + 2 x 18.06 = 38.12.
        assert_eq!(fold_indices(2.0, 2.0 * I10, 0, 40.0), [0, -1, 1, -2, 2]);
        // A bound under the interval's half keeps the reported fold alone.
        assert_eq!(fold_indices(2.0, I10, 0, 4.0), [0]);
        assert_eq!(fold_indices(2.0, I10, 0, 0.0), [0]);
        // A fixed count wins over the bound.
        assert_eq!(fold_indices(2.0, I10, 1, 40.0), [0, -1, 1]);
        // The bound is capped at MAX_FOLD_HYPOTHESES each side.
        assert_eq!(fold_indices(0.0, I10, 0, 1e6).len(), 21);
        let m = Management {
            fold_hypotheses: 0,
            fold_max_range_rate_mps: 40.0,
            ..life().management
        };
        assert_eq!(m.fold_indices(2.0, None), [0], "no interval, no folds");
        assert_eq!(m.fold_indices(2.0, Some(I10)).len(), 9);
    }

    fn life() -> Lifecycle<6, 4, Bistatic3d> {
        let cfg = TrackerConfig {
            fold_hypotheses: 1,
            ..TrackerConfig::default()
        };
        crate::tracker::lifecycle::<6, 4, Bistatic3d>(&cfg, true)
    }

    /// One undecided group: members with the given folds and scores, each
    /// missed this CPI (the state the deleter judges).
    fn group(members: &[(i64, f64)]) -> Lifecycle<6, 4, Bistatic3d> {
        let mut l = life();
        let s = GaussianState {
            mean: Vector::<6>::zeros(),
            covariance: Matrix::<6, 6>::identity(),
            t_s: 0.0,
        };
        for (n, &(k, score)) in members.iter().enumerate() {
            let mut t = Track::born(n as u64 + 1, s.clone(), 20.0, 0.1);
            t.fold_group = Some(1);
            t.fold_k = k;
            t.fold_score = score;
            t.hit_last_step = false;
            l.tracks.push(t);
        }
        l
    }

    #[test]
    fn an_undecided_group_keeps_its_members_through_a_miss() {
        // Best -1, margin ln 10 = 2.3: -2 is within (kept through the
        // deleter's verdict), -4 is behind (-4 < -3.3: left deleted), -3
        // survived the deleter and is within; -3.5 survived the deleter but
        // is behind, so it is deleted.
        let mut l = group(&[(0, -1.0), (-1, -2.0), (1, -4.0), (-2, -3.0), (2, -3.5)]);
        let mut doomed = vec![false, true, true, false, false];
        l.keep_undecided_folds(&mut doomed, &[], 0.0);
        assert_eq!(doomed, [false, false, true, false, true]);
        assert_eq!(l.counts.fold_members_kept, 1);
        assert_eq!(l.counts.fold_members_behind, 1);
        // The reported fold is kept within ln 100 = 4.6: -5 against a best
        // of -1 is kept (a sibling at -5 would be behind), -6 is not.
        let mut l = group(&[(1, -1.0), (0, -5.0), (-1, -5.0)]);
        let mut doomed = vec![false, true, true];
        l.keep_undecided_folds(&mut doomed, &[], 0.0);
        assert_eq!(doomed, [false, false, true]);
        let mut l = group(&[(1, -1.0), (0, -6.0)]);
        let mut doomed = vec![false, false];
        l.keep_undecided_folds(&mut doomed, &[], 0.0);
        assert_eq!(doomed, [false, true]);
    }

    #[test]
    fn a_group_whose_every_member_the_deleter_ends_dies() {
        // The group's existence is its best member's: all below the
        // threshold, none is kept, however close the scores.
        let mut l = group(&[(0, -1.0), (-1, -1.5)]);
        let mut doomed = vec![true, true];
        l.keep_undecided_folds(&mut doomed, &[], 0.0);
        assert_eq!(doomed, [true, true]);
        // A member that left the volume is not kept either.
        let mut l = group(&[(0, -1.0), (-1, -1.5)]);
        let mut doomed = vec![false, true];
        l.keep_undecided_folds(&mut doomed, &[None, Some(Exit::Ground)], 0.0);
        assert_eq!(doomed, [false, true]);
        assert_eq!(l.counts.fold_members_kept, 0);
    }

    #[test]
    fn a_sibling_confirms_only_once_the_reported_fold_is_behind() {
        // The k = 1 member confirmed with score -1; the reported member
        // (-2) is within the margin: -2 + 4.6 > -1, the confirmation waits.
        let mut l = group(&[(0, -2.0), (1, -1.0)]);
        l.tracks[1].status = TrackStatus::Confirmed;
        l.counts.confirmed = 1;
        l.resolve_folds(0.0);
        assert_eq!(l.tracks[1].status, TrackStatus::Tentative);
        assert_eq!(l.counts.fold_confirmations_deferred, 1);
        assert!(!l.tracks[0].fold_superseded);
        // The reported member at -6: -6 + 4.6 = -1.4 < -1, the sibling
        // keeps its confirmation and the reported member goes.
        let mut l = group(&[(0, -6.0), (1, -1.0)]);
        l.tracks[1].status = TrackStatus::Confirmed;
        l.counts.confirmed = 1;
        l.resolve_folds(0.0);
        assert_eq!(l.tracks[1].status, TrackStatus::Confirmed);
        assert_eq!(l.tracks[1].fold_group, None);
        assert!(l.tracks[0].fold_superseded);
        // The reported member itself confirms at the margin 0, as before.
        let mut l = group(&[(0, -1.0), (1, -1.5)]);
        l.tracks[0].status = TrackStatus::Confirmed;
        l.resolve_folds(0.0);
        assert_eq!(l.tracks[0].status, TrackStatus::Confirmed);
        assert!(l.tracks[1].fold_superseded);
    }
}

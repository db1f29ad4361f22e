//! [`MultiTargetTracker`]: the composition of the roles, generic over the
//! state (`N`) and measurement (`M`) dimensions and the bistatic model `O`.
//! GNN, PDA and JPDA differ only in the `associator` plugged in.

use crate::associate::{Association, DataAssociator};
use crate::config::AltitudeFloorDirection;
use crate::deleter::Deleter;
use crate::hypothesis::{Hypothesis, Hypothesiser, Observations, TrackHypotheses};
use crate::initiator::{floor_altitude, Initiator};
use crate::measurement::BistaticModel;
use crate::motion::Predictor;
use crate::state::{reduce_mixture, GaussianState};
use crate::track::Track;
use crate::updater::Updater;
use isac_types::{AltitudeSource, TrackRecord, TrackStatus};
use std::sync::Arc;

/// Track-management settings the composition applies itself.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Management {
    /// Confirmation M of N.
    pub confirm_m: usize,
    /// Confirmation window N.
    pub confirm_n: usize,
    /// Weight of a new SNR in the running fingerprint average.
    pub snr_alpha: f64,
    /// Floor the altitude variance after every update, in this direction
    /// (`None` = off).
    pub altitude_floor: Option<AltitudeFloorDirection>,
    /// Altitude gate threshold on the measured elevation, rad (`None` = off).
    pub altitude_gate_rad: Option<f64>,
    /// Coast-bridging horizon, s (`None` = off).
    pub bridge_max_s: Option<f64>,
    /// Tentative tracks may not use detections inside a confirmed track's gate.
    pub incumbent_priority: bool,
    /// Blind-zone coasting cap, s (`None` = notch model off): a confirmed
    /// track's miss in the blind zone is excused within it.
    pub blind_coast_max_s: Option<f64>,
    /// Existence model: confirm a tentative track when its existence reaches
    /// this (`None` = M-of-N confirmation).
    pub confirm_existence: Option<f64>,
}

/// Counters of one tracker run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct StepCounts {
    /// Tracks born.
    pub born: u64,
    /// Tracks that reached confirmation.
    pub confirmed: u64,
    /// Tracks deleted.
    pub deleted: u64,
    /// Track-report pairs whose innovation covariance was not positive definite.
    pub not_positive_definite: u64,
    /// JPDA clusters that exceeded the event budget (per track).
    pub inexact_associations: u64,
    /// Track-CPIs whose miss the Doppler blind zone excused.
    pub blind_misses: u64,
    /// MHT: track-CPIs whose children exceeded `tracker.mht_max_branches`
    /// (the lowest-scoring were dropped).
    pub mht_branch_limited: u64,
    /// MHT: cluster-CPIs whose global-hypothesis search reached
    /// `tracker.mht_max_search_nodes` (the best hypothesis found so far was
    /// used; its tracks are also counted in `inexact_associations`).
    pub mht_search_limited: u64,
}

/// The composed tracker.
pub struct MultiTargetTracker<const N: usize, const M: usize, O: BistaticModel<N, M>> {
    /// Motion model (also used to publish predictions).
    pub predictor: Arc<dyn Predictor<N>>,
    /// Measurement update.
    pub updater: Arc<dyn Updater<N, M>>,
    /// Gating and hypothesis weights.
    pub hypothesiser: Box<dyn Hypothesiser<N, M>>,
    /// The swappable part: GNN, PDA or JPDA (not consulted while `mht` is set).
    pub associator: Box<dyn DataAssociator<N, M>>,
    /// Track-oriented MHT in place of `associator` (`tracker.association = "mht"`).
    pub mht: Option<crate::mht::MhtTracks<N>>,
    /// Unresolved-target model (`tracker.unresolved_aware`; `None` = off).
    pub unresolved: Option<crate::unresolved::UnresolvedModel>,
    /// Births.
    pub initiator: Box<dyn Initiator<N, M, O>>,
    /// Deaths.
    pub deleter: Box<dyn Deleter<N>>,
    /// Confirmation, fingerprint, altitude rules.
    pub management: Management,
    /// Live tracks.
    pub tracks: Vec<Track<N>>,
    /// Last identifier issued (identifiers start at 1 and never repeat).
    pub last_id: u64,
    /// Counters.
    pub counts: StepCounts,
}

impl<const N: usize, const M: usize, O: BistaticModel<N, M>> MultiTargetTracker<N, M, O> {
    /// One report: hypothesise, associate, update, initiate, delete.
    pub fn step(&mut self, model: &O, obs: &Observations<M>, t_s: f64) {
        let (hyps, used, explained) = if self.mht.is_some() {
            let scan = self.associate_mht(model, obs, t_s);
            (scan.hyps, scan.used, scan.explained)
        } else {
            self.associate_single(model, obs, t_s)
        };
        self.birth_and_death(model, obs, &used, &explained, &hyps, t_s);
    }

    /// Hypothesise and associate with the single-scan associator, folding
    /// each track's association in; returns the hypotheses, the detections
    /// used and how much of each the tracks explain.
    fn associate_single(
        &mut self,
        model: &O,
        obs: &Observations<M>,
        t_s: f64,
    ) -> (Vec<TrackHypotheses<N, M>>, Vec<bool>, Vec<f64>) {
        let mut hyps: Vec<TrackHypotheses<N, M>> = self
            .tracks
            .iter()
            .map(|t| self.hypothesiser.hypothesise(t, model, obs, t_s))
            .collect();
        if let Some(u) = &self.unresolved {
            u.apply(&self.tracks, &mut hyps, obs);
        }
        if self.management.incumbent_priority {
            yield_to_confirmed(&self.tracks, &mut hyps, obs.len());
        }
        let associations = self.associator.associate(&hyps, obs.len());
        let mut used = vec![false; obs.len()];
        let mut explained = vec![0.0; obs.len()];
        for ((track, th), a) in self.tracks.iter_mut().zip(&hyps).zip(&associations) {
            for (h, w) in th.hypotheses.iter().zip(&a.weights) {
                if let (Some(j), true) = (h.detection(), *w > 0.0) {
                    used[j] = true;
                    explained[j] += *w;
                    tracing::trace!(
                        t_s,
                        track = track.id,
                        detection = j,
                        weight = *w,
                        "association"
                    );
                }
            }
            let was = track.status;
            absorb(
                track,
                th,
                a,
                model,
                obs,
                self.updater.as_ref(),
                &self.management,
            );
            self.counts.confirmed += u64::from(was != track.status);
            if was != track.status {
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
                    "track coasted"
                );
            }
            self.counts.not_positive_definite += u64::from(th.measurement_prediction.is_none());
            self.counts.inexact_associations += u64::from(!a.exact);
            self.counts.blind_misses += u64::from(track.blind_last_step);
        }
        (hyps, used, explained)
    }

    /// Births from what the tracks left unexplained, then deletions.
    fn birth_and_death(
        &mut self,
        model: &O,
        obs: &Observations<M>,
        used: &[bool],
        explained: &[f64],
        hyps: &[TrackHypotheses<N, M>],
        t_s: f64,
    ) {
        for b in self
            .initiator
            .initiate(model, obs, used, explained, hyps, t_s)
        {
            self.last_id += 1;
            self.counts.born += 1;
            let (snr, el) = (obs.snr_db[b.detection], obs.elevation_rad[b.detection]);
            tracing::debug!(
                t_s,
                track = self.last_id,
                detection = b.detection,
                snr_db = snr,
                existence = b.existence,
                "track born"
            );
            let mut born = Track::born(self.last_id, b.state, snr, el);
            born.existence = b.existence;
            self.tracks.push(born);
        }
        let doomed = self.deleter.delete_tracks(&self.tracks, t_s);
        for (t, _) in self.tracks.iter().zip(&doomed).filter(|(_, d)| **d) {
            // The deleter's rules (deleter.rs): a track hit this CPI can only
            // be a duplicate; otherwise misses ended it (or, tentative, it
            // can no longer pass M-of-N).
            let reason = match (t.hit_last_step, t.status) {
                (true, _) => "duplicate of an older track",
                (false, TrackStatus::Tentative) => {
                    "tentative: misses, failed M-of-N, or existence below its threshold"
                }
                (false, TrackStatus::Confirmed) => {
                    "confirmed: misses past the coast limit, or existence below its threshold"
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
        let mut flags = doomed.iter();
        self.tracks
            .retain(|_| !flags.next().copied().unwrap_or(false));
        self.counts.deleted += doomed.iter().filter(|d| **d).count() as u64;
        if let Some(m) = &mut self.mht {
            let live: std::collections::HashSet<u64> = self.tracks.iter().map(|t| t.id).collect();
            m.trees.retain(|id, _| live.contains(id));
        }
    }

    /// Records of every live track at `t_s`: predictions read from the filter
    /// state, which is never advanced by publication. With `bridging_only`,
    /// only confirmed tracks inside the coast-bridging horizon, all flagged coasted.
    pub fn publish(&self, model: &O, t_s: f64, bridging_only: bool) -> Vec<TrackRecord> {
        let mut out = Vec::with_capacity(self.tracks.len());
        for t in &self.tracks {
            let coasted = bridging_only || !t.hit_last_step;
            if bridging_only {
                let since_hit_s = t_s - t.last_hit_t_s;
                let bridged = self
                    .management
                    .bridge_max_s
                    .is_some_and(|b| since_hit_s <= b);
                let blind = t.blind_last_step
                    && self
                        .management
                        .blind_coast_max_s
                        .is_some_and(|c| since_hit_s <= c);
                let inside = bridged || blind;
                if t.status != TrackStatus::Confirmed || !inside {
                    continue;
                }
            }
            let pred = self.predictor.predict(&t.state, t_s.max(t.state.t_s));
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
fn yield_to_confirmed<const N: usize, const M: usize>(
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

/// Fold one association into a track: the weighted mixture of the missed
/// (prediction) and detection (EKF update) posteriors, reduced to one
/// Gaussian. With no detection weight the posterior is left untouched. A
/// confirmed track's miss while blind (and within the blind-coast cap) is
/// recorded as excused.
pub(crate) fn absorb<const N: usize, const M: usize, O: BistaticModel<N, M>>(
    track: &mut Track<N>,
    th: &TrackHypotheses<N, M>,
    a: &Association,
    model: &O,
    obs: &Observations<M>,
    updater: &dyn Updater<N, M>,
    mgmt: &Management,
) {
    let was_confirmed = track.status == TrackStatus::Confirmed;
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
        let mut post = reduce_mixture(&components);
        if let Some(direction) = mgmt.altitude_floor {
            floor_altitude(model, &mut post, direction);
        }
        track.state = post;
    }
    let hit = detected >= 0.5;
    if let (true, Some((_, j))) = (hit, best) {
        track.absorb_snr(obs.snr_db[j], mgmt.snr_alpha);
        track.last_elevation_rad = obs.elevation_rad[j];
        track.last_hit_t_s = th.prediction.t_s;
    }
    let excused = th.blind
        && track.status == TrackStatus::Confirmed
        && mgmt
            .blind_coast_max_s
            .is_some_and(|c| th.prediction.t_s - track.last_hit_t_s <= c);
    track.record_outcome(hit, excused, mgmt.confirm_m, mgmt.confirm_n);
    if let Some(confirm) = mgmt.confirm_existence {
        track.existence = th.posterior_existence(a.weights.first().copied().unwrap_or(1.0));
        // record_outcome applied M-of-N; the existence decides instead.
        track.status = if was_confirmed || track.existence >= confirm {
            TrackStatus::Confirmed
        } else {
            TrackStatus::Tentative
        };
    }
}

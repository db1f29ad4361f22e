//! A live track: filter state plus the bookkeeping that track management
//! reads (M-of-N hit window, misses, running echo strength).

use crate::motion::ModeSet;
use crate::state::GaussianState;
use isac_types::TrackStatus;
use std::collections::VecDeque;

/// One live track.
#[derive(Debug, Clone, PartialEq)]
pub struct Track<const N: usize> {
    /// Monotonic identifier, never recycled.
    pub id: u64,
    /// Posterior at the time of its last update (never advanced by publication).
    pub state: GaussianState<N>,
    /// Tentative or confirmed.
    pub status: TrackStatus,
    /// Hit (true) / miss per CPI, newest last, at most `confirm_n` long.
    pub window: VecDeque<bool>,
    /// Consecutive CPIs without a hit.
    pub consecutive_misses: usize,
    /// Consecutive misses that count towards deletion: those not excused by
    /// the Doppler blind zone (equal to `consecutive_misses` without it).
    pub counted_misses: usize,
    /// Whether the latest CPI was a miss excused by the blind zone.
    pub blind_last_step: bool,
    /// CPIs since birth, the birth CPI counting as one.
    pub age_cpis: usize,
    /// Time of the last hit, s.
    pub last_hit_t_s: f64,
    /// Time of the latest report that judged the track (hit or miss; its
    /// birth time at birth), s. A second report at the same time (another
    /// bistatic pair's, a sequential update) is no new CPI: the existence
    /// model's survival is applied once per time step, not per report.
    pub scanned_t_s: f64,
    /// Running echo-strength estimate, dB (the fingerprint).
    pub snr_db: f64,
    /// SNR of the last associated detection, dB.
    pub last_snr_db: f64,
    /// Measured elevation of the last associated detection, rad.
    pub last_elevation_rad: f64,
    /// Whether the latest CPI was a hit.
    pub hit_last_step: bool,
    /// Probability that the target exists (the existence model; 1 without it).
    pub existence: f64,
    /// Misses since the last hit at which a detection was expected
    /// (`TrackHypotheses::detection_expected`; always 0 without
    /// `confirmer.expected_pd`). Blind misses neither count nor reset it.
    pub expected_misses: usize,
    /// Running estimate of the track's detection probability while visible
    /// (`confirmer.expected_pd = "learned"`; 1 and unused otherwise), as of
    /// its last hit: the misses since are held in `pd_pending` and folded
    /// in at the next hit, so a run of misses is weighed with the rate that
    /// preceded it, not one it lowers itself.
    pub pd_estimate: f64,
    /// Product of `1 - w v` over the misses since the last hit (`w` the
    /// learning weight, `v` the miss's visibility): what those misses do to
    /// the running estimate (`pd <- pd (1 - w v)` each).
    pub pd_pending: f64,
    /// Fold hypotheses (`tracker.fold_hypotheses`): the identifier of the
    /// first track born from the same detection with another fold of its
    /// range rate (`None` for a track born alone). Siblings are mutually
    /// exclusive: one may confirm, the others are then deleted.
    pub fold_group: Option<u64>,
    /// Sum over the CPIs since birth of `ln` of the track's scan likelihood
    /// (the sum of its hypotheses' weights): the range history that tells
    /// the right fold from the wrong ones (read only within a fold group).
    pub fold_score: f64,
    /// A sibling confirmed: this fold hypothesis is deleted this CPI.
    pub fold_superseded: bool,
    /// The fold of a fold hypothesis: its range rate at birth was the
    /// reported one plus `fold_k` intervals (0: the reported fold, and
    /// every track born alone).
    pub fold_k: i64,
    /// The IMM's mode probabilities and mode-conditioned posteriors at the
    /// time of `state`, which is their moment-matched mixture
    /// (`tracker.motion = "imm"`; empty for the single-model predictor).
    pub modes: ModeSet<N>,
    /// Per bistatic pair of a several-UE stream (index: pair - 1), what is
    /// the pair's own and not the target's: the echo-strength fingerprint
    /// and the learned detection rate, swapped into `snr_db`, `pd_estimate`
    /// and `pd_pending` while that pair's report is read
    /// ([`Track::enter_pair`], [`Track::leave_pair`]). Empty for a stream of
    /// one pair (reports without a pair stamp).
    pub pair_states: Vec<Option<PairState>>,
}

/// A track's per-pair state (see [`Track::pair_states`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairState {
    /// The pair's running echo-strength estimate, dB.
    pub snr_db: f64,
    /// The pair's learned detection rate.
    pub pd_estimate: f64,
    /// The pair's misses since its last hit ([`Track::pd_pending`]).
    pub pd_pending: f64,
}

impl<const N: usize> Track<N> {
    /// A track born from one detection (the birth counts as a hit).
    pub fn born(id: u64, state: GaussianState<N>, snr_db: f64, elevation_rad: f64) -> Self {
        let t = state.t_s;
        Track {
            id,
            state,
            status: TrackStatus::Tentative,
            window: VecDeque::from([true]),
            consecutive_misses: 0,
            counted_misses: 0,
            blind_last_step: false,
            age_cpis: 1,
            last_hit_t_s: t,
            scanned_t_s: t,
            snr_db,
            last_snr_db: snr_db,
            last_elevation_rad: elevation_rad,
            hit_last_step: true,
            existence: 1.0,
            expected_misses: 0,
            pd_estimate: 1.0,
            pd_pending: 1.0,
            fold_group: None,
            fold_score: 0.0,
            fold_superseded: false,
            fold_k: 0,
            modes: Vec::new(),
            pair_states: Vec::new(),
        }
    }

    /// Take pair `k`'s own state (0-based) before its report is read; a
    /// pair that has not judged the track yet starts from the state the
    /// track has (its birth pair's, or the last pair's).
    pub fn enter_pair(&mut self, k: usize) {
        if let Some(Some(p)) = self.pair_states.get(k) {
            self.snr_db = p.snr_db;
            self.pd_estimate = p.pd_estimate;
            self.pd_pending = p.pd_pending;
        }
    }

    /// Keep pair `k`'s state after its report was read.
    pub fn leave_pair(&mut self, k: usize) {
        if self.pair_states.len() <= k {
            self.pair_states.resize(k + 1, None);
        }
        self.pair_states[k] = Some(PairState {
            snr_db: self.snr_db,
            pd_estimate: self.pd_estimate,
            pd_pending: self.pd_pending,
        });
    }

    /// Hits inside the current window.
    pub fn hits_in_window(&self) -> usize {
        self.window.iter().filter(|h| **h).count()
    }

    /// Record one CPI's outcome, keeping `window_cpis` of hit history. The
    /// status is the confirmer's (`crate::confirmer`).
    pub fn record(&mut self, hit: bool, window_cpis: usize) {
        self.record_outcome(hit, false, window_cpis);
    }

    /// As [`Track::record`], with `excused`: a miss the Doppler blind zone
    /// explains, which does not add to `counted_misses` (ignored on a hit).
    pub fn record_outcome(&mut self, hit: bool, excused: bool, window_cpis: usize) {
        self.age_cpis += 1;
        self.hit_last_step = hit;
        self.blind_last_step = !hit && excused;
        self.window.push_back(hit);
        while self.window.len() > window_cpis {
            self.window.pop_front();
        }
        if hit {
            self.consecutive_misses = 0;
            self.counted_misses = 0;
        } else {
            self.consecutive_misses += 1;
            self.counted_misses += usize::from(!excused);
        }
    }

    /// Fold one associated detection's SNR into the running estimate
    /// (exponential average with weight `alpha` on the new value).
    pub fn absorb_snr(&mut self, snr_db: f64, alpha: f64) {
        self.snr_db += alpha * (snr_db - self.snr_db);
        self.last_snr_db = snr_db;
    }

    /// Fold one CPI into the running detection-rate estimate with weight
    /// `weight` and visibility `visible` in [0, 1]: a miss is held until
    /// the next hit (`pd_pending`), a hit folds the held misses and then
    /// itself, `pd <- pd + w v (1 - pd)`.
    pub fn learn_pd(&mut self, hit: bool, visible: f64, weight: f64) {
        let wv = (weight * visible).clamp(0.0, 1.0);
        if hit {
            self.pd_estimate *= self.pd_pending;
            self.pd_pending = 1.0;
            self.pd_estimate += wv * (1.0 - self.pd_estimate);
        } else {
            self.pd_pending *= 1.0 - wv;
        }
    }

    /// True while a tentative track can still reach M hits within its first N CPIs.
    pub fn can_still_confirm(&self, confirm_m: usize, confirm_n: usize) -> bool {
        let remaining = confirm_n.saturating_sub(self.age_cpis);
        self.hits_in_window() + remaining >= confirm_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::{Matrix, Vector};

    fn track() -> Track<4> {
        Track::born(
            7,
            GaussianState::new(Vector::<4>::zeros(), Matrix::<4, 4>::identity(), 0.0),
            20.0,
            0.3,
        )
    }

    #[test]
    fn each_pair_keeps_its_own_fingerprint_and_detection_rate() {
        let mut t = track();
        t.pd_estimate = 0.9;
        // Nothing kept yet: entering changes nothing.
        t.enter_pair(0);
        assert_eq!((t.snr_db, t.pd_estimate), (20.0, 0.9));
        t.leave_pair(0);
        // Pair 3 has not judged the track: it starts from pair 1's state.
        t.enter_pair(2);
        assert_eq!((t.snr_db, t.pd_estimate), (20.0, 0.9));
        t.snr_db = 12.0;
        t.pd_estimate = 0.5;
        t.pd_pending = 0.7;
        t.leave_pair(2);
        t.enter_pair(0);
        assert_eq!((t.snr_db, t.pd_estimate, t.pd_pending), (20.0, 0.9, 1.0));
        t.enter_pair(2);
        assert_eq!((t.snr_db, t.pd_estimate, t.pd_pending), (12.0, 0.5, 0.7));
        assert_eq!(t.pair_states.len(), 3);
        assert!(t.pair_states[1].is_none());
    }

    #[test]
    fn outcomes_fill_a_bounded_window_and_leave_the_status_alone() {
        let mut t = track();
        for _ in 0..6 {
            t.record(true, 3);
        }
        assert_eq!(t.window.len(), 3);
        assert_eq!((t.hits_in_window(), t.age_cpis), (3, 7));
        assert_eq!(t.status, TrackStatus::Tentative, "the confirmer's call");
    }

    #[test]
    fn cannot_confirm_after_three_misses_of_five() {
        let mut t = track();
        t.record(false, 5);
        t.record(false, 5);
        assert!(t.can_still_confirm(3, 5));
        t.record(false, 5);
        // 1 hit, 1 CPI left: cannot reach 3.
        assert!(!t.can_still_confirm(3, 5));
        assert_eq!(t.consecutive_misses, 3);
    }

    #[test]
    fn excused_misses_do_not_count() {
        let mut t = track();
        t.record(false, 5);
        t.record_outcome(false, true, 5);
        t.record_outcome(false, true, 5);
        assert_eq!((t.consecutive_misses, t.counted_misses), (3, 1));
        assert!(t.blind_last_step);
        t.record_outcome(true, true, 5);
        assert_eq!((t.consecutive_misses, t.counted_misses), (0, 0));
        assert!(!t.blind_last_step);
    }

    #[test]
    fn learned_detection_rate_folds_a_miss_run_at_the_next_hit() {
        let mut t = track();
        t.pd_estimate = 0.8;
        // Misses are held: the run is weighed with the rate before it.
        t.learn_pd(false, 1.0, 0.1);
        t.learn_pd(false, 0.5, 0.1);
        assert_eq!(t.pd_estimate, 0.8);
        assert!((t.pd_pending - 0.9 * 0.95).abs() < 1e-15);
        // A blind miss (visibility 0) changes nothing.
        t.learn_pd(false, 0.0, 0.1);
        assert!((t.pd_pending - 0.855).abs() < 1e-15);
        // The hit folds them: 0.8 x 0.855 = 0.684, then + 0.1 (1 - 0.684).
        t.learn_pd(true, 1.0, 0.1);
        assert!((t.pd_estimate - 0.7156).abs() < 1e-12, "{}", t.pd_estimate);
        assert_eq!(t.pd_pending, 1.0);
    }

    #[test]
    fn snr_average_moves_toward_new_value() {
        let mut t = track();
        t.absorb_snr(30.0, 0.25);
        assert!((t.snr_db - 22.5).abs() < 1e-12);
        assert_eq!(t.last_snr_db, 30.0);
    }
}

//! The [`Confirmer`] role: when a tentative track becomes confirmed.
//!
//! [`MOfN`] is the paper's rule (M hits in the last N CPIs); [`Existence`]
//! is the JIPDA-style rule on the track's existence probability, which it
//! also keeps up to date. The deleter asks the confirmer whether a tentative
//! track can still be confirmed ([`Confirmer::can_still_confirm`]), so the
//! confirmation settings live here only.

use crate::track::Track;
use isac_types::TrackStatus;

/// Role: a track's status after one CPI, given the CPI's outcome already
/// recorded on the track (`Track::record_outcome`).
pub trait Confirmer<const N: usize>: Send + Sync {
    /// CPIs of hit history a track keeps for this rule (the M-of-N window).
    fn window_cpis(&self) -> usize;
    /// Update `track` (its status, and its existence where the rule keeps
    /// one) after this CPI; `posterior_existence` is the existence the
    /// CPI's association supports (JIPDA).
    fn confirm(&self, track: &mut Track<N>, posterior_existence: f64);
    /// False when a tentative track can no longer be confirmed under this
    /// rule (the deleter then ends it).
    fn can_still_confirm(&self, track: &Track<N>) -> bool;
}

/// M hits in the last N CPIs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MOfN {
    /// Hits required ...
    pub m: usize,
    /// ... in the last `n` CPIs.
    pub n: usize,
}

impl<const N: usize> Confirmer<N> for MOfN {
    fn window_cpis(&self) -> usize {
        self.n
    }

    fn confirm(&self, track: &mut Track<N>, _posterior_existence: f64) {
        if track.status == TrackStatus::Tentative && track.hits_in_window() >= self.m {
            track.status = TrackStatus::Confirmed;
        }
    }

    fn can_still_confirm(&self, track: &Track<N>) -> bool {
        track.can_still_confirm(self.m, self.n)
    }
}

/// Confirmation on the existence probability: a tentative track is
/// confirmed once its existence reaches `confirm_existence`, and stays so.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Existence {
    /// Existence that confirms a tentative track.
    pub confirm_existence: f64,
    /// Hit history kept (no rule reads it; the published records do not
    /// depend on it).
    pub window_cpis: usize,
}

impl<const N: usize> Confirmer<N> for Existence {
    fn window_cpis(&self) -> usize {
        self.window_cpis
    }

    fn confirm(&self, track: &mut Track<N>, posterior_existence: f64) {
        track.existence = posterior_existence;
        if track.existence >= self.confirm_existence {
            track.status = TrackStatus::Confirmed;
        }
    }

    /// The existence decides deletion (`MissDeleter::existence_delete`):
    /// a tentative track always may still be confirmed.
    fn can_still_confirm(&self, _track: &Track<N>) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::{GaussianState, Matrix, Vector};

    fn track() -> Track<4> {
        Track::born(
            3,
            GaussianState::new(Vector::<4>::zeros(), Matrix::<4, 4>::identity(), 0.0),
            20.0,
            0.0,
        )
    }

    fn outcome(c: &dyn Confirmer<4>, t: &mut Track<4>, hit: bool, existence: f64) {
        t.record_outcome(hit, false, c.window_cpis());
        c.confirm(t, existence);
    }

    #[test]
    fn m_of_n_confirms_on_the_mth_hit_and_gives_up_when_out_of_reach() {
        let c = MOfN { m: 3, n: 5 };
        let mut t = track();
        outcome(&c, &mut t, false, 1.0);
        outcome(&c, &mut t, true, 1.0);
        assert_eq!(t.status, TrackStatus::Tentative);
        assert!(c.can_still_confirm(&t));
        outcome(&c, &mut t, true, 1.0);
        assert_eq!(t.status, TrackStatus::Confirmed);
        assert_eq!(t.existence, 1.0, "M-of-N keeps no existence");
        let mut u = track();
        for _ in 0..3 {
            outcome(&c, &mut u, false, 1.0);
        }
        // One hit (the birth), one CPI left: three hits are out of reach.
        assert!(!c.can_still_confirm(&u));
        assert_eq!(u.window.len(), 4);
    }

    #[test]
    fn existence_confirms_at_its_threshold_and_keeps_the_existence() {
        let c = Existence {
            confirm_existence: 0.9,
            window_cpis: 5,
        };
        let mut t = track();
        // Hits alone do not confirm: the existence decides.
        for _ in 0..6 {
            outcome(&c, &mut t, true, 0.5);
        }
        assert_eq!(t.status, TrackStatus::Tentative);
        assert_eq!(t.existence, 0.5);
        assert!(c.can_still_confirm(&t));
        outcome(&c, &mut t, false, 0.95);
        assert_eq!(t.status, TrackStatus::Confirmed);
        // A confirmed track stays confirmed when its existence falls.
        outcome(&c, &mut t, false, 0.2);
        assert_eq!((t.status, t.existence), (TrackStatus::Confirmed, 0.2));
    }
}

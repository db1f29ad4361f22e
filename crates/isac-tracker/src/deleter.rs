//! The [`Deleter`] role: when a track ends.

use crate::confirmer::Confirmer;
use crate::track::Track;
use crate::volume::Exit;
use isac_types::TrackStatus;

/// How long a confirmed track may coast without a hit: the deleter's
/// horizons, which publication and the miss bookkeeping read too.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CoastLimits {
    /// Coast-bridging horizon for confirmed tracks, s (`None` = off).
    pub bridge_max_s: Option<f64>,
    /// Cap on coasting through the Doppler blind zone since the last hit, s
    /// (`None` = notch model off).
    pub blind_coast_max_s: Option<f64>,
}

impl CoastLimits {
    /// Whether `since_hit_s` after its last hit is inside the bridging horizon.
    pub fn bridged(&self, since_hit_s: f64) -> bool {
        self.bridge_max_s.is_some_and(|b| since_hit_s <= b)
    }

    /// Whether `since_hit_s` after its last hit a blind miss is still excused.
    pub fn blind_excused(&self, since_hit_s: f64) -> bool {
        self.blind_coast_max_s.is_some_and(|c| since_hit_s <= c)
    }
}

/// Role: decide which tracks are deleted after this CPI.
pub trait Deleter<const N: usize>: Send + Sync {
    /// The coasting horizons this deleter keeps confirmed tracks alive for.
    fn coast_limits(&self) -> CoastLimits;

    /// One flag per track of `tracks`: true when it is removed at `t_s`.
    /// `exits` says, per track, where its prediction left the surveillance
    /// volume (a track that left it is always removed); `confirmer` whether
    /// a tentative track can still be confirmed.
    fn delete_tracks(
        &self,
        tracks: &[Track<N>],
        exits: &[Option<Exit>],
        confirmer: &dyn Confirmer<N>,
        t_s: f64,
    ) -> Vec<bool>;
}

/// Deletion on consecutive misses, on a failed M-of-N confirmation, and,
/// with coast-bridging, a confirmed track kept alive (for re-association
/// under its identifier) until the bridge horizon since its last hit.
/// A confirmed track's misses excused by the Doppler blind zone do not count
/// (`Track::counted_misses`) until `blind_coast_max_s` after its last hit;
/// past that cap all its consecutive misses count.
/// Duplicates: when two tracks updated at `t_s` are statistically one
/// (`dx^T (P_a + P_b)^-1 dx < duplicate_distance2`), the younger
/// (larger identifier) is deleted, so the older identifier survives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissDeleter {
    /// Consecutive missed CPIs that end a track.
    pub delete_after_misses: usize,
    /// Coast-bridging horizon and blind-zone cap.
    pub coast: CoastLimits,
    /// Squared distance under which two tracks are duplicates (0 = off).
    pub duplicate_distance2: f64,
    /// Existence model: delete a track whose existence fell below this
    /// (a confirmed one only past the coast-bridging horizon); `None` = the
    /// miss rules above.
    pub existence_delete: Option<f64>,
    /// Delete a confirmed track after this many consecutive misses at
    /// which a detection was expected (`Track::expected_misses`,
    /// `confirmer.delete_after_expected_misses`), whatever the coasting
    /// horizons; `None` = off.
    pub expected_misses_delete: Option<usize>,
}

impl MissDeleter {
    fn expired<const N: usize>(
        &self,
        track: &Track<N>,
        confirmer: &dyn Confirmer<N>,
        t_s: f64,
    ) -> bool {
        if track.status == TrackStatus::Confirmed
            && self
                .expected_misses_delete
                .is_some_and(|k| track.expected_misses >= k)
        {
            return true;
        }
        if let Some(threshold) = self.existence_delete {
            let low = track.existence < threshold;
            return match track.status {
                TrackStatus::Tentative => low,
                TrackStatus::Confirmed => {
                    low && self
                        .coast
                        .bridge_max_s
                        .is_none_or(|b| t_s - track.last_hit_t_s > b)
                }
            };
        }
        let missed_out = track.consecutive_misses >= self.delete_after_misses;
        match track.status {
            TrackStatus::Tentative => missed_out || !confirmer.can_still_confirm(track),
            TrackStatus::Confirmed => {
                let since_hit_s = t_s - track.last_hit_t_s;
                let counted_out = track.counted_misses >= self.delete_after_misses
                    && self.coast.bridge_max_s.is_none_or(|b| since_hit_s > b);
                let blind_out = self
                    .coast
                    .blind_coast_max_s
                    .is_some_and(|c| missed_out && since_hit_s > c);
                counted_out || blind_out
            }
        }
    }
}

fn duplicates<const N: usize>(a: &Track<N>, b: &Track<N>, t_s: f64, gate: f64) -> bool {
    if a.state.t_s != t_s || b.state.t_s != t_s {
        return false;
    }
    let d = a.state.mean - b.state.mean;
    let sum = a.state.covariance + b.state.covariance;
    // d^T S^-1 d >= d_i^2 / S_ii for every component of a positive definite
    // S: most pairs are rejected here, before any factorization.
    if (0..N).any(|i| d[i] * d[i] >= gate * sum[(i, i)]) {
        return false;
    }
    match sum.try_inverse() {
        Some(inv) => (d.transpose() * inv * d)[(0, 0)] < gate,
        None => false,
    }
}

impl<const N: usize> Deleter<N> for MissDeleter {
    fn coast_limits(&self) -> CoastLimits {
        self.coast
    }

    fn delete_tracks(
        &self,
        tracks: &[Track<N>],
        exits: &[Option<Exit>],
        confirmer: &dyn Confirmer<N>,
        t_s: f64,
    ) -> Vec<bool> {
        let mut out: Vec<bool> = tracks
            .iter()
            .enumerate()
            .map(|(i, t)| {
                exits.get(i).is_some_and(Option::is_some) || self.expired(t, confirmer, t_s)
            })
            .collect();
        if self.duplicate_distance2 > 0.0 {
            for i in 0..tracks.len() {
                for j in 0..tracks.len() {
                    let (a, b) = (&tracks[i], &tracks[j]);
                    if a.id < b.id
                        && !out[i]
                        && !out[j]
                        && duplicates(a, b, t_s, self.duplicate_distance2)
                    {
                        out[j] = true;
                    }
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::confirmer::MOfN;
    use crate::state::{GaussianState, Matrix, Vector};

    impl MissDeleter {
        /// Under the 3-of-5 confirmer.
        fn delete_tracks_m(&self, tracks: &[Track<4>], t_s: f64) -> Vec<bool> {
            self.delete_tracks(tracks, &[], &MOfN { m: 3, n: 5 }, t_s)
        }
    }

    fn confirmed() -> Track<4> {
        let mut t = Track::born(
            1,
            GaussianState::new(Vector::<4>::zeros(), Matrix::<4, 4>::identity(), 0.0),
            10.0,
            0.0,
        );
        t.status = TrackStatus::Confirmed;
        t
    }

    #[test]
    fn bridging_keeps_confirmed_track_until_horizon() {
        let d = MissDeleter {
            delete_after_misses: 5,
            coast: CoastLimits {
                bridge_max_s: Some(8.0),
                blind_coast_max_s: None,
            },
            duplicate_distance2: 0.0,
            existence_delete: None,
            expected_misses_delete: None,
        };
        let mut t = confirmed();
        for _ in 0..5 {
            t.record(false, 5);
        }
        let one = std::slice::from_ref(&t);
        assert_eq!(d.delete_tracks_m(one, 3.2), vec![false]);
        assert_eq!(d.delete_tracks_m(one, 8.0), vec![false]);
        assert_eq!(d.delete_tracks_m(one, 8.01), vec![true]);
        let no_bridge = MissDeleter {
            coast: CoastLimits::default(),
            ..d
        };
        assert_eq!(no_bridge.delete_tracks_m(one, 3.2), vec![true]);
    }

    #[test]
    fn blind_misses_coast_until_the_cap() {
        let d = MissDeleter {
            delete_after_misses: 5,
            coast: CoastLimits {
                bridge_max_s: None,
                blind_coast_max_s: Some(10.0),
            },
            duplicate_distance2: 0.0,
            existence_delete: None,
            expected_misses_delete: None,
        };
        let mut t = confirmed();
        for _ in 0..12 {
            t.record_outcome(false, true, 5);
        }
        let one = std::slice::from_ref(&t);
        // 12 excused misses, 7.68 s after the last hit (t = 0): kept.
        assert_eq!(d.delete_tracks_m(one, 7.68), vec![false]);
        assert_eq!(d.delete_tracks_m(one, 10.0), vec![false]);
        // Past the cap every consecutive miss counts.
        assert_eq!(d.delete_tracks_m(one, 10.01), vec![true]);
        // Five misses outside the blind zone end it at once.
        let mut u = confirmed();
        for _ in 0..3 {
            u.record_outcome(false, true, 5);
        }
        for _ in 0..5 {
            u.record(false, 5);
        }
        assert_eq!(
            d.delete_tracks_m(std::slice::from_ref(&u), 5.12),
            vec![true]
        );
    }

    #[test]
    fn a_track_that_left_the_volume_is_deleted_whatever_its_misses() {
        let d = MissDeleter {
            delete_after_misses: 5,
            coast: CoastLimits {
                bridge_max_s: Some(15.0),
                blind_coast_max_s: None,
            },
            duplicate_distance2: 0.0,
            existence_delete: None,
            expected_misses_delete: None,
        };
        let mut coasting = confirmed();
        coasting.record(false, 5);
        let tracks = [confirmed(), coasting];
        let c = MOfN { m: 3, n: 5 };
        assert_eq!(
            d.delete_tracks(&tracks, &[None, None], &c, 0.64),
            vec![false, false]
        );
        assert_eq!(
            d.delete_tracks(&tracks, &[None, Some(Exit::Box)], &c, 0.64),
            vec![false, true]
        );
        assert_eq!(
            d.delete_tracks(&tracks, &[Some(Exit::Ground), None], &c, 0.64),
            vec![true, false]
        );
    }

    #[test]
    fn expected_misses_end_a_confirmed_track_inside_the_bridge() {
        let d = MissDeleter {
            delete_after_misses: 5,
            coast: CoastLimits {
                bridge_max_s: Some(15.0),
                blind_coast_max_s: Some(10.0),
            },
            duplicate_distance2: 0.0,
            existence_delete: Some(0.05),
            expected_misses_delete: Some(3),
        };
        let mut t = confirmed();
        t.existence = 0.5;
        t.expected_misses = 2;
        let c = MOfN { m: 3, n: 5 };
        assert_eq!(d.delete_tracks(&[t.clone()], &[], &c, 1.92), vec![false]);
        t.expected_misses = 3;
        // 1.92 s after its last hit, well inside the 15 s bridge.
        assert_eq!(d.delete_tracks(&[t.clone()], &[], &c, 1.92), vec![true]);
        // A tentative track is the existence threshold's business.
        let mut u = t.clone();
        u.status = TrackStatus::Tentative;
        assert_eq!(d.delete_tracks(&[u], &[], &c, 1.92), vec![false]);
        let off = MissDeleter {
            expected_misses_delete: None,
            ..d
        };
        assert_eq!(off.delete_tracks(&[t], &[], &c, 1.92), vec![false]);
    }

    #[test]
    fn younger_duplicate_is_deleted() {
        let d = MissDeleter {
            delete_after_misses: 5,
            coast: CoastLimits::default(),
            duplicate_distance2: 4.0,
            existence_delete: None,
            expected_misses_delete: None,
        };
        let a = confirmed();
        let mut b = confirmed();
        b.id = 9;
        b.state.mean[0] = 1.0; // d^2 = 1 / 2 = 0.5 < 4
        let mut c = confirmed();
        c.id = 12;
        c.state.mean[0] = 10.0; // d^2 = 50 from a
        c.state.mean[1] = 10.0;
        assert_eq!(
            d.delete_tracks_m(&[b.clone(), a.clone(), c.clone()], 0.0),
            vec![true, false, false]
        );
        let off = MissDeleter {
            duplicate_distance2: 0.0,
            ..d
        };
        assert_eq!(
            off.delete_tracks_m(&[b, a, c], 0.0),
            vec![false, false, false]
        );
    }
}

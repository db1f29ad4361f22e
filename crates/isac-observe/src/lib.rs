//! What the chain engine tells an observer of a run, on plain types: one
//! [`CpiView`] per CPI ([`Observer`]) and, for a whole `isac run`, its start
//! (the run's scene as the manifest records it, and the truth oracle), the
//! SAPIENT exporter's counters and its end ([`RunObserver`]).
//!
//! It sits below the engine (isac-pipeline) so a watcher — the dashboard —
//! depends on neither the engine nor the scenario format: a new watcher
//! implements these traits, and any engine that calls them can drive it.

use isac_eval::{IncrementalScorer, PerCpiRow};
use isac_phy::PhyStage;
use isac_record::RunScene;
use isac_types::{DetectionReport, TrackSet, TruthSample};
use std::path::Path;

/// One CPI as an observer sees it (a dashboard, a live plot).
#[derive(Clone, Copy)]
pub struct CpiView<'a> {
    /// CPI index, 0-based.
    pub cpi: u64,
    /// CPIs in the run (0 when the source does not say).
    pub total: u64,
    /// The detection report the tracker took (pair 1's in a scene of
    /// several UEs).
    pub report: &'a DetectionReport,
    /// The other pairs' reports of this CPI, pair order (empty with one UE).
    pub other_pairs: &'a [DetectionReport],
    /// The tracks published for this CPI (empty without a tracking stage).
    pub tracks: &'a TrackSet,
    /// Truth of every target at this CPI.
    pub truth: &'a [TruthSample],
    /// The PHY stage that made the report, when it ran on the calling
    /// thread (its power map, its counters); `None` across threads.
    pub phy: Option<&'a PhyStage>,
    /// The run recorder's scores of this CPI, when it scores.
    pub scores: Option<CpiScores<'a>>,
}

/// A scoring sink's view of the CPI it just took: the row it wrote to
/// `metrics_per_cpi.csv` and its scorer, for a snapshot of the run so far.
#[derive(Clone, Copy)]
pub struct CpiScores<'a> {
    /// This CPI's metrics row.
    pub row: &'a PerCpiRow,
    /// The scorer, every CPI so far in it.
    pub scorer: &'a IncrementalScorer,
}

/// Told after every CPI, on the calling thread; every call defaults to nothing.
pub trait Observer {
    /// CPI `cpi` (0-based) of `total` is done.
    fn cpi_done(&mut self, _cpi: u64, _total: u64) {}
    /// Whether [`Observer::cpi_view`] should be called (the engine then
    /// gathers the CPI's truth; off by default so plain runs pay nothing).
    fn wants_views(&self) -> bool {
        false
    }
    /// Everything the chain saw in one CPI, before [`Observer::cpi_done`].
    fn cpi_view(&mut self, _view: &CpiView<'_>) {}
}

/// An observer that ignores everything.
pub struct Quiet;

impl Observer for Quiet {}

/// The start of a run as an observer sees it.
pub struct RunStart<'a> {
    /// The run's scene, as its manifest records it (what `isac view` reads
    /// back from the finished directory).
    pub scene: &'a RunScene,
    /// The run's seed.
    pub seed: u64,
    /// The directory the run is being written to.
    pub dir: &'a Path,
    /// Truth of every target at a CPI (0-based): the whole paths, before
    /// the run has made them.
    pub truth_at_cpi: &'a dyn Fn(u64) -> Vec<TruthSample>,
    /// Every bistatic pair's geometry in pair order (one with one UE).
    pub pairs: &'a [isac_types::BistaticGeometry],
}

/// An observer of a whole `isac run`; every call defaults to nothing.
pub trait RunObserver: Observer {
    /// The run starts.
    fn run_started(&mut self, _start: &RunStart<'_>) {}
    /// The run exports over SAPIENT; `live` reads the exporter's counters.
    fn sapient_attached(&mut self, _live: isac_sapient::SapientLive) {}
    /// The run directory is complete.
    fn run_finished(&mut self, _dir: &Path) {}
}

/// Observes nothing.
pub struct NoRunObserver;

impl Observer for NoRunObserver {}
impl RunObserver for NoRunObserver {}

/// Two observers as one: every call goes to `0`, then `1`.
pub struct Both<'a, A: Observer + ?Sized, B: Observer + ?Sized>(pub &'a mut A, pub &'a mut B);

impl<A: Observer + ?Sized, B: Observer + ?Sized> Observer for Both<'_, A, B> {
    fn cpi_done(&mut self, cpi: u64, total: u64) {
        self.0.cpi_done(cpi, total);
        self.1.cpi_done(cpi, total);
    }
    fn wants_views(&self) -> bool {
        self.0.wants_views() || self.1.wants_views()
    }
    fn cpi_view(&mut self, view: &CpiView<'_>) {
        if self.0.wants_views() {
            self.0.cpi_view(view);
        }
        if self.1.wants_views() {
            self.1.cpi_view(view);
        }
    }
}

impl<A: RunObserver + ?Sized, B: RunObserver + ?Sized> RunObserver for Both<'_, A, B> {
    fn run_started(&mut self, start: &RunStart<'_>) {
        self.0.run_started(start);
        self.1.run_started(start);
    }
    fn sapient_attached(&mut self, live: isac_sapient::SapientLive) {
        self.0.sapient_attached(live.clone());
        self.1.sapient_attached(live);
    }
    fn run_finished(&mut self, dir: &Path) {
        self.0.run_finished(dir);
        self.1.run_finished(dir);
    }
}

/// A per-CPI [`Observer`] as a [`RunObserver`] that ignores the run-level calls.
pub struct CpisOnly<'a>(pub &'a mut dyn Observer);

impl Observer for CpisOnly<'_> {
    fn cpi_done(&mut self, cpi: u64, total: u64) {
        self.0.cpi_done(cpi, total);
    }
    fn wants_views(&self) -> bool {
        self.0.wants_views()
    }
    fn cpi_view(&mut self, view: &CpiView<'_>) {
        self.0.cpi_view(view);
    }
}

impl RunObserver for CpisOnly<'_> {}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Default)]
    struct Count {
        done: Vec<u64>,
        wants: bool,
        views: u64,
        finished: u64,
    }
    impl Observer for Count {
        fn cpi_done(&mut self, cpi: u64, _total: u64) {
            self.done.push(cpi);
        }
        fn wants_views(&self) -> bool {
            self.wants
        }
        fn cpi_view(&mut self, _v: &CpiView<'_>) {
            self.views += 1;
        }
    }
    impl RunObserver for Count {
        fn run_finished(&mut self, _dir: &Path) {
            self.finished += 1;
        }
    }

    #[test]
    fn both_forwards_every_call_and_views_only_to_who_wants_them() {
        let (mut a, mut b) = (
            Count {
                wants: true,
                ..Count::default()
            },
            Count::default(),
        );
        let geometry = isac_types::BistaticGeometry::new(
            isac_types::Vec3::new(0.0, 0.0, 10.0),
            isac_types::Vec3::new(100.0, 0.0, 1.5),
        );
        let operating = isac_types::DetectorOperatingData::paper_reference();
        let report = DetectionReport::empty("gnb-1", 3, 3, 1.0, geometry, operating);
        let tracks = TrackSet {
            cpi: 3,
            t: 1.0,
            records: Vec::new(),
        };
        let view = CpiView {
            cpi: 3,
            total: 9,
            report: &report,
            other_pairs: &[],
            tracks: &tracks,
            truth: &[],
            phy: None,
            scores: None,
        };
        {
            let mut both = Both(&mut a, &mut b);
            assert!(both.wants_views());
            both.cpi_view(&view);
            both.cpi_done(3, 9);
            both.run_finished(Path::new("/tmp/run"));
        }
        assert_eq!((a.views, b.views), (1, 0));
        assert_eq!((a.done, b.done), (vec![3], vec![3]));
        assert_eq!((a.finished, b.finished), (1, 1));
    }

    #[test]
    fn cpis_only_passes_the_cpi_calls_and_drops_the_run_ones() {
        let mut a = Count::default();
        {
            let mut only = CpisOnly(&mut a);
            only.cpi_done(0, 1);
            only.run_finished(Path::new("/tmp/run"));
            assert!(!only.wants_views());
        }
        assert_eq!(a.done, vec![0]);
        assert_eq!(a.finished, 0);
    }
}

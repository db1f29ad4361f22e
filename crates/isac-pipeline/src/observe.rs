//! What `isac run` tells an outside observer (a dashboard) beyond the
//! engine's per-CPI [`Observer`] calls: the scenario it loaded, the SAPIENT
//! exporter's live counters, and the end of the run.

use crate::engine::{CpiView, Observer};
use isac_scenario::Scenario;

/// An observer of a whole `isac run`; every call defaults to nothing.
pub trait RunObserver: Observer {
    /// The run starts: its validated scenario, seed and directory.
    fn run_started(&mut self, _scenario: &Scenario, _seed: u64, _dir: &std::path::Path) {}
    /// The run exports over SAPIENT; `live` reads the exporter's counters.
    fn sapient_attached(&mut self, _live: isac_sapient::SapientLive) {}
    /// The run directory is complete.
    fn run_finished(&mut self, _dir: &std::path::Path) {}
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
    fn run_started(&mut self, scenario: &Scenario, seed: u64, dir: &std::path::Path) {
        self.0.run_started(scenario, seed, dir);
        self.1.run_started(scenario, seed, dir);
    }
    fn sapient_attached(&mut self, live: isac_sapient::SapientLive) {
        self.0.sapient_attached(live.clone());
        self.1.sapient_attached(live);
    }
    fn run_finished(&mut self, dir: &std::path::Path) {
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

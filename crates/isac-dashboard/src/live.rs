//! The live feed: a run observer that turns every CPI into a frame on the
//! hub, with the incremental metrics, the SAPIENT counters and, at most every
//! [`LiveObserver::MAP_EVERY`] of wall time, the range-Doppler map.

use crate::frame::{Frame, FrameInput, RdJson, Scene};
use crate::hub::Hub;
use isac_eval::{EvalConfig, IncrementalScorer};
use isac_pipeline::engine::{CpiView, Observer};
use isac_pipeline::observe::RunObserver;
use isac_scenario::Scenario;
use isac_types::{BistaticGeometry, PdCurve, TrackRecord};
use std::collections::{BTreeMap, VecDeque};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Feeds a [`Hub`] from `isac run`.
pub struct LiveObserver {
    hub: Arc<Hub>,
    curve: PdCurve,
    run: Option<RunState>,
    sapient: Option<isac_sapient::SapientLive>,
    last_map: Option<Instant>,
    last_rd: Option<RdJson>,
    trails: BTreeMap<u64, (u64, VecDeque<[f64; 3]>)>,
    snapshot_every: u64,
}

/// Most points kept per track trail (for the last frame's late joiners).
const MAX_TRAIL: usize = 300;
/// A trail is forgotten this many CPIs after its track's last record.
const TRAIL_KEEP_CPIS: u64 = 64;

struct RunState {
    geometry: BistaticGeometry,
    range_bias_m: f64,
    scorer: Option<IncrementalScorer>,
}

impl LiveObserver {
    /// Wall time between two range-Doppler maps on the page.
    pub const MAP_EVERY: Duration = Duration::from_millis(150);

    /// An observer publishing to `hub`; `curve` gives the confidence column.
    pub fn new(hub: Arc<Hub>, curve: PdCurve) -> LiveObserver {
        LiveObserver {
            hub,
            curve,
            run: None,
            sapient: None,
            last_map: None,
            last_rd: None,
            trails: BTreeMap::new(),
            snapshot_every: 8,
        }
    }
}

impl Observer for LiveObserver {
    fn wants_views(&self) -> bool {
        true
    }

    fn cpi_view(&mut self, v: &CpiView<'_>) {
        let Some(run) = self.run.as_mut() else {
            return;
        };
        let ids: BTreeMap<u64, String> = self
            .sapient
            .as_ref()
            .map(|s| s.object_ids())
            .unwrap_or_default();
        let recs: Vec<&TrackRecord> = v.tracks.records.iter().collect();
        let mut f = Frame::of(&FrameInput {
            cpi: v.cpi,
            total: v.total,
            t_s: v.tracks.t,
            truth: v.truth,
            tracks: &recs,
            report: Some(v.report),
            geometry: &run.geometry,
            range_bias_m: run.range_bias_m,
            curve: &self.curve,
            object_ids: &ids,
        });
        // The run's own PHY product, throttled: a map at most every MAP_EVERY.
        let due = self.last_map.is_none_or(|t| t.elapsed() >= Self::MAP_EVERY);
        if let Some(phy) = v.phy.filter(|_| due) {
            let rd = RdJson::of(&isac_phy::RdMap::from_phy(phy, v.report));
            self.last_rd = Some(rd.clone());
            f.rd = Some(rd);
            self.last_map = Some(Instant::now());
        }
        for r in recs
            .iter()
            .filter(|r| r.status == isac_types::TrackStatus::Confirmed)
        {
            let (last, pts) = self.trails.entry(r.id).or_default();
            *last = v.cpi;
            pts.push_back([r.state[0], r.state[1], r.state[2]]);
            if pts.len() > MAX_TRAIL {
                pts.pop_front();
            }
        }
        self.trails
            .retain(|_, (last, _)| *last + TRAIL_KEEP_CPIS >= v.cpi);
        if let Some(scorer) = run.scorer.as_mut() {
            let input = isac_eval::CpiInput {
                t: v.tracks.t,
                truth: v.truth,
                tracks: &v.tracks.records,
                report: Some(v.report),
            };
            match scorer.observe(&input) {
                Ok(row) => f.metrics = Some(row),
                Err(e) => {
                    tracing::warn!("dashboard: incremental metrics stopped: {e}");
                    run.scorer = None;
                }
            }
            if let Some(s) = &run.scorer {
                if v.cpi.is_multiple_of(self.snapshot_every) || v.cpi + 1 == v.total {
                    f.summary_line = Some(isac_eval::summary_line(&s.snapshot()));
                }
            }
        }
        f.sapient = self.sapient.as_ref().map(|s| s.stats());
        f.done = v.cpi + 1 == v.total;
        if f.done {
            // The last frame stays for late joiners: give it the latest map
            // and the trails the page would have drawn.
            if f.rd.is_none() {
                f.rd = self.last_rd.clone();
            }
            f.trails = Some(
                self.trails
                    .iter()
                    .map(|(id, (_, p))| (*id, p.iter().copied().collect()))
                    .collect(),
            );
        }
        let row = f
            .metrics
            .as_ref()
            .and_then(|m| serde_json::to_value(m).ok());
        match serde_json::to_string(&f) {
            Ok(json) => self.hub.publish_frame(&json, row),
            Err(e) => tracing::warn!("dashboard: frame {} not encoded: {e}", v.cpi),
        }
    }
}

impl RunObserver for LiveObserver {
    fn run_started(&mut self, s: &Scenario, _seed: u64, _dir: &std::path::Path) {
        let geometry = s.geometry();
        let scorer = IncrementalScorer::new(
            &EvalConfig::default(),
            &isac_pipeline::scoring::scoring_settings(&s.tracker),
            &geometry,
        )
        .map_err(|e| tracing::warn!("dashboard: no incremental metrics: {e}"))
        .ok();
        self.run = Some(RunState {
            geometry,
            range_bias_m: s.tracker.range_bias_m,
            scorer,
        });
        match serde_json::to_string(&Scene::of(s, "live")) {
            Ok(json) => self.hub.set_scene(&json),
            Err(e) => tracing::warn!("dashboard: scene not encoded: {e}"),
        }
    }

    fn sapient_attached(&mut self, live: isac_sapient::SapientLive) {
        self.sapient = Some(live);
    }

    fn run_finished(&mut self, dir: &std::path::Path) {
        let sapient = self.sapient.as_ref().map(|s| s.stats());
        let json = serde_json::json!({ "dir": dir.display().to_string(), "sapient": sapient });
        self.hub.finish(&json.to_string());
    }
}

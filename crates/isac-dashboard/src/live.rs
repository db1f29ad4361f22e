//! The live feed: a run observer that turns every CPI into a frame on the
//! hub, with the run recorder's own per-CPI scores (the engine hands them
//! over in [`CpiView::scores`]; the dashboard scores nothing itself), the
//! SAPIENT counters and, at most every
//! [`LiveObserver::MAP_EVERY`] of wall time, the range-Doppler map: the
//! run's own PHY product when the chain hands it over. The staged chain's
//! PHY runs behind E2 and hands over none; its frames say so
//! ([`crate::frame::NO_MAP_STAGED`]), and no second chain makes one.

use crate::frame::{Frame, FrameInput, RdJson, Scene, NO_MAP_STAGED};
use crate::hub::Hub;
use isac_observe::{CpiView, Observer, RunObserver, RunStart};
use isac_types::{PdCurve, TrackRecord};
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
    mode: &'static str,
}

/// Most points kept per track trail (for the last frame's late joiners).
const MAX_TRAIL: usize = 300;
/// A trail is forgotten this many CPIs after its track's last record.
const TRAIL_KEEP_CPIS: u64 = 64;

struct RunState {
    range_bias_m: f64,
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
            mode: "batch",
        }
    }
}

impl LiveObserver {
    /// The run is paced in real time (`isac run --live`): the page says
    /// "live run" rather than "batch run".
    pub fn paced(mut self, paced: bool) -> LiveObserver {
        self.mode = if paced { "live" } else { "batch" };
        self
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
            reports: &std::iter::once(v.report)
                .chain(v.other_pairs)
                .collect::<Vec<_>>(),
            range_bias_m: run.range_bias_m,
            curve: &self.curve,
            object_ids: &ids,
        });
        // The run's own PHY product, throttled: a map at most every MAP_EVERY.
        let last = v.cpi + 1 == v.total;
        match v.phy {
            Some(phy) if last || self.last_map.is_none_or(|t| t.elapsed() >= Self::MAP_EVERY) => {
                let rd = RdJson::of(&isac_phy::RdMap::from_phy(phy, v.report));
                self.last_rd = Some(rd.clone());
                f.rd = Some(rd);
                self.last_map = Some(Instant::now());
            }
            Some(_) => {}
            None => f.rd_absent = Some(NO_MAP_STAGED),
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
        if let Some(scores) = v.scores {
            f.metrics = Some(scores.row.clone());
            if v.cpi.is_multiple_of(self.snapshot_every) || v.cpi + 1 == v.total {
                f.summary_line = Some(isac_eval::summary_line(&scores.scorer.snapshot()));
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
    fn run_started(&mut self, start: &RunStart<'_>) {
        self.run = Some(RunState {
            range_bias_m: start.scene.range_bias_m,
        });
        match serde_json::to_string(
            &Scene::of_live(start.scene, start.truth_at_cpi, self.mode).with_pairs(start.pairs),
        ) {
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

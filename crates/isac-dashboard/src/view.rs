//! A finished run directory as dashboard frames: every CPI from the
//! recorded files. Run directories keep no range-Doppler maps, and the
//! dashboard never runs a second chain to make one: each frame says so
//! ([`crate::frame::NO_MAPS_KEPT`]; docs/dashboard.md).

use crate::frame::{Frame, FrameInput, Scene, NO_MAPS_KEPT};
use anyhow::Result;
use isac_plot::RunDir;
use isac_types::{DetectionReport, TrackRecord};
use std::collections::BTreeMap;

/// Most points of one track trail in a frame.
const MAX_TRAIL: usize = 300;

/// A run directory ready to serve frame by frame.
pub struct RunView {
    run: RunDir,
    scene_json: String,
    by_cpi: BTreeMap<u64, Vec<TrackRecord>>,
    object_ids: BTreeMap<u64, String>,
    sapient: Option<isac_sapient::SapientStats>,
}

impl RunView {
    /// Load `dir` (errors name the file).
    pub fn load(dir: &std::path::Path) -> Result<RunView> {
        let run = RunDir::load(dir)?;
        let scene_json = serde_json::to_string(
            &Scene::of_run(&run.scene, &run.truth, "view").with_pairs(&run.pair_geometries()),
        )?;
        let by_cpi = run
            .tracks_by_cpi()
            .into_iter()
            .map(|(k, v)| (k, v.into_iter().cloned().collect()))
            .collect();
        let object_ids = run
            .object_ids_by_track()
            .into_iter()
            .filter_map(|(k, v)| v.last().cloned().map(|id| (k, id)))
            .collect();
        let sapient = run
            .summary
            .get("sapient")
            .and_then(|v| serde_json::from_value(v.clone()).ok());
        Ok(RunView {
            run,
            scene_json,
            by_cpi,
            object_ids,
            sapient,
        })
    }

    /// The run.
    pub fn run(&self) -> &RunDir {
        &self.run
    }

    /// The scene JSON.
    pub fn scene_json(&self) -> &str {
        &self.scene_json
    }

    /// CPIs in the run.
    pub fn cpi_count(&self) -> u64 {
        self.run.scene.cpi_count
    }

    /// Every metric row as JSON values (the page's history).
    pub fn history(&self) -> Vec<serde_json::Value> {
        self.run
            .metrics
            .iter()
            .filter_map(|r| serde_json::to_value(r).ok())
            .collect()
    }

    /// The frame of CPI `k` (no range-Doppler map: the run kept none).
    pub fn frame(&self, k: u64) -> Result<Frame> {
        let total = self.cpi_count();
        if k >= total {
            anyhow::bail!(
                "cpi {k}: the run has {total} CPIs (0..{})",
                total.saturating_sub(1)
            );
        }
        let s = &self.run.scene;
        let t_s = s.cpi_time_s(k);
        let truth: Vec<_> = self
            .run
            .truth
            .iter()
            .filter(|x| (x.t - t_s).abs() < 1e-6)
            .cloned()
            .collect();
        let empty = Vec::new();
        let recs: Vec<&TrackRecord> = self.by_cpi.get(&k).unwrap_or(&empty).iter().collect();
        let reports: Vec<&DetectionReport> =
            self.run.reports.iter().filter(|r| r.cpi == k).collect();
        let curve = isac_plot::pd_curve_for(&self.run.dir)
            .map(|c| c.0)
            .unwrap_or_else(|_| isac_eval::detector::characterization::default_pd_curve());
        let mut f = Frame::of(&FrameInput {
            cpi: k,
            total,
            t_s,
            truth: &truth,
            tracks: &recs,
            reports: &reports,
            range_bias_m: s.range_bias_m,
            curve: &curve,
            object_ids: &self.object_ids,
        });
        f.metrics = self.run.metrics.iter().find(|r| r.cpi == k).cloned();
        f.sapient = self.sapient.clone();
        f.done = true;
        let mut trails: BTreeMap<u64, Vec<[f64; 3]>> = BTreeMap::new();
        for (_, rs) in self.by_cpi.range(..=k) {
            for r in rs
                .iter()
                .filter(|r| r.status == isac_types::TrackStatus::Confirmed)
            {
                let t = trails.entry(r.id).or_default();
                t.push([r.state[0], r.state[1], r.state[2]]);
                if t.len() > MAX_TRAIL {
                    t.remove(0);
                }
            }
        }
        f.trails = Some(trails);
        f.rd_absent = Some(NO_MAPS_KEPT);
        Ok(f)
    }
}

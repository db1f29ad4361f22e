//! The JSON the page draws: one `scene` per run, one `frame` per CPI.

use isac_phy::RdMap;
use isac_record::RunScene;
use isac_types::{BistaticGeometry, DetectionReport, PdCurve, TrackRecord, TruthSample};
use serde::Serialize;
use std::collections::BTreeMap;

/// What a finished run's frames say of the map: the run directory keeps none.
pub const NO_MAPS_KEPT: &str = "this run directory keeps no range-Doppler maps: the map is the \
     run's own PHY product, shown only while the run is live";

/// What a staged run's frames say of the map: its PHY runs on the gNB's
/// thread, behind E2, and hands the observer no map.
pub const NO_MAP_STAGED: &str = "the staged chain's PHY runs behind E2 on its own thread and \
     hands over no range-Doppler map";

/// Most points of a truth path in the scene.
const MAX_PATH_POINTS: u64 = 400;

/// What does not change during a run.
#[derive(Debug, Clone, Serialize)]
pub struct Scene {
    /// Scenario name.
    pub name: String,
    /// `live` (a run paced in real time), `batch` (a run as fast as it
    /// goes) or `view` (a finished run directory).
    pub mode: &'static str,
    /// CPIs in the run.
    pub cpi_count: u64,
    /// CPI duration, s.
    pub cpi_s: f64,
    /// gNB position, ENU m.
    pub gnb_m: [f64; 3],
    /// UE position, ENU m (pair 1's in a scene of several UEs).
    pub ue_m: [f64; 3],
    /// Every UE's position in pair order, ENU m (one in a one-UE scene).
    pub ues_m: Vec<[f64; 3]>,
    /// Scene boundary `[x_min, x_max, y_min, y_max, z_max]`, m.
    pub bounds_m: [f64; 5],
    /// Every target's whole path (drawn dashed).
    pub truth_paths: Vec<TruthPath>,
}

/// One target's path.
#[derive(Debug, Clone, Serialize)]
pub struct TruthPath {
    /// Target name.
    pub name: String,
    /// Points, ENU m.
    pub points_m: Vec<[f64; 3]>,
}

impl Scene {
    /// The scene of a live run: its manifest's scene and the truth oracle,
    /// sampled at the CPIs a finished run's scene takes from `truth.csv`.
    pub fn of_live(
        s: &RunScene,
        truth_at_cpi: &dyn Fn(u64) -> Vec<TruthSample>,
        mode: &'static str,
    ) -> Scene {
        let step = path_step(s);
        let truth: Vec<TruthSample> = (0..s.cpi_count)
            .step_by(step as usize)
            .flat_map(truth_at_cpi)
            .collect();
        Scene::of_truth(s, truth.iter(), mode)
    }

    /// The scene of a finished run: its manifest's scene and its recorded
    /// truth (`truth.csv`, the same samples a live run's scene takes).
    pub fn of_run(s: &RunScene, truth: &[TruthSample], mode: &'static str) -> Scene {
        let step = path_step(s);
        let t0 = s.cpi_time_s(0);
        let sampled = truth.iter().filter(|t| {
            let k = ((t.t - t0) / s.cpi_duration_s).round().max(0.0) as u64;
            k.is_multiple_of(step)
        });
        Scene::of_truth(s, sampled, mode)
    }

    fn of_truth<'t>(
        s: &RunScene,
        truth: impl Iterator<Item = &'t TruthSample>,
        mode: &'static str,
    ) -> Scene {
        let mut paths = empty_paths(s.targets.iter().cloned());
        for t in truth {
            push_truth(&mut paths, t);
        }
        Scene {
            name: s.name.clone(),
            mode,
            cpi_count: s.cpi_count,
            cpi_s: s.cpi_duration_s,
            gnb_m: v3(s.geometry.gnb_m),
            ue_m: v3(s.geometry.ue_m),
            ues_m: vec![v3(s.geometry.ue_m)],
            bounds_m: s.bounds_m,
            truth_paths: paths,
        }
    }

    /// The scene with every pair's UE (pair order) in `ues_m`.
    pub fn with_pairs(mut self, pairs: &[BistaticGeometry]) -> Scene {
        if !pairs.is_empty() {
            self.ues_m = pairs.iter().map(|g| v3(g.ue_m)).collect();
        }
        self
    }
}

/// Every how many CPIs a truth path takes a point (at most
/// [`MAX_PATH_POINTS`] per path).
fn path_step(s: &RunScene) -> u64 {
    s.cpi_count.div_ceil(MAX_PATH_POINTS).max(1)
}

fn empty_paths(names: impl Iterator<Item = String>) -> Vec<TruthPath> {
    names
        .map(|name| TruthPath {
            name,
            points_m: Vec::new(),
        })
        .collect()
}

fn push_truth(paths: &mut [TruthPath], t: &TruthSample) {
    if let Some(p) = paths.iter_mut().find(|p| p.name == t.target) {
        p.points_m.push(v3(t.position_m));
    }
}

fn v3(v: isac_types::Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// One target at one CPI.
#[derive(Debug, Clone, Serialize)]
pub struct TruthNow {
    /// Target name.
    pub name: String,
    /// Position, ENU m.
    pub pos_m: [f64; 3],
}

/// One row of the track table.
#[derive(Debug, Clone, Serialize)]
pub struct TrackRow {
    /// Track id.
    pub id: u64,
    /// `tentative` or `confirmed`.
    pub status: &'static str,
    /// Predicted without a detection this CPI.
    pub coasted: bool,
    /// `measured`, `withheld` or `prior`.
    pub altitude_source: &'static str,
    /// Position, ENU m.
    pub pos_m: [f64; 3],
    /// Speed, m/s.
    pub speed_mps: f64,
    /// Last associated cell S/N, dB.
    pub snr_db: f64,
    /// Detector-cell confidence (Pd at that S/N), as exported over SAPIENT.
    pub confidence: Option<f64>,
    /// SAPIENT object id the track is exported under.
    pub object_id: Option<String>,
}

/// A range-Doppler map quantized for the page: one byte per cell over
/// `[db_lo, db_hi]`, base64.
#[derive(Debug, Clone, Serialize)]
pub struct RdJson {
    /// CPI of the map.
    pub cpi: u64,
    /// Rows (range rate, increasing).
    pub rows: usize,
    /// Columns (excess range, increasing).
    pub cols: usize,
    /// Excess range of column 0, m.
    pub r0_m: f64,
    /// Excess range per column, m.
    pub dr_m: f64,
    /// Range rate of row 0, m/s.
    pub v0_mps: f64,
    /// Range rate per row, m/s.
    pub dv_mps: f64,
    /// dB of byte 0.
    pub db_lo: f32,
    /// dB of byte 255.
    pub db_hi: f32,
    /// Cells, row-major, base64.
    pub cells_b64: String,
    /// CFAR detections `[excess_range_m, range_rate_mps, snr_db]`.
    pub detections: Vec<[f64; 3]>,
}

/// Dynamic range of the page's map, dB.
const RD_SPAN_DB: f32 = 40.0;

impl RdJson {
    /// Quantize `m`.
    pub fn of(m: &RdMap) -> RdJson {
        let (_, hi) = m.db_range();
        let lo = hi - RD_SPAN_DB;
        let bytes: Vec<u8> = m
            .power_db
            .iter()
            .map(|v| (((v - lo) / RD_SPAN_DB).clamp(0.0, 1.0) * 255.0).round() as u8)
            .collect();
        RdJson {
            cpi: m.cpi,
            rows: m.rows,
            cols: m.cols,
            r0_m: m.excess_range_m0,
            dr_m: m.excess_range_step_m,
            v0_mps: m.range_rate_mps0,
            dv_mps: m.range_rate_step_mps,
            db_lo: lo,
            db_hi: hi,
            cells_b64: base64(&bytes),
            detections: m.detections.clone(),
        }
    }
}

/// Standard base64 with padding.
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let n = ((b[0] as u32) << 16) | ((b[1] as u32) << 8) | b[2] as u32;
        for i in 0..4 {
            if i <= c.len() {
                out.push(A[((n >> (18 - 6 * i)) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// Everything the page draws for one CPI.
#[derive(Debug, Clone, Serialize)]
pub struct Frame {
    /// CPI index.
    pub cpi: u64,
    /// CPIs in the run.
    pub total: u64,
    /// Sensor time, s.
    pub t_s: f64,
    /// Truth now.
    pub truth: Vec<TruthNow>,
    /// The published tracks.
    pub tracks: Vec<TrackRow>,
    /// Detections placed on their measured ellipsoid, ENU m.
    pub detections_m: Vec<[f64; 3]>,
    /// The latest range-Doppler map (not every frame carries one).
    pub rd: Option<RdJson>,
    /// Why the page has no map to draw, when the source keeps none (a
    /// finished run directory, the staged chain's PHY on its own thread).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rd_absent: Option<&'static str>,
    /// This CPI's row of the incremental metrics.
    pub metrics: Option<isac_eval::PerCpiRow>,
    /// The run's summary so far, one line.
    pub summary_line: Option<String>,
    /// SAPIENT message counters so far.
    pub sapient: Option<isac_sapient::SapientStats>,
    /// Track paths up to this CPI (a finished run's frames only; live, the
    /// page accumulates them).
    pub trails: Option<BTreeMap<u64, Vec<[f64; 3]>>>,
    /// The run is over.
    pub done: bool,
}

/// What a frame is built from (the parts both modes share).
pub struct FrameInput<'a> {
    /// CPI index.
    pub cpi: u64,
    /// CPIs in the run.
    pub total: u64,
    /// Sensor time, s.
    pub t_s: f64,
    /// Truth now.
    pub truth: &'a [TruthSample],
    /// Published records.
    pub tracks: &'a [&'a TrackRecord],
    /// The CPI's reports, one per bistatic pair; each detection is placed
    /// on its own report's geometry.
    pub reports: &'a [&'a DetectionReport],
    /// Range bias of the tracker, m.
    pub range_bias_m: f64,
    /// The Pd(S/N) curve of the SAPIENT confidence.
    pub curve: &'a PdCurve,
    /// Latest object id per track.
    pub object_ids: &'a BTreeMap<u64, String>,
}

impl Frame {
    /// The frame of `i` (no map, metrics, counters or trails yet).
    pub fn of(i: &FrameInput<'_>) -> Frame {
        let mut tracks: Vec<TrackRow> = i
            .tracks
            .iter()
            .map(|r| TrackRow {
                id: r.id,
                status: r.status.as_str(),
                coasted: r.coasted,
                altitude_source: r.altitude_source.as_str(),
                pos_m: [r.state[0], r.state[1], r.state[2]],
                speed_mps: (r.state[3].powi(2) + r.state[4].powi(2) + r.state[5].powi(2)).sqrt(),
                snr_db: r.last_snr_db,
                confidence: i.curve.pd_at(r.last_snr_db),
                object_id: i.object_ids.get(&r.id).cloned(),
            })
            .collect();
        tracks.sort_by_key(|t| t.id);
        let detections_m = i
            .reports
            .iter()
            .flat_map(|rep| {
                let g = &rep.geometry;
                rep.detections.iter().filter_map(move |d| {
                    let m = d.to_measurement(g, i.range_bias_m);
                    g.position_from(m.total_range_m, m.azimuth_rad, m.elevation_rad)
                        .map(v3)
                })
            })
            .collect();
        Frame {
            cpi: i.cpi,
            total: i.total,
            t_s: i.t_s,
            truth: i
                .truth
                .iter()
                .map(|t| TruthNow {
                    name: t.target.clone(),
                    pos_m: v3(t.position_m),
                })
                .collect(),
            tracks,
            detections_m,
            rd: None,
            rd_absent: None,
            metrics: None,
            summary_line: None,
            sapient: None,
            trails: None,
            done: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_the_rfc_vectors() {
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(i.as_bytes()), o, "{i}");
        }
    }
}

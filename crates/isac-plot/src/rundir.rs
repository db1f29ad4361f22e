//! A finished run directory read back for display: the scene as
//! `manifest.json` records it ([`RunScene`], plain data), truth, tracks, detections, per-CPI metrics, the summary
//! and the SAPIENT capture decoded into a feed of messages.

use anyhow::{bail, Context, Result};
use isac_eval::PerCpiRow;
use isac_record::{Manifest, RunScene};
use isac_sapient::proto::sapient_message::Content;
use isac_types::{DetectionReport, TrackRecord, TruthSample};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One SAPIENT message of the capture.
#[derive(Debug, Clone, PartialEq)]
pub struct FeedMessage {
    /// Frame index in the capture.
    pub frame: u64,
    /// Message time (its timestamp), Unix seconds.
    pub unix_s: f64,
    /// Message type (`registration`, `status_report`, `detection_report`, ...).
    pub kind: String,
    /// For a detection report: what it says.
    pub detection: Option<FeedDetection>,
}

/// The content of one SAPIENT DetectionReport.
#[derive(Debug, Clone, PartialEq)]
pub struct FeedDetection {
    /// Object id (a ULID).
    pub object_id: String,
    /// Slant range from the array, m.
    pub range_m: f64,
    /// Compass azimuth from the array, degrees (0 north, 90 east).
    pub azimuth_deg: f64,
    /// Elevation, degrees.
    pub elevation_deg: f64,
    /// Detector-cell confidence in [0, 1].
    pub confidence: f64,
}

impl FeedDetection {
    /// East / north offset from the array of the report's ground projection, m.
    pub fn east_north_m(&self) -> (f64, f64) {
        let g = self.range_m * self.elevation_deg.to_radians().cos();
        let a = self.azimuth_deg.to_radians();
        (g * a.sin(), g * a.cos())
    }
}

/// Everything of a run directory a figure or the dashboard reads.
#[derive(Debug, Clone)]
pub struct RunDir {
    /// The directory.
    pub dir: PathBuf,
    /// The scene, as the manifest records it.
    pub scene: RunScene,
    /// The manifest (the scenario's source and overrides, the seed, the settings in force).
    pub manifest: Manifest,
    /// The run's seed.
    pub seed: u64,
    /// Truth of every CPI (`truth.csv`).
    pub truth: Vec<TruthSample>,
    /// Every published track record (`tracks.jsonl`).
    pub tracks: Vec<TrackRecord>,
    /// Every detection report (`detections.jsonl`).
    pub reports: Vec<DetectionReport>,
    /// Per-CPI metric rows (`metrics_per_cpi.csv`; empty if absent).
    pub metrics: Vec<PerCpiRow>,
    /// `summary.json` as JSON.
    pub summary: serde_json::Value,
    /// The SAPIENT capture decoded (empty if the run exported nothing).
    pub feed: Vec<FeedMessage>,
}

impl RunDir {
    /// Read `dir`; errors name the file and the line or field.
    pub fn load(dir: &Path) -> Result<RunDir> {
        if !dir.join(isac_record::RunFile::Manifest.name()).is_file() {
            bail!("{}: not a run directory (no manifest.json)", dir.display());
        }
        let manifest: Manifest =
            isac_record::read_json(&dir.join(isac_record::RunFile::Manifest.name()))?;
        let scene = RunScene::of_manifest(
            &manifest,
            &dir.join(isac_record::RunFile::Manifest.name())
                .display()
                .to_string(),
        )?;
        let truth_path = dir.join(isac_record::RunFile::Truth.name());
        let text = std::fs::read_to_string(&truth_path)
            .with_context(|| format!("{}: cannot read", truth_path.display()))?;
        let truth = isac_record::read_truth_csv(&text, &truth_path.display().to_string())?;
        let tracks =
            isac_record::read_tracks_jsonl(&dir.join(isac_record::RunFile::TracksJsonl.name()))?;
        let reports =
            isac_record::read_reports(&dir.join(isac_record::RunFile::Detections.name()))?;
        let metrics = read_metrics(&dir.join(isac_record::RunFile::MetricsPerCpi.name()))?;
        let summary: serde_json::Value =
            isac_record::read_json(&dir.join(isac_record::RunFile::Summary.name()))?;
        let capture = dir.join(isac_record::RunFile::SapientCapture.name());
        let feed = if capture.is_file() {
            read_capture(&capture)?
        } else {
            Vec::new()
        };
        Ok(RunDir {
            dir: dir.to_path_buf(),
            scene,
            seed: manifest.seed,
            manifest,
            truth,
            tracks,
            reports,
            metrics,
            summary,
            feed,
        })
    }

    /// Bistatic pairs (UEs) the run's reports come from: the highest pair
    /// index a report carries (a report without one is pair 1).
    pub fn pair_count(&self) -> usize {
        self.reports
            .iter()
            .map(|r| usize::from(r.pair.unwrap_or(1)))
            .max()
            .unwrap_or(1)
    }

    /// Each pair's geometry in pair order, from its first report (pair 1
    /// with no report of its own: the scene's).
    pub fn pair_geometries(&self) -> Vec<isac_types::BistaticGeometry> {
        let mut out = vec![self.scene.geometry; self.pair_count()];
        let mut seen = vec![false; out.len()];
        for r in &self.reports {
            let k = usize::from(r.pair.unwrap_or(1)).max(1) - 1;
            if !seen[k] {
                out[k] = r.geometry;
                seen[k] = true;
            }
        }
        out
    }

    /// Track records grouped by CPI (by record time against the CPI times).
    pub fn tracks_by_cpi(&self) -> BTreeMap<u64, Vec<&TrackRecord>> {
        let mut out: BTreeMap<u64, Vec<&TrackRecord>> = BTreeMap::new();
        let dt = self.scene.cpi_duration_s;
        let t0 = self.scene.cpi_time_s(0);
        for r in &self.tracks {
            let k = ((r.t - t0) / dt).round().max(0.0) as u64;
            out.entry(k).or_default().push(r);
        }
        out
    }

    /// The SAPIENT object ids each track was exported under (`summary.json`).
    pub fn object_ids_by_track(&self) -> BTreeMap<u64, Vec<String>> {
        self.summary
            .pointer("/sapient/object_ids_by_track")
            .and_then(|v| serde_json::from_value(v.clone()).ok())
            .unwrap_or_default()
    }
}

/// Read `metrics_per_cpi.csv` (no file: no rows).
pub fn read_metrics(path: &Path) -> Result<Vec<PerCpiRow>> {
    if !path.is_file() {
        return Ok(Vec::new());
    }
    let mut r =
        csv::Reader::from_path(path).with_context(|| format!("{}: cannot read", path.display()))?;
    let mut rows = Vec::new();
    for (i, row) in r.deserialize().enumerate() {
        rows.push(row.with_context(|| format!("{}: row {}", path.display(), i + 2))?);
    }
    Ok(rows)
}

/// Decode a `sapient.capture` (the exact frames the fusion node received).
pub fn read_capture(path: &Path) -> Result<Vec<FeedMessage>> {
    let bytes = std::fs::read(path).with_context(|| format!("{}: cannot read", path.display()))?;
    let max = isac_sapient::frame::DEFAULT_MAX_FRAME;
    let mut out = Vec::new();
    let mut pos = 0usize;
    while pos < bytes.len() {
        let n = match isac_sapient::frame::check_frame(&bytes[pos..], max) {
            Ok(Some(n)) => n,
            Ok(None) => bail!(
                "{}: truncated frame at byte {pos} ({} bytes left)",
                path.display(),
                bytes.len() - pos
            ),
            Err(e) => bail!("{}: frame at byte {pos}: {e}", path.display()),
        };
        let msg = isac_sapient::frame::decode_frame(&bytes[pos..pos + n])
            .with_context(|| format!("{}: frame at byte {pos}", path.display()))?;
        let unix_s = msg
            .timestamp
            .as_ref()
            .map(|t| t.seconds as f64 + t.nanos as f64 * 1e-9)
            .unwrap_or(f64::NAN);
        let kind = msg
            .content
            .as_ref()
            .map(|c| isac_sapient::content_name(c).to_string())
            .unwrap_or_else(|| "empty".into());
        let detection = match &msg.content {
            Some(Content::DetectionReport(d)) => {
                use isac_sapient::proto::detection_report::LocationOneof;
                match &d.location_oneof {
                    Some(LocationOneof::RangeBearing(rb)) => Some(FeedDetection {
                        object_id: d.object_id.clone().unwrap_or_default(),
                        range_m: rb.range.unwrap_or(f64::NAN),
                        azimuth_deg: rb.azimuth.unwrap_or(f64::NAN),
                        elevation_deg: rb.elevation.unwrap_or(0.0),
                        confidence: d.detection_confidence.unwrap_or(0.0) as f64,
                    }),
                    _ => None,
                }
            }
            _ => None,
        };
        out.push(FeedMessage {
            frame: out.len() as u64,
            unix_s,
            kind,
            detection,
        });
        pos += n;
    }
    Ok(out)
}

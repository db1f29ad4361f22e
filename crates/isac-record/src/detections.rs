//! `detections.jsonl`: one detection report per line, as the PHY produced it.

use crate::error::RecordError;
use isac_runtime::{DetectionSink, RuntimeError};
use isac_types::{DetectionReport, DETECTION_SCHEMA_VERSION};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Append one detection report as a JSON line.
pub fn write_report_line<W: Write>(w: &mut W, r: &DetectionReport) -> std::io::Result<()> {
    serde_json::to_writer(&mut *w, r)?;
    w.write_all(b"\n")
}

/// Read `detections.jsonl`: every line a report of this build's schema,
/// its values in range ([`crate::check_report`]), times never going backwards.
pub fn read_reports(path: &Path) -> Result<Vec<DetectionReport>, RecordError> {
    crate::check_file_complete(path)?;
    let text = std::fs::read_to_string(path).map_err(|e| RecordError::io(path, e))?;
    parse_reports(&text, &path.display().to_string())
}

/// Parse the text of a `detections.jsonl`; `file` names it in errors.
pub fn parse_reports(text: &str, file: &str) -> Result<Vec<DetectionReport>, RecordError> {
    let mut out: Vec<DetectionReport> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            return Err(RecordError::malformed(
                file,
                i + 1,
                "empty line: every line is one CPI's report",
            ));
        }
        let r: DetectionReport = serde_json::from_str(line)
            .map_err(|e| RecordError::malformed(file, i + 1, e.to_string()))?;
        crate::checks::check_report(&r, file, i + 1)?;
        if r.schema_version != DETECTION_SCHEMA_VERSION {
            return Err(RecordError::malformed(
                file,
                i + 1,
                format!(
                    "schema_version {} is not the {DETECTION_SCHEMA_VERSION} this build reads",
                    r.schema_version
                ),
            ));
        }
        if let Some(prev) = out.last() {
            if r.t < prev.t {
                return Err(RecordError::malformed(
                    file,
                    i + 1,
                    format!("time {} goes backwards (previous {})", r.t, prev.t),
                ));
            }
        }
        out.push(r);
    }
    Ok(out)
}

/// The recorder's detection sink: appends each report to `detections.jsonl`.
pub struct DetectionsFile {
    path: PathBuf,
    out: BufWriter<File>,
}

impl DetectionsFile {
    /// Create (truncate) the file.
    pub fn create(path: &Path) -> Result<DetectionsFile, RecordError> {
        let f = File::create(path).map_err(|e| RecordError::io(path, e))?;
        Ok(DetectionsFile {
            path: path.to_path_buf(),
            out: BufWriter::new(f),
        })
    }
}

impl DetectionSink for DetectionsFile {
    fn send_report(&mut self, report: &DetectionReport) -> Result<(), RuntimeError> {
        write_report_line(&mut self.out, report)
            .map_err(|e| RuntimeError::io(self.path.display().to_string(), e))
    }

    fn finish(&mut self) -> Result<(), RuntimeError> {
        self.out
            .flush()
            .map_err(|e| RuntimeError::io(self.path.display().to_string(), e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use isac_types::{BistaticGeometry, Detection, DetectorOperatingData, Vec3};

    fn report(k: u64, t: f64) -> DetectionReport {
        let g = BistaticGeometry::new(Vec3::new(-75.0, 0.0, 10.0), Vec3::new(55.0, 0.0, 1.5));
        let mut r = DetectionReport::empty(
            "gnb-1",
            k,
            k,
            t,
            g,
            DetectorOperatingData::paper_reference(),
        );
        r.detections.push(Detection {
            excess_range_m: 41.25,
            range_rate_mps: -1.5,
            azimuth_deg: 3.0,
            elevation_deg: 23.0,
            snr_db: 18.0,
            power_db: -40.0,
            range_bin: 140,
            doppler_bin: 3,
            resolution: None,
            hover: false,
            unfolded: None,
        });
        r.crossers = 10;
        r
    }

    #[test]
    fn reports_round_trip_through_the_sink_and_bad_lines_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("detections.jsonl");
        let mut sink = DetectionsFile::create(&p).unwrap();
        for k in 0..3 {
            sink.send_report(&report(k, k as f64 * 0.64 + 0.315))
                .unwrap();
        }
        sink.finish().unwrap();
        let back = read_reports(&p).unwrap();
        assert_eq!(
            back,
            (0..3)
                .map(|k| report(k, k as f64 * 0.64 + 0.315))
                .collect::<Vec<_>>()
        );

        let mut text = std::fs::read_to_string(&p).unwrap();
        text.push_str("{\"cpi\": 3\n");
        let e = parse_reports(&text, "d.jsonl").unwrap_err().to_string();
        assert!(e.starts_with("d.jsonl: line 4:"), "{e}");

        let old = serde_json::to_string(&report(0, 0.3))
            .unwrap()
            .replace("\"schema_version\":2", "\"schema_version\":1");
        let e = parse_reports(&old, "d.jsonl").unwrap_err().to_string();
        assert!(e.contains("schema_version 1"), "{e}");

        let back_in_time = format!(
            "{}\n{}\n",
            serde_json::to_string(&report(0, 1.0)).unwrap(),
            serde_json::to_string(&report(1, 0.5)).unwrap()
        );
        let e = parse_reports(&back_in_time, "d.jsonl")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2") && e.contains("backwards"), "{e}");
    }
}

//! The files a run directory holds (DESIGN.md section 4), their readers and
//! writers, and the recorder: sinks on the runtime seams that write them CPI
//! by CPI, so nothing of a run is held in memory just to be written at the end.
//!
//! | file | rows | writer | reader |
//! |---|---|---|---|
//! | `truth.csv` | `t,target,x,y,z,vx,vy,vz` | [`write_truth_csv`] | [`read_truth_csv`] |
//! | `detections.jsonl` | one [`isac_types::DetectionReport`] per line | [`DetectionsFile`] | [`read_reports`] |
//! | `tracks.csv` | `t,track,x,y,z,vx,vy,vz,status,coasted,altitude_source` | [`TracksFiles`] | [`read_tracks_csv`] |
//! | `tracks.jsonl` | one [`isac_types::TrackRecord`] per line | [`TracksFiles`] | [`read_tracks_jsonl`] |
//!
//! Every reader names the file and line of anything malformed, and checks
//! each value's physical range; against a scenario's CPI grid
//! ([`CpiGrid`]) the `check_*_on_grid` functions refuse a missing,
//! misnumbered, off-grid or backwards record (replay and `isac score`
//! both call them). CSV goes
//! through the `csv` crate, so a field with a comma is quoted, not split.
//! A directory holding the [`INCOMPLETE_MARKER`] (a run that did not finish)
//! is refused by every reader of a file in it.
//!
//! [`Recorder`] writes a run CPI by CPI (report, tracks, truth, per-CPI
//! metrics, the detector summary) from a [`RunTruth`] of its scene;
//! [`Manifest`] is `manifest.json`, read back by [`RunDir::manifest`];
//! [`Speed`] is what a run reports of its own speed (`timing.json`).
#![deny(missing_docs)]

mod checks;
mod complete;
mod detections;
mod error;
mod layout;
mod manifest;
mod preflight;
mod recorder;
mod rundir;
mod scene;
mod speed;
mod staging;
mod tracks;
mod truth;

pub use checks::{
    check_report, check_reports_on_grid, check_track, check_tracks_on_grid, check_truth_on_grid,
    CpiGrid, CSV_TIME_TOLERANCE_S, JSON_TIME_TOLERANCE_S, MAX_RECORD_RANGE_M, MAX_RECORD_SPEED_MPS,
};
pub use complete::{check_complete, check_file_complete, INCOMPLETE_MARKER};
pub use detections::{parse_reports, read_reports, write_report_line, DetectionsFile};
pub use error::RecordError;
pub use layout::RunFile;
pub use manifest::{InForce, Manifest, StageSettings};
pub use preflight::{check_free_space, free_bytes, is_mount_point, prepare_out_dir};
pub use recorder::{Recorder, Records, RunTruth, Scoring};
pub use rundir::{CsvRows, RunDir, RunDirWriter};
pub use scene::RunScene;
pub use speed::{Speed, StageMs, StageSeconds};
pub use staging::{
    check_dest, default_run_dir, is_run_dir, readable_set, sanitize_component, short_hash,
    ExclusiveLock, Staging, MAX_NAME_BYTES,
};
pub use tracks::{
    parse_tracks_csv, parse_tracks_jsonl, read_tracks_csv, read_tracks_jsonl, write_tracks_csv,
    write_tracks_jsonl, TrackCsvRow, TracksFiles, TRACKS_HEADER,
};
pub use truth::{read_truth_csv, write_truth_csv, TruthFile, TRUTH_HEADER};

use std::io::Write;
use std::path::Path;

/// Write a value as pretty JSON with a final newline.
pub fn write_json<T: serde::Serialize>(path: &Path, v: &T) -> Result<(), RecordError> {
    let f = std::fs::File::create(path).map_err(|e| RecordError::io(path, e))?;
    let mut w = std::io::BufWriter::new(f);
    serde_json::to_writer_pretty(&mut w, v).map_err(|e| RecordError::io(path, e.into()))?;
    w.write_all(b"\n").map_err(|e| RecordError::io(path, e))?;
    w.flush().map_err(|e| RecordError::io(path, e))?;
    Ok(())
}

/// Read a JSON file into `T`, naming the file in errors.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, RecordError> {
    check_file_complete(path)?;
    let text = std::fs::read_to_string(path).map_err(|e| RecordError::io(path, e))?;
    serde_json::from_str(&text).map_err(|e| RecordError::Malformed {
        file: path.display().to_string(),
        line: e.line(),
        message: e.to_string(),
    })
}

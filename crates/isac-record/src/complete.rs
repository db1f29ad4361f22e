//! The `INCOMPLETE` marker: a run directory that is still being written, or
//! whose run was interrupted, holds it, and every reader refuses it.

use crate::error::RecordError;
use std::path::Path;

/// File name of the marker of an unfinished run directory.
pub const INCOMPLETE_MARKER: &str = "INCOMPLETE";

/// `Err` when `dir` holds the [`INCOMPLETE_MARKER`].
pub fn check_complete(dir: &Path) -> Result<(), RecordError> {
    if dir.join(INCOMPLETE_MARKER).exists() {
        return Err(RecordError::Incomplete {
            dir: dir.display().to_string(),
            marker: INCOMPLETE_MARKER,
        });
    }
    Ok(())
}

/// `Err` when the directory holding `file` is marked incomplete.
pub fn check_file_complete(file: &Path) -> Result<(), RecordError> {
    match file.parent() {
        Some(d) if !d.as_os_str().is_empty() => check_complete(d),
        _ => check_complete(Path::new(".")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_marked_directory_is_refused_by_the_readers() {
        let dir = tempfile::tempdir().unwrap();
        let det = dir.path().join("detections.jsonl");
        std::fs::write(&det, "").unwrap();
        assert!(crate::read_reports(&det).unwrap().is_empty());
        std::fs::write(dir.path().join(INCOMPLETE_MARKER), "").unwrap();
        let e = crate::read_reports(&det).unwrap_err().to_string();
        assert!(e.contains("did not finish"), "{e}");
        let e = crate::read_tracks_jsonl(&dir.path().join("tracks.jsonl"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("did not finish"), "{e}");
        assert!(check_complete(dir.path()).is_err());
    }
}

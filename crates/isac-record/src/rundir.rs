//! [`RunDir`] and [`RunDirWriter`]: the one owner of a run directory's
//! layout. The writer stages the directory (one writer at a time, see
//! [`crate::Staging`]), hands out the per-file sinks (detections, tracks,
//! truth, per-CPI rows) that the chain feeds CPI by CPI, writes the JSON
//! files and commits; the reader serves replay, plot, dashboard, calibrate
//! and score. Every reader refuses a directory that did not finish.

use crate::complete::check_complete;
use crate::error::RecordError;
use crate::layout::RunFile;
use crate::staging::Staging;
use crate::{DetectionsFile, TracksFiles, TruthFile};
use isac_types::{DetectionReport, TrackRecord, TruthSample};
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// A finished run (or replay, or campaign) directory, read back.
#[derive(Debug, Clone)]
pub struct RunDir {
    path: PathBuf,
}

impl RunDir {
    /// Open `path`: it must be a directory of a run that finished.
    pub fn open(path: &Path) -> Result<RunDir, RecordError> {
        if !path.is_dir() {
            return Err(RecordError::Dest {
                dir: path.display().to_string(),
                message: if path.exists() {
                    "is not a directory (expected a run directory)".into()
                } else {
                    "no such run directory".into()
                },
            });
        }
        check_complete(path)?;
        Ok(RunDir {
            path: path.to_path_buf(),
        })
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Where `file` is (whether or not it exists).
    pub fn file(&self, file: RunFile) -> PathBuf {
        self.path.join(file.name())
    }

    /// Whether the directory holds `file`.
    pub fn has(&self, file: RunFile) -> bool {
        self.file(file).exists()
    }

    /// Read a JSON file (`manifest.json`, `summary.json`, ...) into `T`.
    pub fn read_json<T: DeserializeOwned>(&self, file: RunFile) -> Result<T, RecordError> {
        crate::read_json(&self.file(file))
    }

    /// `manifest.json`: what the run was.
    pub fn manifest(&self) -> Result<crate::Manifest, RecordError> {
        self.read_json(RunFile::Manifest)
    }

    /// `detections.jsonl`, in file order.
    pub fn reports(&self) -> Result<Vec<DetectionReport>, RecordError> {
        crate::read_reports(&self.file(RunFile::Detections))
    }

    /// `truth.csv`.
    pub fn truth(&self) -> Result<Vec<TruthSample>, RecordError> {
        let p = self.file(RunFile::Truth);
        let text = std::fs::read_to_string(&p).map_err(|e| RecordError::io(&p, e))?;
        crate::read_truth_csv(&text, &p.display().to_string())
    }

    /// `tracks.jsonl`: every published record with its covariance.
    pub fn tracks(&self) -> Result<Vec<TrackRecord>, RecordError> {
        crate::read_tracks_jsonl(&self.file(RunFile::TracksJsonl))
    }

    /// `tracks.csv`, row by row.
    pub fn tracks_csv(&self) -> Result<Vec<crate::TrackCsvRow>, RecordError> {
        crate::read_tracks_csv(&self.file(RunFile::TracksCsv))
    }

    /// A CSV file of serde rows (`metrics_per_cpi.csv`).
    pub fn csv_rows<R: DeserializeOwned>(&self, file: RunFile) -> Result<Vec<R>, RecordError> {
        let p = self.file(file);
        let f = File::open(&p).map_err(|e| RecordError::io(&p, e))?;
        let mut r = csv::Reader::from_reader(std::io::BufReader::new(f));
        r.deserialize()
            .enumerate()
            .map(|(i, row)| {
                row.map_err(|e| {
                    RecordError::malformed(&p.display().to_string(), i + 2, e.to_string())
                })
            })
            .collect()
    }
}

/// A run directory being written (staged, locked, committed at the end).
#[derive(Debug)]
pub struct RunDirWriter {
    staging: Staging,
}

impl RunDirWriter {
    /// Stage `dest` (refused when it holds something else, another writer
    /// holds it, or it holds an earlier run and `force` is not given).
    pub fn create(dest: &Path, force: bool) -> Result<RunDirWriter, RecordError> {
        Ok(RunDirWriter {
            staging: Staging::begin(dest, force)?,
        })
    }

    /// Where the files are written until the commit.
    pub fn staging_path(&self) -> &Path {
        self.staging.path()
    }

    /// The final directory.
    pub fn dest(&self) -> &Path {
        self.staging.dest()
    }

    /// Where `file` is written now (for a service that writes its own file:
    /// `e2.pcap`, `sapient.capture`).
    pub fn file(&self, file: RunFile) -> PathBuf {
        self.staging.path().join(file.name())
    }

    /// Write `v` as pretty JSON into `file`.
    pub fn write_json<T: Serialize>(&self, file: RunFile, v: &T) -> Result<(), RecordError> {
        crate::write_json(&self.file(file), v)
    }

    /// The `detections.jsonl` sink.
    pub fn detections(&self) -> Result<DetectionsFile, RecordError> {
        DetectionsFile::create(&self.file(RunFile::Detections))
    }

    /// The `tracks.csv` + `tracks.jsonl` sink.
    pub fn tracks(&self) -> Result<TracksFiles, RecordError> {
        TracksFiles::create(self.staging.path())
    }

    /// The `truth.csv` writer.
    pub fn truth(&self) -> Result<TruthFile, RecordError> {
        TruthFile::create(&self.file(RunFile::Truth))
    }

    /// A CSV file of serde rows, written as they come (header from the first row).
    pub fn csv_rows<R: Serialize>(&self, file: RunFile) -> Result<CsvRows<R>, RecordError> {
        let path = self.file(file);
        let f = File::create(&path).map_err(|e| RecordError::io(&path, e))?;
        Ok(CsvRows {
            w: csv::WriterBuilder::new()
                .terminator(csv::Terminator::Any(b'\n'))
                .from_writer(BufWriter::new(f)),
            path,
            _row: std::marker::PhantomData,
        })
    }

    /// Copy `file` from a finished run, if it has it (a replay keeps the
    /// run's detections). Returns whether it was there.
    pub fn copy_from(&self, run: &RunDir, file: RunFile) -> Result<bool, RecordError> {
        let from = run.file(file);
        if !from.exists() {
            return Ok(false);
        }
        std::fs::copy(&from, self.file(file)).map_err(|e| RecordError::io(&from, e))?;
        Ok(true)
    }

    /// Move the finished directory into place.
    pub fn commit(self) -> Result<PathBuf, RecordError> {
        self.staging.commit()
    }
}

/// Serde rows appended to one CSV file of a run directory.
pub struct CsvRows<R> {
    w: csv::Writer<BufWriter<File>>,
    path: PathBuf,
    _row: std::marker::PhantomData<fn(R)>,
}

impl<R: Serialize> CsvRows<R> {
    /// Append one row.
    pub fn write(&mut self, row: &R) -> Result<(), RecordError> {
        self.w
            .serialize(row)
            .map_err(|e| RecordError::io(&self.path, std::io::Error::other(e)))
    }

    /// Flush to disk.
    pub fn finish(&mut self) -> Result<(), RecordError> {
        self.w.flush().map_err(|e| RecordError::io(&self.path, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::INCOMPLETE_MARKER;

    #[derive(Debug, PartialEq, Serialize, serde::Deserialize)]
    struct Row {
        t: f64,
        n: u32,
    }

    #[test]
    fn a_written_directory_reads_back_through_the_same_names() {
        let root = tempfile::tempdir().unwrap();
        let dest = root.path().join("r");
        let w = RunDirWriter::create(&dest, false).unwrap();
        w.write_json(RunFile::Summary, &serde_json::json!({ "coverage": 0.5 }))
            .unwrap();
        let mut rows = w.csv_rows::<Row>(RunFile::MetricsPerCpi).unwrap();
        rows.write(&Row { t: 0.64, n: 2 }).unwrap();
        rows.write(&Row { t: 1.28, n: 3 }).unwrap();
        rows.finish().unwrap();
        let mut truth = w.truth().unwrap();
        truth.finish().unwrap();
        // Not readable while staged.
        assert!(RunDir::open(&dest).is_err());
        assert!(RunDir::open(w.staging_path())
            .unwrap_err()
            .to_string()
            .contains(INCOMPLETE_MARKER));
        let dir = w.commit().unwrap();
        let r = RunDir::open(&dir).unwrap();
        let v: serde_json::Value = r.read_json(RunFile::Summary).unwrap();
        assert_eq!(v["coverage"], 0.5);
        let back: Vec<Row> = r.csv_rows(RunFile::MetricsPerCpi).unwrap();
        assert_eq!(back, vec![Row { t: 0.64, n: 2 }, Row { t: 1.28, n: 3 }]);
        assert!(r.truth().unwrap().is_empty());
        assert!(!r.has(RunFile::E2Pcap));
        let e = RunDir::open(&root.path().join("nope"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("no such run directory"), "{e}");
    }
}

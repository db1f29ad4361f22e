//! `tracks.csv` (the contract columns) and `tracks.jsonl` (full records with
//! covariance and SNR, for rescoring).

use crate::error::RecordError;
use isac_runtime::{RuntimeError, TrackSink};
use isac_types::{AltitudeSource, TrackRecord, TrackSet, TrackStatus};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Header of `tracks.csv` (`status` is the confirmation state; the state
/// vector is the `x .. vz` columns, `state` in `tracks.jsonl`).
pub const TRACKS_HEADER: &str = "t,track,x,y,z,vx,vy,vz,status,coasted,altitude_source";

fn csv_writer<W: Write>(w: W) -> csv::Writer<W> {
    csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(w)
}

fn csv_row(r: &TrackRecord) -> [String; 11] {
    let s = r.state;
    [
        format!("{:.3}", r.t),
        r.id.to_string(),
        format!("{:.3}", s[0]),
        format!("{:.3}", s[1]),
        format!("{:.3}", s[2]),
        format!("{:.4}", s[3]),
        format!("{:.4}", s[4]),
        format!("{:.4}", s[5]),
        r.status.as_str().to_string(),
        r.coasted.to_string(),
        r.altitude_source.as_str().to_string(),
    ]
}

fn io(e: csv::Error) -> std::io::Error {
    std::io::Error::other(e)
}

/// Write `tracks.csv` (header and one row per record).
pub fn write_tracks_csv<W: Write>(w: W, rows: &[TrackRecord]) -> std::io::Result<()> {
    let mut c = csv_writer(w);
    c.write_record(TRACKS_HEADER.split(',')).map_err(io)?;
    for r in rows {
        c.write_record(csv_row(r)).map_err(io)?;
    }
    c.flush()
}

/// Write `tracks.jsonl`.
pub fn write_tracks_jsonl<W: Write>(mut w: W, rows: &[TrackRecord]) -> std::io::Result<()> {
    for r in rows {
        serde_json::to_writer(&mut w, r)?;
        w.write_all(b"\n")?;
    }
    w.flush()
}

/// One row of `tracks.csv`: a [`TrackRecord`] without covariance and SNR.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackCsvRow {
    /// Sensor time, s.
    pub t: f64,
    /// Track id.
    pub track: u64,
    /// `[x, y, z, vx, vy, vz]`, ENU m and m/s.
    pub state: [f64; 6],
    /// Tentative or confirmed.
    pub status: TrackStatus,
    /// Coasted this CPI (no associated detection).
    pub coasted: bool,
    /// Where the altitude comes from.
    pub altitude_source: AltitudeSource,
}

/// Read `tracks.csv`; refuses a directory marked incomplete.
pub fn read_tracks_csv(path: &Path) -> Result<Vec<TrackCsvRow>, RecordError> {
    crate::check_file_complete(path)?;
    let text = std::fs::read_to_string(path).map_err(|e| RecordError::io(path, e))?;
    parse_tracks_csv(&text, &path.display().to_string())
}

/// Parse `tracks.csv` text; `file` names it in errors, with the line and column.
pub fn parse_tracks_csv(text: &str, file: &str) -> Result<Vec<TrackCsvRow>, RecordError> {
    let mut rd = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(text.as_bytes());
    let header = rd
        .headers()
        .map_err(|e| RecordError::malformed(file, 1, e.to_string()))?
        .iter()
        .collect::<Vec<_>>()
        .join(",");
    if header != TRACKS_HEADER {
        return Err(RecordError::malformed(
            file,
            1,
            format!("expected header `{TRACKS_HEADER}`, got `{header}`"),
        ));
    }
    let names: Vec<&str> = TRACKS_HEADER.split(',').collect();
    let mut out = Vec::new();
    for rec in rd.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line() as usize);
            RecordError::malformed(file, line, e.to_string())
        })?;
        let line = rec.position().map_or(0, |p| p.line() as usize);
        if rec.len() != names.len() {
            return Err(RecordError::malformed(
                file,
                line,
                format!("expected {} fields, got {}", names.len(), rec.len()),
            ));
        }
        let bad = |j: usize, what: &str| {
            RecordError::malformed(
                file,
                line,
                format!("field `{}` = `{}` is not {what}", names[j], &rec[j]),
            )
        };
        let num = |j: usize| -> Result<f64, RecordError> {
            match rec[j].trim().parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(bad(j, "a finite number")),
            }
        };
        let mut state = [0.0; 6];
        for (k, v) in state.iter_mut().enumerate() {
            *v = num(2 + k)?;
        }
        out.push(TrackCsvRow {
            t: num(0)?,
            track: rec[1].trim().parse().map_err(|_| bad(1, "a track id"))?,
            state,
            status: match rec[8].trim() {
                "tentative" => TrackStatus::Tentative,
                "confirmed" => TrackStatus::Confirmed,
                _ => return Err(bad(8, "`tentative` or `confirmed`")),
            },
            coasted: match rec[9].trim() {
                "true" => true,
                "false" => false,
                _ => return Err(bad(9, "`true` or `false`")),
            },
            altitude_source: match rec[10].trim() {
                "measured" => AltitudeSource::Measured,
                "withheld" => AltitudeSource::Withheld,
                "prior" => AltitudeSource::Prior,
                _ => return Err(bad(10, "`measured`, `withheld` or `prior`")),
            },
        });
    }
    Ok(out)
}

/// Read `tracks.jsonl`; refuses a directory marked incomplete.
pub fn read_tracks_jsonl(path: &Path) -> Result<Vec<TrackRecord>, RecordError> {
    crate::check_file_complete(path)?;
    let text = std::fs::read_to_string(path).map_err(|e| RecordError::io(path, e))?;
    parse_tracks_jsonl(&text, &path.display().to_string())
}

/// Parse `tracks.jsonl` text, every record's values in range
/// ([`crate::check_track`]); `file` names it in errors.
pub fn parse_tracks_jsonl(text: &str, file: &str) -> Result<Vec<TrackRecord>, RecordError> {
    text.lines()
        .enumerate()
        .map(|(i, l)| {
            if l.trim().is_empty() {
                return Err(RecordError::malformed(
                    file,
                    i + 1,
                    "empty line: every line is one track record",
                ));
            }
            let r: TrackRecord = serde_json::from_str(l)
                .map_err(|e| RecordError::malformed(file, i + 1, e.to_string()))?;
            crate::checks::check_track(&r, file, i + 1)?;
            Ok(r)
        })
        .collect()
}

/// The recorder's track sink: appends each CPI's records to `tracks.csv`
/// and `tracks.jsonl` as they are published.
pub struct TracksFiles {
    csv_path: PathBuf,
    jsonl_path: PathBuf,
    csv: csv::Writer<BufWriter<File>>,
    jsonl: BufWriter<File>,
}

impl TracksFiles {
    /// Create (truncate) `tracks.csv` and `tracks.jsonl` in `dir`.
    pub fn create(dir: &Path) -> Result<TracksFiles, RecordError> {
        let csv_path = dir.join(crate::RunFile::TracksCsv.name());
        let jsonl_path = dir.join(crate::RunFile::TracksJsonl.name());
        let f = File::create(&csv_path).map_err(|e| RecordError::io(&csv_path, e))?;
        let mut csv = csv_writer(BufWriter::new(f));
        csv.write_record(TRACKS_HEADER.split(','))
            .map_err(|e| RecordError::io(&csv_path, io(e)))?;
        let j = File::create(&jsonl_path).map_err(|e| RecordError::io(&jsonl_path, e))?;
        Ok(TracksFiles {
            csv_path,
            jsonl_path,
            csv,
            jsonl: BufWriter::new(j),
        })
    }
}

impl TrackSink for TracksFiles {
    fn publish(&mut self, tracks: &TrackSet) -> Result<(), RuntimeError> {
        for r in &tracks.records {
            self.csv
                .write_record(csv_row(r))
                .map_err(|e| RuntimeError::io(self.csv_path.display().to_string(), io(e)))?;
            serde_json::to_writer(&mut self.jsonl, r)
                .map_err(|e| RuntimeError::io(self.jsonl_path.display().to_string(), e.into()))?;
            self.jsonl
                .write_all(b"\n")
                .map_err(|e| RuntimeError::io(self.jsonl_path.display().to_string(), e))?;
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<(), RuntimeError> {
        self.csv
            .flush()
            .map_err(|e| RuntimeError::io(self.csv_path.display().to_string(), e))?;
        self.jsonl
            .flush()
            .map_err(|e| RuntimeError::io(self.jsonl_path.display().to_string(), e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(t: f64, id: u64) -> TrackRecord {
        TrackRecord {
            t,
            id,
            state: [1.23456, -2.0, 55.0, 0.1, 2.0, 0.0],
            covariance: std::array::from_fn(|i| std::array::from_fn(|j| f64::from(i == j))),
            status: TrackStatus::Confirmed,
            coasted: true,
            altitude_source: AltitudeSource::Withheld,
            last_snr_db: 12.0,
        }
    }

    #[test]
    fn tracks_csv_has_the_contract_columns_and_the_sink_matches_the_batch_writer() {
        let mut buf = Vec::new();
        write_tracks_csv(&mut buf, &[rec(0.315, 3)]).unwrap();
        let text = String::from_utf8(buf.clone()).unwrap();
        assert_eq!(
            text,
            format!("{TRACKS_HEADER}\n0.315,3,1.235,-2.000,55.000,0.1000,2.0000,0.0000,confirmed,true,withheld\n")
        );
        let dir = tempfile::tempdir().unwrap();
        let mut sink = TracksFiles::create(dir.path()).unwrap();
        let set = TrackSet {
            cpi: 0,
            t: 0.315,
            records: vec![rec(0.315, 3)],
        };
        sink.publish(&set).unwrap();
        sink.finish().unwrap();
        assert_eq!(std::fs::read(dir.path().join("tracks.csv")).unwrap(), buf);
        let back = read_tracks_jsonl(&dir.path().join("tracks.jsonl")).unwrap();
        assert_eq!(back, set.records);
        let rows = read_tracks_csv(&dir.path().join("tracks.csv")).unwrap();
        assert_eq!(rows.len(), 1);
        assert_eq!((rows[0].track, rows[0].status), (3, TrackStatus::Confirmed));
        assert_eq!(rows[0].state[0], 1.235);
        let e = parse_tracks_csv(
            &format!("{TRACKS_HEADER}\n1,2,0,0,0,0,0,0,lost,true,prior\n"),
            "tracks.csv",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("tracks.csv: line 2") && e.contains("`status` = `lost`"),
            "{e}"
        );
    }
}

//! `truth.csv`: ground truth on the sensor timeline.

use crate::error::RecordError;
use isac_types::{TruthSample, Vec3};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Header of `truth.csv`.
pub const TRUTH_HEADER: &str = "t,target,x,y,z,vx,vy,vz";

/// One truth sample as its `truth.csv` row.
fn truth_row(r: &TruthSample) -> [String; 8] {
    let (p, v) = (r.position_m, r.velocity_mps);
    [
        format!("{:.3}", r.t),
        r.target.clone(),
        format!("{:.4}", p.x),
        format!("{:.4}", p.y),
        format!("{:.4}", p.z),
        format!("{:.4}", v.x),
        format!("{:.4}", v.y),
        format!("{:.4}", v.z),
    ]
}

fn truth_writer<W: Write>(w: W) -> csv::Writer<W> {
    csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(w)
}

/// Write truth rows (`t,target,x,y,z,vx,vy,vz`); a target name with a comma
/// or quote is quoted.
pub fn write_truth_csv<W: Write>(w: W, rows: &[TruthSample]) -> std::io::Result<()> {
    let mut c = truth_writer(w);
    let io = |e: csv::Error| std::io::Error::other(e);
    c.write_record(TRUTH_HEADER.split(',')).map_err(io)?;
    for r in rows {
        c.write_record(truth_row(r)).map_err(io)?;
    }
    c.flush()
}

/// `truth.csv` written CPI by CPI (the header at creation), as
/// [`write_truth_csv`] writes it whole.
pub struct TruthFile {
    path: PathBuf,
    csv: csv::Writer<BufWriter<File>>,
}

impl TruthFile {
    /// Create (truncate) the file and write its header.
    pub fn create(path: &Path) -> Result<TruthFile, RecordError> {
        let f = File::create(path).map_err(|e| RecordError::io(path, e))?;
        let mut csv = truth_writer(BufWriter::new(f));
        csv.write_record(TRUTH_HEADER.split(','))
            .map_err(|e| RecordError::io(path, std::io::Error::other(e)))?;
        Ok(TruthFile {
            path: path.to_path_buf(),
            csv,
        })
    }

    /// Append one CPI's samples.
    pub fn write(&mut self, rows: &[TruthSample]) -> Result<(), RecordError> {
        for r in rows {
            self.csv
                .write_record(truth_row(r))
                .map_err(|e| RecordError::io(&self.path, std::io::Error::other(e)))?;
        }
        Ok(())
    }

    /// Flush to disk.
    pub fn finish(&mut self) -> Result<(), RecordError> {
        self.csv.flush().map_err(|e| RecordError::io(&self.path, e))
    }
}

/// Read `truth.csv` text back; `file` names it in errors.
pub fn read_truth_csv(text: &str, file: &str) -> Result<Vec<TruthSample>, RecordError> {
    let mut rd = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(text.as_bytes());
    let header = rd
        .headers()
        .map_err(|e| RecordError::malformed(file, 1, e.to_string()))?
        .iter()
        .collect::<Vec<_>>()
        .join(",");
    if header != TRUTH_HEADER {
        return Err(RecordError::malformed(
            file,
            1,
            format!("expected header `{TRUTH_HEADER}`, got `{header}`"),
        ));
    }
    let mut out = Vec::new();
    for rec in rd.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line() as usize);
            RecordError::malformed(file, line, e.to_string())
        })?;
        let line = rec.position().map_or(0, |p| p.line() as usize);
        if rec.len() != 8 {
            return Err(RecordError::malformed(
                file,
                line,
                format!("expected 8 fields, got {}", rec.len()),
            ));
        }
        let num = |j: usize| -> Result<f64, RecordError> {
            let f = &rec[j];
            let v: f64 = f.trim().parse().map_err(|_| {
                RecordError::malformed(
                    file,
                    line,
                    format!(
                        "field `{}` = `{f}` is not a number",
                        TRUTH_HEADER.split(',').nth(j).unwrap_or("?")
                    ),
                )
            })?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(RecordError::malformed(
                    file,
                    line,
                    format!("field {} is not finite", j + 1),
                ))
            }
        };
        out.push(TruthSample {
            t: num(0)?,
            target: rec[1].to_string(),
            position_m: Vec3::new(num(2)?, num(3)?, num(4)?),
            velocity_mps: Vec3::new(num(5)?, num(6)?, num(7)?),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_name_with_a_comma_round_trips() {
        // issue 10: a target named `A,B` wrote an unquoted comma.
        let rows = vec![TruthSample {
            t: 0.315,
            target: "A,B".into(),
            position_m: Vec3::new(27.0, -40.0, 55.0),
            velocity_mps: Vec3::new(0.0, 2.0, 0.0),
        }];
        let mut buf = Vec::new();
        write_truth_csv(&mut buf, &rows).unwrap();
        let text = String::from_utf8(buf).unwrap();
        assert!(text.contains("\"A,B\""), "{text}");
        let back = read_truth_csv(&text, "truth.csv").unwrap();
        assert_eq!(back, rows);
        let e = read_truth_csv("t,target\n1,A\n", "truth.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("truth.csv: line 1: expected header"), "{e}");
        let e = read_truth_csv(&format!("{TRUTH_HEADER}\n1,A,x,0,0,0,0,0\n"), "truth.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2") && e.contains("`x`"), "{e}");
    }
}

//! The layout of a run directory: every file a run, replay or campaign
//! writes, by role. No other crate spells a file name; they ask for a
//! [`RunFile`] and the [`crate::RunDir`] reader or [`crate::RunDirWriter`]
//! turns it into a path.

/// One file of a run (or replay, or campaign) directory (DESIGN.md section 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RunFile {
    /// `manifest.json`: every value in force, the scenario source, the stages' settings.
    Manifest,
    /// `summary.json`: every metric and the links' counters.
    Summary,
    /// `truth.csv`: ground truth per CPI.
    Truth,
    /// `detections.jsonl`: one detection report per CPI.
    Detections,
    /// `tracks.csv`: published track records, one row each.
    TracksCsv,
    /// `tracks.jsonl`: the same records with covariances.
    TracksJsonl,
    /// `metrics_per_cpi.csv`: GOSPA, coverage and track counts per CPI.
    MetricsPerCpi,
    /// `detection_summary.json`: detector-side availability per target.
    DetectionSummary,
    /// `timing.json`: the run's speed (the same figures as the summary's speed block).
    Timing,
    /// `e2.pcap`: every E2AP PDU of the run's E2 link.
    E2Pcap,
    /// `sapient.capture`: the exact SAPIENT wire bytes the fusion node received.
    SapientCapture,
    /// `sapient.jsonl`: their decoding.
    SapientJsonl,
    /// `visible.jsonl`: a wall-timeline replay's records visible at the polls.
    Visible,
    /// `campaign.json`: a campaign's spec.
    Campaign,
    /// `report.md`: the paper's tables beside ours.
    Report,
    /// `characterization.json`: a detector characterization (Pd curve, realized Pfa).
    Characterization,
}

impl RunFile {
    /// Every file, in the order docs/outputs.md lists them.
    pub const ALL: [RunFile; 16] = [
        RunFile::Manifest,
        RunFile::Summary,
        RunFile::Truth,
        RunFile::Detections,
        RunFile::TracksCsv,
        RunFile::TracksJsonl,
        RunFile::MetricsPerCpi,
        RunFile::DetectionSummary,
        RunFile::Timing,
        RunFile::E2Pcap,
        RunFile::SapientCapture,
        RunFile::SapientJsonl,
        RunFile::Visible,
        RunFile::Campaign,
        RunFile::Report,
        RunFile::Characterization,
    ];

    /// The file's name inside the directory.
    pub fn name(self) -> &'static str {
        match self {
            RunFile::Manifest => "manifest.json",
            RunFile::Summary => "summary.json",
            RunFile::Truth => "truth.csv",
            RunFile::Detections => "detections.jsonl",
            RunFile::TracksCsv => "tracks.csv",
            RunFile::TracksJsonl => "tracks.jsonl",
            RunFile::MetricsPerCpi => "metrics_per_cpi.csv",
            RunFile::DetectionSummary => "detection_summary.json",
            RunFile::Timing => "timing.json",
            RunFile::E2Pcap => "e2.pcap",
            RunFile::SapientCapture => "sapient.capture",
            RunFile::SapientJsonl => "sapient.jsonl",
            RunFile::Visible => "visible.jsonl",
            RunFile::Campaign => "campaign.json",
            RunFile::Report => "report.md",
            RunFile::Characterization => "characterization.json",
        }
    }

    /// The files whose presence marks a directory as written by isac (so
    /// `--force` may replace it).
    pub const MARKS_A_RUN: [RunFile; 3] = [RunFile::Manifest, RunFile::Summary, RunFile::Campaign];
}

impl std::fmt::Display for RunFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_file_has_its_own_name() {
        let mut names: Vec<&str> = RunFile::ALL.iter().map(|f| f.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), RunFile::ALL.len());
        assert_eq!(RunFile::Detections.to_string(), "detections.jsonl");
    }
}

#[cfg(test)]
mod no_names_elsewhere {
    use super::RunFile;
    use std::path::Path;

    /// Every `.rs` file under `dir`.
    fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                rust_files(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }

    #[test]
    fn no_other_crate_spells_a_run_file_name() {
        // Plot, replay and calibrate each used to read a run their own way,
        // with the names written out in 10 files of 3 crates.
        let crates = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let mut files = Vec::new();
        for e in std::fs::read_dir(&crates).unwrap().flatten() {
            let src = e.path().join("src");
            if e.file_name() != "isac-record" && src.is_dir() {
                rust_files(&src, &mut files);
            }
        }
        assert!(files.len() > 50, "found only {} source files", files.len());
        let mut hits = Vec::new();
        for f in &files {
            let text = std::fs::read_to_string(f).unwrap();
            // Unit tests may build directories by hand.
            let code = text.split("#[cfg(test)]").next().unwrap_or("");
            for (i, line) in code.lines().enumerate() {
                if line.trim_start().starts_with("//") {
                    continue;
                }
                for rf in RunFile::ALL {
                    if line.contains(&format!("\"{}\"", rf.name())) {
                        hits.push(format!("{}:{}: {}", f.display(), i + 1, line.trim()));
                    }
                }
            }
        }
        assert!(
            hits.is_empty(),
            "run-file names outside isac-record:\n{}",
            hits.join("\n")
        );
    }
}

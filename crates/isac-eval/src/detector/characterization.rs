//! The detector's Pd(S/N) curve and the characterization file it comes from
//! (`isac characterize` writes it; the SAPIENT exporter and the plots read
//! it). [`pd_curve`] is the one place a run's curve is chosen.

use isac_types::{PdCurve, PdCurvePoint};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A characterization file that cannot be read or written, naming the file.
#[derive(Debug, Error)]
pub enum CharacterizationError {
    /// The file or its directory could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file at fault.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// The file is not a characterization.
    #[error("parsing {}: {source}", path.display())]
    Parse {
        /// The file at fault.
        path: PathBuf,
        /// Where and why it does not parse.
        source: serde_json::Error,
    },
}

type Result<T> = std::result::Result<T, CharacterizationError>;

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> CharacterizationError + '_ {
    move |source| CharacterizationError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// One point of the Pd curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PdPoint {
    /// Target RCS, dBsm.
    pub rcs_dbsm: f64,
    /// Median cell SNR of the matched detections, dB (`None` if never detected).
    pub snr_db_median: Option<f64>,
    /// Fraction of observable CPIs with a detection in the gate.
    pub pd: f64,
    /// Observable CPIs (live, outside the notch), over all seeds.
    pub observable_cpis: u64,
    /// Of those, CPIs with a detection in the gate.
    pub detected_cpis: u64,
}

/// The characterization (the JSON the SAPIENT exporter reads).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Characterization {
    /// Nominal per-cell false-alarm probability (`detector.pfa`).
    pub pfa_nominal: f64,
    /// False crossers / cells tested on the target-absent scene.
    pub pfa_realized: f64,
    /// False crossers counted.
    pub false_crossers: u64,
    /// Cells tested.
    pub cells_tested: u64,
    /// Target-absent CPIs processed (all seeds).
    pub absent_cpis: u64,
    /// Reported (post-NMS) false detections per target-absent CPI.
    pub false_detections_per_cpi: f64,
    /// Calibration offset in force, dB.
    pub cfar_offset_db: f64,
    /// OS-CFAR multiplier in force (closed form times the offset).
    pub cfar_multiplier: f64,
    /// Pd against RCS and cell SNR, ascending RCS.
    pub pd_curve: Vec<PdPoint>,
    /// Pd at the single-target scene's own RCS.
    pub operating_point: PdPoint,
    /// Pd gate in excess range, m (default 10 m: wide enough for the diffuse
    /// sphere's under-read of the paper profile, up to 2 r = 6 m for a 3 m sphere).
    pub gate_excess_range_m: f64,
    /// Pd gate in range rate, m/s.
    pub gate_range_rate_mps: f64,
    /// Seeds used.
    pub seeds: Vec<u64>,
    /// Scenario names (absent, target).
    pub scenarios: [String; 2],
}

/// The curve a run uses: the characterization at `path` when one is given,
/// else the shipped paper-profile curve.
pub fn pd_curve(path: Option<&Path>) -> Result<PdCurve> {
    match path {
        Some(p) => Ok(pd_curve_of(&read_characterization(p)?)),
        None => Ok(default_pd_curve()),
    }
}

/// The paper profile's Pd(S/N) curve as `isac characterize` measured it
/// (`data/characterization-paper.json`, written by `isac characterize --seeds 1,2,3,4,5,6,7,8,9,10`
/// on the paper-profile scenarios).
pub fn default_pd_curve() -> PdCurve {
    let c: Characterization =
        serde_json::from_str(include_str!("../../data/characterization-paper.json"))
            .expect("the shipped characterization parses");
    pd_curve_of(&c)
}

/// The Pd(S/N) curve of a characterization (points with a measured S/N).
pub fn pd_curve_of(c: &Characterization) -> PdCurve {
    PdCurve::new(
        c.pd_curve
            .iter()
            .filter_map(|p| {
                p.snr_db_median
                    .map(|snr_db| PdCurvePoint { snr_db, pd: p.pd })
            })
            .collect(),
    )
}

/// Write the characterization as pretty JSON to `path` (parent directories created).
pub fn write_characterization(path: &Path, c: &Characterization) -> Result<()> {
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        }
    }
    let text = serde_json::to_string_pretty(c).map_err(|source| CharacterizationError::Parse {
        path: path.to_path_buf(),
        source,
    })?;
    std::fs::write(path, text + "\n").map_err(io_err(path))
}

/// Read a characterization written by [`write_characterization`].
pub fn read_characterization(path: &Path) -> Result<Characterization> {
    let text = std::fs::read_to_string(path).map_err(io_err(path))?;
    serde_json::from_str(&text).map_err(|source| CharacterizationError::Parse {
        path: path.to_path_buf(),
        source,
    })
}

//! The chain's stages one at a time: `Channel` (a CPI frame), `Phy` (a
//! frame to its detection report) and `Tracker` (a report to track records),
//! each built from the scenario's settings exactly as the run engine builds them.

use crate::{from_json, to_json};
use isac_channel::ChannelEmulator;
use isac_phy::{PhyStage, RdMap};
use isac_types::{CpiFrame, DetectionReport};
use num_complex::Complex32;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyBytes;

/// The channel emulator of a scenario, every random stream seeded by `seed`.
#[pyclass(module = "isac._isac")]
pub struct Channel {
    emulator: ChannelEmulator,
    cpi_count: u64,
}

#[pymethods]
impl Channel {
    #[new]
    #[pyo3(signature = (scenario, seed = 1))]
    fn new(scenario: &crate::scenario::Scenario, seed: u64) -> PyResult<Self> {
        scenario
            .inner
            .single_pair("Channel")
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let emulator = ChannelEmulator::new(&scenario.inner.channel_settings(), seed)
            .map_err(|e| PyValueError::new_err(format!("channel: {e}")))?;
        Ok(Channel {
            emulator,
            cpi_count: scenario.inner.cpi_count,
        })
    }

    /// CPI `cpi`'s frame (the configured synthesis path, as a run uses):
    /// `(bytes, occasions, ports, tones, t0_s)`, the bytes complex64 values
    /// in `[occasion][port][tone]` order.
    fn cpi<'py>(
        &mut self,
        py: Python<'py>,
        cpi: u64,
    ) -> PyResult<(Bound<'py, PyBytes>, usize, usize, usize, f64)> {
        if cpi >= self.cpi_count {
            return Err(PyValueError::new_err(format!(
                "cpi {cpi}: the scenario has {} CPIs",
                self.cpi_count
            )));
        }
        let mut frame = self.emulator.new_frame(cpi);
        let emulator = &mut self.emulator;
        py.allow_threads(|| emulator.synthesize_configured(cpi, &mut frame))
            .map_err(|e| PyRuntimeError::new_err(format!("channel, cpi {cpi}: {e}")))?;
        let mut bytes = Vec::with_capacity(frame.data.len() * 8);
        for z in &frame.data {
            bytes.extend_from_slice(&z.re.to_le_bytes());
            bytes.extend_from_slice(&z.im.to_le_bytes());
        }
        Ok((
            PyBytes::new(py, &bytes),
            frame.occasions,
            frame.ports,
            frame.tones,
            frame.t0_s,
        ))
    }
}

/// The PHY sensing stage of a scenario.
#[pyclass(module = "isac._isac")]
pub struct Phy {
    phy: PhyStage,
    shape: (usize, usize, usize),
}

#[pymethods]
impl Phy {
    #[new]
    fn new(scenario: &crate::scenario::Scenario) -> PyResult<Self> {
        let phy = PhyStage::new(&scenario.inner.phy_settings())
            .map_err(|e| PyValueError::new_err(format!("phy: {e}")))?;
        // The frame shape the PHY takes is the one the scenario's channel makes.
        let ch = ChannelEmulator::new(&scenario.inner.channel_settings(), 0)
            .map_err(|e| PyValueError::new_err(format!("channel: {e}")))?;
        let f = ch.new_frame(0);
        Ok(Phy {
            phy,
            shape: (f.occasions, f.ports, f.tones),
        })
    }

    /// The frame shape this PHY takes: `(occasions, ports, tones)`.
    #[getter]
    fn shape(&self) -> (usize, usize, usize) {
        self.shape
    }

    /// Detect one CPI: `data` complex64 little-endian bytes of the
    /// `(occasions, ports, tones)` frame of CPI `cpi` (first occasion at
    /// `t0_s`), the report stamped `t_s`. Returns the report as JSON.
    fn process(
        &mut self,
        py: Python<'_>,
        data: &[u8],
        cpi: u64,
        t0_s: f64,
        t_s: f64,
    ) -> PyResult<String> {
        let (occasions, ports, tones) = self.shape;
        let n = occasions * ports * tones;
        if data.len() != n * 8 {
            return Err(PyValueError::new_err(format!(
                "frame: {} bytes, the PHY takes {occasions} x {ports} x {tones} complex64 values ({} bytes)",
                data.len(),
                n * 8
            )));
        }
        let mut frame = CpiFrame::zeros(cpi, t0_s, occasions, ports, tones);
        for (z, b) in frame.data.iter_mut().zip(data.chunks_exact(8)) {
            let re = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
            let im = f32::from_le_bytes([b[4], b[5], b[6], b[7]]);
            *z = Complex32::new(re, im);
        }
        if let Some(i) = frame
            .data
            .iter()
            .position(|z| !(z.re.is_finite() && z.im.is_finite()))
        {
            return Err(PyValueError::new_err(format!(
                "frame: value {i} (occasion {}, port {}, tone {}) is not finite",
                i / (ports * tones),
                (i / tones) % ports,
                i % tones
            )));
        }
        let phy = &mut self.phy;
        let report = py.allow_threads(|| phy.process(&frame, t_s));
        to_json(&report)
    }

    /// The range-Doppler map of the last CPI processed, whose report is
    /// `report_json`, as JSON (isac-phy's `RdMap`).
    fn rd_map(&self, report_json: &str) -> PyResult<String> {
        let report: DetectionReport = from_json(report_json, "report")?;
        to_json(&RdMap::from_phy(&self.phy, &report))
    }
}

/// The multi-target tracker.
#[pyclass(module = "isac._isac")]
pub struct Tracker {
    // A Python object may be shared between threads; the tracker is `Send` only.
    tracker: std::sync::Mutex<isac_tracker::Tracker>,
}

impl Tracker {
    fn locked(&self) -> PyResult<std::sync::MutexGuard<'_, isac_tracker::Tracker>> {
        self.tracker
            .lock()
            .map_err(|_| PyRuntimeError::new_err("tracker: a previous step panicked"))
    }
}

#[pymethods]
impl Tracker {
    /// A tracker from its settings as JSON (isac-tracker's `TrackerConfig`,
    /// e.g. `Scenario.tracker_json()`).
    #[new]
    fn new(config_json: &str) -> PyResult<Self> {
        let cfg: isac_tracker::TrackerConfig = from_json(config_json, "tracker config")?;
        let tracker = isac_tracker::Tracker::new(&cfg)
            .map_err(|e| PyValueError::new_err(format!("tracker: {e}")))?;
        Ok(Tracker {
            tracker: std::sync::Mutex::new(tracker),
        })
    }

    /// Track one report (JSON, a line of detections.jsonl) at its time;
    /// returns the CPI's published track records as a JSON list.
    fn step(&self, report_json: &str) -> PyResult<String> {
        let report: DetectionReport = from_json(report_json, "report")?;
        let records = self
            .locked()?
            .step(report.t, &report)
            .map_err(|e| PyValueError::new_err(format!("tracker, t {} s: {e}", report.t)))?;
        to_json(&records)
    }

    /// The tracker's counters (births, confirmations, deletions, ...), as JSON.
    fn stats_json(&self) -> PyResult<String> {
        to_json(&self.locked()?.stats())
    }
}

//! Staggered periodicity (`waveform.stagger_offset_s`): the second SRS
//! resource's range-Doppler maps, formed by a twin stage of the same plan
//! (sync, deflation, range over the gate, Doppler) from
//! `CpiFrame::second`, and each detection's fold from the phase of the two
//! maps at its peak cell ([`isac_dsp::stagger`]).
//!
//! Detection runs on the first resource alone (its CFAR, NMS and estimates
//! are the one-resource stage's, bit for bit); the second resource only
//! adds `Detection::unfolded`. Summing the two maps' powers before the CFAR
//! would gain about 3 dB of S/N but change the detector's statistics
//! (its characterized Pfa and sigmas), so it is not done.

use crate::error::PhyError;
use crate::settings::PhySettings;
use crate::stage::PhyStage;
use isac_types::{CpiFrame, Detection, DetectionReport, UnfoldedRate};
use num_complex::Complex32;

/// The twin stage and the estimator's constants.
pub(crate) struct Stagger {
    twin: PhyStage,
    /// The twin's (unused) report.
    report: DetectionReport,
    offset_s: f64,
    period_s: f64,
    wavelength_m: f64,
    first: Vec<Complex32>,
    second: Vec<Complex32>,
}

impl Stagger {
    pub(crate) fn new(settings: &PhySettings, offset_s: f64) -> Result<Stagger, PhyError> {
        let mut one = settings.clone();
        one.stagger_offset_s = None;
        let mut twin = PhyStage::new(&one)?;
        twin.second_input = true;
        // The twin forms maps only: no hover detector, no resolver.
        twin.hover = None;
        let report = DetectionReport {
            schema_version: isac_types::DETECTION_SCHEMA_VERSION,
            node_id: String::new(),
            sequence: 0,
            cpi: 0,
            t: 0.0,
            detections: Vec::new(),
            crossers: 0,
            dropped: 0,
            geometry: settings.geometry,
            pair: None,
            operating: twin.operating,
            wall_s: None,
        };
        Ok(Stagger {
            twin,
            report,
            offset_s,
            period_s: settings.srs_period_s,
            wavelength_m: settings.wavelength_m,
            first: vec![Complex32::new(0.0, 0.0); settings.ports()],
            second: vec![Complex32::new(0.0, 0.0); settings.ports()],
        })
    }
}

impl PhyStage {
    /// Form the second resource's maps and unfold every non-hover detection
    /// whose peak cell both maps hold. A frame without a second resource
    /// (`CpiFrame::second` empty) leaves the detections as they are.
    pub(crate) fn unfold(&mut self, frame: &CpiFrame, t_s: f64, detections: &mut [Detection]) {
        let Some(mut st) = self.stagger.take() else {
            return;
        };
        if frame.second.len() == frame.data.len() && !detections.is_empty() {
            st.twin.process_into(frame, t_s, &mut st.report);
            let (m, nd, nr) = (self.map_cols, self.doppler_size, self.range_size as i64);
            for det in detections.iter_mut().filter(|d| !d.hover) {
                let row = det.doppler_bin as usize;
                let col1 = (det.range_bin as i64 - self.map_start).rem_euclid(nr) as usize;
                let col2 = (det.range_bin as i64 - st.twin.map_start).rem_euclid(nr) as usize;
                if row >= nd || col1 >= m || col2 >= m {
                    continue;
                }
                for p in 0..self.ports {
                    st.first[p] = self.dop[(p * m + col1) * nd + row];
                    st.second[p] = st.twin.dop[(p * m + col2) * nd + row];
                }
                let phase = isac_dsp::stagger::pair_phase(&st.first, &st.second);
                let u = isac_dsp::stagger::unfold(
                    det.range_rate_mps,
                    phase,
                    st.wavelength_m,
                    st.period_s,
                    st.offset_s,
                );
                det.unfolded = Some(UnfoldedRate {
                    range_rate_mps: u.range_rate_mps,
                    fold: u.fold,
                    margin: u.margin,
                });
            }
        }
        self.stagger = Some(st);
    }
}

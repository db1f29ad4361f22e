//! `detector.domain = "angle"`: detection in range x Doppler x beam.
//!
//! Each range-Doppler cell's port snapshot is projected on the
//! [`BeamGrid`] of the report's array (a 2-D spatial DFT zero-padded
//! [`OVERSAMPLE`] times in each direction, so any `rows x columns`), and the
//! cell crosses when its best beam's power exceeds `beta X_(k)`, `X_(k)` the
//! OS-CFAR order statistic of the same range-Doppler training cells of the
//! port power sum. In spatially white noise each beam's noise is one port's,
//! and the power sum's order statistic estimates `L` of it, so this is the
//! per-beam OS-CFAR with the beams sharing their training set (the power
//! sum's is the beams' average over an orthonormal set: every beam of the
//! `o = 1` grid has the same training law).
//!
//! Pfa is per range-Doppler cell over all its beams: `P(max_b B_b > beta
//! X_(k))`, solved in closed form with the best of `B_eff` independent
//! exponentials ([`isac_dsp::gamma::beam_cfar_multiplier`]); the `o = 2`
//! grid's beams are correlated, so `B_eff` is [`EFFECTIVE_BEAMS`] times
//! the beam count (the whole grid: a union bound), and the training cells'
//! correlation (zero-padded maps) is corrected by [`ANGLE_OFFSET_DB`] on top
//! of `detector.cfar_offset_db`, both measured (docs/phy.md).
//!
//! Two screens keep the cost down, neither losing a crossing: the OS-CFAR's
//! screen on the power sum (a cell whose power sum lies below the level of
//! its `beta X_(k)` has no beam above it, by Cauchy-Schwarz), then the best
//! beam against the same level; only the rest take the exact count.
//!
//! The peak test: NMS as `detector.nms_mode` on the power-sum map, then per
//! survivor the beams above the threshold that are local maxima of the beam
//! grid. One peak: the stage's usual estimate (interferometric angles,
//! log-parabolic sub-bin). Two or more: the array fit of `detector.resolve =
//! "angle"` decides how many sources the cell holds (model-order test
//! against the cell's noise), one detection per source.

use crate::stage::PhyStage;
use isac_dsp::beams::BeamGrid;
use isac_dsp::cfar::CfarStats;
use num_complex::Complex32;

/// Beam-grid oversampling in each direction.
pub(crate) const OVERSAMPLE: usize = 2;

/// Effective number of independent beams, as a fraction of the grid's, in
/// the closed form of the threshold: the whole grid, a union bound over its
/// correlated beams (docs/phy.md).
pub(crate) const EFFECTIVE_BEAMS: f64 = 1.0;

/// Calibration added to `detector.cfar_offset_db` in the angle domain, dB,
/// measured on the target-absent scene (768 CPIs, seeds 1-3: realized /
/// nominal Pfa 1.23 at an offset of 0.0 dB, 0.91 at 0.1, 0.68 at 0.2).
pub(crate) const ANGLE_OFFSET_DB: f64 = -0.1;

/// The angle domain's plans and buffers.
pub(crate) struct AngleDomain {
    pub(crate) grid: BeamGrid,
    /// Closed-form multiplier of the best beam against `X_(k)`.
    pub(crate) beta: f64,
    pub(crate) snapshot: Vec<Complex32>,
    pub(crate) powers: Vec<f32>,
    pub(crate) peaks: Vec<(usize, f32)>,
    /// Best-beam power of every cell of the gate's columns, column-major
    /// (`cut columns x Doppler rows`), when the grid computes many cells at
    /// a time ([`BeamGrid::is_2x4`]).
    pub(crate) best: Vec<f32>,
}

impl AngleDomain {
    pub(crate) fn new(
        rows: usize,
        columns: usize,
        spacing: f64,
        n_train: usize,
        k: usize,
        pfa: f64,
    ) -> AngleDomain {
        let grid = BeamGrid::new(rows, columns, spacing, OVERSAMPLE);
        let ports = (rows * columns) as u32;
        let b_eff = EFFECTIVE_BEAMS * grid.beams() as f64;
        let beta = isac_dsp::gamma::beam_cfar_multiplier(n_train, k, ports, b_eff, pfa);
        AngleDomain {
            snapshot: vec![Complex32::new(0.0, 0.0); grid.ports()],
            powers: vec![0.0; grid.beams()],
            peaks: Vec::with_capacity(grid.beams()),
            best: Vec::new(),
            grid,
            beta,
        }
    }
}

impl PhyStage {
    /// The angle-domain OS-CFAR over the gate into `self.crossers` (each
    /// crosser carries its best beam's power).
    pub(crate) fn angle_cfar(&mut self) -> CfarStats {
        let a = self.angle.as_mut().expect("angle domain planned");
        let (m, nd) = (self.map_cols, self.doppler_size);
        let dop = &self.dop;
        let cut = self.cfar.cut_cols();
        if a.grid.is_2x4() {
            // Every gate cell's best beam, sixteen Doppler rows at a time
            // (the same bits as one cell at a time), then the CFAR reads them.
            a.best.resize(cut.len() * nd, 0.0);
            for (i, c) in cut.clone().enumerate() {
                let col: [&[Complex32]; 8] =
                    std::array::from_fn(|p| &dop[(p * m + c) * nd..(p * m + c + 1) * nd]);
                isac_dsp::beams::best_powers_2x4(col, &mut a.best[i * nd..(i + 1) * nd]);
            }
            let best = &a.best;
            let c0 = cut.start;
            return self.cfar.detect_by(
                &self.power,
                &self.row_enabled,
                &mut self.crossers,
                |d, c, s| best[(c - c0) * nd + d].min(s),
            );
        }
        self.cfar.detect_by(
            &self.power,
            &self.row_enabled,
            &mut self.crossers,
            |d, c, s| {
                for (p, z) in a.snapshot.iter_mut().enumerate() {
                    *z = dop[(p * m + c) * nd + d];
                }
                a.grid.max_power(&a.snapshot).min(s)
            },
        )
    }

    /// The best beam's power of the (residual) cube's cell `(row, col)`.
    pub(crate) fn best_beam(&mut self, row: usize, col: usize) -> f32 {
        let a = self.angle.as_mut().expect("angle domain planned");
        let (m, nd) = (self.map_cols, self.doppler_size);
        for (p, z) in a.snapshot.iter_mut().enumerate() {
            *z = self.dop[(p * m + col) * nd + row];
        }
        a.grid.max_power(&a.snapshot)
    }

    /// The beams of cell `(row, col)` above `threshold` that are peaks of
    /// the beam grid; how many.
    pub(crate) fn angle_peaks(&mut self, row: usize, col: usize, threshold: f32) -> usize {
        let a = self.angle.as_mut().expect("angle domain planned");
        let (m, nd) = (self.map_cols, self.doppler_size);
        for (p, z) in a.snapshot.iter_mut().enumerate() {
            *z = self.dop[(p * m + col) * nd + row];
        }
        a.grid.powers_into(&a.snapshot, &mut a.powers);
        a.grid.peaks(&a.powers, threshold, &mut a.peaks);
        a.peaks.len()
    }
}

//! The resolver of `detector.resolve = "angle" | "clean"`: the array fitter,
//! range kernel and buffers the resolving rules need, planned once by the
//! stage beside its own plans. Apart from the rules (`resolve.rs`, methods
//! of the stage) so that the stage can own its resolver while the rules
//! depend on the stage, not the other way round.

use crate::config::ResolveMode;
use isac_dsp::arrayfit::ArrayFitter;
use isac_dsp::response::RangeKernel;
use num_complex::Complex32;
use rustfft::Fft;
use std::sync::Arc;

/// The order test's false-split probability per step.
const ORDER_TAIL: f64 = 1e-3;
/// The array model's relative error floor (-25 dB of the snapshot energy).
const ARRAY_MISMATCH: f64 = 3e-3;
/// Range cells each side of a source over which its response is cancelled.
pub(crate) const PATCH_CELLS: f64 = 5.0;

/// What the resolving rules need beyond the stage's own plans.
pub(crate) struct Resolver {
    pub(crate) mode: ResolveMode,
    pub(crate) fitter: ArrayFitter,
    pub(crate) kernel: RangeKernel,
    pub(crate) fft: Arc<dyn Fft<f32>>,
    pub(crate) fft_scratch: Vec<rustfft::num_complex::Complex32>,
    /// Range bins per resolution cell.
    pub(crate) bins_per_cell: f64,
    /// Range migration per occasion per m/s of range rate, bins.
    pub(crate) migration_per_mps: f64,
    /// The threshold's S/N: an added source must carry this much.
    pub(crate) threshold_snr: f64,
    pub(crate) model: Vec<Complex32>,
    pub(crate) column: Vec<Complex32>,
    /// A source's slow-time phase ramp, `occasions` long.
    pub(crate) ramp: Vec<Complex32>,
    pub(crate) residual_power: Vec<f32>,
    pub(crate) subtracted: Vec<f32>,
    pub(crate) done: Vec<bool>,
    /// Crossing peaks of the notch rows (cancelled, never reported).
    pub(crate) notch_peaks: Vec<isac_dsp::cfar::Crosser>,
    pub(crate) snapshot: Vec<Complex32>,
}

impl Resolver {
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        mode: ResolveMode,
        rows: usize,
        columns: usize,
        spacing: f64,
        range_window: isac_dsp::window::Window,
        tones: usize,
        range_size: usize,
        bins_per_cell: f64,
        migration_per_mps: f64,
        max_migration_bins: f64,
        threshold_snr: f64,
        fft: Arc<dyn Fft<f32>>,
        map_len: usize,
        nd: usize,
        occasions: usize,
    ) -> Resolver {
        let half = PATCH_CELLS * bins_per_cell + max_migration_bins + 2.0;
        let cols = 2 * (half.ceil() as usize) + 1;
        let zero = Complex32::new(0.0, 0.0);
        Resolver {
            mode,
            fitter: ArrayFitter::new(rows, columns, spacing, ORDER_TAIL, ARRAY_MISMATCH),
            kernel: RangeKernel::new(range_window, tones, range_size, half + 1.0),
            fft_scratch: vec![zero; fft.get_inplace_scratch_len()],
            fft,
            bins_per_cell,
            migration_per_mps,
            threshold_snr,
            model: vec![zero; cols * nd],
            column: vec![zero; nd],
            ramp: vec![zero; occasions],
            residual_power: vec![0.0; map_len],
            subtracted: vec![0.0; map_len],
            done: Vec::new(),
            notch_peaks: Vec::new(),
            snapshot: vec![zero; rows * columns],
        }
    }
}

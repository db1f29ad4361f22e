//! Building the sensing stage once from its validated settings: every plan,
//! window, multiplier and buffer the per-CPI path needs.

use crate::angle_domain::AngleDomain;
use crate::bins::signed_bin;
use crate::config::{CapacityMode, DetectionDomain, WindowKind};
use crate::error::PhyError;
use crate::resolve_plan::Resolver;
use crate::settings::PhySettings;
use isac_dsp::cfar::{Crosser, OsCfar};
use isac_dsp::deflate::Deflator;
use isac_dsp::gamma::os_cfar_constants;
use isac_dsp::sync::ToneGrid;
use isac_dsp::window::Window;
use isac_dsp::zoom::ZoomIdft;
use isac_types::{ArrayGeometry, BistaticGeometry, DetectorOperatingData, NmsWindow};
use num_complex::Complex32;
use rustfft::Fft;
use serde::Serialize;
use std::sync::Arc;

/// Power-iteration convergence: stop when `1 - |<u_prev, u>|^2` is below this.
///
/// The directions are single precision: two f32 unit vectors of the same
/// direction give an overlap whose `1 - |.|^2` carries rounding noise of
/// about `1e-8`, so a tolerance under that (it was `1e-9`) was met after
/// convergence only by chance, and the step cap often bound (paper-3uav
/// still changed with a cap of 7 of its 8 steps). `1e-7` stops at the first
/// step that agrees with the last to single precision.
pub const POWER_ITERATION_TOLERANCE: f64 = 1e-7;

/// Wall time of each part of the last CPI, milliseconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct PartTimes {
    /// Per-occasion timing / phase synchronisation (0 when off).
    pub sync_ms: f64,
    /// Direct-path (timing reference) estimate.
    pub direct_ms: f64,
    /// Clutter deflation (power iteration).
    pub deflation_ms: f64,
    /// Range transforms of every occasion and port over the gate.
    pub range_ms: f64,
    /// Doppler transforms over the gate.
    pub doppler_ms: f64,
    /// Non-coherent port sum.
    pub power_ms: f64,
    /// OS-CFAR over the gate.
    pub cfar_ms: f64,
    /// Capacity, NMS, interpolation, angles, SNR.
    pub post_ms: f64,
    /// The whole CPI.
    pub total_ms: f64,
}

/// Counters of the last CPI, beside its report.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct CpiStats {
    /// CFAR cells under test (gate columns x Doppler rows outside the notch).
    pub cells_tested: usize,
    /// Cells decided by an exact count (not rejected by the CFAR's screen).
    pub exact_checks: usize,
    /// Raw threshold crossings (before any cap).
    pub crossers: usize,
    /// Crossers lost to the raw-list cap.
    pub dropped_raw: usize,
    /// Detections lost to the report cap.
    pub dropped_report: usize,
    /// Fractional range bin of the direct path (the timing reference).
    pub direct_bin: f64,
    /// Power-iteration steps of the first direction, port 0.
    pub power_iterations: usize,
    /// Part timings.
    pub times: PartTimes,
}

/// The NMS rule of `detector.nms_mode`, with what the `lobe` rule needs.
#[derive(Debug, Clone, Copy)]
pub(crate) enum NmsRule {
    /// `greedy`: over crossings only.
    Greedy,
    /// `local-max`: the paper's "NMS-merged".
    LocalMax,
    /// `lobe`, with the waveform's bins per cell and the margin.
    Lobe(isac_dsp::localmax::LobeRule),
}

/// The PHY sensing stage: `CpiFrame -> DetectionReport`, built once from its settings.
pub struct PhyStage {
    pub(crate) geometry: BistaticGeometry,
    pub(crate) node_id: String,
    pub(crate) operating: DetectorOperatingData,
    pub(crate) sequence: u64,
    pub(crate) occasions: usize,
    pub(crate) ports: usize,
    pub(crate) tones: usize,
    pub(crate) array_rows: usize,
    pub(crate) array_cols: usize,
    pub(crate) spacing_wavelengths: f64,
    pub(crate) range_size: usize,
    pub(crate) doppler_size: usize,
    pub(crate) range_bin_m: f64,
    pub(crate) doppler_bin_mps: f64,
    pub(crate) gate_m: (f64, f64),
    pub(crate) gate_cols: usize,
    pub(crate) half_range: usize,
    pub(crate) map_cols: usize,
    pub(crate) range_window: Vec<f32>,
    pub(crate) doppler_window: Vec<f32>,
    pub(crate) zoom: ZoomIdft,
    pub(crate) premul: Vec<Complex32>,
    pub(crate) range_out: Vec<Complex32>,
    pub(crate) work: Vec<Complex32>,
    pub(crate) scratch: Vec<Complex32>,
    pub(crate) direct_fft: Arc<dyn Fft<f32>>,
    pub(crate) direct_buf: Vec<Complex32>,
    pub(crate) direct_scratch: Vec<Complex32>,
    pub(crate) profile: Vec<f32>,
    pub(crate) mean: Vec<Complex32>,
    /// The column energies of one port's `occasions x tones` matrix.
    pub(crate) port_energy: Vec<f64>,
    /// One deflation per port (each found before the direct path, used after it).
    pub(crate) deflators: Vec<Deflator>,
    pub(crate) doppler_fft: Arc<dyn Fft<f32>>,
    pub(crate) doppler_scratch: Vec<Complex32>,
    pub(crate) dop: Vec<Complex32>,
    pub(crate) power: Vec<f32>,
    /// The power sum being accumulated port by port, `map_cols x doppler_size`.
    pub(crate) power_acc: Vec<f32>,
    pub(crate) row_enabled: Vec<bool>,
    pub(crate) cfar: OsCfar,
    pub(crate) alpha: f64,
    pub(crate) noise_scale: f64,
    pub(crate) crossers: Vec<Crosser>,
    pub(crate) kept: Vec<Crosser>,
    pub(crate) port_vals: Vec<Complex32>,
    pub(crate) sync_buf: Vec<Complex32>,
    /// The per-occasion sync's plan (when `sync`).
    pub(crate) occ_sync: Option<isac_dsp::sync::OccasionSync>,
    pub(crate) raw_cap: Option<usize>,
    pub(crate) report_cap: usize,
    pub(crate) nms_range: u32,
    pub(crate) nms_doppler: u32,
    pub(crate) nms: NmsRule,
    pub(crate) notch_mps: f64,
    pub(crate) map_start: i64,
    /// The last CPI's gate start bin: the range work of each port is done
    /// for it while the port's rows are in cache, and redone only when this
    /// CPI's direct path puts the gate elsewhere (no effect on outputs).
    pub(crate) gate_guess: Option<usize>,
    pub(crate) last: CpiStats,
    /// The array-resolving rules' plans (`detector.resolve` other than
    /// `local-max`, or `detector.domain = "angle"`).
    pub(crate) resolver: Option<Resolver>,
    /// The angle domain's beam grid (`detector.domain = "angle"`).
    pub(crate) angle: Option<AngleDomain>,
    /// The hover detector (`detector.hover`).
    pub(crate) hover: Option<crate::hover::Hover>,
    /// The range-walk compensation (`detector.range_walk`).
    pub(crate) walk: Option<crate::walk::RangeWalk>,
    /// This stage reads the frame's second SRS resource (`CpiFrame::second`)
    /// and stops once its maps are formed: the twin of a staggered stage.
    pub(crate) second_input: bool,
    /// The second resource's twin stage and the fold estimator
    /// (`waveform.stagger_offset_s`).
    pub(crate) stagger: Option<Box<crate::stagger::Stagger>>,
}

fn window_of(kind: WindowKind) -> Window {
    match kind {
        WindowKind::Rect => Window::Rect,
        WindowKind::Hann => Window::Hann,
        WindowKind::Blackman => Window::BlackmanHarris,
    }
}

impl PhyStage {
    /// Plan the stage for `settings`: FFT plans, windows, the OS-CFAR
    /// multiplier for `detector.pfa` (plus `detector.cfar_offset_db`), the
    /// range gate and every buffer. Errors name the scenario key at fault.
    pub fn new(settings: &PhySettings) -> Result<PhyStage, PhyError> {
        settings.validate().map_err(|e| PhyError::Config {
            field: e.key,
            message: e.message,
        })?;
        let d = &settings.detector;
        let occasions = settings.occasions;
        let ports = settings.ports();
        let tones = settings.tones();
        let nr = settings.range_fft_size;
        let nd = settings.doppler_fft_size;
        let cw = settings.cfar_window();
        let n_train = cw.training_cells();
        let k = ((d.cfar_percentile * n_train as f64).round() as usize).clamp(1, n_train);
        let (lo, hi) = settings.range_gate_m;
        let (gate_cols, map_cols) = settings.gate_columns();
        let half_range = cw.half_range();
        // The quadrature's answers, precomputed or remembered (docs/phy.md, "Multiplier").
        let (multiplier, os_mean) = os_cfar_constants(n_train, k, ports as u32, d.pfa);
        let noise_scale = ports as f64 / os_mean;
        let angle = (d.domain == DetectionDomain::Angle).then(|| {
            AngleDomain::new(
                settings.rows,
                settings.columns,
                settings.spacing_wavelengths,
                n_train,
                k,
                d.pfa,
            )
        });
        // The angle domain's multiplier applies to the best beam (per-port
        // units) against the power sum's order statistic.
        let alpha = match &angle {
            Some(a) => {
                a.beta
                    * 10f64.powf((d.cfar_offset_db + crate::angle_domain::ANGLE_OFFSET_DB) / 10.0)
            }
            None => multiplier * 10f64.powf(d.cfar_offset_db / 10.0),
        };
        // The S/N an added source must carry to cross alone: the power sum's
        // threshold over the noise, or the best beam's (a beam holds the
        // source's whole power plus one port's noise).
        let threshold_snr = if angle.is_some() {
            (alpha / noise_scale - 1.0 / ports as f64).max(1e-3)
        } else {
            (alpha / noise_scale - 1.0).max(1.0)
        };
        let zoom = ZoomIdft::new(nr, tones, map_cols);
        // The process's plans: every UE's chain and every sensing thread
        // built for this waveform share them.
        let direct_fft = isac_dsp::plans::inverse(nr);
        let doppler_fft = isac_dsp::plans::forward(nd);
        let (raw_cap, report_cap) = match d.capacity_mode {
            CapacityMode::Declared => (Some(d.declared_raw_list()), d.declared_max_detections()),
            CapacityMode::Adaptive => (None, d.adaptive_max_detections.max(1)),
        };
        let doppler_bin_mps = settings.doppler_bin_mps;
        let row_enabled: Vec<bool> = (0..nd)
            .map(|r| (signed_bin(r, nd) as f64 * doppler_bin_mps).abs() >= d.notch_halfwidth_mps)
            .collect();
        let sync = d.occasion_sync;
        let offsets = &settings.tone_offsets_hz;
        let grid = ToneGrid {
            first_hz: offsets[0],
            spacing_hz: if tones > 1 {
                offsets[1] - offsets[0]
            } else {
                // One tone: the comb spacing, from range bin = c / (spacing N_r).
                isac_types::consts::SPEED_OF_LIGHT_MPS / (settings.range_bin_m * nr as f64)
            },
        };
        let zero = Complex32::new(0.0, 0.0);
        let cut = half_range..half_range + gate_cols;
        let operating = DetectorOperatingData {
            notch_halfwidth_mps: d.notch_halfwidth_mps,
            pfa_nominal: d.pfa,
            range_resolution_m: settings.range_resolution_m,
            range_bin_m: settings.range_bin_m,
            range_rate_resolution_mps: settings.doppler_resolution_mps,
            range_rate_bin_mps: settings.doppler_bin_mps,
            range_gate_m: [lo, hi],
            sigmas: d.measurement_sigmas,
            array: ArrayGeometry {
                rows: settings.rows as u32,
                columns: settings.columns as u32,
                spacing_m: settings.spacing_wavelengths * settings.wavelength_m,
                wavelength_m: settings.wavelength_m,
            },
            nms: Some(NmsWindow {
                range_bins: d.nms_range_bins as u32,
                doppler_bins: d.nms_doppler_bins as u32,
                rule: d.nms_mode,
                lobe_margin_db: match d.nms_mode {
                    crate::config::NmsMode::Lobe => d.nms_lobe_margin_db,
                    _ => 0.0,
                },
            }),
            range_rate_interval_mps: Some(nd as f64 * settings.doppler_bin_mps),
        };
        let hover = d.hover.then(|| {
            crate::hover::Hover::new(
                d.pfa,
                &window_of(d.doppler_window).coefficients(occasions),
                &row_enabled,
                ports,
                &window_of(d.range_window).coefficients(tones),
                nr,
                d.cfar_guard_range,
                d.cfar_train_range,
                map_cols,
            )
        });
        let walk = (!d.range_walk.is_off()).then(|| {
            crate::walk::RangeWalk::new(crate::walk::WalkPlan {
                folds: d.range_walk_folds,
                occasions,
                tones,
                range_size: nr,
                map_cols,
                doppler_size: nd,
                fold_bins_per_occasion: nd as f64 * doppler_bin_mps * settings.srs_period_s
                    / settings.range_bin_m,
                row_bins_per_occasion: doppler_bin_mps * settings.srs_period_s
                    / settings.range_bin_m,
                window: &window_of(d.doppler_window).coefficients(occasions),
                fft: doppler_fft.clone(),
            })
        });
        let mut stage = PhyStage {
            walk,
            geometry: settings.geometry,
            node_id: d.node_id.clone(),
            operating,
            sequence: 0,
            occasions,
            ports,
            tones,
            array_rows: settings.rows,
            array_cols: settings.columns,
            spacing_wavelengths: settings.spacing_wavelengths,
            range_size: nr,
            doppler_size: nd,
            range_bin_m: settings.range_bin_m,
            doppler_bin_mps,
            gate_m: (lo, hi),
            gate_cols,
            half_range,
            map_cols,
            range_window: window_of(d.range_window).coefficients(tones),
            doppler_window: window_of(d.doppler_window).coefficients(occasions),
            premul: vec![zero; tones],
            range_out: vec![zero; occasions * map_cols],
            work: vec![zero; zoom.work_len()],
            scratch: vec![zero; zoom.scratch_len()],
            zoom,
            direct_buf: vec![zero; nr],
            direct_scratch: vec![zero; direct_fft.get_inplace_scratch_len()],
            direct_fft,
            profile: vec![0.0; nr],
            mean: vec![zero; ports * tones],
            port_energy: vec![0.0; tones],
            deflators: (0..ports)
                .map(|_| {
                    let mut df = Deflator::new(
                        occasions,
                        tones,
                        d.clutter_rank,
                        d.power_iterations,
                        POWER_ITERATION_TOLERANCE,
                    );
                    // Keep the slow-time bins inside the notch (docs/phy.md, "Deflation ghost").
                    df.set_slow_time_lowpass(d.deflation_lowpass.then(|| {
                        (d.notch_halfwidth_mps / settings.doppler_resolution_mps).floor() as usize
                    }));
                    df
                })
                .collect(),
            doppler_scratch: vec![zero; doppler_fft.get_inplace_scratch_len()],
            doppler_fft: doppler_fft.clone(),
            dop: vec![zero; ports * map_cols * nd],
            power: vec![0.0; nd * map_cols],
            power_acc: vec![0.0; nd * map_cols],
            row_enabled,
            cfar: OsCfar::new(cw, k, alpha as f32, nd, map_cols, cut),
            alpha,
            noise_scale,
            crossers: Vec::with_capacity(nd * gate_cols),
            kept: Vec::with_capacity(nd * gate_cols),
            port_vals: vec![zero; ports],
            sync_buf: if sync {
                vec![zero; occasions * ports * tones]
            } else {
                Vec::new()
            },
            occ_sync: sync
                .then(|| isac_dsp::sync::OccasionSync::new(occasions, ports, tones, grid)),
            raw_cap,
            report_cap,
            nms_range: d.nms_range_bins as u32,
            nms_doppler: d.nms_doppler_bins as u32,
            nms: match d.nms_mode {
                crate::config::NmsMode::Greedy => NmsRule::Greedy,
                crate::config::NmsMode::LocalMax => NmsRule::LocalMax,
                crate::config::NmsMode::Lobe => NmsRule::Lobe(isac_dsp::localmax::LobeRule {
                    range_bins_per_cell: settings.range_resolution_m / settings.range_bin_m,
                    doppler_bins_per_cell: settings.doppler_resolution_mps
                        / settings.doppler_bin_mps,
                    margin: isac_types::consts::db_to_lin(d.nms_lobe_margin_db),
                    response: isac_types::special::hann_power_response,
                }),
            },
            hover,
            notch_mps: d.notch_halfwidth_mps,
            map_start: 0,
            gate_guess: None,
            last: CpiStats::default(),
            resolver: (!d.resolve.is_local_max() || angle.is_some()).then(|| {
                let t = settings.srs_period_s;
                let v_max = nd as f64 / 2.0 * doppler_bin_mps;
                Resolver::new(
                    d.resolve,
                    settings.rows,
                    settings.columns,
                    settings.spacing_wavelengths,
                    window_of(d.range_window),
                    tones,
                    nr,
                    settings.range_resolution_m / settings.range_bin_m,
                    t / settings.range_bin_m,
                    v_max * t * occasions as f64 / (2.0 * settings.range_bin_m),
                    threshold_snr,
                    doppler_fft.clone(),
                    nd * map_cols,
                    nd,
                    occasions,
                )
            }),
            angle,
            second_input: false,
            stagger: None,
        };
        if let Some(d) = settings.stagger_offset_s {
            stage.stagger = Some(Box::new(crate::stagger::Stagger::new(settings, d)?));
        }
        Ok(stage)
    }

    /// The operating data this stage puts in every report.
    pub fn operating(&self) -> &DetectorOperatingData {
        &self.operating
    }

    /// Counters and timings of the last processed CPI.
    pub fn last_stats(&self) -> &CpiStats {
        &self.last
    }

    /// The OS-CFAR threshold multiplier in force (closed form times the calibration offset).
    pub fn cfar_multiplier(&self) -> f64 {
        self.alpha
    }

    /// OS-CFAR order `k` and training-cell count `N`.
    pub fn cfar_order(&self) -> (usize, usize) {
        (self.cfar.k(), self.cfar.window().training_cells())
    }

    /// Excess-range gate processed, m.
    pub fn range_gate_m(&self) -> (f64, f64) {
        self.gate_m
    }

    /// Number of range bins tested by the CFAR (the gate) and held in the map (gate plus CFAR support).
    pub fn gate_bins(&self) -> (usize, usize) {
        (self.gate_cols, self.map_cols)
    }

    /// True when the range transform uses the chirp-z method (else a full inverse FFT).
    pub fn range_is_chirp_z(&self) -> bool {
        self.zoom.is_chirp()
    }

    /// True when per-occasion synchronisation to the direct path is on.
    pub fn sync_enabled(&self) -> bool {
        self.occ_sync.is_some()
    }

    /// The last CPI's port-summed power map, `doppler_bins x map_cols`
    /// row-major (a row per Doppler bin in FFT order), and the absolute range
    /// bin of its column 0 (relative to the direct path: subtract
    /// [`CpiStats::direct_bin`]).
    pub fn power_map(&self) -> (&[f32], usize, usize, i64) {
        (
            &self.power,
            self.doppler_size,
            self.map_cols,
            self.map_start,
        )
    }

    /// The hover detector's closed-form constants `(multiplier, Gamma shape
    /// K, effective training cells)` and its last CPI's `(cells tested,
    /// crossings)`; `None` when `detector.hover` is off.
    pub fn hover_stats(&self) -> Option<crate::hover::HoverStats> {
        self.hover.as_ref().map(|h| {
            (
                (h.alpha, h.shape, h.effective_train),
                (h.cells_tested, h.crossers),
            )
        })
    }

    /// Fold hypotheses the range-walk compensation tries per cell (0 when
    /// `detector.range_walk` is off).
    pub fn range_walk_hypotheses(&self) -> usize {
        self.walk.as_ref().map_or(0, |w| w.hypotheses())
    }

    /// Raw-list cap (`None` = adaptive: none) and report cap in force.
    pub fn capacity(&self) -> (Option<usize>, usize) {
        (self.raw_cap, self.report_cap)
    }
}

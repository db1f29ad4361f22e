//! `detector.resolve = "angle" | "clean"`: detections resolved with the array.
//!
//! * `angle`: each NMS survivor's 8-port (any `rows x columns`) snapshot is
//!   fitted with 1 to 3 plane waves ([`isac_dsp::arrayfit`]), and each
//!   source is one detection with its own angles, S/N and sub-bin range and
//!   range rate (log-parabolic on that source's least-squares amplitude in
//!   the neighbouring cells, the other sources held fixed).
//! * `clean`: no NMS. The strongest CFAR crossing that is a peak of the
//!   residual power (no neighbour larger, untested cells included) and
//!   whose residual power still exceeds its threshold (and [`MODEL_ERROR`]
//!   times the power already subtracted there) is fitted as in `angle`; each source's full response,
//!   range and Doppler kernels with sidelobes and range migration
//!   ([`isac_dsp::response`]) times its steering vector, is subtracted from
//!   the cube over [`PATCH_CELLS`] cells each side in range and every Doppler
//!   bin; then the crossings are looked at again. An echo 1-2 cells from a
//!   stronger one is reported; the stronger one's sidelobes are cancelled.
//!
//! Cost: only CFAR crossings are touched. A fit is a few tens of thousands
//! of complex multiply-adds; a cancellation `(2 P + 1)` columns of
//! `occasions` kernel values, one Doppler FFT each and `ports` subtractions
//! of `N_d` bins (about 0.1 ms per source on the paper's waveform).

use crate::bins::signed_bin;
use crate::resolve_plan::PATCH_CELLS;
use crate::stage::PhyStage;
use isac_dsp::arrayfit::OrderTest;
use isac_dsp::cfar::Crosser;
use isac_dsp::interp::log_parabolic_offset;
use isac_dsp::localmax::{is_local_maximum, PowerMap};
use isac_types::{CellResolution, Detection};
use num_complex::Complex32;

/// A cancelled cell must exceed this fraction of the power subtracted there
/// (-20 dB: the point model's own error on a strong echo).
pub(crate) const MODEL_ERROR: f32 = 0.01;

/// One source of a cell: direction cosines, amplitude, sub-bin position.
struct Placed {
    u: f64,
    v: f64,
    power: f64,
    amplitude: num_complex::Complex64,
    dr: f64,
    dd: f64,
}

/// Whether `(row, col)` is the largest cell of its 3 x 3 neighbourhood of
/// the `rows x cols` map (the local-maximum rule's, one bin each way).
fn is_peak_of(map: &[f32], rows: usize, cols: usize, row: usize, col: usize) -> bool {
    let c = Crosser {
        row: row as u32,
        col: col as u32,
        power: map[row * cols + col],
    };
    let map = PowerMap {
        power: map,
        rows: rows as u32,
        cols: cols as u32,
    };
    is_local_maximum(&c, &map, 1, 1)
}

impl PhyStage {
    fn snapshot_at(&self, out: &mut [Complex32], row: usize, col: usize) {
        let (m, nd) = (self.map_cols, self.doppler_size);
        for (p, z) in out.iter_mut().enumerate() {
            *z = self.dop[(p * m + col) * nd + row];
        }
    }

    /// Fit the cell `(row, col)` of the (residual) cube: the sources with
    /// their sub-bin offsets, and the fit's residual over the noise, dB.
    fn fit_cell(&mut self, row: usize, col: usize, noise: f64) -> (Vec<Placed>, f64) {
        let (m, nd) = (self.map_cols, self.doppler_size);
        let ports = self.ports as f64;
        let mut r = self.resolver.take().expect("resolver planned");
        let mut x = std::mem::take(&mut r.snapshot);
        self.snapshot_at(&mut x, row, col);
        let test = OrderTest {
            noise_per_port: noise / ports,
            min_source_power: r.threshold_snr * noise,
        };
        let fit = r.fitter.fit(&x, test, isac_dsp::arrayfit::MAX_SOURCES);
        let dirs: Vec<(f64, f64)> = fit.sources.iter().map(|s| (s.u, s.v)).collect();
        // Each source's power in the neighbouring cells, the others held fixed.
        let mut at = |rw: usize, cl: usize| -> Vec<f64> {
            self.snapshot_at(&mut x, rw, cl);
            r.fitter
                .amplitudes(&dirs, &x)
                .iter()
                .map(|a| a.norm_sqr())
                .collect()
        };
        let left = (col > 0).then(|| at(row, col - 1));
        let right = (col + 1 < m).then(|| at(row, col + 1));
        let up = at((row + 1) % nd, col);
        let down = at((row + nd - 1) % nd, col);
        let placed = fit
            .sources
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let p0 = s.amplitude.norm_sqr();
                let dr = match (&left, &right) {
                    (Some(l), Some(rt)) => {
                        log_parabolic_offset(l[i] as f32, p0 as f32, rt[i] as f32)
                    }
                    _ => 0.0,
                };
                let dd = log_parabolic_offset(down[i] as f32, p0 as f32, up[i] as f32);
                Placed {
                    u: s.u,
                    v: s.v,
                    power: ports * p0,
                    amplitude: s.amplitude,
                    dr,
                    dd,
                }
            })
            .collect();
        r.snapshot = x;
        self.resolver = Some(r);
        let residual_db = 10.0 * (fit.residual / noise).max(1e-6).log10();
        (placed, residual_db)
    }

    /// The detection of one fitted source of cell `(row, col)`, or `None`
    /// inside the notch.
    fn source_detection(
        &self,
        s: &Placed,
        row: usize,
        col: usize,
        direct_bin: f64,
        noise: f64,
        resolution: CellResolution,
    ) -> Option<Detection> {
        let nd = self.doppler_size;
        let range_rate_mps = -(signed_bin(row, nd) as f64 + s.dd) * self.doppler_bin_mps;
        if range_rate_mps.abs() < self.notch_mps {
            return None;
        }
        let abs_bin = self.map_start + col as i64;
        let snr = if noise > 0.0 {
            s.power / noise
        } else {
            f64::INFINITY
        };
        Some(Detection {
            excess_range_m: (abs_bin as f64 + s.dr - direct_bin) * self.range_bin_m,
            range_rate_mps,
            azimuth_deg: s.u.clamp(-1.0, 1.0).asin().to_degrees(),
            elevation_deg: s.v.clamp(-1.0, 1.0).asin().to_degrees(),
            snr_db: 10.0 * snr.max(1e-3).log10(),
            power_db: 10.0 * s.power.max(1e-30).log10(),
            range_bin: abs_bin.rem_euclid(self.range_size as i64) as u32,
            doppler_bin: row as u32,
            resolution: Some(resolution),
            hover: false,
            unfolded: None,
        })
    }

    fn cell_noise(&mut self, row: usize, col: usize) -> f64 {
        self.cfar.order_statistic(&self.power, row, col) as f64 * self.noise_scale
    }

    /// `angle`: fit every NMS survivor in `self.kept`.
    pub(crate) fn resolve_kept(&mut self, direct_bin: f64, out: &mut Vec<Detection>) {
        for i in 0..self.kept.len() {
            let cell = self.kept[i];
            self.resolve_cell(cell.row as usize, cell.col as usize, direct_bin, out);
        }
    }

    /// Fit cell `(row, col)` and report one detection per source.
    pub(crate) fn resolve_cell(
        &mut self,
        row: usize,
        col: usize,
        direct_bin: f64,
        out: &mut Vec<Detection>,
    ) {
        let noise = self.cell_noise(row, col);
        let (placed, residual_db) = self.fit_cell(row, col, noise);
        let res = CellResolution {
            sources: placed.len() as u32,
            residual_db,
        };
        for s in &placed {
            if let Some(d) = self.source_detection(s, row, col, direct_bin, noise, res) {
                out.push(d);
            }
        }
    }

    /// `clean`: successive cancellation over the CFAR crossings (module doc),
    /// at most `max_detections` detections.
    pub(crate) fn resolve_clean(
        &mut self,
        direct_bin: f64,
        max_detections: usize,
        out: &mut Vec<Detection>,
    ) {
        let mut r = self.resolver.take().expect("resolver planned");
        r.residual_power.copy_from_slice(&self.power);
        r.subtracted.fill(0.0);
        self.resolver = Some(r);
        self.find_notch_peaks();
        let r = self.resolver.as_mut().expect("resolver planned");
        r.done.clear();
        r.done
            .resize(self.crossers.len() + r.notch_peaks.len(), false);
        let m = self.map_cols;
        while out.len() < max_detections {
            let r = self.resolver.as_ref().expect("resolver planned");
            // The strongest remaining crossing above its model-error floor.
            let mut best: Option<(usize, f32)> = None;
            let cands = self.crossers.iter().chain(&r.notch_peaks);
            for (i, c) in cands.enumerate() {
                if r.done[i] {
                    continue;
                }
                let k = c.row as usize * m + c.col as usize;
                let p = r.residual_power[k];
                if p <= MODEL_ERROR * r.subtracted[k] {
                    continue;
                }
                if best.is_none_or(|(_, bp)| p > bp) {
                    best = Some((i, p));
                }
            }
            let Some((i, p)) = best else { break };
            let r = self.resolver.as_mut().expect("planned");
            r.done[i] = true;
            let in_notch = i >= self.crossers.len();
            let c = match i.checked_sub(self.crossers.len()) {
                Some(j) => r.notch_peaks[j],
                None => self.crossers[i],
            };
            let (row, col) = (c.row as usize, c.col as usize);
            // The skirt of something the detector does not report (a static
            // path's wander in the notch rows, the direct path outside the
            // gate) rises towards it: only a peak of the residual is a source.
            if !self.residual_peak(row, col) {
                continue;
            }
            // Most residual crossings fall far below their threshold once a
            // stronger echo is cancelled: the early-stopping count decides
            // them without selecting the order statistic.
            if !self.cfar.crosses_at(&self.power, row, col, p) {
                continue;
            }
            // Angle domain: the residual's best beam must still cross.
            if self.angle.is_some() {
                let b = self.best_beam(row, col);
                if !self.cfar.crosses_at(&self.power, row, col, b) {
                    continue;
                }
            }
            let os = self.cfar.order_statistic(&self.power, row, col);
            let noise = os as f64 * self.noise_scale;
            let (placed, residual_db) = self.fit_cell(row, col, noise);
            let res = CellResolution {
                sources: placed.len() as u32,
                residual_db,
            };
            for s in &placed {
                self.cancel(s, row, col);
                if !in_notch && out.len() < max_detections {
                    if let Some(d) = self.source_detection(s, row, col, direct_bin, noise, res) {
                        out.push(d);
                    }
                }
            }
        }
    }

    /// The notch rows' crossings that are peaks of the map: echoes the
    /// detector never reports, whose sidelobes in the tested rows `clean`
    /// must still cancel (`Resolver::notch_peaks`).
    fn find_notch_peaks(&mut self) {
        let (m, nd) = (self.map_cols, self.doppler_size);
        let mut r = self.resolver.take().expect("resolver planned");
        r.notch_peaks.clear();
        for row in (0..nd).filter(|&d| !self.row_enabled[d]) {
            for col in self.cfar.cut_cols() {
                let p = self.power[row * m + col];
                let peak = is_peak_of(&self.power, nd, m, row, col);
                if peak && self.cfar.crosses_at(&self.power, row, col, p) {
                    r.notch_peaks.push(Crosser {
                        row: row as u32,
                        col: col as u32,
                        power: p,
                    });
                }
            }
        }
        self.resolver = Some(r);
    }

    /// Whether no cell next to `(row, col)` (one bin in range, clipped to the
    /// map, and in Doppler, cyclic; notch rows and columns outside the gate
    /// included) outranks it in the residual power.
    fn residual_peak(&self, row: usize, col: usize) -> bool {
        let r = self.resolver.as_ref().expect("resolver planned");
        is_peak_of(
            &r.residual_power,
            self.doppler_size,
            self.map_cols,
            row,
            col,
        )
    }

    /// Subtract source `s` of cell `(row, col)` from the cube over its patch
    /// and update the residual and subtracted power maps.
    fn cancel(&mut self, s: &Placed, row: usize, col: usize) {
        let (m, nd, occ) = (self.map_cols, self.doppler_size, self.occasions);
        let mut r = self.resolver.take().expect("resolver planned");
        let d0 = signed_bin(row, nd) as f64 + s.dd;
        let rate = -d0 * self.doppler_bin_mps;
        let beta = rate * r.migration_per_mps;
        let centre = col as f64 + s.dr;
        let half = (PATCH_CELLS * r.bins_per_cell + (beta.abs() * occ as f64 / 2.0)).ceil() as i64;
        let lo = (col as i64 - half).max(0) as usize;
        let hi = ((col as i64 + half) as usize).min(m - 1);
        let mid = (occ as f64 - 1.0) / 2.0;
        // The source's slow-time phase ramp, the same in every column.
        for (n, e) in r.ramp.iter_mut().enumerate() {
            let ph = 2.0 * std::f64::consts::PI * n as f64 * d0 / nd as f64;
            *e = Complex32::new(ph.cos() as f32, ph.sin() as f32);
        }
        // Unit model M(c, d) over the patch, column by column.
        for c in lo..=hi {
            let z = &mut r.column;
            let slow = self.doppler_window.iter().zip(&r.ramp);
            for (n, (zn, (&w, &e))) in z[..occ].iter_mut().zip(slow).enumerate() {
                let u = c as f64 - (centre + beta * (n as f64 - mid));
                *zn = e * (r.kernel.at(u) * w);
            }
            z[occ..].fill(Complex32::new(0.0, 0.0));
            r.fft.process_with_scratch(z, &mut r.fft_scratch);
            let lin = r.kernel.bin_phase((c as f64) - col as f64);
            let rot = Complex32::new(lin.cos() as f32, lin.sin() as f32);
            let dst = &mut r.model[(c - lo) * nd..(c - lo + 1) * nd];
            for (o, &v) in dst.iter_mut().zip(z.iter()) {
                *o = v * rot;
            }
        }
        let peak = r.model[(col - lo) * nd + row];
        if peak.norm_sqr() == 0.0 {
            self.resolver = Some(r);
            return;
        }
        let amp = Complex32::new(s.amplitude.re as f32, s.amplitude.im as f32) / peak;
        let a = r.fitter.steering_vector(s.u, s.v);
        for (p, ap) in a.iter().enumerate() {
            let g = amp * Complex32::new(ap.re as f32, ap.im as f32);
            for c in lo..=hi {
                let src = &r.model[(c - lo) * nd..(c - lo + 1) * nd];
                let dst = &mut self.dop[(p * m + c) * nd..(p * m + c + 1) * nd];
                for (x, &mv) in dst.iter_mut().zip(src) {
                    *x -= g * mv;
                }
            }
        }
        let ports = self.ports as f32;
        let g2 = amp.norm_sqr() * ports;
        for c in lo..=hi {
            for d in 0..nd {
                let mut e = 0.0;
                for p in 0..self.ports {
                    e += self.dop[(p * m + c) * nd + d].norm_sqr();
                }
                let k = d * m + c;
                r.residual_power[k] = e;
                r.subtracted[k] += g2 * r.model[(c - lo) * nd + d].norm_sqr();
            }
        }
        self.resolver = Some(r);
    }
}

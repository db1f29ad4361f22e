//! The per-CPI path: sync -> direct-path reference -> deflation -> range over
//! the gate -> Doppler -> port power sum -> OS-CFAR -> capacity -> NMS ->
//! per-detection estimates. Allocation-free after construction (only the
//! returned report's detection list is new, and [`PhyStage::process_into`]
//! reuses that too).

use crate::bins::signed_bin;
use crate::config::ResolveMode;
use crate::error::PhyError;
use crate::stage::{NmsRule, PartTimes, PhyStage};
use isac_dsp::angle::interferometric_angles;
use isac_dsp::deflate::MatrixView;
use isac_dsp::interp::log_parabolic_offset;
use isac_dsp::{localmax, nms};
use isac_types::{CpiFrame, Detection, DetectionReport};
use num_complex::Complex32;
use std::time::Instant;

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

impl PhyStage {
    /// The frame's estimates this stage reads: its first SRS resource, or
    /// the second for the twin of a staggered stage.
    fn input<'f>(&self, frame: &'f CpiFrame) -> &'f [Complex32] {
        if self.second_input {
            &frame.second
        } else {
            &frame.data
        }
    }

    /// `Ok` when `frame` has the shape this stage was built for.
    pub fn check_frame(&self, frame: &CpiFrame) -> Result<(), PhyError> {
        let want = (self.occasions, self.ports, self.tones);
        let got = (frame.occasions, frame.ports, frame.tones);
        let input = self.input(frame);
        if got != want || input.len() != self.occasions * self.ports * self.tones {
            return Err(PhyError::FrameShape {
                got: format!("{} x {} x {} ({} values)", got.0, got.1, got.2, input.len()),
                want: format!("{} x {} x {}", want.0, want.1, want.2),
            });
        }
        Ok(())
    }

    /// Detect in one CPI; `t_s` stamps the report (sensor time).
    ///
    /// # Panics
    /// If the frame's shape is not the scenario's (see [`PhyStage::check_frame`]).
    pub fn process(&mut self, frame: &CpiFrame, t_s: f64) -> DetectionReport {
        let mut report = DetectionReport {
            schema_version: isac_types::DETECTION_SCHEMA_VERSION,
            node_id: self.node_id.clone(),
            sequence: 0,
            cpi: frame.cpi,
            t: t_s,
            detections: Vec::new(),
            crossers: 0,
            dropped: 0,
            geometry: self.geometry,
            pair: None,
            operating: self.operating,
            wall_s: None,
        };
        self.process_into(frame, t_s, &mut report);
        report
    }

    /// As [`PhyStage::process`], writing into `report` (its detection list is reused).
    ///
    /// # Panics
    /// If the frame's shape is not the scenario's.
    pub fn process_into(&mut self, frame: &CpiFrame, t_s: f64, report: &mut DetectionReport) {
        if let Err(e) = self.check_frame(frame) {
            panic!("PhyStage::process: {e}");
        }
        let t_all = Instant::now();
        let mut times = PartTimes::default();

        // 1. Per-occasion sync to the direct path (impairments on).
        let t = Instant::now();
        let synced = std::mem::take(&mut self.sync_buf);
        let mut synced = synced;
        let input = self.input(frame);
        if let Some(sync) = self.occ_sync.as_mut() {
            sync.run(input, &mut synced);
        }
        times.sync_ms = ms(t);
        let src: &[Complex32] = if self.occ_sync.is_some() {
            &synced
        } else {
            input
        };

        // 2-6. Per port: one pass over its rows for its slow-time mean (the
        // direct path's input) and its column energies, its deflation, then
        // range over the gate, Doppler and its share of the power sum, all
        // while its rows are in cache. The gate hangs on the direct path,
        // which needs every port's mean, so the per-port range work is done
        // for the gate start of the last CPI (the direct path of a fixed
        // link does not move) and done again, for the right start, only when
        // the direct path moved: the outputs depend on this CPI alone.
        let (occ, stride) = (self.occasions, self.ports * self.tones);
        let guess = self.gate_guess;
        if let Some(s) = guess {
            self.zoom.prepare(s, &self.range_window, &mut self.premul);
        }
        let mut t_defl = 0.0;
        let mut t_parts = (0.0, 0.0, 0.0);
        self.power_acc.fill(0.0);
        if let Some(w) = self.walk.as_mut() {
            w.reset();
        }
        self.mean.fill(Complex32::new(0.0, 0.0));
        for p in 0..self.ports {
            let t = Instant::now();
            let energy = &mut self.port_energy;
            energy.fill(0.0);
            let mean = &mut self.mean[p * self.tones..(p + 1) * self.tones];
            for n in 0..occ {
                let o = (n * self.ports + p) * self.tones;
                isac_dsp::deflate::accumulate_mean_energy(mean, energy, &src[o..o + self.tones]);
            }
            let view = MatrixView {
                data: &src[p * self.tones..],
                rows: occ,
                cols: self.tones,
                row_stride: stride,
            };
            self.deflators[p].compute_with_energy(&view, &self.port_energy);
            t_defl += ms(t);
            if let Some(s) = guess {
                self.range_doppler_port(p, src, s, &mut t_parts);
            }
        }
        self.last.power_iterations = self.deflators[0]
            .iterations_used()
            .first()
            .copied()
            .unwrap_or(0);

        // Direct-path timing reference.
        let t = Instant::now();
        let direct_bin = self.direct_path_bin();
        times.direct_ms = ms(t);

        // Gate placement: map column c is absolute bin map_start + c.
        let (lo, _) = self.gate_m;
        let first_cut = (direct_bin + lo / self.range_bin_m).floor() as i64;
        self.map_start = first_cut - self.half_range as i64;
        let start = self.map_start.rem_euclid(self.range_size as i64) as usize;
        if guess != Some(start) {
            // The direct path moved (or first CPI): the range work again.
            self.zoom
                .prepare(start, &self.range_window, &mut self.premul);
            self.power_acc.fill(0.0);
            if let Some(w) = self.walk.as_mut() {
                w.reset();
            }
            for p in 0..self.ports {
                self.range_doppler_port(p, src, start, &mut t_parts);
            }
            self.gate_guess = Some(start);
        }
        if self.second_input {
            // The twin of a staggered stage: its maps (`dop`, `map_start`)
            // are all its primary reads.
            self.sync_buf = synced;
            self.last.direct_bin = direct_bin;
            return;
        }
        let (t_range, t_dop, t_pow) = t_parts;
        let (m, nd) = (self.map_cols, self.doppler_size);
        times.deflation_ms = t_defl;
        times.range_ms = t_range;
        times.doppler_ms = t_dop;

        // 7. Non-coherent sum over ports (accumulated above, column-major)
        // into power[d][c].
        let t = Instant::now();
        if let Some(w) = self.walk.as_ref() {
            w.finish(&mut self.power_acc);
        }
        transpose_power(&self.power_acc, m, nd, &mut self.power);
        times.power_ms = t_pow + ms(t);

        // 8. OS-CFAR over the gate, notch rows untested.
        let t = Instant::now();
        self.crossers.clear();
        let stats = if self.angle.is_some() {
            self.angle_cfar()
        } else {
            self.cfar
                .detect(&self.power, &self.row_enabled, &mut self.crossers)
        };
        times.cfar_ms = ms(t);

        // 9. Capacity, NMS, estimates.
        let t = Instant::now();
        let mut dropped_raw = 0;
        nms::sort_strongest_first(&mut self.crossers);
        if let Some(cap) = self.raw_cap {
            if self.crossers.len() > cap {
                dropped_raw = self.crossers.len() - cap;
                self.crossers.truncate(cap);
            }
        }
        self.kept.clear();
        let map = isac_dsp::localmax::PowerMap {
            power: &self.power,
            rows: nd as u32,
            cols: m as u32,
        };
        let (cells, range, doppler) = (&self.crossers, self.nms_range, self.nms_doppler);
        let mode = self.resolver.as_ref().map(|r| r.mode);
        match &self.nms {
            _ if mode == Some(ResolveMode::Clean) => {}
            NmsRule::Lobe(rule) => {
                localmax::suppress_lobe(cells, &map, range, doppler, rule, &mut self.kept);
            }
            NmsRule::LocalMax => {
                localmax::suppress_local(cells, &map, range, doppler, &mut self.kept);
            }
            NmsRule::Greedy => {
                nms::suppress(cells, range, doppler, nd as u32, &mut self.kept);
            }
        }
        report.detections.clear();
        match mode {
            Some(ResolveMode::Clean) => {
                let most = 3 * self.crossers.len();
                self.resolve_clean(direct_bin, most, &mut report.detections);
            }
            Some(ResolveMode::Angle) => self.resolve_kept(direct_bin, &mut report.detections),
            _ => {
                for i in 0..self.kept.len() {
                    let cell = self.kept[i];
                    let (row, col) = (cell.row as usize, cell.col as usize);
                    if self.angle.is_some() {
                        // Two or more beam peaks above the threshold: the
                        // array fit says how many sources the cell holds.
                        let t =
                            self.cfar.alpha() * self.cfar.order_statistic(&self.power, row, col);
                        if self.angle_peaks(row, col, t) >= 2 {
                            self.resolve_cell(row, col, direct_bin, &mut report.detections);
                            continue;
                        }
                    }
                    if let Some(det) = self.estimate(row, col, direct_bin) {
                        report.detections.push(det);
                    }
                }
            }
        }
        if let Some(h) = self.hover.as_mut() {
            let input = crate::hover::HoverInput {
                power: &self.power,
                dop: &self.dop,
                row_enabled: &self.row_enabled,
                map_cols: m,
                doppler_size: nd,
                ports: self.ports,
                rows: self.array_rows,
                columns: self.array_cols,
                spacing_wavelengths: self.spacing_wavelengths,
                cut: self.half_range..self.half_range + self.gate_cols,
                map_start: self.map_start,
                direct_bin,
                range_bin_m: self.range_bin_m,
                range_resolution_m: self.operating.range_resolution_m,
                range_size: self.range_size,
            };
            h.detect(&input, &mut report.detections);
        }
        if self.stagger.is_some() {
            self.unfold(frame, t_s, &mut report.detections);
        }
        let mut dropped_report = 0;
        if report.detections.len() > self.report_cap {
            dropped_report = report.detections.len() - self.report_cap;
            report.detections.truncate(self.report_cap);
        }
        times.post_ms = ms(t);
        times.total_ms = ms(t_all);

        report.schema_version = isac_types::DETECTION_SCHEMA_VERSION;
        report.node_id.clone_from(&self.node_id);
        report.sequence = self.sequence;
        self.sequence += 1;
        report.operating = self.operating;
        report.cpi = frame.cpi;
        report.t = t_s;
        report.crossers = stats.crossers;
        report.dropped = dropped_raw + dropped_report;
        report.geometry = self.geometry;
        report.wall_s = None;
        self.sync_buf = synced;
        self.last.cells_tested = stats.cells_tested;
        self.last.exact_checks = stats.exact_checks;
        self.last.crossers = stats.crossers;
        self.last.dropped_raw = dropped_raw;
        self.last.dropped_report = dropped_report;
        self.last.direct_bin = direct_bin;
        self.last.times = times;
    }

    /// Port `p`'s range transforms over the gate starting at FFT bin `start`
    /// (with `premul` prepared for it), its Doppler transforms, and its share
    /// of the power sum into `power_acc`; adds the part times to `times`
    /// (range, Doppler, power).
    fn range_doppler_port(
        &mut self,
        p: usize,
        src: &[Complex32],
        start: usize,
        times: &mut (f64, f64, f64),
    ) {
        let (m, nd, occ) = (self.map_cols, self.doppler_size, self.occasions);
        let t = Instant::now();
        let half = self.tones / 2;
        for n in 0..occ {
            let o = (n * self.ports + p) * self.tones;
            // The next port's row n, which the next pass over the frame
            // streams, is fetched in two halves while this row is transformed.
            let next = (p + 1 < self.ports).then(|| &src[o + self.tones..o + 2 * self.tones]);
            if let Some(row) = next {
                isac_dsp::simd::prefetch_l2(&row[..half]);
            }
            // The deflated row times the gate's input factor, straight into
            // the transform's work buffer.
            self.deflators[p].deflate_row_times(
                n,
                &src[o..o + self.tones],
                &self.premul,
                &mut self.work[..self.tones],
            );
            if let Some(row) = next {
                isac_dsp::simd::prefetch_l2(&row[half..]);
            }
            self.zoom.process_premultiplied(
                start,
                &mut self.range_out[n * m..(n + 1) * m],
                &mut self.work,
                &mut self.scratch,
            );
        }
        times.0 += ms(t);

        let t = Instant::now();
        let dop = &mut self.dop[p * m * nd..(p + 1) * m * nd];
        if let Some(w) = self.walk.as_mut() {
            // Focused Doppler per fold hypothesis, and its power sums.
            w.port(&self.range_out, start, dop);
            times.1 += ms(t);
            return;
        }
        for (c, col) in dop.chunks_exact_mut(nd).enumerate() {
            for (n, (z, &w)) in col[..occ].iter_mut().zip(&self.doppler_window).enumerate() {
                *z = self.range_out[n * m + c] * w;
            }
            col[occ..].fill(Complex32::new(0.0, 0.0));
        }
        self.doppler_fft
            .process_with_scratch(dop, &mut self.doppler_scratch);
        times.1 += ms(t);

        // This port's share of the power sum while its map is in cache.
        let t = Instant::now();
        add_norm_sqr(&mut self.power_acc, dop);
        times.2 += ms(t);
    }

    /// Fractional bin of the strongest peak of the slow-time-averaged
    /// (`self.mean`, the sum over occasions per port and tone), windowed,
    /// port-summed range profile (before deflation).
    fn direct_path_bin(&mut self) -> f64 {
        self.profile.fill(0.0);
        let nr = self.range_size;
        for p in 0..self.ports {
            let row = &self.mean[p * self.tones..(p + 1) * self.tones];
            for ((b, &z), &w) in self.direct_buf.iter_mut().zip(row).zip(&self.range_window) {
                *b = z * w;
            }
            self.direct_buf[self.tones..].fill(Complex32::new(0.0, 0.0));
            self.direct_fft
                .process_with_scratch(&mut self.direct_buf, &mut self.direct_scratch);
            for (a, z) in self.profile.iter_mut().zip(&self.direct_buf) {
                *a += z.norm_sqr();
            }
        }
        let (mut best, mut best_v) = (0usize, f32::NEG_INFINITY);
        for (i, &v) in self.profile.iter().enumerate() {
            if v > best_v {
                best = i;
                best_v = v;
            }
        }
        let l = self.profile[(best + nr - 1) % nr];
        let r = self.profile[(best + 1) % nr];
        best as f64 + log_parabolic_offset(l, best_v, r)
    }

    /// The detection of map cell `(row, col)`, or `None` when its
    /// interpolated range rate falls inside the notch.
    fn estimate(&mut self, row: usize, col: usize, direct_bin: f64) -> Option<Detection> {
        let (m, nd) = (self.map_cols, self.doppler_size);
        let p0 = self.power[row * m + col];
        let dr = log_parabolic_offset(
            self.power[row * m + col - 1],
            p0,
            self.power[row * m + col + 1],
        );
        let up = (row + 1) % nd;
        let down = (row + nd - 1) % nd;
        let dd = log_parabolic_offset(self.power[down * m + col], p0, self.power[up * m + col]);
        let range_rate_mps = -(signed_bin(row, nd) as f64 + dd) * self.doppler_bin_mps;
        if range_rate_mps.abs() < self.notch_mps {
            return None;
        }
        let abs_bin = self.map_start + col as i64;
        let excess_range_m = (abs_bin as f64 + dr - direct_bin) * self.range_bin_m;
        for p in 0..self.ports {
            self.port_vals[p] = self.dop[(p * m + col) * nd + row];
        }
        let (az, el) = interferometric_angles(
            &self.port_vals,
            self.array_rows,
            self.array_cols,
            self.spacing_wavelengths,
        );
        let noise = self.cfar.order_statistic(&self.power, row, col) as f64 * self.noise_scale;
        // The cell holds S + N; the CFAR statistic estimates N, so S/N is the
        // excess over 1 (floored at -30 dB when the cell is at the noise level).
        let snr_db = if noise > 0.0 {
            10.0 * (p0 as f64 / noise - 1.0).max(1e-3).log10()
        } else {
            f64::INFINITY
        };
        Some(Detection {
            excess_range_m,
            range_rate_mps,
            // `PhySettings::validate` refuses arrays without both baselines.
            azimuth_deg: az.expect("array has two columns").to_degrees(),
            elevation_deg: el.expect("array has two rows").to_degrees(),
            snr_db,
            power_db: 10.0 * (p0 as f64).log10(),
            range_bin: abs_bin.rem_euclid(self.range_size as i64) as u32,
            doppler_bin: row as u32,
            resolution: None,
            hover: false,
            unfolded: None,
        })
    }
}

isac_dsp::multiversion! {
    /// `acc[i] += |z[i]|^2`: one port's share of the power sum (`acc` and
    /// `z` both `m x nd`, column-major as the Doppler transforms leave them).
    /// Adding the ports in order into a zeroed `acc` does
    /// [`port_power_sum`]'s operations cell by cell, so the bits are its.
    fn add_norm_sqr / add_norm_sqr_baseline(acc: &mut [f32], z: &[Complex32]) {
        for (a, z) in acc.iter_mut().zip(z) {
            *a += z.norm_sqr();
        }
    }
}

/// `power[d * m + c] = acc[c * nd + d]`.
fn transpose_power(acc: &[f32], m: usize, nd: usize, power: &mut [f32]) {
    // Blocks of 8 columns: each pass reads 8 contiguous Doppler columns and
    // writes 8-wide runs of each row.
    const B: usize = 8;
    let mut c0 = 0;
    while c0 < m {
        let cb = B.min(m - c0);
        for d in 0..nd {
            let row = &mut power[d * m + c0..d * m + c0 + cb];
            for (j, v) in row.iter_mut().enumerate() {
                *v = acc[(c0 + j) * nd + d];
            }
        }
        c0 += cb;
    }
}

#[cfg(test)]
isac_dsp::multiversion! {
    /// `power[d][c] = sum_p |dop[p][c][d]|^2` for the `m` map columns, ports
    /// summed in order (`dop` is `ports x m x nd`, `col` is `nd` of working
    /// memory): the reference of the per-port accumulation.
    fn port_power_sum / port_power_sum_baseline(
        dop: &[Complex32],
        m: usize,
        ports: usize,
        col: &mut [f32],
        power: &mut [f32],
    ) {
        let nd = col.len();
        for c in 0..m {
            col.fill(0.0);
            for p in 0..ports {
                let z = &dop[(p * m + c) * nd..(p * m + c + 1) * nd];
                for (a, z) in col.iter_mut().zip(z) {
                    *a += z.norm_sqr();
                }
            }
            for (d, &v) in col.iter().enumerate() {
                power[d * m + c] = v;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn port_power_sum_builds_agree_and_sum_the_ports() {
        let (m, ports, nd) = (5, 3, 16);
        let dop: Vec<Complex32> = (0..ports * m * nd)
            .map(|i| Complex32::new((i as f32 * 0.37).sin(), (i as f32 * 0.11).cos()))
            .collect();
        let mut col = vec![0.0; nd];
        let (mut a, mut b) = (vec![0.0; nd * m], vec![0.0; nd * m]);
        port_power_sum(&dop, m, ports, &mut col, &mut a);
        port_power_sum_baseline(&dop, m, ports, &mut col, &mut b);
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&b));
        // Per-port accumulation, then the transpose: the same bits.
        let (mut acc, mut acc_b) = (vec![0.0; nd * m], vec![0.0; nd * m]);
        for p in 0..ports {
            add_norm_sqr(&mut acc, &dop[p * m * nd..(p + 1) * m * nd]);
            add_norm_sqr_baseline(&mut acc_b, &dop[p * m * nd..(p + 1) * m * nd]);
        }
        assert_eq!(bits(&acc), bits(&acc_b));
        let mut c = vec![0.0; nd * m];
        transpose_power(&acc, m, nd, &mut c);
        assert_eq!(bits(&a), bits(&c));
        let (d, c) = (7, 2);
        let want = (0..ports).fold(0.0f32, |s, p| s + dop[(p * m + c) * nd + d].norm_sqr());
        assert_eq!(a[d * m + c], want);
    }
}

//! OFDM time-domain synthesis: the check that the frequency-domain shortcut is honest.
//!
//! Per occasion: the SRS ([`crate::srs`]) is mapped onto its comb tones of an
//! `N`-point grid (`N` the smallest power of two with at least 1.25x the carrier's
//! subcarriers: 2048 for 106 PRB, sample rate `N * scs` = 61.44 MHz), inverse
//! FFT'd and given a normal cyclic prefix (`144 N / 2048` samples). Every path
//! is applied as a copy of that symbol delayed by its (fractional) delay with a
//! Kaiser-windowed sinc interpolator (half-length 24 taps, beta 8), scaled by its
//! complex gain at the carrier, rotated by its Doppler
//! `exp(j 2 pi f_D (t - t_n))` across the symbol, and weighted by the port's
//! array phase. Samples outside the symbol are zero (an isolated symbol). The
//! receiver drops the CP, FFTs the `N`-sample window whose centre is the occasion
//! time `t_n`, and divides each SRS tone by the transmitted value (LS).
//! Noise and impairments are then added exactly as in the fast path, so a
//! noiseless OFDM frame must match the frequency-domain frame (tested: NMSE
//! under -40 dB).

use crate::emulator::{ChannelEmulator, ImpairmentState};
use crate::error::ChannelError;
use crate::paths::Ray;
use crate::srs::SrsSequence;
use isac_types::consts::SPEED_OF_LIGHT_MPS;
use isac_types::CpiFrame;
use num_complex::Complex64;
use rustfft::FftPlanner;
use std::f64::consts::PI;

/// Interpolator half-length, taps.
pub const INTERP_HALF_TAPS: usize = 24;
const KAISER_BETA: f64 = 8.0;

fn bessel_i0(x: f64) -> f64 {
    // Power series; converges fast for the arguments used here (|x| <= 8).
    let mut sum = 1.0;
    let mut term = 1.0;
    let q = x * x / 4.0;
    for k in 1..60 {
        term *= q / (k as f64 * k as f64);
        sum += term;
        if term < 1e-17 * sum {
            break;
        }
    }
    sum
}

fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-12 {
        1.0
    } else {
        (PI * x).sin() / (PI * x)
    }
}

/// Geometry of the OFDM grid used by [`ChannelEmulator::synthesize_ofdm`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OfdmGrid {
    /// FFT size.
    pub fft_size: usize,
    /// Cyclic prefix, samples.
    pub cp_len: usize,
}

impl OfdmGrid {
    /// Grid for a carrier of `subcarriers` subcarriers.
    pub fn for_subcarriers(subcarriers: usize) -> Self {
        let mut n = subcarriers.next_power_of_two().max(16);
        if (n as f64) < 1.25 * subcarriers as f64 {
            n *= 2;
        }
        OfdmGrid {
            fft_size: n,
            cp_len: (144 * n).div_ceil(2048),
        }
    }
}

impl ChannelEmulator {
    /// Synthesize CPI `cpi` through the OFDM time-domain path (slow; tests and
    /// `--ofdm`). Noise and impairments as in [`ChannelEmulator::synthesize`].
    /// Errors when a path's delay does not fit in the cyclic prefix.
    pub fn synthesize_ofdm(&mut self, cpi: u64, frame: &mut CpiFrame) -> Result<(), ChannelError> {
        if self.settings.waveform.stagger_offset_s.is_some() {
            return Err(ChannelError::config(
                "waveform.stagger_offset_s",
                "the OFDM time-domain path synthesizes one SRS resource; \
                 a staggered second resource needs the frequency-domain synthesis",
            ));
        }
        let sc_total = 12 * self.settings.waveform.carrier_prbs;
        let grid = OfdmGrid::for_subcarriers(sc_total);
        let (n, ncp) = (grid.fft_size, grid.cp_len);
        let scs = self.settings.waveform.scs_hz;
        let fs = n as f64 * scs;
        let srs = SrsSequence::for_waveform(&self.settings.waveform)?;
        let centre = sc_total as f64 / 2.0;
        let bins: Vec<usize> = srs
            .subcarriers
            .iter()
            .map(|&sc| ((sc as f64 - centre) as i64).rem_euclid(n as i64) as usize)
            .collect();
        let mut planner = FftPlanner::<f64>::new();
        let ifft = planner.plan_fft_inverse(n);
        let fft = planner.plan_fft_forward(n);
        let mut x = vec![Complex64::new(0.0, 0.0); n];
        for (b, v) in bins.iter().zip(&srs.values) {
            x[*b] = *v;
        }
        ifft.process(&mut x);
        // Transmitted symbol with CP.
        let sym: Vec<Complex64> = (0..n + ncp).map(|i| x[(i + n - ncp) % n]).collect();

        self.shape_frame(cpi, frame);
        self.begin_cpi(cpi);
        let mut imp = ImpairmentState::new(
            self.seed(),
            cpi,
            self.impairments(),
            self.settings.waveform.srs_period_s,
        );
        let lam = SPEED_OF_LIGHT_MPS / self.carrier_hz;
        let mut rx = vec![vec![Complex64::new(0.0, 0.0); n]; self.ports];
        let mut copy = vec![Complex64::new(0.0, 0.0); n];
        let mut rays: Vec<Ray> = Vec::new();
        let l = INTERP_HALF_TAPS as i64;
        let mut taps = vec![0.0f64; 2 * INTERP_HALF_TAPS];
        let i0b = bessel_i0(KAISER_BETA);
        for occ in 0..self.occasions {
            let t = self.settings.occasion_time_s(cpi, occ);
            rays.clear();
            self.source.rays_at(t, &mut rays);
            rx.iter_mut()
                .for_each(|v| v.iter_mut().for_each(|z| *z = Complex64::new(0.0, 0.0)));
            for r in &rays {
                let mu = r.delay_s() * fs;
                let d = mu.floor() as i64;
                let f = mu - d as f64;
                if d > ncp as i64 - l {
                    return Err(ChannelError::config(
                        "channel",
                        format!(
                            "OFDM mode: a {} path of {:.3} us does not fit in the {:.3} us cyclic prefix",
                            r.kind.as_str(),
                            r.delay_s() * 1e6,
                            (ncp as i64 - l) as f64 / fs * 1e6
                        ),
                    ));
                }
                for (j, tap) in taps.iter_mut().enumerate() {
                    let i = j as f64 - (l - 1) as f64; // i in -L+1 ..= L
                    let xx = i - f;
                    let w = (1.0 - (xx / l as f64).powi(2)).max(0.0);
                    *tap = sinc(xx) * bessel_i0(KAISER_BETA * w.sqrt()) / i0b;
                }
                let gain = r.gain_at_carrier(lam);
                let fd = r.doppler_hz(lam);
                for (m, c) in copy.iter_mut().enumerate() {
                    let out = (ncp + m) as i64;
                    let mut acc = Complex64::new(0.0, 0.0);
                    for (j, tap) in taps.iter().enumerate() {
                        let i = j as i64 - (l - 1);
                        let src = out - d - i;
                        if src >= 0 && (src as usize) < sym.len() {
                            acc += sym[src as usize] * *tap;
                        }
                    }
                    let t_rel = (m as f64 - n as f64 / 2.0) / fs;
                    *c = acc * gain * Complex64::from_polar(1.0, 2.0 * PI * fd * t_rel);
                }
                for (p, buf) in rx.iter_mut().enumerate() {
                    let a = self.array.phase_from_cosines(r.cos_col, r.cos_row, p);
                    for (y, c) in buf.iter_mut().zip(&copy) {
                        *y += a * *c;
                    }
                }
            }
            let t_tones = self.tones;
            for (p, buf) in rx.iter_mut().enumerate() {
                fft.process(buf);
                for k in 0..t_tones {
                    let h = buf[bins[k]] / (srs.values[k] * n as f64);
                    self.acc_re[p * t_tones + k] = h.re as f32;
                    self.acc_im[p * t_tones + k] = h.im as f32;
                }
            }
            self.finish_occasion(occ, &mut imp, frame);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_of_the_paper_carrier() {
        let g = OfdmGrid::for_subcarriers(1272);
        assert_eq!(
            g,
            OfdmGrid {
                fft_size: 2048,
                cp_len: 144
            }
        );
    }

    #[test]
    fn bessel_reference_values() {
        // I0(1) = 1.2660658777520082, I0(8) = 427.56411572180474.
        assert!((bessel_i0(1.0) - 1.266_065_877_752_008_2).abs() < 1e-13);
        assert!((bessel_i0(8.0) / 427.564_115_721_804_74 - 1.0).abs() < 1e-12);
    }
}

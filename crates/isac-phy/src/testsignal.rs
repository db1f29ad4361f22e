//! A small, exact test-signal generator in the channel convention shared with
//! `isac-channel`, for oracle tests and the stand-alone benchmark. It is *not*
//! the channel emulator (no ground bounce, no link budget): every path is a
//! point source with a constant range rate over the CPI,
//!
//! ```text
//! H[n][p][k] = sum_paths g e^{j phi0} exp(-j 2 pi (f_c + f_k) (R + v n T) / c) a_p(az, el)
//!              * e^{j phi_n} exp(-j 2 pi f_k delta_n)  +  w,
//! a_p = exp(+j 2 pi s ((col - (C-1)/2) sin az + (row - (R-1)/2) sin el)),
//! ```
//!
//! with optional per-occasion impairments `(phi_n, delta_n)` and complex AWGN
//! `w` of standard deviation `noise_sigma` per real component.

use crate::settings::PhySettings;
use isac_types::consts::SPEED_OF_LIGHT_MPS;
use isac_types::{CpiFrame, Vec3};
use num_complex::{Complex32, Complex64};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::f64::consts::PI;

/// One point path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TestPath {
    /// Total path length at occasion 0, m (the direct path has the baseline).
    pub total_range_m: f64,
    /// Rate of change of the total path, m/s.
    pub range_rate_mps: f64,
    /// Cone-angle azimuth, rad.
    pub azimuth_rad: f64,
    /// Elevation, rad.
    pub elevation_rad: f64,
    /// Complex amplitude modulus.
    pub amplitude: f64,
    /// Complex amplitude phase, rad.
    pub phase_rad: f64,
}

impl TestPath {
    /// The direct path UE -> gNB of `g` (the baseline, static, phase 0) at
    /// `amplitude`.
    pub fn direct(g: &isac_types::BistaticGeometry, amplitude: f64) -> TestPath {
        TestPath {
            total_range_m: g.baseline_m(),
            range_rate_mps: 0.0,
            azimuth_rad: g.azimuth_rad(g.ue_m),
            elevation_rad: g.elevation_rad(g.ue_m),
            amplitude,
            phase_rad: 0.0,
        }
    }
}

/// A CPI's worth of paths, noise and impairments.
#[derive(Debug, Clone, PartialEq)]
pub struct TestSignal {
    /// The paths.
    pub paths: Vec<TestPath>,
    /// AWGN standard deviation per real component.
    pub noise_sigma: f64,
    /// Noise seed.
    pub seed: u64,
    /// Per-occasion `(common phase rad, timing offset s)`; empty = none.
    pub impairments: Vec<(f64, f64)>,
}

/// A target as the test signal sees it at the CPI reference time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TestTarget {
    /// Position, ENU m.
    pub position_m: Vec3,
    /// Velocity, ENU m/s.
    pub velocity_mps: Vec3,
    /// Radar cross-section, dBsm.
    pub rcs_dbsm: f64,
}

impl TestSignal {
    /// The direct path of the stage's geometry (amplitude 1) and each target
    /// at the reference time of `cpi` (bistatic-radar amplitude relative to
    /// the direct path, `sqrt(sigma L^2 / (4 pi R_G^2 R_U^2))`), with noise
    /// for a per-tone direct-path SNR of `direct_snr_db` (31 dB is the
    /// paper's link).
    pub fn from_targets(
        settings: &PhySettings,
        cpi: u64,
        targets: &[TestTarget],
        direct_snr_db: f64,
        seed: u64,
    ) -> Self {
        let g = settings.geometry;
        let l = g.baseline_m();
        let mut paths = vec![TestPath::direct(&g, 1.0)];
        let t0 = settings.occasion_time_s(cpi, 0);
        let tc = settings.cpi_time_s(cpi);
        for t in targets {
            let (p, v) = (t.position_m, t.velocity_mps);
            let m = g.measure(p, v);
            let rg = (p - g.gnb_m).norm();
            let ru = (p - g.ue_m).norm();
            let sigma = 10f64.powf(t.rcs_dbsm / 10.0);
            paths.push(TestPath {
                total_range_m: m.total_range_m - m.range_rate_mps * (tc - t0),
                range_rate_mps: m.range_rate_mps,
                azimuth_rad: m.azimuth_rad,
                elevation_rad: m.elevation_rad,
                amplitude: (sigma * l * l / (4.0 * PI * rg * rg * ru * ru)).sqrt(),
                phase_rad: 0.3 * paths.len() as f64,
            });
        }
        TestSignal {
            paths,
            noise_sigma: (0.5 / 10f64.powf(direct_snr_db / 10.0)).sqrt(),
            seed,
            impairments: Vec::new(),
        }
    }

    /// Write the CPI into `frame` (reshaped to the scenario's occasions x
    /// ports x tones); with `settings.stagger_offset_s`, the second SRS
    /// resource too (`frame.second`: every occasion the offset later, the
    /// same paths and impairments, its own noise draws).
    pub fn synthesize(&self, settings: &PhySettings, cpi: u64, frame: &mut CpiFrame) {
        let (occ, ports, tones) = (settings.occasions, settings.ports(), settings.tones());
        frame.cpi = cpi;
        frame.t0_s = settings.occasion_time_s(cpi, 0);
        frame.occasions = occ;
        frame.ports = ports;
        frame.tones = tones;
        frame.data.clear();
        frame
            .data
            .resize(occ * ports * tones, Complex32::new(0.0, 0.0));
        let rng = ChaCha8Rng::seed_from_u64(self.seed ^ cpi.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        self.write(settings, 0.0, rng, &mut frame.data);
        frame.second.clear();
        if let Some(d) = settings.stagger_offset_s {
            frame
                .second
                .resize(occ * ports * tones, Complex32::new(0.0, 0.0));
            let rng = ChaCha8Rng::seed_from_u64(
                (self.seed ^ 0x5354_4147_4745_5232) ^ cpi.wrapping_mul(0x9E37_79B9_7F4A_7C15),
            );
            self.write(settings, d, rng, &mut frame.second);
        }
    }

    /// One resource's occasions, each `offset_s` after the CPI's occasion
    /// times, into `out`, noise from `rng`.
    fn write(
        &self,
        settings: &PhySettings,
        offset_s: f64,
        mut rng: ChaCha8Rng,
        out: &mut [Complex32],
    ) {
        let (occ, ports, tones) = (settings.occasions, settings.ports(), settings.tones());
        let (rows, cols) = (settings.rows, settings.columns);
        let s = settings.spacing_wavelengths;
        let f = &settings.tone_offsets_hz;
        let mut acc = vec![Complex64::new(0.0, 0.0); ports * tones];
        let normal = Normal::new(0.0, self.noise_sigma.max(0.0)).expect("finite sigma");
        for n in 0..occ {
            acc.fill(Complex64::new(0.0, 0.0));
            for path in &self.paths {
                // The first resource's expression as it was (bit for bit).
                let mut r =
                    path.total_range_m + path.range_rate_mps * n as f64 * settings.srs_period_s;
                if offset_s != 0.0 {
                    r += path.range_rate_mps * offset_s;
                }
                let tau = r / SPEED_OF_LIGHT_MPS;
                for p in 0..ports {
                    let (r, c) = ((p / cols) as f64, (p % cols) as f64);
                    let ph_arr = 2.0
                        * PI
                        * s
                        * ((c - (cols as f64 - 1.0) / 2.0) * path.azimuth_rad.sin()
                            + (r - (rows as f64 - 1.0) / 2.0) * path.elevation_rad.sin());
                    let a = Complex64::from_polar(path.amplitude, path.phase_rad + ph_arr);
                    for k in 0..tones {
                        let cyc = ((settings.carrier_hz + f[k]) * tau).fract();
                        acc[p * tones + k] += a * Complex64::from_polar(1.0, -2.0 * PI * cyc);
                    }
                }
            }
            let imp = self.impairments.get(n).copied();
            for p in 0..ports {
                for k in 0..tones {
                    let mut z = acc[p * tones + k];
                    if let Some((phi, delta)) = imp {
                        z *= Complex64::from_polar(1.0, phi - 2.0 * PI * f[k] * delta);
                    }
                    let o = (n * ports + p) * tones + k;
                    let noise = if self.noise_sigma > 0.0 {
                        Complex64::new(normal.sample(&mut rng), normal.sample(&mut rng))
                    } else {
                        Complex64::new(0.0, 0.0)
                    };
                    let v = z + noise;
                    out[o] = Complex32::new(v.re as f32, v.im as f32);
                }
            }
        }
    }
}

//! Per-CPI channel synthesis in the frequency domain (the default, fast path).
//!
//! `H[n][p][k] = sum_paths g exp(-j 2 pi (f_c + f_k) tau(t_n)) a_p(u(t_n)) + w`,
//! with `t_n = settings.occasion_time_s(cpi, n)`, every path re-evaluated at
//! each occasion (targets move within a CPI), `a_p` the array phase of
//! [`crate::array`], and `w` the calibrated AWGN of [`crate::noise`].
//!
//! What does not change per CPI is precomputed: the static paths' (LOS,
//! ground, scatterers) whole `ports x tones` contribution, the tone grid and the
//! noise scale. Per occasion and moving path, the tone phasors
//! `exp(-j 2 pi (f_c + f_0 + k df) tau)` come from a 16-wide block recurrence
//! (16 exact phasors, then one multiply per block) instead of a sin/cos per
//! element, and the port phases from a row phase times a column phase. The
//! accumulation runs on split real / imaginary `f32` buffers so it vectorizes.

use crate::array::UpaArray;
use crate::error::ChannelError;
use crate::noise::{
    estimate_noise_variance, impairment_rng, port_stream, second_impairment_rng, second_port_stream,
};
use crate::paths::Ray;
use crate::settings::ChannelSettings;
use crate::source::RaySource;
use isac_types::consts::SPEED_OF_LIGHT_MPS;
use isac_types::CpiFrame;
use num_complex::{Complex32, Complex64};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::Serialize;
use std::f64::consts::PI;

use crate::kernels;

/// Moving paths per occasion from which [`crate::nufft`] replaces the direct
/// sum. On the paper's 8 x 624 shape a directly summed path costs about 3.5 k
/// cycles (624 tone phasors, 8 x 624 multiply-adds) and the grid's fixed part
/// about 55 k (eight 1024-point FFTs and the read-out), so they cross near 16
/// paths; 24 keeps paper-3uav's 9 moving paths on the direct sum with margin
/// (`cargo bench -p isac-channel` times both on swarm-50). It is the default
/// of `channel.gridded_min_paths` (0 grids nothing).
pub const SUGGESTED_GRIDDED_MIN_PATHS: usize = 24;

/// Receiver impairments in force (zero = off).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Impairments {
    /// Per-occasion carrier frequency offset standard deviation, Hz.
    pub cfo_sigma_hz: f64,
    /// Per-occasion timing offset standard deviation, s.
    pub timing_sigma_s: f64,
}

/// The channel settings actually in force, for the run manifest.
#[derive(Debug, Clone, Serialize)]
pub struct ChannelManifest {
    /// `builtin` or `replay:<file>`.
    pub model: String,
    /// Noise / impairment seed.
    pub seed: u64,
    /// AWGN on.
    pub noise: bool,
    /// Noise variance of one tone in the normalised estimate, `N_tone / P_tone`, dB.
    pub noise_variance_db: f64,
    /// OFDM time-domain synthesis selected (`channel.ofdm_time_domain`).
    pub ofdm_time_domain: bool,
    /// Ground relative permittivity.
    pub ground_relative_permittivity: f64,
    /// Ground conductivity, S/m.
    pub ground_conductivity_s_per_m: f64,
    /// Complex relative permittivity at the carrier, real part.
    pub ground_eta_re: f64,
    /// Complex relative permittivity at the carrier, imaginary part.
    pub ground_eta_im: f64,
    /// Polarization of the Fresnel coefficient.
    pub polarization: String,
    /// Path kinds on, JSON spelling.
    pub path_kinds: Vec<String>,
    /// Impairments.
    pub impairments: Impairments,
    /// Occasions x ports x tones.
    pub shape: [usize; 3],
    /// Channel profile and realism effects in force (docs/channel.md).
    pub realism: crate::profile::ResolvedRealism,
}

/// The SRS channel emulator of one scene.
pub struct ChannelEmulator {
    pub(crate) source: RaySource,
    pub(crate) array: UpaArray,
    pub(crate) occasions: usize,
    pub(crate) ports: usize,
    pub(crate) tones: usize,
    pub(crate) carrier_hz: f64,
    /// Baseband offset of tone 0, Hz.
    pub(crate) f0_hz: f64,
    /// Spacing between SRS tones, Hz.
    pub(crate) df_hz: f64,
    period_s: f64,
    /// The second SRS resource's offset (staggered periodicity), s.
    stagger_s: Option<f64>,
    cpi_count: u64,
    seed: u64,
    noise_sigma: f32,
    noise_on: bool,
    impairments: Impairments,
    static_re: Vec<f32>,
    static_im: Vec<f32>,
    pub(crate) acc_re: Vec<f32>,
    pub(crate) acc_im: Vec<f32>,
    tone_re: Vec<f32>,
    tone_im: Vec<f32>,
    steer: Vec<Complex32>,
    rays: Vec<Ray>,
    /// This occasion's moving paths after the realism effects (working memory).
    echoed: Vec<Ray>,
    /// The gridded synthesis of many moving paths ([`crate::nufft`]).
    nufft: crate::nufft::ToneNufft,
    /// Moving paths per occasion from which the gridded synthesis is used.
    nufft_min_rays: usize,
    rngs: Vec<crate::stream::LaneRng>,
    /// The second resource's noise streams (staggered periodicity).
    rngs_second: Vec<crate::stream::LaneRng>,
    /// Noise words of one occasion, port by port (working memory).
    words: Vec<u32>,
    normals: Vec<f32>,
    /// This occasion's impairment ramp over tones (real, imaginary; working memory).
    ramp: (Vec<f32>, Vec<f32>),
    realism: crate::realism::Realism,
    pub(crate) settings: ChannelSettings,
}

impl ChannelEmulator {
    /// Build the emulator of `settings` (`Scenario::channel_settings`);
    /// `seed` keys the noise and impairment streams.
    pub fn new(settings: &ChannelSettings, seed: u64) -> Result<Self, ChannelError> {
        let source = RaySource::new(settings)?;
        Self::with_source(settings, source, seed)
    }

    /// Build with an explicit path source (e.g. one with every path enabled).
    pub fn with_source(
        settings: &ChannelSettings,
        source: RaySource,
        seed: u64,
    ) -> Result<Self, ChannelError> {
        let w = &settings.waveform;
        let imp = &settings.channel.impairments;
        for (f, v) in [
            ("channel.impairments.cfo_sigma_hz", imp.cfo_sigma_hz),
            ("channel.impairments.timing_sigma_s", imp.timing_sigma_s),
        ] {
            if !v.is_finite() || v < 0.0 {
                return Err(ChannelError::config(
                    f,
                    format!("must be finite and not negative, got {v}"),
                ));
            }
        }
        let tones = w.srs_tones;
        let ports = settings.array.ports();
        let builtin = matches!(source, RaySource::Builtin(_));
        let realism = crate::realism::Realism::new(settings, seed, builtin)?;
        let var =
            estimate_noise_variance(
                w.scs_hz,
                settings.array.noise_figure_db,
                settings.tx_power_dbm,
                tones,
            ) * crate::realism::noise_variance_factor(realism.resolved(), w.carrier_prbs, tones);
        let mut emu = ChannelEmulator {
            array: UpaArray::new(&settings.array, settings.geometry.array, w.wavelength_m),
            occasions: w.occasions_per_cpi,
            ports,
            tones,
            carrier_hz: w.carrier_hz,
            f0_hz: w.tone_offset_hz(0),
            df_hz: w.tone_spacing_hz,
            period_s: w.srs_period_s,
            stagger_s: w.stagger_offset_s,
            cpi_count: settings.cpi_count,
            seed,
            noise_sigma: (var / 2.0).sqrt() as f32,
            noise_on: settings.channel.noise,
            impairments: Impairments {
                cfo_sigma_hz: imp.cfo_sigma_hz,
                timing_sigma_s: imp.timing_sigma_s,
            },
            static_re: vec![0.0; ports * tones],
            static_im: vec![0.0; ports * tones],
            acc_re: vec![0.0; ports * tones],
            acc_im: vec![0.0; ports * tones],
            tone_re: vec![0.0; tones],
            tone_im: vec![0.0; tones],
            steer: vec![Complex32::new(0.0, 0.0); ports],
            rays: Vec::new(),
            echoed: Vec::new(),
            nufft: crate::nufft::ToneNufft::new(ports, tones),
            nufft_min_rays: match settings.channel.gridded_min_paths {
                0 => usize::MAX,
                n => n,
            },
            rngs: Vec::with_capacity(ports),
            rngs_second: Vec::new(),
            words: Vec::with_capacity(ports * (2 * tones + 16)),
            normals: vec![0.0; 2 * tones],
            ramp: (vec![1.0; tones], vec![0.0; tones]),
            realism,
            settings: settings.clone(),
            source,
        };
        emu.rebuild_static();
        Ok(emu)
    }

    /// Turn every path kind on (benchmark mode) and refresh the precomputation.
    pub fn enable_all_paths(&mut self) {
        self.source.enable_all();
        self.rebuild_static();
    }

    /// Turn the AWGN on or off (noiseless frames for tests and oracles).
    pub fn set_noise(&mut self, on: bool) {
        self.noise_on = on;
    }

    /// Moving paths per occasion from which they are gridded ([`crate::nufft`])
    /// rather than summed directly: 0 always grids, `usize::MAX` never (tests
    /// and benches compare the two; the default is `channel.gridded_min_paths`).
    pub fn set_gridding_min_paths(&mut self, paths: usize) {
        self.nufft_min_rays = paths;
    }

    /// Per-component noise standard deviation in the frame (`sqrt(N_tone / P_tone / 2)`).
    pub fn noise_sigma(&self) -> f32 {
        self.noise_sigma
    }

    /// The path source in force.
    pub fn source(&self) -> &RaySource {
        &self.source
    }

    /// Number of CPIs of the run.
    pub fn cpi_count(&self) -> u64 {
        self.cpi_count
    }

    pub(crate) fn seed(&self) -> u64 {
        self.seed
    }

    pub(crate) fn impairments(&self) -> Impairments {
        self.impairments
    }

    /// The settings in force (echo this into the run manifest).
    pub fn manifest(&self) -> ChannelManifest {
        let c = &self.settings.channel;
        let eta = crate::ground::Ground::new(
            c.ground_relative_permittivity,
            c.ground_conductivity_s_per_m,
            self.carrier_hz,
            crate::ground::Polarization::Vertical,
        )
        .eta;
        use crate::paths::PathKind as K;
        let kinds = [
            K::Los,
            K::Ground,
            K::Target,
            K::GroundTarget,
            K::TargetGround,
            K::Scatterer,
        ];
        let sw = self.source.switches();
        ChannelManifest {
            model: self.source.describe(),
            seed: self.seed,
            noise: self.noise_on,
            noise_variance_db: 20.0 * (self.noise_sigma as f64 * 2f64.sqrt()).log10(),
            ofdm_time_domain: c.ofdm_time_domain,
            ground_relative_permittivity: c.ground_relative_permittivity,
            ground_conductivity_s_per_m: c.ground_conductivity_s_per_m,
            ground_eta_re: eta.re,
            ground_eta_im: eta.im,
            polarization: c.polarization.clone(),
            path_kinds: kinds
                .iter()
                .filter(|k| sw.allows(**k))
                .map(|k| k.as_str().to_string())
                .collect(),
            impairments: self.impairments,
            shape: [self.occasions, self.ports, self.tones],
            realism: self.realism.resolved().clone(),
        }
    }

    /// A frame of the right shape for `cpi`.
    pub fn new_frame(&self, cpi: u64) -> CpiFrame {
        CpiFrame::zeros(
            cpi,
            self.settings.occasion_time_s(cpi, 0),
            self.occasions,
            self.ports,
            self.tones,
        )
    }

    fn rebuild_static(&mut self) {
        self.acc_re.iter_mut().for_each(|x| *x = 0.0);
        self.acc_im.iter_mut().for_each(|x| *x = 0.0);
        let mut rays = std::mem::take(&mut self.rays);
        rays.clear();
        self.source.static_rays(&mut rays);
        for (slot, r) in rays.iter().enumerate() {
            self.stage_ray(slot, r);
        }
        self.add_staged(rays.len());
        self.rays = rays;
        self.static_re.copy_from_slice(&self.acc_re);
        self.static_im.copy_from_slice(&self.acc_im);
    }

    pub(crate) fn shape_frame(&self, cpi: u64, frame: &mut CpiFrame) {
        frame.cpi = cpi;
        frame.t0_s = self.settings.occasion_time_s(cpi, 0);
        frame.occasions = self.occasions;
        frame.ports = self.ports;
        frame.tones = self.tones;
        frame.data.resize(
            self.occasions * self.ports * self.tones,
            Complex32::new(0.0, 0.0),
        );
        if self.stagger_s.is_some() {
            frame
                .second
                .resize(frame.data.len(), Complex32::new(0.0, 0.0));
        } else {
            frame.second.clear();
        }
    }

    /// Synthesize CPI `cpi` into `frame` (reshaped if needed; allocation-free
    /// once it has the right size). A CPI beyond the run is synthesized
    /// all the same (targets are absent once their trajectories end).
    pub fn synthesize(&mut self, cpi: u64, frame: &mut CpiFrame) {
        self.shape_frame(cpi, frame);
        self.begin_cpi(cpi);
        let mut imp = ImpairmentState::new(self.seed, cpi, self.impairments, self.period_s);
        let mut rays = std::mem::take(&mut self.rays);
        for n in 0..self.occasions {
            let t = self.settings.occasion_time_s(cpi, n);
            self.occasion(n, t, &mut imp, &mut rays, frame);
        }
        self.rays = rays;
        if let Some(d) = self.stagger_s {
            self.synthesize_second(cpi, d, frame);
        }
    }

    /// Occasion `n` at sensor time `t`: static part, moving paths, then
    /// impairments and noise into `frame.data`.
    fn occasion(
        &mut self,
        n: usize,
        t: f64,
        imp: &mut ImpairmentState,
        rays: &mut Vec<Ray>,
        frame: &mut CpiFrame,
    ) {
        self.realism.write_static(
            n,
            (self.f0_hz, self.df_hz),
            (&self.static_re, &self.static_im),
            (&mut self.acc_re, &mut self.acc_im),
        );
        rays.clear();
        self.source.dynamic_rays(t, rays);
        let mut echoed = std::mem::take(&mut self.echoed);
        echoed.clear();
        echoed.extend(rays.iter().filter_map(|r| self.realism.echo(r, t)));
        self.add_moving(&echoed);
        self.echoed = echoed;
        self.finish_occasion(n, imp, frame);
    }

    /// The second SRS resource of CPI `cpi` (staggered periodicity) into
    /// `frame.second`: every occasion `d` after the first resource's, the
    /// CPI's realism draws (echo gains, dropouts, timing walk; drawn once
    /// per CPI by `begin_cpi`), its own noise streams
    /// ([`crate::noise::second_port_stream`]) and impairment stream. The
    /// first resource's frame and streams are untouched.
    fn synthesize_second(&mut self, cpi: u64, d: f64, frame: &mut CpiFrame) {
        std::mem::swap(&mut frame.data, &mut frame.second);
        std::mem::swap(&mut self.rngs, &mut self.rngs_second);
        self.rngs.clear();
        for p in 0..self.ports {
            self.rngs.push(second_port_stream(self.seed, cpi, p));
        }
        let mut imp = ImpairmentState::from_rng(
            second_impairment_rng(self.seed, cpi),
            self.impairments,
            self.period_s,
        );
        let mut rays = std::mem::take(&mut self.rays);
        for n in 0..self.occasions {
            let t = self.settings.occasion_time_s(cpi, n) + d;
            self.occasion(n, t, &mut imp, &mut rays, frame);
        }
        self.rays = rays;
        std::mem::swap(&mut self.rngs, &mut self.rngs_second);
        std::mem::swap(&mut frame.data, &mut frame.second);
    }

    /// Synthesize with the path the settings select (`channel.ofdm_time_domain`):
    /// [`ChannelEmulator::synthesize`] by default, else
    /// [`ChannelEmulator::synthesize_ofdm`].
    pub fn synthesize_configured(
        &mut self,
        cpi: u64,
        frame: &mut CpiFrame,
    ) -> Result<(), ChannelError> {
        if self.settings.channel.ofdm_time_domain {
            self.synthesize_ofdm(cpi, frame)
        } else {
            self.synthesize(cpi, frame);
            Ok(())
        }
    }

    pub(crate) fn begin_cpi(&mut self, cpi: u64) {
        self.realism.begin_cpi(cpi);
        self.rngs.clear();
        for p in 0..self.ports {
            self.rngs.push(port_stream(self.seed, cpi, p));
        }
    }

    /// Add the moving paths `rays` of one occasion to `acc_*`: summed
    /// directly (tone phasors times port gains) below `nufft_min_rays` paths,
    /// gridded ([`crate::nufft`]) from there on, where the direct sum's
    /// `paths x tones x ports` cost overtakes the grid's FFTs.
    fn add_moving(&mut self, rays: &[Ray]) {
        if rays.len() < self.nufft_min_rays {
            for (slot, r) in rays.iter().enumerate() {
                self.stage_ray(slot, r);
            }
            self.add_staged(rays.len());
            return;
        }
        let ports = self.ports;
        if self.steer.len() < ports {
            self.steer.resize(ports, Complex32::new(0.0, 0.0));
        }
        let h = self.nufft.centre() as f64;
        for r in rays {
            let tau = r.length_m / SPEED_OF_LIGHT_MPS;
            let cycles0 = ((self.carrier_hz + self.f0_hz) * tau).fract();
            // Tone k's phase -2 pi (cycles0 + k x); centred on k = h.
            let x = (self.df_hz * tau).fract();
            let shift = Complex64::from_polar(1.0, -2.0 * PI * (cycles0 + (h * x).fract()));
            self.array.steering_into(
                r.cos_col,
                r.cos_row,
                r.amplitude * shift,
                &mut self.steer[..ports],
            );
            self.nufft.spread(x, &self.steer[..ports]);
        }
        let n_acc = ports * self.tones;
        self.nufft
            .finish(&mut self.acc_re[..n_acc], &mut self.acc_im[..n_acc]);
    }

    /// Tone phasors and port gains of path `r` into staging slot `slot`
    /// (slots grow on demand; allocation-free once the scene's path count is seen).
    fn stage_ray(&mut self, slot: usize, r: &Ray) {
        let (t, ports) = (self.tones, self.ports);
        if self.tone_re.len() < (slot + 1) * t {
            self.tone_re.resize((slot + 1) * t, 0.0);
            self.tone_im.resize((slot + 1) * t, 0.0);
            self.steer
                .resize((slot + 1) * ports, Complex32::new(0.0, 0.0));
        }
        let tau = r.length_m / SPEED_OF_LIGHT_MPS;
        // Phase of tone 0 in cycles, reduced before it becomes an angle.
        let cycles0 = ((self.carrier_hz + self.f0_hz) * tau).fract();
        let step = -2.0 * PI * self.df_hz * tau;
        kernels::tone_phasors(
            -2.0 * PI * cycles0,
            step,
            &mut self.tone_re[slot * t..(slot + 1) * t],
            &mut self.tone_im[slot * t..(slot + 1) * t],
        );
        self.array.steering_into(
            r.cos_col,
            r.cos_row,
            r.amplitude,
            &mut self.steer[slot * ports..(slot + 1) * ports],
        );
    }

    /// Add the first `rays` staged paths to `acc_*`, in slot order.
    fn add_staged(&mut self, rays: usize) {
        let (t, ports) = (self.tones, self.ports);
        kernels::accumulate_rays(
            &self.steer[..rays * ports],
            ports,
            &self.tone_re[..rays * t],
            &self.tone_im[..rays * t],
            &mut self.acc_re[..ports * t],
            &mut self.acc_im[..ports * t],
        );
    }

    /// Apply impairments to `acc_*`, add noise, write occasion `n` of `frame`.
    pub(crate) fn finish_occasion(
        &mut self,
        n: usize,
        imp: &mut ImpairmentState,
        frame: &mut CpiFrame,
    ) {
        let t = self.tones;
        if let Some((phase, delay)) = imp.next() {
            // Common phase from the CFO, linear phase over tones from the timing offset.
            let step = -2.0 * PI * self.df_hz * delay;
            let start = phase - 2.0 * PI * self.f0_hz * delay;
            // The ramp once, then one contiguous pass per port.
            let (rr, ri) = &mut self.ramp;
            for (k, (r, i)) in rr.iter_mut().zip(ri.iter_mut()).enumerate() {
                let z = Complex64::from_polar(1.0, start + step * k as f64);
                (*r, *i) = (z.re as f32, z.im as f32);
            }
            let n_acc = self.ports * t;
            kernels::rotate_rows_in_place(
                (&self.ramp.0, &self.ramp.1),
                &mut self.acc_re[..n_acc],
                &mut self.acc_im[..n_acc],
            );
        }
        let sigma = self.noise_sigma;
        // Every port's noise words of the occasion at once (the streams
        // side by side), then each port's normals.
        let per_port = crate::boxmuller::words_for(self.normals.len());
        if self.noise_on {
            self.words.resize(self.ports * per_port, 0);
            crate::stream::fill_words_each(&mut self.rngs[..self.ports], per_port, &mut self.words);
        }
        for p in 0..self.ports {
            let o = (n * self.ports + p) * t;
            let out = &mut frame.data[o..o + t];
            let ar = &self.acc_re[p * t..(p + 1) * t];
            let ai = &self.acc_im[p * t..(p + 1) * t];
            if self.noise_on {
                let words = &self.words[p * per_port..(p + 1) * per_port];
                crate::boxmuller::from_words(words, &mut self.normals);
                kernels::write_noisy(ar, ai, sigma, &self.normals, out);
            } else {
                kernels::write_clean(ar, ai, out);
            }
        }
    }
}

/// Per-CPI impairment draws: a CFO random-walk phase and a timing offset per occasion.
///
/// Model: occasion `n` has a residual CFO `df_n ~ N(0, cfo_sigma^2)` held over
/// the SRS period before it, so the common phase of the estimates is the random
/// walk `phi_n = phi_{n-1} + 2 pi df_n T_SRS` from a uniform `phi_0`; the timing
/// offset `dt_n ~ N(0, timing_sigma^2)` multiplies tone `k` by
/// `exp(-j 2 pi f_k dt_n)`. Intra-symbol ICI of the CFO is neglected.
pub(crate) struct ImpairmentState {
    rng: Option<ChaCha8Rng>,
    cfg: Impairments,
    period_s: f64,
    phase: f64,
}

impl ImpairmentState {
    pub(crate) fn new(seed: u64, cpi: u64, cfg: Impairments, period_s: f64) -> Self {
        Self::from_rng(impairment_rng(seed, cpi), cfg, period_s)
    }

    /// As [`ImpairmentState::new`], drawing from `rng`.
    pub(crate) fn from_rng(rng: ChaCha8Rng, cfg: Impairments, period_s: f64) -> Self {
        let on = cfg.cfo_sigma_hz > 0.0 || cfg.timing_sigma_s > 0.0;
        let mut rng = if on { Some(rng) } else { None };
        let phase = match (&mut rng, cfg.cfo_sigma_hz > 0.0) {
            (Some(r), true) => r.gen_range(0.0..2.0 * PI),
            _ => 0.0,
        };
        ImpairmentState {
            rng,
            cfg,
            period_s,
            phase,
        }
    }

    /// `(common phase, timing offset)` of the next occasion, or `None` when off.
    fn next(&mut self) -> Option<(f64, f64)> {
        let rng = self.rng.as_mut()?;
        let z1: f64 = rng.sample(StandardNormal);
        let z2: f64 = rng.sample(StandardNormal);
        self.phase += 2.0 * PI * self.cfg.cfo_sigma_hz * z1 * self.period_s;
        Some((self.phase, self.cfg.timing_sigma_s * z2))
    }
}

//! `isac bench channel`: time to synthesize one CPI, single thread.

use crate::emulator::ChannelEmulator;
use crate::error::ChannelError;
use crate::paths::Ray;
use crate::settings::ChannelSettings;
use serde::Serialize;
use std::fmt::Write as _;
use std::time::Instant;

/// Result of [`bench`](fn@bench).
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// Scenario name.
    pub scenario: String,
    /// Occasions x ports x tones of one CPI.
    pub occasions: usize,
    /// Receive ports.
    pub ports: usize,
    /// SRS tones.
    pub tones: usize,
    /// Paths at the first occasion of the first CPI (every kind on).
    pub paths_first_occasion: usize,
    /// AWGN included in the timing.
    pub noise: bool,
    /// Timed CPIs.
    pub iterations: usize,
    /// Median wall time per CPI, ms.
    pub cpi_ms_median: f64,
    /// Fastest CPI, ms.
    pub cpi_ms_min: f64,
    /// Slowest CPI, ms.
    pub cpi_ms_max: f64,
    /// CPI duration on the sensor timeline, s.
    pub cpi_duration_s: f64,
    /// `cpi_duration / median time`.
    pub realtime_factor: f64,
    /// Threads used (always 1).
    pub threads: usize,
}

/// Time `iterations` CPIs (cycling over the run's CPIs, after one warm-up)
/// with every path kind on and noise on, single thread.
pub fn bench(settings: &ChannelSettings, iterations: usize) -> Result<BenchReport, ChannelError> {
    let iterations = iterations.max(1);
    let mut emu = ChannelEmulator::new(settings, 1)?;
    emu.enable_all_paths();
    emu.set_noise(true);
    let mut frame = emu.new_frame(0);
    let mut rays: Vec<Ray> = Vec::new();
    emu.source()
        .rays_at(settings.occasion_time_s(0, 0), &mut rays);
    emu.synthesize(0, &mut frame);
    let n = settings.cpi_count.max(1);
    let mut ms = Vec::with_capacity(iterations);
    for i in 0..iterations {
        let cpi = i as u64 % n;
        let t0 = Instant::now();
        emu.synthesize(cpi, &mut frame);
        ms.push(t0.elapsed().as_secs_f64() * 1e3);
        std::hint::black_box(&frame.data);
    }
    ms.sort_by(|a, b| a.total_cmp(b));
    let median = if ms.len() % 2 == 1 {
        ms[ms.len() / 2]
    } else {
        0.5 * (ms[ms.len() / 2 - 1] + ms[ms.len() / 2])
    };
    let cpi_duration_s = settings.waveform.cpi_duration_s;
    Ok(BenchReport {
        scenario: settings.name.clone(),
        occasions: frame.occasions,
        ports: frame.ports,
        tones: frame.tones,
        paths_first_occasion: rays.len(),
        noise: true,
        iterations,
        cpi_ms_median: median,
        cpi_ms_min: ms[0],
        cpi_ms_max: ms[ms.len() - 1],
        cpi_duration_s,
        realtime_factor: cpi_duration_s / (median * 1e-3),
        threads: 1,
    })
}

/// Human-readable summary of a [`BenchReport`].
pub fn render_bench(b: &BenchReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "channel synthesis, {}: {} x {} x {} per CPI, {} paths, noise {}, {} CPIs, 1 thread",
        b.scenario, b.occasions, b.ports, b.tones, b.paths_first_occasion, b.noise, b.iterations
    );
    let _ = writeln!(
        s,
        "  median {:.3} ms (min {:.3}, max {:.3}) per {:.2} s CPI: {:.0}x real time",
        b.cpi_ms_median, b.cpi_ms_min, b.cpi_ms_max, b.cpi_duration_s, b.realtime_factor
    );
    s
}

/// How a [`SynthesisCase`] adds its moving paths.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gridding {
    /// The emulator's own threshold (as the chain runs).
    Configured,
    /// Every occasion summed directly (tone phasors times port gains).
    Direct,
    /// Every occasion gridded (non-uniform FFT), however few its paths.
    Gridded,
}

/// One CPI's synthesis of a scene, set up once: the case `cargo bench -p
/// isac-channel` times with criterion and `isac bench kernels` times
/// in-process, so both time the same call on the same emulator.
pub struct SynthesisCase {
    emu: ChannelEmulator,
    frame: isac_types::CpiFrame,
    cpi: u64,
}

impl SynthesisCase {
    /// The emulator of `settings` (seed 1, as configured) on CPI `cpi`
    /// with its moving paths added as `gridding` says.
    pub fn new(
        settings: &ChannelSettings,
        cpi: u64,
        gridding: Gridding,
    ) -> Result<SynthesisCase, ChannelError> {
        let mut emu = ChannelEmulator::new(settings, 1)?;
        match gridding {
            Gridding::Configured => {}
            Gridding::Direct => emu.set_gridding_min_paths(usize::MAX),
            Gridding::Gridded => emu.set_gridding_min_paths(0),
        }
        let frame = emu.new_frame(cpi);
        Ok(SynthesisCase { emu, frame, cpi })
    }

    /// Synthesize the CPI once.
    pub fn run(&mut self) {
        self.emu.synthesize(self.cpi, &mut self.frame);
        std::hint::black_box(&self.frame.data);
    }
}

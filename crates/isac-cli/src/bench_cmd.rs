//! `isac bench`: per-stage benchmarks, reported as ratios (real-time factor,
//! speed-up over the paper) as well as times.

use anyhow::Result;
use clap::{Args, Subcommand};

/// Arguments of a per-CPI stage benchmark.
#[derive(Debug, Args)]
pub struct StageArgs {
    /// Scenario file or embedded scenario name.
    #[arg(default_value = "paper-3uav")]
    scenario: String,
    /// Timed CPIs.
    #[arg(long, default_value_t = 100)]
    iterations: usize,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Arguments of `isac bench kernels`.
#[derive(Debug, Args)]
pub struct KernelArgs {
    /// Scene of the FFT floor and of the paper channel case (file or embedded name).
    #[arg(long, default_value = "paper-3uav")]
    paper: String,
    /// Scene of the swarm channel cases (file or embedded name).
    #[arg(long, default_value = "swarm-50")]
    swarm: String,
    /// Timed CPIs of the FFT floor (`isac bench phy --iterations`).
    #[arg(long, default_value_t = 50)]
    iterations: usize,
    /// Wall time spent timing each kernel, ms (at least 5 calls each).
    #[arg(long, default_value_t = 300.0)]
    budget_ms: f64,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Subcommand)]
pub enum BenchStage {
    /// Channel synthesis of one CPI (64 x 8 x 624, every path on), single thread.
    Channel(StageArgs),
    /// The PHY sensing chain on one CPI, with the bare FFT work timed alongside.
    Phy(StageArgs),
    /// Every hot kernel the criterion benches time (channel synthesis, the
    /// PHY's zoom, CFAR and deflation, tracker steps), timed in-process as
    /// ratios to the FFT floor measured in the same call.
    Kernels(KernelArgs),
    /// Tracker step time per CPI for 3 targets and a 50-target swarm, each association.
    Tracker {
        /// Swarm size.
        #[arg(long, default_value_t = 50)]
        swarm: usize,
        /// CPIs per scene.
        #[arg(long, default_value_t = 64)]
        cpis: usize,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

pub fn bench(stage: BenchStage) -> Result<()> {
    match stage {
        BenchStage::Channel(StageArgs {
            scenario,
            iterations,
            json,
        }) => {
            let (s, _) = isac_scenario::catalog::load(&scenario, &Default::default())?;
            s.single_pair("isac bench channel")?;
            let r = isac_channel::bench(&s.channel_settings(), iterations.max(1))?;
            crate::print_or_json(json, &r, || isac_channel::render_bench(&r))
        }
        BenchStage::Phy(StageArgs {
            scenario,
            iterations,
            json,
        }) => {
            let line = |r: &isac_phy::PhyBench| {
                format!(
                    "PHY chain: median {:.2} ms per CPI, bare FFT floor {:.2} ms (chain/FFT {:.2}), {:.1}x real time, {:.1}x faster than the paper's 141 ms\n",
                    r.cpi_ms_median,
                    r.fft_floor_ms_median,
                    r.cpi_ms_median / r.fft_floor_ms_median.max(1e-9),
                    r.realtime_factor,
                    r.speedup_vs_paper
                )
            };
            let (s, _) = isac_scenario::catalog::load(&scenario, &Default::default())?;
            if s.pair_count() == 1 {
                let r = phy_bench(&scenario, iterations)?;
                return crate::print_or_json(json, &r, || line(&r));
            }
            // Several UEs: each pair's PHY on its own emulated CPI.
            let r = (0..s.pair_count())
                .map(|k| pair_phy_bench(&s, k, iterations))
                .collect::<Result<Vec<_>>>()?;
            crate::print_or_json(json, &r, || {
                r.iter()
                    .enumerate()
                    .map(|(k, b)| format!("pair {}: {}", k + 1, line(b)))
                    .collect()
            })
        }
        BenchStage::Kernels(a) => {
            let floor = phy_bench(&a.paper, a.iterations)?;
            let r = kernel_bench(&a.paper, &a.swarm, &floor, a.budget_ms)?;
            crate::print_or_json(a.json, &r, || render_kernels(&r))
        }
        BenchStage::Tracker { swarm, cpis, json } => {
            let cfg = isac_tracker::BenchConfig {
                swarm_targets: swarm.max(1),
                cpis: cpis.max(2),
                ..isac_tracker::BenchConfig::default()
            };
            let r = isac_tracker::bench(&cfg);
            crate::print_or_json(json, &r, || {
                let mut out = render_tracker_cases(&r.cases);
                if r.debug_build {
                    out.push_str("(debug build: timings are not representative; use --release)\n");
                }
                out.push_str(&format!(
                    "one 3-D EKF predict+update: {:.2} us (paper's Python: {} ms)\n",
                    r.ekf_update_us, r.paper_python_ekf_update_ms
                ));
                out
            })
        }
    }
}

/// `isac bench phy`: the PHY chain and the bare FFT floor timed on a real
/// emulated CPI of the scene (CPI 16: all targets present), not only on the
/// built-in test signal.
pub fn phy_bench(scenario: &str, iterations: usize) -> Result<isac_phy::PhyBench> {
    let (s, _) = isac_scenario::catalog::load(scenario, &Default::default())?;
    s.single_pair("isac bench phy")?;
    let mut emu = isac_channel::ChannelEmulator::new(&s.channel_settings(), 1)?;
    let cpi = 16.min(s.cpi_count.saturating_sub(1));
    let mut frame = emu.new_frame(cpi);
    emu.synthesize(cpi, &mut frame);
    Ok(isac_phy::bench_frame(
        &s.name,
        &s.phy_settings(),
        &frame,
        iterations.max(1),
    )?)
}

/// [`phy_bench`] of pair `k` (0-based) of a scene of several UEs: its own
/// channel (seeded as the chain seeds it) and PHY.
fn pair_phy_bench(
    s: &isac_scenario::Scenario,
    k: usize,
    iterations: usize,
) -> Result<isac_phy::PhyBench> {
    let p = s
        .pair(k)
        .ok_or_else(|| anyhow::anyhow!("{}: no pair {}", s.name, k + 1))?;
    let seed = isac_channel::noise::pair_seed(1, k);
    let mut emu = isac_channel::ChannelEmulator::new(&p.channel_settings(), seed)?;
    let cpi = 16.min(p.cpi_count.saturating_sub(1));
    let mut frame = emu.new_frame(cpi);
    emu.synthesize(cpi, &mut frame);
    Ok(isac_phy::bench_frame(
        &format!("{} pair {}", s.name, k + 1),
        &p.phy_settings(),
        &frame,
        iterations.max(1),
    )?)
}

/// One hot kernel timed in-process.
#[derive(Debug, Clone, serde::Serialize)]
pub struct KernelTime {
    /// The criterion benchmark's name (`cargo bench -p CRATE -- NAME`).
    pub kernel: String,
    /// The crate whose criterion bench times it.
    pub bench_crate: String,
    /// What one timed unit is: `call`, or `step` (a tracker step: a whole
    /// run's time over its steps, as criterion's throughput reports it).
    pub per: String,
    /// Median time per unit, ms.
    pub ms_median: f64,
    /// Timed calls.
    pub calls: usize,
    /// `ms_median` over the FFT floor.
    pub over_fft_floor: f64,
}

/// `isac bench kernels`: every hot kernel beside the FFT floor.
#[derive(Debug, Clone, serde::Serialize)]
pub struct KernelBench {
    /// The FFT floor the ratios are to (`isac bench phy`'s
    /// `fft_floor_ms_median` of this same call), ms.
    pub fft_floor_ms: f64,
    /// The floor's scene.
    pub floor_scenario: String,
    /// Timing budget per kernel, ms.
    pub budget_ms: f64,
    /// One row per criterion benchmark, in the benches' order.
    pub kernels: Vec<KernelTime>,
}

/// Median wall time of one call of `f`, ms, and the calls timed: one
/// untimed warm-up call, then calls until `budget_ms` has passed (at least
/// 5, at most 10 000).
pub fn time_calls(mut f: impl FnMut(), budget_ms: f64) -> (f64, usize) {
    f();
    let budget = std::time::Duration::from_secs_f64(budget_ms.max(0.0) * 1e-3);
    let start = std::time::Instant::now();
    let mut ms = Vec::new();
    while ms.len() < 5 || (start.elapsed() < budget && ms.len() < 10_000) {
        let t = std::time::Instant::now();
        f();
        ms.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let n = ms.len();
    (isac_types::special::median(&ms).unwrap_or(f64::NAN), n)
}

/// Time every case of the criterion benches (`isac-channel`'s synthesis,
/// `isac-dsp`'s kernels, `isac-tracker`'s steps; the same case objects the
/// benches run) in this process, each over `budget_ms`, as ratios to the
/// FFT floor of `floor`.
pub fn kernel_bench(
    paper: &str,
    swarm: &str,
    floor: &isac_phy::PhyBench,
    budget_ms: f64,
) -> Result<KernelBench> {
    use isac_channel::{Gridding, SynthesisCase};
    let fft_floor_ms = floor.fft_floor_ms_median;
    let mut kernels = Vec::new();
    let mut push = |kernel: String, bench_crate: &str, per: &str, (ms, calls): (f64, usize)| {
        kernels.push(KernelTime {
            kernel,
            bench_crate: bench_crate.into(),
            per: per.into(),
            ms_median: ms,
            calls,
            over_fft_floor: ms / fft_floor_ms,
        })
    };
    let settings = |scene: &str| -> Result<isac_channel::ChannelSettings> {
        let (s, _) = isac_scenario::catalog::load(scene, &Default::default())?;
        s.single_pair("isac bench kernels")?;
        Ok(s.channel_settings())
    };
    let (paper_s, swarm_s) = (settings(paper)?, settings(swarm)?);
    let channel = [
        (&paper_s, Gridding::Configured, ""),
        (&swarm_s, Gridding::Direct, " direct"),
        (&swarm_s, Gridding::Gridded, " gridded"),
    ];
    for (s, gridding, label) in channel {
        let mut case = SynthesisCase::new(s, 16, gridding)?;
        push(
            format!("channel CPI 64 x 8 x 624, {}{label}", s.name),
            "isac-channel",
            "call",
            time_calls(|| case.run(), budget_ms),
        );
    }
    for mut case in isac_dsp::benchcases::reference_cases() {
        let t = time_calls(|| case.run(), budget_ms);
        push(case.name().to_string(), "isac-dsp", "call", t);
    }
    for n in [3usize, 10, 20, 50] {
        for kind in [
            isac_tracker::AssociationKind::Gnn,
            isac_tracker::AssociationKind::Pda,
            isac_tracker::AssociationKind::Jpda,
        ] {
            let case = isac_tracker::StepCase::new(n, kind);
            let steps = case.steps().max(1) as f64;
            let (ms, calls) = time_calls(|| case.run(), budget_ms);
            push(case.name(), "isac-tracker", "step", (ms / steps, calls));
        }
    }
    Ok(KernelBench {
        fft_floor_ms,
        floor_scenario: floor.scenario.clone(),
        budget_ms,
        kernels,
    })
}

/// The kernel benchmark as a table.
fn render_kernels(r: &KernelBench) -> String {
    let mut out = format!(
        "FFT floor ({}): {:.4} ms\n{:<48} {:>13} {:>12} {:>6} {:>10}\n",
        r.floor_scenario, r.fft_floor_ms, "kernel", "crate", "ms per", "calls", "/ floor"
    );
    for k in &r.kernels {
        out.push_str(&format!(
            "{:<48} {:>13} {:>7.4} {:<4} {:>6} {:>9.3}x\n",
            k.kernel, k.bench_crate, k.ms_median, k.per, k.calls, k.over_fft_floor
        ));
    }
    out
}

/// The tracker benchmark as a table.
fn render_tracker_cases(cases: &[isac_tracker::bench::BenchCase]) -> String {
    let mut out = format!(
        "{:<12} {:>7} {:>6} {:>5} {:>10} {:>10} {:>10} {:>10} {:>7} {:>6} {:>9} {:>9}\n",
        "scene",
        "targets",
        "assoc",
        "CPIs",
        "mean us",
        "median us",
        "max us",
        "cpu us",
        "dets",
        "live",
        "confirmed",
        "inexact"
    );
    for c in cases {
        out.push_str(&format!(
            "{:<12} {:>7} {:>6} {:>5} {:>10.1} {:>10.1} {:>10.1} {:>10.1} {:>7.1} {:>6.1} {:>9} {:>9}\n",
            c.scene,
            c.targets,
            c.association,
            c.cpis,
            c.mean_step_us,
            c.median_step_us,
            c.max_step_us,
            c.cpu_mean_step_us,
            c.mean_detections,
            c.mean_live_tracks,
            c.confirmed_tracks,
            c.inexact_associations
        ));
    }
    out
}

/// `isac characterize`: run the detector characterization and store it.
pub fn characterize(
    absent: String,
    target: String,
    rcs_dbsm: Vec<f64>,
    seeds: Vec<u64>,
    out: std::path::PathBuf,
    json: bool,
    set: Vec<String>,
) -> Result<()> {
    use isac_experiment::characterize as ch;
    if rcs_dbsm.is_empty() || seeds.is_empty() {
        anyhow::bail!("--rcs-dbsm and --seeds need at least one value each");
    }
    let opts = ch::CharacterizeOptions {
        absent_scenario: absent,
        target_scenario: target,
        overrides: isac_scenario::Overrides::parse(&set)?,
        rcs_levels_dbsm: rcs_dbsm,
        seeds,
        ..ch::CharacterizeOptions::default()
    };
    let c = ch::characterize(&opts)?;
    let path = out.join(isac_record::RunFile::Characterization.name());
    isac_eval::detector::characterization::write_characterization(&path, &c)?;
    crate::print_or_json(json, &c, || {
        let mut s = format!(
            "realized Pfa {:.2e} (nominal {:.0e}; {} false crossers / {} cells over {} CPIs), {:.2} false detections per CPI after NMS\n",
            c.pfa_realized, c.pfa_nominal, c.false_crossers, c.cells_tested, c.absent_cpis, c.false_detections_per_cpi
        );
        s.push_str("rcs_dBsm  snr_dB_median     pd  (detected / observable CPIs)\n");
        for p in &c.pd_curve {
            s.push_str(&format!(
                "{:>8.1} {:>14} {:>6.3}  ({}/{})\n",
                p.rcs_dbsm,
                p.snr_db_median
                    .map(|v| format!("{v:.1}"))
                    .unwrap_or_else(|| "-".into()),
                p.pd,
                p.detected_cpis,
                p.observable_cpis
            ));
        }
        let o = &c.operating_point;
        s.push_str(&format!(
            "operating point {:.1} dBsm: Pd {:.3} at {} dB median cell SNR\nwrote {}\n",
            o.rcs_dbsm,
            o.pd,
            o.snr_db_median
                .map(|v| format!("{v:.1}"))
                .unwrap_or_else(|| "-".into()),
            path.display()
        ));
        s
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kernel_is_timed_beside_a_positive_floor() {
        let floor = phy_bench("paper-3uav", 2).unwrap();
        let r = kernel_bench("paper-3uav", "swarm-50", &floor, 0.0).unwrap();
        // 3 channel cases, 3 PHY kernels, 4 swarm sizes x 3 associations.
        assert_eq!(r.kernels.len(), 22);
        assert!(r.fft_floor_ms > 0.0);
        for k in &r.kernels {
            assert!(k.calls >= 5, "{k:?}");
            assert!(k.ms_median.is_finite() && k.ms_median > 0.0, "{k:?}");
            assert!(
                k.over_fft_floor.is_finite() && k.over_fft_floor > 0.0,
                "{k:?}"
            );
        }
        assert!(render_kernels(&r).contains("tracker step/jpda/50"));
    }
}

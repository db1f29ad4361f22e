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

#[derive(Debug, Subcommand)]
pub enum BenchStage {
    /// Channel synthesis of one CPI (64 x 8 x 624, every path on), single thread.
    Channel(StageArgs),
    /// The PHY sensing chain on one CPI, with the bare FFT work timed alongside.
    Phy(StageArgs),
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
            let r = phy_bench(&scenario, iterations)?;
            crate::print_or_json(json, &r, || {
                format!(
                    "PHY chain: median {:.2} ms per CPI, bare FFT floor {:.2} ms (chain/FFT {:.2}), {:.1}x real time, {:.1}x faster than the paper's 141 ms\n",
                    r.cpi_ms_median,
                    r.fft_floor_ms_median,
                    r.cpi_ms_median / r.fft_floor_ms_median.max(1e-9),
                    r.realtime_factor,
                    r.speedup_vs_paper
                )
            })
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

//! `isac bench`: per-stage benchmarks, reported as ratios (real-time factor,
//! speed-up over the paper) as well as times.

use anyhow::Result;
use clap::Subcommand;

#[derive(Debug, Subcommand)]
pub enum BenchStage {
    /// Channel synthesis of one CPI (64 x 8 x 624, every path on), single thread.
    Channel {
        /// Scenario file.
        #[arg(default_value = "scenarios/paper-3uav.toml")]
        scenario: String,
        /// Timed CPIs.
        #[arg(long, default_value_t = 100)]
        iterations: usize,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// The PHY sensing chain on one CPI, with the bare FFT work timed alongside.
    Phy {
        /// Scenario file.
        #[arg(default_value = "scenarios/paper-3uav.toml")]
        scenario: String,
        /// Timed CPIs.
        #[arg(long, default_value_t = 100)]
        iterations: usize,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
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
        BenchStage::Channel {
            scenario,
            iterations,
            json,
        } => {
            let (s, _) = isac_pipeline::run::load(&scenario, &[])?;
            let r = isac_channel::bench(&s, iterations.max(1))?;
            crate::print_or_json(json, &r, || isac_channel::render_bench(&r))
        }
        BenchStage::Phy {
            scenario,
            iterations,
            json,
        } => {
            let (s, _) = isac_pipeline::run::load(&scenario, &[])?;
            let r = isac_phy::bench(&s, iterations.max(1))?;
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
                let mut out = String::new();
                for c in &r.cases {
                    out.push_str(&format!(
                        "{}\n",
                        serde_json::to_string(c).unwrap_or_default()
                    ));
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

//! `isac`: the command-line front of isac-uav. Glue only: every subcommand
//! parses its arguments, calls one library function and prints its result.

mod args;
mod bench_cmd;
mod c2_cmd;
mod design_cmd;
mod e2_cmd;
mod e2_dump;
mod eval_cmd;
mod flags;
mod live_cmd;
mod paths_cmd;
mod pin;
mod plot_cmd;
mod results_cmd;
mod results_page;
mod results_pairs;
mod run_cmd;
mod scenarios_cmd;
mod signals;
mod summary_print;
mod view_cmd;

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;

/// End-to-end 5G uplink-SRS ISAC testbed: detect, track and score several UAVs.
///
/// Start with `isac scenarios` (the embedded reference scenes), `isac design
/// paper-3uav` (closed-form screens of the scene) and `isac run paper-3uav`
/// (the whole chain; writes runs/<scenario>-seed<N>/). A SCENARIO argument is
/// a TOML file or the name of an embedded scenario.
#[derive(Debug, Parser)]
#[command(name = "isac", version)]
struct Cli {
    /// Log filter (tracing EnvFilter syntax), e.g. `info` or `isac_tracker=debug`
    /// [default: warn; -v info, -vv debug, -vvv trace; -q errors only].
    #[arg(long, global = true, env = "ISAC_LOG")]
    log: Option<String>,
    /// More log output (repeat for more).
    #[arg(short, long, global = true, action = clap::ArgAction::Count, conflicts_with = "quiet")]
    verbose: u8,
    /// Only errors: no log lines below error on stderr and no printed
    /// summary on stdout (`--json` output, asked for, still prints).
    #[arg(short, long, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run the chain on a scenario and write the run directory.
    Run {
        /// Scenario file (TOML), e.g. scenarios/paper-3uav.toml.
        scenario: String,
        /// Seed of every random stream (noise, ...).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output directory [default: runs/<scenario>-seed<N>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override any scenario key, e.g. `--set tracker.association=jpda`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Print the summary as JSON on stdout.
        #[arg(long)]
        json: bool,
        /// The E2 arrow: `in-process` (a function call) or `tcp` (E2AP over a
        /// loopback socket, non-standard length framing; writes e2.pcap).
        #[arg(long, value_name = "LINK", value_enum, default_value_t = args::E2Arg::InProcess)]
        e2: args::E2Arg,
        /// SAPIENT export: `embedded` (a validating fusion node on loopback,
        /// writing sapient.capture), `none`, or HOST:PORT of an external one.
        #[arg(long, value_name = "TARGET", default_value = "embedded", value_parser = args::parse_c2)]
        c2: isac_pipeline::run::C2Link,
        /// characterization.json whose Pd(S/N) curve gives the SAPIENT
        /// confidence [default: the paper profile's, shipped with isac].
        #[arg(long, value_name = "FILE")]
        pd_curve: Option<PathBuf>,
        /// Serve the browser dashboard on this address while the run goes,
        /// e.g. 127.0.0.1:8080 (docs/dashboard.md).
        #[arg(long, value_name = "ADDR")]
        dashboard: Option<SocketAddr>,
        /// Keep the dashboard up after the run until Ctrl-C.
        #[arg(long, requires = "dashboard")]
        dashboard_hold: bool,
        /// Start the run only once a page has connected (at most 60 s), so
        /// it sees every CPI.
        #[arg(long, requires = "dashboard")]
        dashboard_wait: bool,
        #[command(flatten)]
        live: live_cmd::LiveArgs,
        /// Replace the output directory when it holds an earlier run.
        #[arg(long)]
        force: bool,
        /// Refuse a run of more CPIs (checked before anything is written).
        #[arg(long, value_name = "N", default_value_t = isac_scenario::budget::Budget::default().max_cpis)]
        max_cpis: u64,
        /// Refuse a run whose projected output exceeds this many MB.
        #[arg(long, value_name = "MB", default_value_t = isac_scenario::budget::Budget::default().max_output_bytes / 1_000_000)]
        max_output_mb: u64,
        /// Sensing threads: this many consecutive CPIs' channel and PHY made
        /// side by side. The outputs are the same bits for every N.
        #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=64))]
        threads: u64,
    },
    /// Serve a finished run directory on the browser dashboard (CPI slider).
    View(view_cmd::ViewArgs),
    /// Draw the figures of a run or campaign directory (PNG, and a GIF of the transit).
    Plot(plot_cmd::PlotArgs),
    /// List the reference scenarios embedded in the binary, or `show NAME`.
    Scenarios(scenarios_cmd::ScenariosArgs),
    /// E2 tools: `isac e2 dump FILE.pcap` prints every PDU of a capture decoded.
    E2(e2_dump::E2Args),
    /// The sensing E2 node: channel + PHY, one SM-SENS RIC indication per CPI
    /// to a RIC or xApp (reconnects with backoff, re-runs setup).
    Gnb {
        /// Scenario file (TOML).
        scenario: String,
        /// Address of the RIC / xApp, e.g. 127.0.0.1:36421.
        #[arg(long)]
        ric: SocketAddr,
        /// `auto` (SCTP where the kernel offers it, else `tcp`, said in one
        /// line), `sctp` (the standard) or `tcp` (non-standard 4-byte length
        /// framing).
        #[arg(long, value_enum, default_value_t = args::TransportArg::Auto)]
        e2_transport: args::TransportArg,
        /// Write every E2AP PDU of the node to this pcap.
        #[arg(long)]
        pcap: Option<PathBuf>,
        /// Offer E2SM-KPM alone, without SM-SENS: what a stock FlexRIC
        /// nearRT-RIC needs (it aborts on a RAN function it has no plugin
        /// for). A CPI then counts as delivered when its KPM indication went
        /// out.
        #[arg(long)]
        kpm_only: bool,
        /// Seed of every random stream.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Override any scenario key.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// The tracking xApp: terminates E2 for SM-SENS, subscribes, tracks and
    /// writes tracks.csv / tracks.jsonl / e2.pcap into --out.
    Xapp {
        /// Address to listen on (loopback by default).
        #[arg(long, default_value = "127.0.0.1:36421")]
        e2_listen: SocketAddr,
        /// Scenario whose [tracker] section to use [default: the default tracker preset].
        #[arg(long)]
        scenario: Option<String>,
        /// Output directory.
        #[arg(long, default_value = "runs/xapp")]
        out: PathBuf,
        /// `auto` (SCTP where the kernel offers it, else `tcp`), `sctp` or
        /// `tcp` (non-standard framing).
        #[arg(long, value_enum, default_value_t = args::TransportArg::Auto)]
        e2_transport: args::TransportArg,
        /// Override any scenario key (with --scenario).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Every propagation path of the scene at one instant (like a ray tracer's path list),
    /// echoes whose Doppler aliases at the SRS period marked.
    Paths {
        /// Scenario file (TOML).
        scenario: String,
        /// Sensor time, seconds.
        #[arg(long = "t", value_name = "SECONDS")]
        t: f64,
        /// Which UE's bistatic pair (1-based), in a scene of several UEs.
        #[arg(long, value_name = "K")]
        ue: Option<usize>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Override any scenario key.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Link budget: noise floor, direct path, echo power and expected cell SNR per target.
    LinkBudget {
        /// Scenario file (TOML).
        scenario: String,
        /// Which UE's bistatic pair (1-based), in a scene of several UEs.
        #[arg(long, value_name = "K")]
        ue: Option<usize>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Override any scenario key.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Detector characterization: realized Pfa on the target-absent scene and Pd
    /// against RCS and cell SNR on the single-target scene (the paper's appendix).
    Characterize {
        /// Target-absent scenario.
        #[arg(long, default_value = "target-absent")]
        absent: String,
        /// Single-target scenario (its first target's RCS is swept).
        #[arg(long, default_value = "single-target")]
        target: String,
        /// RCS levels of the sweep, dBsm (comma-separated; default the paper's band,
        /// +20 .. -20 dBsm in its 10 dB steps, as in the paper's appendix on
        /// detector characterization).
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "20,10,0,-10,-20",
            allow_hyphen_values = true
        )]
        rcs_dbsm: Vec<f64>,
        /// Channel seeds (comma-separated).
        #[arg(long, value_delimiter = ',', default_value = "1,2,3")]
        seeds: Vec<u64>,
        /// Write characterization.json (the Pd(SNR) curve the SAPIENT confidence reads) into DIR.
        #[arg(long, default_value = "runs/characterize")]
        out: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Override any scenario key (both scenarios).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Score given truth and track files with the run metrics (summary.json on stdout).
    Score {
        /// Scenario whose geometry and tracker sigmas the metrics use.
        scenario: String,
        /// truth.csv (`t,target,x,y,z,vx,vy,vz`).
        #[arg(long)]
        truth: PathBuf,
        /// tracks.jsonl (full track records, one JSON object per line).
        #[arg(long)]
        tracks: PathBuf,
        /// detections.jsonl, for availability and contention (optional).
        #[arg(long)]
        detections: Option<PathBuf>,
        /// Override any scenario key.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Measure the detector's residual spread on recorded runs and recommend
    /// tracker sigmas, by the paper's procedure (outlier-inclusive, truth-referenced).
    Calibrate {
        /// Scenario the runs were made with.
        scenario: String,
        /// Run directories (each with truth.csv and detections.jsonl).
        #[arg(required = true)]
        runs: Vec<PathBuf>,
        /// Matching window in resolution cells (range and range rate).
        #[arg(long, default_value_t = 2.0)]
        window_cells: f64,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Benchmarks of one stage (release build recommended: `cargo run --release -- bench ...`).
    Bench {
        #[command(subcommand)]
        stage: bench_cmd::BenchStage,
    },
    /// Re-run only the tracker on a run's recorded detections and rescore (sensor or wall timeline).
    Replay(eval_cmd::ReplayArgs),
    /// N seeded runs (resumable, shardable), optionally against a `--vs` arm; or `campaign merge DIR...` / `campaign compare A B`.
    Campaign(eval_cmd::CampaignCmd),
    /// Same as `campaign merge`: combine shard directories into one summary.json.
    CampaignMerge(eval_cmd::MergeArgs),
    /// Write DIR/report.md (the paper's tables beside ours) for a run or campaign directory.
    Report(eval_cmd::ReportArgs),
    /// Regenerate docs/results.md and docs/figures from fresh runs (`--quick`: CI's short form).
    Results(results_cmd::ResultsArgs),
    /// SAPIENT mock fusion node: validate what edge nodes send (or `--check` a capture).
    C2(c2_cmd::C2Args),
    /// Closed-form design screens of a scenario (no simulation).
    Design {
        /// Scenario file (TOML).
        scenario: String,
        /// Print JSON instead of tables.
        #[arg(long)]
        json: bool,
        /// Azimuth limit of the elevation/azimuth bound (the paper's section
        /// "Birth Admission Under Stacked Targets"), degrees.
        #[arg(long, default_value_t = 30.0)]
        azimuth_limit_deg: f64,
        /// Instead: Monte Carlo over N drawn scenes per draw (the paper's section
        /// "Availability and the Role of Contention").
        #[arg(long, value_name = "N")]
        monte_carlo: Option<usize>,
        /// Independent draws for the Monte Carlo spread.
        #[arg(long, default_value_t = 8)]
        draws: usize,
        /// Seed of the Monte Carlo draws.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Override any scenario key.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
}

/// Restore the default SIGPIPE action so that `isac ... | head` ends quietly,
/// as Unix filters do, instead of panicking inside `println!` (Rust ignores
/// SIGPIPE by default and turns the closed pipe into a write error).
fn restore_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called once at start-up, before any other thread exists;
    // `signal` with SIG_DFL has no preconditions beyond a valid signal number.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// `-q`: commands print no summary of their own on stdout.
static QUIET: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Whether `-q` was given (a command skips its printed summary).
pub(crate) fn quiet() -> bool {
    QUIET.load(std::sync::atomic::Ordering::Relaxed)
}

fn main() -> ExitCode {
    restore_sigpipe();
    let cli = Cli::parse();
    QUIET.store(cli.quiet, std::sync::atomic::Ordering::Relaxed);
    let filter = match log_filter(cli.log.as_deref(), cli.verbose, cli.quiet) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    // Colour only on a terminal: a log written to a file or a pipe stays plain.
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stderr())
        && std::env::var_os("NO_COLOR").is_none();
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(ansi)
        .init();
    // The process's one tokio runtime: every service spawns onto it.
    let runtime = match isac_runtime::rt::AppRuntime::get() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    match run(cli.command, runtime.handle()) {
        // A run stopped by a signal is written (marked interrupted); the
        // exit code still says it was stopped.
        Ok(()) => signals::exit_code().map_or(ExitCode::SUCCESS, ExitCode::from),
        Err(e) => {
            eprintln!("error: {}", one_line(&e));
            // Stopped by a signal and then failed: the code still says which.
            signals::exit_code().map_or(ExitCode::FAILURE, ExitCode::from)
        }
    }
}

/// The log filter: `--log` / `ISAC_LOG` when given (an invalid one is an
/// error), else `-q` / `-v` on the default `warn`.
fn log_filter(
    log: Option<&str>,
    verbose: u8,
    quiet: bool,
) -> Result<tracing_subscriber::EnvFilter, String> {
    let spec = match log {
        Some(s) => s.to_string(),
        None if quiet => "error".into(),
        None => ["warn", "info", "debug", "trace"][verbose.min(3) as usize].into(),
    };
    // EnvFilter accepts unknown level names as target names (`--log verbose`
    // would mean "everything of target `verbose`"); a directive without `=`
    // must be a level.
    for d in spec.split(',').map(str::trim).filter(|d| !d.is_empty()) {
        if !d.contains('=')
            && !d.contains('[')
            && d.parse::<tracing::Level>().is_err()
            && !d.eq_ignore_ascii_case("off")
            && !d.contains("::")
            && !d.starts_with("isac")
        {
            return Err(format!(
                "--log `{spec}`: `{d}` is neither a level (error, warn, info, debug, trace, off) nor TARGET=LEVEL"
            ));
        }
    }
    tracing_subscriber::EnvFilter::builder()
        .parse(&spec)
        .map_err(|e| format!("--log `{spec}`: {e}"))
}

/// The whole error chain on one line.
fn one_line(e: &anyhow::Error) -> String {
    let mut parts: Vec<String> = Vec::new();
    for c in e.chain() {
        let s = flags::in_flag_terms(c);
        if !parts.iter().any(|p| p.contains(&s)) {
            parts.push(s);
        }
    }
    parts.join(": ").replace('\n', " ")
}

fn run(cmd: Command, rt: &isac_runtime::rt::Handle) -> Result<()> {
    match cmd {
        Command::Run {
            scenario,
            seed,
            out,
            set,
            json,
            e2,
            c2,
            pd_curve,
            dashboard,
            dashboard_hold,
            dashboard_wait,
            live,
            force,
            max_cpis,
            max_output_mb,
            threads,
        } => live_cmd::dispatch(
            live,
            run_cmd::RunArgs {
                scenario,
                seed,
                out,
                set,
                e2,
                c2,
                pd_curve,
                force,
                budget: isac_scenario::budget::Budget {
                    max_cpis,
                    max_output_bytes: max_output_mb.saturating_mul(1_000_000),
                },
                threads: threads as usize,
            },
            json,
            dashboard.map(|addr| view_cmd::DashboardArgs {
                addr,
                hold: dashboard_hold,
                wait: dashboard_wait,
            }),
        ),
        Command::View(a) => view_cmd::view(rt, a),
        Command::Plot(a) => plot_cmd::plot(a),
        Command::Scenarios(a) => scenarios_cmd::scenarios(a),
        Command::E2(a) => e2_dump::e2(a),
        Command::Gnb {
            scenario,
            ric,
            e2_transport,
            pcap,
            kpm_only,
            seed,
            set,
        } => e2_cmd::gnb(
            rt,
            scenario,
            set,
            seed,
            ric,
            e2_cmd::GnbLink {
                e2_transport,
                pcap,
                kpm_only,
            },
        ),
        Command::Xapp {
            e2_listen,
            scenario,
            out,
            e2_transport,
            set,
        } => e2_cmd::xapp(rt, e2_listen, scenario, set, out, e2_transport),
        Command::Paths {
            scenario,
            t,
            ue,
            json,
            set,
        } => {
            let (s, _) =
                isac_scenario::catalog::load(&scenario, &isac_scenario::Overrides::parse(&set)?)?;
            paths_cmd::paths(s.pick_pair(ue)?, t, json)
        }
        Command::LinkBudget {
            scenario,
            ue,
            json,
            set,
        } => {
            let (s, _) =
                isac_scenario::catalog::load(&scenario, &isac_scenario::Overrides::parse(&set)?)?;
            let s = s.pick_pair(ue)?;
            let r = isac_channel::link_budget(&s.channel_settings(), &s.budget_detector())?;
            print_or_json(json, &r, || isac_channel::render_link_budget(&r))
        }
        Command::Bench { stage } => bench_cmd::bench(stage),
        Command::Calibrate {
            scenario,
            runs,
            window_cells,
            json,
        } => {
            if !(window_cells > 0.0 && window_cells.is_finite()) {
                anyhow::bail!("--window-cells must be positive, got {window_cells}");
            }
            let (s, _) = isac_scenario::catalog::load(&scenario, &Default::default())?;
            let dirs: Vec<&std::path::Path> = runs.iter().map(|p| p.as_path()).collect();
            let c = isac_experiment::calibrate::calibrate(&s, &dirs, window_cells)?;
            print_or_json(json, &c, || {
                let names = isac_experiment::calibrate::ESTIMATORS;
                let mut t = format!(
                    "matching window: {} cells = {:.2} m x {:.3} m/s (--window-cells)\n\
                     {} matched detections ({} unmatched) over {} runs; {} inside the paper's gate (d^2 <= {} with its sigmas)\n\
                     {:<16} {:>10} {:>10} {:>12} {:>12} {:>8}\n",
                    c.window_cells, c.window[0], c.window[1],
                    c.residuals, c.unmatched, c.runs.len(), c.in_gate_residuals, c.paper_gate,
                    "residual", "bias", "rms", "rms in gate", "recommended", "paper"
                );
                for (k, name) in names.iter().enumerate() {
                    t.push_str(&format!(
                        "{:<16} {:>10.4} {:>10.4} {:>12.4} {:>12} {:>8}\n",
                        name, c.bias[k], c.rms[k], c.in_gate_rms[k], c.sigma[k], c.paper_sigma[k]
                    ));
                }
                t.push_str(&c.efficiency_table());
                t.push_str("recommended (outlier-inclusive rms), scenario-ready:\n");
                t.push_str(&c.toml_block);
                t.push_str(&format!(
                    "put in force with: --set {}\n",
                    c.overrides.join(" --set ")
                ));
                t
            })
        }
        Command::Replay(a) => eval_cmd::replay_cmd(a),
        Command::Campaign(c) => eval_cmd::campaign_cmd(c),
        Command::CampaignMerge(m) => eval_cmd::merge_cmd(m),
        Command::Report(a) => eval_cmd::report_cmd(a),
        Command::Results(a) => results_cmd::results(a),
        Command::C2(a) => c2_cmd::c2(rt, a),
        Command::Score {
            scenario,
            truth,
            tracks,
            detections,
            set,
        } => eval_cmd::score_cmd(&scenario, &truth, &tracks, detections.as_deref(), &set),
        Command::Characterize {
            absent,
            target,
            rcs_dbsm,
            seeds,
            out,
            json,
            set,
        } => bench_cmd::characterize(absent, target, rcs_dbsm, seeds, out, json, set),
        Command::Design {
            scenario,
            json,
            azimuth_limit_deg,
            monte_carlo,
            draws,
            seed,
            set,
        } => {
            let (s, _) =
                isac_scenario::catalog::load(&scenario, &isac_scenario::Overrides::parse(&set)?)?;
            match monte_carlo {
                Some(n) => design_cmd::monte_carlo(&s, n, draws, seed, json),
                None => design_cmd::design(&s, azimuth_limit_deg, json),
            }
        }
    }
}

/// Print `v` as pretty JSON, or the rendered text.
pub(crate) fn print_or_json<T: serde::Serialize>(
    json: bool,
    v: &T,
    text: impl FnOnce() -> String,
) -> Result<()> {
    if json {
        println!("{}", serde_json::to_string_pretty(v)?);
    } else {
        println!("{}", text().trim_end());
    }
    Ok(())
}

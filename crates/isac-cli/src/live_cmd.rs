//! `isac run --live` / `--links real` / `--store`: the live chain, and the
//! closing speed line and metric table every run prints.

use crate::summary_print::{link_lines, metric_table, run_failures};
use anyhow::{bail, Result};
use indicatif::{ProgressBar, ProgressStyle};
use isac_pipeline::engine::Observer;
use isac_pipeline::live::{run_live_observed, Links, LiveOptions};
use isac_pipeline::observe::{Both, RunObserver};
use isac_pipeline::run::RunOptions;
use isac_store::{StoreClock, StoreSpec};
use std::io::IsTerminal;

/// The live-chain options of `isac run`.
#[derive(Debug, clap::Args)]
pub struct LiveArgs {
    /// Run live: every stage its own task on the real links (E2 over loopback
    /// TCP, the track store, SAPIENT to the fusion node), paced to the sensor
    /// clock times --speed. Ctrl-C stops it and still writes the run directory.
    #[arg(long)]
    pub live: bool,
    /// Pace of --live, times real time (1 = real time).
    #[arg(long, default_value_t = 1.0, value_name = "X")]
    pub speed: f64,
    /// `real` or `in-process` E2 in the staged chain; without --live, `real`
    /// runs the real links unpaced [default: real with --live; without
    /// --live and --links, the one-loop in-process run].
    #[arg(long, value_name = "LINKS", value_enum)]
    pub links: Option<crate::args::LinksArg>,
    /// Track store of the staged chain: `memory` (embedded) or redis://HOST:PORT.
    #[arg(long, value_name = "STORE", default_value = "memory", value_parser = crate::args::parse_store)]
    pub store: StoreSpec,
    /// Clock of the store's TTL: `sensor` or `wall`.
    #[arg(long, value_name = "CLOCK", default_value = "sensor", value_parser = crate::args::parse_store_clock)]
    pub store_clock: StoreClock,
    /// TTL of a published track record in the store, s (positive, at most 1e12).
    #[arg(long, value_name = "SECONDS", default_value = "5", value_parser = crate::args::parse_store_ttl_s)]
    pub store_ttl_s: f64,
    /// Connect, read and write timeout of a Redis store, s; a command that
    /// times out or loses its connection is retried on a new one (3
    /// attempts, doubling backoff, within 5 s), then the store is given up
    /// and named in summary.json `sinks_failed` (the run's files are kept,
    /// the exit code is non-zero).
    #[arg(long, value_name = "SECONDS", default_value = "2", value_parser = crate::args::parse_store_timeout_s)]
    pub store_timeout_s: std::time::Duration,
}

impl LiveArgs {
    /// Whether the staged chain runs (any of its options given).
    fn engaged(&self) -> bool {
        self.live || self.links.is_some() || self.store != StoreSpec::Memory
    }
}

/// Run the staged chain when asked to, otherwise the in-process run; either
/// with the browser dashboard when `dashboard` is given.
pub fn dispatch(
    live: LiveArgs,
    a: crate::run_cmd::RunArgs,
    json: bool,
    dashboard: Option<crate::view_cmd::DashboardArgs>,
) -> Result<()> {
    if !live.engaged() {
        return crate::view_cmd::run_maybe_dashboard(a, json, dashboard);
    }
    let pd_file = a.pd_curve.clone();
    let paced = live.live;
    crate::view_cmd::with_dashboard(dashboard, pd_file.as_deref(), paced, |o| {
        staged(live, a, json, o)
    })
}

/// The staged chain (`--live` / `--links` / `--store`).
fn staged(
    live: LiveArgs,
    a: crate::run_cmd::RunArgs,
    json: bool,
    observer: &mut dyn RunObserver,
) -> Result<()> {
    if a.e2 != crate::args::E2Arg::InProcess {
        bail!("--e2 tcp: the staged chain takes its E2 link from --links");
    }
    let links: Links = live.links.map_or(Links::Real, Into::into);
    if !(live.speed.is_finite() && live.speed > 0.0) {
        bail!(
            "--speed: must be a positive factor (1 = real time), got {}",
            live.speed
        );
    }
    let c2 = a.c2;
    let pd_curve = a
        .pd_curve
        .as_deref()
        .map(|p| isac_eval::detector::characterization::pd_curve(Some(p)))
        .transpose()?;
    let opts = RunOptions {
        scenario_file: a.scenario,
        scenario_text: None,
        overrides: isac_scenario::Overrides::parse(&a.set)?,
        seed: a.seed,
        out_dir: a.out,
        progress: false,
        e2: isac_pipeline::run::E2Link::InProcess,
        c2,
        pd_curve,
        force: a.force,
        budget: a.budget,
        threads: a.threads,
    };
    let lo = LiveOptions {
        links,
        speed: live.live.then_some(live.speed),
        store: live.store,
        store_clock: live.store_clock,
        store_ttl_s: live.store_ttl_s,
        store_limits: isac_store::RedisLimits {
            connect_timeout: live.store_timeout_s,
            io_timeout: live.store_timeout_s,
            ..isac_store::RedisLimits::default()
        },
        stop: crate::signals::stop_flag(),
        ..LiveOptions::default()
    };
    let mut progress = Progress::new();
    let (o, report) = run_live_observed(&opts, &lo, &mut Both(&mut progress, observer))?;
    progress.0.finish_and_clear();
    let failed = run_failures(&o);
    if json {
        let v: serde_json::Value =
            isac_record::RunDir::open(&o.dir)?.read_json(isac_record::RunFile::Summary)?;
        println!("{}", serde_json::to_string_pretty(&v)?);
        if let Some(why) = failed {
            bail!("{why} (the run is written to {})", o.dir.display());
        }
        return Ok(());
    }
    if crate::quiet() {
        if let Some(why) = failed {
            bail!("{why} (the run is written to {})", o.dir.display());
        }
        return Ok(());
    }
    println!(
        "wrote {}{}",
        o.dir.display(),
        if report.interrupted {
            format!(
                " (interrupted at CPI {} of {})",
                report.cpis, report.cpis_planned
            )
        } else {
            String::new()
        }
    );
    println!("{}", report.speed_report.line());
    let st = &report.store_stats;
    println!(
        "store {} ({} clock, TTL {} s): {} puts, {} expired; SAPIENT views dropped to a slow consumer: {}",
        report.store, serde_json::to_value(report.store_clock)?.as_str().unwrap_or("?"),
        report.store_ttl_s, st.puts, st.expired, st.sapient_throttled_cpis
    );
    println!();
    print!("{}", metric_table(&o.summary));
    print!("{}", link_lines(&o.blocks));
    println!(
        "summary: {}",
        o.dir.join(isac_record::RunFile::Summary.name()).display()
    );
    for f in &o.sinks_failed {
        println!(
            "{} failed at CPI {}: {} ({} track writes and {} CPIs lost)",
            f.sink, f.at_cpi, f.error, f.writes_lost, f.cpis_lost
        );
    }
    if let Some(why) = failed {
        bail!("{why} (the run is written to {})", o.dir.display());
    }
    Ok(())
}

/// A progress bar on stderr (hidden when it is not a terminal).
struct Progress(ProgressBar);

impl Progress {
    fn new() -> Progress {
        let bar = if std::io::stderr().is_terminal() {
            ProgressBar::new(0)
        } else {
            ProgressBar::hidden()
        };
        bar.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} CPIs ({per_sec})")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        Progress(bar)
    }
}

impl Observer for Progress {
    fn cpi_done(&mut self, _cpi: u64, total: u64) {
        self.0.set_length(total);
        self.0.inc(1);
    }
}

impl RunObserver for Progress {}

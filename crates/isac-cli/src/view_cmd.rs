//! `isac view RUN_DIR` and `isac run ... --dashboard ADDR`: the browser
//! dashboard on a finished run or on a run as it goes (docs/dashboard.md).

use crate::run_cmd::{self, RunArgs};
use anyhow::Result;
use isac_pipeline::observe::{NoRunObserver, RunObserver};
use std::net::SocketAddr;
use std::path::PathBuf;

/// The arguments of `isac view`.
#[derive(Debug, clap::Args)]
pub struct ViewArgs {
    /// A run directory (written by `isac run`).
    pub run_dir: PathBuf,
    /// Address to serve on (loopback by default; port 0 for any free port).
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub addr: SocketAddr,
}

/// Serve a finished run until Ctrl-C.
pub fn view(rt: &isac_runtime::rt::Handle, a: ViewArgs) -> Result<()> {
    let d = isac_dashboard::serve_run_dir(rt, &a.run_dir, a.addr)?;
    eprintln!(
        "dashboard: http://{}/ ({}; Ctrl-C to stop)",
        d.addr(),
        a.run_dir.display()
    );
    isac_dashboard::wait_for_ctrl_c(rt)?;
    d.stop();
    Ok(())
}

/// The dashboard options of `isac run`.
pub struct DashboardArgs {
    /// Address to serve on.
    pub addr: SocketAddr,
    /// Keep serving after the run until Ctrl-C.
    pub hold: bool,
    /// Wait for the first page before the first CPI.
    pub wait: bool,
}

/// How long `--dashboard-wait` waits for a page.
const WAIT_FOR_PAGE: std::time::Duration = std::time::Duration::from_secs(60);

/// `isac run`, with the dashboard when `dashboard` is given: it serves from
/// before the first CPI, every CPI is published as it is done, and with
/// `hold` the page stays up after the run until Ctrl-C.
pub fn run_maybe_dashboard(
    args: RunArgs,
    json: bool,
    dashboard: Option<DashboardArgs>,
) -> Result<()> {
    let pd_curve = args.pd_curve.clone();
    with_dashboard(dashboard, pd_curve.as_deref(), false, |o| {
        run_cmd::run_with(args, json, o)
    })
}

/// Run `body` with the dashboard's observer when `dashboard` is given (and
/// with an observer of nothing otherwise): the one-loop run and the live
/// chain both publish through it. `paced`: the run keeps real time
/// (`--live`), which the page's header says.
pub fn with_dashboard(
    dashboard: Option<DashboardArgs>,
    pd_curve: Option<&std::path::Path>,
    paced: bool,
    body: impl FnOnce(&mut dyn RunObserver) -> Result<()>,
) -> Result<()> {
    let Some(DashboardArgs { addr, hold, wait }) = dashboard else {
        return body(&mut NoRunObserver);
    };
    let curve = isac_eval::detector::characterization::pd_curve(pd_curve)?;
    let hub = isac_dashboard::live_hub();
    let d =
        isac_dashboard::Dashboard::start(&isac_runtime::rt::handle()?, addr, hub.clone(), None)?;
    eprintln!("dashboard: http://{}/", d.addr());
    if wait {
        let t0 = std::time::Instant::now();
        while d.hub().stats().subscribed == 0 && t0.elapsed() < WAIT_FOR_PAGE {
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        if d.hub().stats().subscribed == 0 {
            eprintln!("dashboard: no page connected in {WAIT_FOR_PAGE:?}; running anyway");
        }
    }
    let mut observer = isac_dashboard::LiveObserver::new(hub, curve).paced(paced);
    let result = body(&mut observer);
    if let Err(e) = &result {
        // End the pages' event streams with the reason.
        d.hub()
            .finish(&serde_json::json!({ "error": format!("{e:#}") }).to_string());
    }
    if hold {
        match &result {
            Ok(()) => eprintln!(
                "dashboard: run complete, serving http://{}/ until Ctrl-C",
                d.addr()
            ),
            Err(e) => eprintln!(
                "dashboard: run failed ({e}); serving http://{}/ until Ctrl-C",
                d.addr()
            ),
        }
        isac_dashboard::wait_for_ctrl_c(&isac_runtime::rt::handle()?)?;
    }
    let stats = d.hub().stats();
    if stats.dropped_slow > 0 {
        eprintln!(
            "dashboard: {} slow client(s) dropped (queue full)",
            stats.dropped_slow
        );
    }
    d.stop();
    result
}

//! The staged chain's settings: `isac run --live` and `--links real`. The
//! run itself is the one engine ([`crate::engine`]) with the gNB and xApp
//! sides on threads of their own, the track store and SAPIENT behind the
//! tracker ([`crate::export`]), the recorder on the calling thread; paced to
//! the sensor clock times `speed`, or unpaced. Raising [`LiveOptions::stop`]
//! (what the CLI's Ctrl-C handler does) ends the sensing stream; the stages
//! drain and the run directory is written as for a complete run, with
//! `"interrupted": true` and the CPIs reached.

use crate::observe::RunObserver;
use crate::options::RunOptions;
pub use crate::options::{Links, LiveOptions};
pub use crate::report::LiveReport;
use crate::report::RunOutput;
use anyhow::Result;

/// Run the staged chain and write the run directory; `observer` is told
/// after every CPI (a progress bar).
pub fn run_live(
    opts: &RunOptions,
    live: &LiveOptions,
    observer: &mut dyn crate::engine::Observer,
) -> Result<(RunOutput, LiveReport)> {
    run_live_observed(opts, live, &mut crate::observe::CpisOnly(observer))
}

/// [`run_live`] with a whole-run observer (a dashboard): told the scenario
/// and directory at the start, every CPI's view (no range-Doppler map: it
/// stays on the gNB side) and the end of the run.
pub fn run_live_observed(
    opts: &RunOptions,
    live: &LiveOptions,
    observer: &mut dyn RunObserver,
) -> Result<(RunOutput, LiveReport)> {
    let (out, report) = crate::run::execute(opts, Some(live), observer)?;
    let report = report.ok_or_else(|| anyhow::anyhow!("the staged run made no live report"))?;
    Ok((out, report))
}

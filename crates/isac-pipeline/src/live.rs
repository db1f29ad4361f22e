//! The staged chain's settings: `isac run --live` and `--links real`. The
//! run itself is the one engine ([`crate::engine`]) with the gNB and xApp
//! sides on threads of their own, the track store and SAPIENT behind the
//! tracker ([`crate::export`]), the recorder on the calling thread; paced to
//! the sensor clock times `speed`, or unpaced. Raising [`LiveOptions::stop`]
//! (what the CLI's Ctrl-C handler does) ends the sensing stream; the stages
//! drain and the run directory is written as for a complete run, with
//! `"interrupted": true` and the CPIs reached.

use crate::export::StoreOut;
use crate::observe::RunObserver;
use crate::run::{RunOptions, RunOutput};
use crate::timing::Speed;
use anyhow::Result;
use isac_store::{RedisLimits, StoreClock, StoreSpec};
use serde::{Deserialize, Serialize};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;

/// How the E2 arrow is carried in the live chain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Links {
    /// E2AP over loopback TCP between an E2 node and the xApp (`e2.pcap`).
    #[default]
    Real,
    /// A bounded in-process queue.
    InProcess,
}

/// Settings of the live chain beyond [`RunOptions`].
#[derive(Debug, Clone)]
pub struct LiveOptions {
    /// The E2 arrow.
    pub links: Links,
    /// `Some(x)`: paced to the sensor clock times x (1 = real time).
    pub speed: Option<f64>,
    /// The track store.
    pub store: StoreSpec,
    /// The clock of the store's TTL.
    pub store_clock: StoreClock,
    /// TTL of a published record, s (the paper's 5 s).
    pub store_ttl_s: f64,
    /// Timeouts and retries of a Redis store's connection.
    pub store_limits: RedisLimits,
    /// Depth of each queue between stages, CPIs.
    pub queue_cpis: usize,
    /// Depth of the store -> SAPIENT queue, CPIs; a view that finds it full
    /// is dropped and counted, so a slow fusion node never holds the chain.
    pub sapient_queue_cpis: usize,
    /// CPIs the SAPIENT exporter itself may queue (its `channel_cpis`).
    pub sapient_channel_cpis: usize,
    /// Reports the exporter buffers while the fusion node lags (oldest dropped, counted).
    pub sapient_buffer_reports: usize,
    /// How long the SAPIENT finish may take before it is abandoned.
    pub sapient_finish_wait: Duration,
    /// How long the exporter waits for the fusion node's RegistrationAck
    /// before it reconnects (a slow C2 may need longer).
    pub sapient_ack_timeout: Duration,
    /// Raise to stop the run (what the CLI's Ctrl-C handler does).
    pub stop: Arc<AtomicBool>,
}

impl Default for LiveOptions {
    fn default() -> Self {
        LiveOptions {
            links: Links::Real,
            speed: None,
            store: StoreSpec::Memory,
            store_clock: StoreClock::Sensor,
            store_ttl_s: 5.0,
            store_limits: RedisLimits::default(),
            queue_cpis: 4,
            sapient_queue_cpis: 64,
            sapient_channel_cpis: 64,
            sapient_buffer_reports: 4096,
            sapient_finish_wait: Duration::from_secs(10),
            sapient_ack_timeout: Duration::from_millis(
                isac_sapient::AsmConfig::default().ack_timeout_ms,
            ),
            stop: Arc::new(AtomicBool::new(false)),
        }
    }
}

/// What the live chain reports beyond [`RunOutput`] (the `live` block of
/// `summary.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LiveReport {
    /// The run was stopped before its last CPI.
    pub interrupted: bool,
    /// CPIs the scenario has.
    pub cpis_planned: u64,
    /// CPIs processed.
    pub cpis: u64,
    /// The E2 arrow.
    pub links: Links,
    /// Pacing, times real time (`None`: unpaced).
    pub speed: Option<f64>,
    /// `memory` or the Redis URL.
    pub store: String,
    /// Clock of the TTL.
    pub store_clock: StoreClock,
    /// TTL, s.
    pub store_ttl_s: f64,
    /// Store and SAPIENT hand-over counters.
    pub store_stats: StoreOut,
    /// Reports that reached the recorder without tracks because the E2 link
    /// lost them on the way to the tracker.
    pub lost_on_link: u64,
    /// Depth of every inter-stage queue, CPIs.
    pub queue_cpis: usize,
    /// Wall time the sensing stage waited for its pace, s.
    pub paced_s: f64,
    /// Speed of the run (in the summary's top level, not repeated in `live`).
    #[serde(skip)]
    pub speed_report: Speed,
}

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

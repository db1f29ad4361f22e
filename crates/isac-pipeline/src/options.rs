//! What a run is asked to do: the scenario, seed and output of every run
//! ([`RunOptions`]), how its E2 and SAPIENT arrows are carried, and the
//! staged chain's settings ([`LiveOptions`]). Plain settings: the CLI builds
//! them once from its flags; [`crate::run`] and [`crate::live`] read them.

use isac_scenario::Overrides;
use isac_store::{RedisLimits, StoreClock, StoreSpec};
use isac_types::PdCurve;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;

/// What to run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Scenario file (or embedded name); with `scenario_text`, only its name.
    pub scenario_file: String,
    /// The scenario's TOML text when it has no file (a library caller's
    /// scenario): read from here, and recorded as `text:<scenario_file>`.
    pub scenario_text: Option<String>,
    /// `--set` overrides, parsed.
    pub overrides: Overrides,
    /// Seed of every random stream.
    pub seed: u64,
    /// Output directory (default `runs/<scenario>-seed<N>`).
    pub out_dir: Option<PathBuf>,
    /// Show a progress bar (when stderr is a terminal).
    pub progress: bool,
    /// The E2 arrow: in process (default) or E2AP over a loopback socket.
    pub e2: E2Link,
    /// The SAPIENT export: to an embedded fusion node (the `isac run`
    /// default), an external one, or off (campaigns, tests of the chain alone).
    pub c2: C2Link,
    /// The detector's Pd(S/N) curve for the SAPIENT confidence (default: the
    /// paper profile's characterization shipped with the binary).
    pub pd_curve: Option<PdCurve>,
    /// Replace a non-empty output directory (only a run directory).
    pub force: bool,
    /// Size limits checked before anything is written.
    pub budget: isac_scenario::budget::Budget,
    /// Sensing threads: consecutive CPIs' channel + PHY made side by side
    /// (1: on the chain's own thread). The outputs do not depend on it.
    pub threads: usize,
}

/// How the detection reports reach the tracker.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum E2Link {
    /// A function call (no E2AP).
    #[default]
    InProcess,
    /// E2AP over TCP on loopback (non-standard 4-byte length framing), with
    /// `e2.pcap` of every PDU.
    Tcp,
}

/// Where the tracks are exported over SAPIENT.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum C2Link {
    /// No export.
    #[default]
    Off,
    /// An embedded validating fusion node on loopback, recording
    /// `sapient.capture` and `sapient.jsonl` into the run directory.
    Embedded,
    /// An external fusion node or middleware at `HOST:PORT`.
    External(String),
}

impl RunOptions {
    /// Options for `scenario_file` with `seed`: no overrides, default
    /// directory, no progress bar, links in process, no export.
    pub fn new(scenario_file: impl Into<String>, seed: u64) -> RunOptions {
        RunOptions {
            scenario_file: scenario_file.into(),
            scenario_text: None,
            overrides: Overrides::default(),
            seed,
            out_dir: None,
            progress: false,
            e2: E2Link::InProcess,
            c2: C2Link::Off,
            pd_curve: None,
            force: false,
            budget: isac_scenario::budget::Budget::default(),
            threads: 1,
        }
    }
}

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

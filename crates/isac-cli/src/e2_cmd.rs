//! `isac gnb` and `isac xapp`: the two E2 endpoints as separate processes.
//! The gNB runs channel + PHY and is an E2 node towards a RIC; the xApp
//! terminates E2 on the RIC side for SM-SENS, subscribes, tracks and writes
//! the tracks.

use crate::args::TransportArg;
use anyhow::{bail, Result};
use isac_e2::Transport;
use isac_pipeline::engine::{
    Chain, ChainError, CpiSink, Discard, Link, Quiet, RestartingCounters, Sensing, Source,
    TrackStage, TrackerCounters, Tracking,
};
use isac_runtime::TrackSink;
use isac_types::{DetectionReport, TrackSet};
use std::net::SocketAddr;
use std::path::PathBuf;

/// The transport `arg` asks for on this machine. `auto` probes the kernel
/// for SCTP and, where it has none, says in one line on stderr that it
/// falls back to the TCP framing and why; an explicit `sctp` without the
/// kernel's SCTP is an error saying so.
pub fn select_transport(arg: TransportArg, who: &str) -> Result<Transport> {
    let probe = isac_e2::transport::sctp_available();
    Ok(match (arg, probe) {
        (TransportArg::Tcp, _) => Transport::Tcp,
        (TransportArg::Sctp | TransportArg::Auto, Ok(())) => Transport::Sctp,
        (TransportArg::Sctp, Err(e)) => bail!(
            "--e2-transport sctp: this kernel offers no SCTP sockets ({e}); load its sctp module or use --e2-transport tcp (non-standard framing)"
        ),
        (TransportArg::Auto, Err(e)) => {
            eprintln!(
                "{who}: E2 over TCP with a 4-byte length framing (non-standard; no stock RIC speaks it): this kernel offers no SCTP sockets ({e})"
            );
            Transport::Tcp
        }
    })
}

/// How `isac gnb` reaches its RIC.
pub struct GnbLink {
    /// `--e2-transport`.
    pub e2_transport: TransportArg,
    /// `--pcap`.
    pub pcap: Option<PathBuf>,
    /// `--kpm-only`: offer E2SM-KPM without SM-SENS.
    pub kpm_only: bool,
}

/// `isac gnb`: sense the scenario CPI by CPI and report each over E2.
pub fn gnb(
    rt: &isac_runtime::rt::Handle,
    scenario: String,
    set: Vec<String>,
    seed: u64,
    ric: SocketAddr,
    link: GnbLink,
) -> Result<()> {
    let (s, _) = isac_scenario::catalog::load(&scenario, &isac_scenario::Overrides::parse(&set)?)?;
    // One E2 node's stream carries one pair's reports today (the chain
    // refuses a node over several pairs too): refused before connecting.
    s.single_pair("isac gnb")?;
    let sensing = Sensing::new(&s, seed)?;
    let cfg = isac_e2::NodeConfig {
        transport: select_transport(link.e2_transport, "isac gnb")?,
        pcap: link.pcap,
        offer_smsens: !link.kpm_only,
        ..isac_e2::NodeConfig::default()
    }
    .for_scenario(s.waveform.srs_prbs, s.waveform.cpi_duration_s);
    let wait_s = cfg.startup_wait.as_secs_f64();
    let (node, stats) = isac_e2::E2Node::connect(rt, ric, cfg)?;
    if !node.is_subscribed() {
        eprintln!(
            "isac gnb: warning: no subscription from the RIC at {ric} within {wait_s} s (setups so far: {}); CPIs sensed before one are lost, and the run fails if no E2 setup ever succeeds",
            stats.snapshot().setups
        );
    }
    tracing::info!(%ric, cpis = s.cpi_count, "gnb start");
    let mut chain = Chain::new(Source::Sensing(Box::new(sensing)));
    chain.scenario = Some(&s);
    chain.link = Link::Node(Box::new(node));
    chain.stop = Some(crate::signals::stop_flag());
    let ran = chain.run(&mut Discard, &mut Quiet)?;
    let st = stats.snapshot();
    println!("{}", serde_json::to_string_pretty(&st)?);
    // A link that lost what it was meant to deliver is a failure, even
    // when every CPI was sensed.
    if st.setups == 0 {
        bail!(
            "E2: no E2 Setup with {ric} succeeded; none of the {} CPIs was delivered",
            ran.cpis
        );
    }
    if st.lost_cpis > 0 {
        bail!(
            "E2: {} of {} CPIs were not delivered to {ric} (reconnects {})",
            st.lost_cpis,
            ran.cpis,
            st.reconnects
        );
    }
    Ok(())
}

/// The tracker over a stream that may restart: a node that reconnects and
/// begins again (its time going back) is a new stream, tracked by a fresh
/// tracker, never a step backwards for the old one.
struct PerStream {
    cfg: isac_tracker::TrackerConfig,
    tracking: Tracking,
    last_t: Option<f64>,
    restarts: u64,
}

impl TrackStage for PerStream {
    fn step(&mut self, report: &DetectionReport) -> Result<TrackSet, ChainError> {
        if self.last_t.is_some_and(|t| report.t < t) {
            tracing::warn!(node = %report.node_id, t = report.t, "a new stream: the node restarted; tracking it afresh");
            self.tracking = Tracking::from_config(&self.cfg)?;
            self.restarts += 1;
        }
        self.last_t = Some(report.t);
        self.tracking.step(report)
    }

    fn counters(&self) -> TrackerCounters {
        TrackerCounters::Restarting(RestartingCounters {
            tracker: self.tracking.stats(),
            streams_restarted: self.restarts,
        })
    }
}

/// The tracks of the xApp's stream into `tracks.csv` / `tracks.jsonl`.
struct TrackFiles(isac_record::TracksFiles);

impl CpiSink for TrackFiles {
    fn cpi(&mut self, _: &DetectionReport, tracks: Option<&TrackSet>) -> Result<(), ChainError> {
        if let Some(t) = tracks {
            self.0.publish(t)?;
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<(), ChainError> {
        Ok(self.0.finish()?)
    }
}

/// `isac xapp`: listen for E2 nodes, subscribe to SM-SENS, track and write
/// `tracks.csv` / `tracks.jsonl` into `out` until the node ends its stream.
pub fn xapp(
    rt: &isac_runtime::rt::Handle,
    listen: SocketAddr,
    scenario: Option<String>,
    set: Vec<String>,
    out: PathBuf,
    e2_transport: TransportArg,
) -> Result<()> {
    let tracker_cfg = match &scenario {
        Some(f) => {
            isac_scenario::catalog::load(f, &isac_scenario::Overrides::parse(&set)?)?
                .0
                .tracker
        }
        None if set.is_empty() => isac_tracker::TrackerConfig::default(),
        None => bail!("--set needs --scenario (the overrides apply to its [tracker] section)"),
    };
    let tracking = PerStream {
        tracking: Tracking::from_config(&tracker_cfg)?,
        cfg: tracker_cfg,
        last_t: None,
        restarts: 0,
    };
    // Refused now if it cannot take files, not after the work.
    isac_record::prepare_out_dir(&out)?;
    let cfg = isac_e2::XAppConfig {
        transport: select_transport(e2_transport, "isac xapp")?,
        pcap: Some(out.join(isac_record::RunFile::E2Pcap.name())),
        ..isac_e2::XAppConfig::default()
    };
    let (source, stats) = isac_e2::XApp::listen(rt, listen, cfg)?;
    eprintln!("xapp listening on {}", source.local_addr());
    // Ctrl-C / SIGTERM: the xApp deletes its subscriptions and ends the
    // stream, so the run ends through its normal path with its summary.
    let stop = source.shutdown_handle();
    crate::signals::on_signal_do(move || stop.shutdown());
    let mut files = TrackFiles(isac_record::TracksFiles::create(&out)?);
    let mut chain = Chain::new(Source::Remote(Box::new(source)));
    chain.tracking = Some(Box::new(tracking));
    let ran = chain.run(&mut files, &mut Quiet)?;
    let st = stats.snapshot();
    let mut summary = serde_json::to_value(st.summary(None))?;
    summary["tracker"] = serde_json::to_value(ran.tracker)?;
    summary["cpis_tracked"] = ran.cpis.into();
    // Stream by stream, so a caller can balance each against its node.
    summary["streams"] = serde_json::to_value(&st.streams)?;
    summary["streams_untracked"] = st.streams_untracked.into();
    println!("{}", serde_json::to_string_pretty(&summary)?);
    if st.lost_data() {
        bail!(
            "E2: CPIs were lost on the way in (lost {}, incomplete {}, integrity failures {})",
            st.lost_cpis,
            st.incomplete_reports,
            st.integrity_failures
        );
    }
    Ok(())
}

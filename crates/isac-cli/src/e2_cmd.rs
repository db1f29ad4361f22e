//! `isac gnb` and `isac xapp`: the two E2 endpoints as separate processes.
//! The gNB runs channel + PHY and is an E2 node towards a RIC; the xApp
//! terminates E2 on the RIC side for SM-SENS, subscribes, tracks and writes
//! the tracks.

use anyhow::{bail, Context, Result};
use isac_pipeline::engine::{
    Chain, ChainError, CpiSink, Discard, Link, Quiet, Sensing, Source, Tracking,
};
use isac_runtime::TrackSink;
use isac_types::{DetectionReport, TrackSet};
use std::net::SocketAddr;
use std::path::PathBuf;

fn transport(name: &str) -> Result<isac_e2::Transport> {
    Ok(match name {
        "tcp" => isac_e2::Transport::Tcp,
        "sctp" => isac_e2::Transport::Sctp,
        other => bail!("--e2-transport: `{other}` is neither `tcp` nor `sctp`"),
    })
}

/// `isac gnb`: sense the scenario CPI by CPI and report each over E2.
pub fn gnb(
    scenario: String,
    set: Vec<String>,
    seed: u64,
    ric: SocketAddr,
    e2_transport: String,
    pcap: Option<PathBuf>,
) -> Result<()> {
    let (s, _) = isac_pipeline::run::load(&scenario, &set)?;
    let sensing = Sensing::new(&s, seed)?;
    let cfg = isac_e2::NodeConfig {
        transport: transport(&e2_transport)?,
        pcap,
        ..isac_e2::NodeConfig::default()
    };
    let (node, stats) = isac_e2::E2Node::connect(ric, cfg)?;
    tracing::info!(%ric, cpis = s.cpi_count, "gnb start");
    let mut chain = Chain::new(Source::Sensing(Box::new(sensing)));
    chain.scenario = Some(&s);
    chain.link = Link::Node(Box::new(node));
    chain.run(&mut Discard, &mut Quiet)?;
    let st = stats.snapshot();
    println!("{}", serde_json::to_string_pretty(&st)?);
    Ok(())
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
    listen: SocketAddr,
    scenario: Option<String>,
    set: Vec<String>,
    out: PathBuf,
    e2_transport: String,
) -> Result<()> {
    let tracker_cfg = match &scenario {
        Some(f) => isac_pipeline::run::load(f, &set)?.0.tracker,
        None if set.is_empty() => isac_tracker::TrackerConfig::default(),
        None => bail!("--set needs --scenario (the overrides apply to its [tracker] section)"),
    };
    let tracking = Tracking::from_config(&tracker_cfg)?;
    std::fs::create_dir_all(&out).with_context(|| format!("{}: cannot create", out.display()))?;
    let cfg = isac_e2::XAppConfig {
        transport: transport(&e2_transport)?,
        pcap: Some(out.join(isac_record::RunFile::E2Pcap.name())),
        ..isac_e2::XAppConfig::default()
    };
    let (source, stats) = isac_e2::XApp::listen(listen, cfg)?;
    eprintln!("xapp listening on {}", source.local_addr());
    let mut files = TrackFiles(isac_record::TracksFiles::create(&out)?);
    let mut chain = Chain::new(Source::Remote(Box::new(source)));
    chain.tracking = Some(Box::new(tracking));
    chain.run(&mut files, &mut Quiet)?;
    let summary = stats.snapshot().summary(None);
    println!("{}", serde_json::to_string_pretty(&summary)?);
    Ok(())
}

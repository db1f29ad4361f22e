#![allow(dead_code)]
//! Shared helpers: a fusion node on the process's runtime, synthetic tracks.

use isac_sapient::proto::{sapient_message::Content, SapientMessage};
use isac_sapient::{frame, AsmConfig, FusionConfig, FusionNode, FusionSummary, SummaryHandle};
use isac_types::{AltitudeSource, PdCurve, PdCurvePoint, TrackRecord, TrackSet, TrackStatus};
use std::net::SocketAddr;
use std::path::Path;
use std::time::{Duration, Instant};

/// The process's one runtime, which the services spawn onto.
pub fn rt() -> isac_runtime::rt::Handle {
    isac_runtime::rt::handle().expect("runtime")
}

pub struct Node {
    pub addr: SocketAddr,
    pub handle: SummaryHandle,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    join: Option<tokio::task::JoinHandle<FusionSummary>>,
}

impl Node {
    pub fn start(addr: &str, cfg: FusionConfig) -> Node {
        let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
        let rt = rt();
        let node = rt.block_on(FusionNode::bind(addr, cfg)).expect("bind");
        let (addr, handle) = (node.local_addr(), node.summary_handle());
        let join = rt.spawn(node.run(async move {
            let _ = stop_rx.await;
        }));
        Node {
            addr,
            handle,
            stop: Some(stop_tx),
            join: Some(join),
        }
    }

    pub fn stop(mut self) -> FusionSummary {
        let _ = self.stop.take().unwrap().send(());
        rt().block_on(self.join.take().unwrap()).expect("node task")
    }
}

/// Wait until `f` holds (or panic after `secs`).
pub fn wait_for(secs: f64, what: &str, mut f: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !f() {
        assert!(
            t0.elapsed().as_secs_f64() < secs,
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

pub fn curve() -> PdCurve {
    PdCurve::new(vec![
        PdCurvePoint {
            snr_db: 0.0,
            pd: 0.05,
        },
        PdCurvePoint {
            snr_db: 10.0,
            pd: 0.5,
        },
        PdCurvePoint {
            snr_db: 20.0,
            pd: 0.95,
        },
    ])
}

pub fn cfg() -> AsmConfig {
    AsmConfig {
        status_interval_s: 0.2,
        epoch_unix_s: Some(1_765_000_000.0),
        reconnect_initial_ms: 20,
        reconnect_max_ms: 200,
        ack_timeout_ms: 2_000,
        ..AsmConfig::default()
    }
}

pub fn rec(id: u64, t: f64, status: TrackStatus, coasted: bool) -> TrackRecord {
    let mut cov = [[0.0; 6]; 6];
    for (i, row) in cov.iter_mut().enumerate() {
        row[i] = if i < 3 { 4.0 } else { 1.0 };
    }
    cov[0][1] = 1.0;
    cov[1][0] = 1.0;
    let k = id as f64;
    TrackRecord {
        t,
        id,
        state: [10.0 * k + 2.0 * t, 20.0 + 3.0 * t, 40.0 + k, 2.0, 3.0, 0.1],
        covariance: cov,
        status,
        coasted,
        altitude_source: if id.is_multiple_of(2) {
            AltitudeSource::Measured
        } else {
            AltitudeSource::Withheld
        },
        last_snr_db: 5.0 + k,
    }
}

pub fn set(cpi: u64, records: Vec<TrackRecord>) -> TrackSet {
    TrackSet {
        cpi,
        t: cpi as f64 * 0.1,
        records,
    }
}

/// Every frame of a capture, decoded.
pub fn read_capture(path: &Path) -> Vec<SapientMessage> {
    let bytes = std::fs::read(path).unwrap();
    let mut out = Vec::new();
    let mut at = 0;
    while at < bytes.len() {
        let n = frame::check_frame(&bytes[at..], frame::DEFAULT_MAX_FRAME)
            .unwrap()
            .expect("whole frame");
        out.push(frame::decode_frame(&bytes[at..at + n]).unwrap());
        at += n;
    }
    out
}

pub fn detections(
    msgs: &[SapientMessage],
) -> Vec<(prost_types::Timestamp, isac_sapient::proto::DetectionReport)> {
    msgs.iter()
        .filter_map(|m| match &m.content {
            Some(Content::DetectionReport(d)) => Some((m.timestamp.unwrap(), d.clone())),
            _ => None,
        })
        .collect()
}

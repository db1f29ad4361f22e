//! Loopback TCP transport latency of the 50-report exchange: report handed
//! to the node's sink -> decoded into a DetectionReport at the xApp.
//!
//! `cargo run --release -p isac-e2 --example e2_latency [-- PACE_MS [PCAP]]`
//! (default pace 10 ms between reports; 0 sends back to back).
use isac_e2::vectors::sample_report;
use isac_e2::{E2Node, NodeConfig, XApp, XAppConfig};
use isac_runtime::{DetectionSink, DetectionSource};
use std::time::Duration;

/// The process's one runtime, which the E2 ends spawn onto.
fn rt() -> isac_runtime::rt::Handle {
    isac_runtime::rt::handle().expect("runtime")
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let pace_ms: u64 = args.first().and_then(|s| s.parse().ok()).unwrap_or(10);
    let pcap = args.get(1).map(std::path::PathBuf::from);
    let (mut xapp, xstats) = XApp::listen(
        &rt(),
        "127.0.0.1:0".parse().unwrap(),
        XAppConfig {
            pcap,
            ..Default::default()
        },
    )
    .expect("listen");
    let (mut node, nstats) =
        E2Node::connect(&rt(), xapp.local_addr(), NodeConfig::default()).expect("connect");
    let consumer = std::thread::spawn(move || {
        let mut n = 0;
        while xapp.next_report().expect("next").is_some() {
            n += 1;
        }
        n
    });
    for k in 0..50 {
        node.send_report(&sample_report(k, (k as usize * 7) % 40))
            .expect("send");
        if pace_ms > 0 {
            std::thread::sleep(Duration::from_millis(pace_ms));
        }
    }
    node.finish().expect("finish");
    let n = consumer.join().expect("consumer");
    let s = xstats.snapshot().summary(Some(&nstats.snapshot()));
    println!(
        "reports={n} pace_ms={pace_ms} {}",
        serde_json::to_string(&s).unwrap()
    );
}

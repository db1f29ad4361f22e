//! One E2 node serving every bistatic pair of a multistatic gNB, over a real
//! loopback link: each CPI carries one report per pair (SM-SENS `pairId`,
//! each with its own geometry), numbered by the node (`sequence` +1 per
//! report, so several reports share a CPI and none shares a sequence). The
//! xApp delivers them in order and its stream accounting counts neither a
//! loss nor a restart for reports that share a CPI; a report that does go
//! missing is still one lost.

use isac_e2::vectors::sample_report;
use isac_e2::{E2Node, NodeConfig, XApp, XAppConfig};
use isac_runtime::{DetectionSink, DetectionSource};
use isac_types::{BistaticGeometry, DetectionReport, Vec3};
use std::net::SocketAddr;
use std::time::Duration;

fn rt() -> isac_runtime::rt::Handle {
    isac_runtime::rt::handle().expect("runtime")
}

fn any_port() -> SocketAddr {
    "127.0.0.1:0".parse().unwrap()
}

fn quick_node() -> NodeConfig {
    NodeConfig {
        backoff_initial: Duration::from_millis(20),
        backoff_max: Duration::from_millis(200),
        ..NodeConfig::default()
    }
}

const PAIRS: u16 = 3;

/// Pair `k`'s report of CPI `cpi`: the node's `seq`-th report, the pair's
/// own UE, `n` detections.
fn pair_report(cpi: u64, k: u16, seq: u64, n: usize) -> DetectionReport {
    let mut r = sample_report(seq, n);
    r.cpi = 1000 + cpi;
    r.t = 0.32 + 0.64 * cpi as f64;
    r.pair = Some(k);
    let ue = [
        Vec3::new(120.5, -3.25, 1.5),
        Vec3::new(-40.0, 95.0, 1.5),
        Vec3::new(10.0, -110.0, 12.0),
    ][usize::from(k - 1)];
    r.geometry = BistaticGeometry::new(r.geometry.gnb_m, ue);
    r
}

/// Every pair's report of CPIs 0..cpis, in pair order, numbered over the
/// node; pair 2 of CPI 4 has enough detections to be split over several
/// indications.
fn reports(cpis: u64) -> Vec<DetectionReport> {
    let mut v = vec![];
    for cpi in 0..cpis {
        for k in 1..=PAIRS {
            let n = if (cpi, k) == (4, 2) {
                3000
            } else {
                ((cpi as usize) * 5 + usize::from(k)) % 30
            };
            v.push(pair_report(cpi, k, v.len() as u64, n));
        }
    }
    v
}

fn run(sent: &[DetectionReport]) -> (Vec<DetectionReport>, isac_e2::NodeStats, isac_e2::XAppStats) {
    let (mut xapp, xstats) = XApp::listen(&rt(), any_port(), XAppConfig::default()).unwrap();
    let (mut node, nstats) = E2Node::connect(&rt(), xapp.local_addr(), quick_node()).unwrap();
    assert!(node.is_subscribed());
    let consumer = std::thread::spawn(move || {
        let mut got = Vec::new();
        while let Some(r) = xapp.next_report().unwrap() {
            got.push(r);
        }
        got
    });
    for r in sent {
        node.send_report(r).unwrap();
    }
    node.finish().unwrap();
    let got = consumer.join().unwrap();
    (got, nstats.snapshot(), xstats.snapshot())
}

#[test]
fn every_pairs_report_of_a_cpi_arrives_in_order_and_none_counts_lost() {
    let sent = reports(12);
    let (got, n, x) = run(&sent);
    // Identical, in order: pairs 1, 2, 3 of each CPI, their own geometry.
    assert_eq!(got, sent);
    assert!(got.chunks(3).all(|c| c.iter().all(|r| r.cpi == c[0].cpi)));
    assert_eq!(
        got.iter().take(6).map(|r| r.pair).collect::<Vec<_>>(),
        [1, 2, 3, 1, 2, 3].map(Some)
    );
    assert_ne!(got[0].geometry, got[1].geometry);
    assert_eq!(n.split_reports, 1);
    assert_eq!((n.reports, n.lost_cpis), (36, 0), "{n:?}");
    assert_eq!(
        (x.reports, x.lost_cpis, x.restarts, x.incomplete_reports),
        (36, 0, 0, 0),
        "{x:?}"
    );
    let s = x.summary(Some(&n));
    assert!(!x.lost_data(), "{s:?}");
}

/// Pair 2's report of CPI 7 never reaches the node (the PHY lost it): the
/// xApp counts exactly that one report lost, the other two of CPI 7 arrive.
#[test]
fn a_missing_pair_report_is_one_lost_report_and_no_restart() {
    let mut sent = reports(10);
    let gone = sent.remove(7 * 3 + 1);
    assert_eq!((gone.cpi, gone.pair), (1007, Some(2)));
    let (got, n, x) = run(&sent);
    assert_eq!(got, sent);
    assert_eq!(n.reports, 29);
    assert_eq!((x.reports, x.lost_cpis, x.restarts), (29, 1, 0), "{x:?}");
    let cpi7: Vec<_> = got
        .iter()
        .filter(|r| r.cpi == 1007)
        .map(|r| r.pair)
        .collect();
    assert_eq!(cpi7, vec![Some(1), Some(3)]);
}

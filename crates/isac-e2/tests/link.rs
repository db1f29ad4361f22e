//! The two endpoints over real loopback sockets.
use isac_e2::codec::*;
use isac_e2::vectors::sample_report;
use isac_e2::{E2Node, NodeConfig, Transport, XApp, XAppConfig};
use isac_runtime::{DetectionSink, DetectionSource};
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::Duration;

/// The process's one runtime, which the E2 ends spawn onto.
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

fn init_log() {
    let _ = tracing_subscriber::fmt()
        .with_test_writer()
        .with_env_filter("isac_e2=info")
        .try_init();
}

#[test]
fn fifty_reports_arrive_identical_and_in_order() {
    init_log();
    let dir = tempfile::tempdir().unwrap();
    let pcap = dir.path().join("e2.pcap");
    let (mut xapp, xstats) = XApp::listen(
        &rt(),
        any_port(),
        XAppConfig {
            pcap: Some(pcap.clone()),
            ..Default::default()
        },
    )
    .unwrap();
    let (mut node, nstats) = E2Node::connect(&rt(), xapp.local_addr(), quick_node()).unwrap();
    assert!(node.is_subscribed());
    let sent: Vec<_> = (0..50)
        .map(|k| sample_report(k, (k as usize * 7) % 40))
        .collect();
    let consumer = std::thread::spawn(move || {
        let mut got = Vec::new();
        while let Some(r) = xapp.next_report().unwrap() {
            got.push(r);
        }
        got
    });
    for r in &sent {
        node.send_report(r).unwrap();
    }
    node.finish().unwrap();
    let got = consumer.join().unwrap();
    assert_eq!(got, sent);
    let (n, x) = (nstats.snapshot(), xstats.snapshot());
    assert_eq!(
        (n.reports, n.lost_cpis, n.indications),
        (50, 0, 51),
        "{n:?}"
    );
    assert_eq!(
        (x.reports, x.lost_cpis, x.indications),
        (50, 0, 51),
        "{x:?}"
    );
    let s = x.summary(Some(&n));
    assert!(
        s.latency_ms_median.unwrap() >= 0.0
            && s.latency_ms_p95.unwrap() >= s.latency_ms_median.unwrap()
    );
    assert!(std::fs::metadata(&pcap).unwrap().len() > 24);
}

#[test]
fn a_report_over_32_kib_is_split_and_reassembled() {
    let (mut xapp, xstats) = XApp::listen(&rt(), any_port(), XAppConfig::default()).unwrap();
    let (mut node, nstats) = E2Node::connect(&rt(), xapp.local_addr(), quick_node()).unwrap();
    let big = sample_report(0, 3000);
    node.send_report(&big).unwrap();
    node.finish().unwrap();
    assert_eq!(xapp.next_report().unwrap().unwrap(), big);
    assert!(xapp.next_report().unwrap().is_none());
    let n = nstats.snapshot();
    assert_eq!(n.split_reports, 1);
    assert!(n.indications > 5, "{n:?}");
    assert_eq!(xstats.snapshot().reports, 1);
}

/// Collect reports until `n` arrived or the timeout.
fn take(xapp: &mut isac_e2::XAppSource, n: usize) -> Vec<isac_types::DetectionReport> {
    let mut got = Vec::new();
    while got.len() < n {
        match xapp.next_report_timeout(Duration::from_secs(5)).unwrap() {
            Some(r) => got.push(r),
            None => break,
        }
    }
    got
}

#[test]
fn node_killed_and_restarted_reregisters_and_every_cpi_is_accounted_for() {
    init_log();
    let (mut xapp, xstats) = XApp::listen(&rt(), any_port(), XAppConfig::default()).unwrap();
    let addr = xapp.local_addr();
    let (mut node, _) = E2Node::connect(&rt(), addr, quick_node()).unwrap();
    for k in 0..20 {
        node.send_report(&sample_report(k, 2)).unwrap();
    }
    let first = take(&mut xapp, 20);
    node.kill(); // crash: no end of stream
                 // The restarted gNB goes on with its sequence; some CPIs happened while it was down.
    let (mut node, nstats) = E2Node::connect(&rt(), addr, quick_node()).unwrap();
    assert!(node.is_subscribed());
    for k in 25..50 {
        node.send_report(&sample_report(k, 2)).unwrap();
    }
    node.finish().unwrap();
    let mut rest = Vec::new();
    while let Some(r) = xapp.next_report().unwrap() {
        rest.push(r);
    }
    let x = xstats.snapshot();
    let delivered = first.len() + rest.len();
    assert_eq!(delivered as u64 + x.lost_cpis, 50, "{x:?}");
    assert_eq!(x.lost_cpis, 5);
    assert_eq!(x.reconnects, 1, "the xApp saw the node set up again");
    assert_eq!(x.subscriptions, 2, "and subscribed again");
    assert_eq!(nstats.snapshot().lost_cpis, 0);
    let seqs: Vec<u64> = first.iter().chain(&rest).map(|r| r.sequence).collect();
    assert!(seqs.windows(2).all(|w| w[0] < w[1]));
}

#[test]
fn xapp_killed_and_restarted_node_reconnects_and_every_cpi_is_accounted_for() {
    init_log();
    let (mut xapp, _) = XApp::listen(&rt(), any_port(), XAppConfig::default()).unwrap();
    let addr = xapp.local_addr();
    let (mut node, nstats) = E2Node::connect(&rt(), addr, quick_node()).unwrap();
    for k in 0..20 {
        node.send_report(&sample_report(k, 1)).unwrap();
    }
    let first = take(&mut xapp, 20);
    assert_eq!(first.len(), 20);
    xapp.kill();
    // While the xApp is down the node goes on: those CPIs are lost, and counted.
    for k in 20..30 {
        node.send_report(&sample_report(k, 1)).unwrap();
        std::thread::sleep(Duration::from_millis(5));
    }
    let (mut xapp2, xstats2) = XApp::listen(&rt(), addr, XAppConfig::default()).unwrap();
    assert!(
        node.wait_subscribed(Duration::from_secs(5)),
        "node re-registered and was resubscribed"
    );
    for k in 30..50 {
        node.send_report(&sample_report(k, 1)).unwrap();
    }
    node.finish().unwrap();
    let mut second = Vec::new();
    while let Some(r) = xapp2.next_report().unwrap() {
        second.push(r);
    }
    let n = nstats.snapshot();
    let x2 = xstats2.snapshot();
    assert!(n.reconnects >= 1, "{n:?}");
    assert_eq!(n.setups, 2);
    assert_eq!(n.subscriptions, 2);
    // The restarted xApp's view covers the whole stream ...
    assert_eq!(second.len() as u64 + x2.lost_cpis, 50, "{x2:?}");
    // ... and across both instances every CPI was delivered once or lost.
    let mut seqs: Vec<u64> = first.iter().chain(&second).map(|r| r.sequence).collect();
    let all = seqs.len();
    seqs.dedup();
    assert_eq!(seqs.len(), all, "no CPI delivered twice");
    assert!(
        second.iter().all(|r| r.sequence >= 30),
        "the last 20 arrived after resubscription"
    );
    assert_eq!(second.len(), 20);
    assert!(
        n.lost_cpis >= 1 && first.len() as u64 + second.len() as u64 + n.lost_cpis <= 50,
        "{n:?}"
    );
}

// ---- raw-byte tests against the node, mini-redis style: a fake RIC on a
// plain socket speaking length-prefixed frames.

fn read_frame(s: &mut TcpStream) -> Option<Vec<u8>> {
    let mut len = [0u8; 4];
    s.read_exact(&mut len).ok()?;
    let mut b = vec![0; u32::from_be_bytes(len) as usize];
    s.read_exact(&mut b).ok()?;
    Some(b)
}

fn write_frame(s: &mut TcpStream, b: &[u8]) {
    s.write_all(&(b.len() as u32).to_be_bytes()).unwrap();
    s.write_all(b).unwrap();
}

fn fake_ric_setup(s: &mut TcpStream) -> E2SetupRequest {
    let E2apPdu::E2SetupRequest(req) = E2apPdu::decode(&read_frame(s).unwrap()).unwrap() else {
        panic!("not setup")
    };
    let resp = E2apPdu::E2SetupResponse(E2SetupResponse {
        transaction_id: req.transaction_id,
        ric_id: GlobalRicId {
            plmn: Plmn::TEST,
            ric_id: 1,
        },
        accepted: vec![(req.ran_functions[0].id, 1)],
        rejected: vec![],
        component_acks: ComponentConfigAdditionAck::all_succeeded(&req.components),
    });
    write_frame(s, &resp.encode());
    req
}

fn subscribe(s: &mut TcpStream, rid: RicRequestId) {
    let sub = E2apPdu::RicSubscriptionRequest(RicSubscriptionRequest {
        request_id: rid,
        ran_function_id: 1,
        event_trigger: isac_e2::smsens::EventTrigger::EveryCpi.encode(),
        actions: vec![RicActionToBeSetup {
            id: 7,
            action_type: RicActionType::Report,
            definition: None,
            subsequent: None,
        }],
    });
    write_frame(s, &sub.encode());
    let E2apPdu::RicSubscriptionResponse(r) = E2apPdu::decode(&read_frame(s).unwrap()).unwrap()
    else {
        panic!()
    };
    assert_eq!(r.admitted, vec![7]);
}

#[test]
fn node_answers_garbage_and_wrong_procedures_with_error_indications_and_honours_delete() {
    init_log();
    let l = std::net::TcpListener::bind(any_port()).unwrap();
    let addr = l.local_addr().unwrap();
    let ric = std::thread::spawn(move || {
        let (mut s, _) = l.accept().unwrap();
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        fake_ric_setup(&mut s);
        let rid = RicRequestId {
            requestor: 5,
            instance: 9,
        };
        subscribe(&mut s, rid);
        // Garbage APER.
        write_frame(&mut s, &[0xFF, 0x13, 0x37]);
        let E2apPdu::ErrorIndication(e) = E2apPdu::decode(&read_frame(&mut s).unwrap()).unwrap()
        else {
            panic!()
        };
        assert!(e.cause.is_some());
        // A procedure outside the subset (RIC Control, code 4).
        let mut b = E2apPdu::RicSubscriptionDeleteRequest(RicSubscriptionRef {
            request_id: rid,
            ran_function_id: 1,
        })
        .encode();
        b[1] = 4;
        write_frame(&mut s, &b);
        let E2apPdu::ErrorIndication(e) = E2apPdu::decode(&read_frame(&mut s).unwrap()).unwrap()
        else {
            panic!()
        };
        assert_eq!(
            e.cause,
            Some(Cause::Protocol(CauseProtocol::AbstractSyntaxErrorReject))
        );
        // The subscription still works: one indication.
        let E2apPdu::RicIndication(i) = E2apPdu::decode(&read_frame(&mut s).unwrap()).unwrap()
        else {
            panic!()
        };
        assert_eq!(i.action_id, 7);
        // Delete.
        write_frame(
            &mut s,
            &E2apPdu::RicSubscriptionDeleteRequest(RicSubscriptionRef {
                request_id: rid,
                ran_function_id: 1,
            })
            .encode(),
        );
        let p = E2apPdu::decode(&read_frame(&mut s).unwrap()).unwrap();
        assert!(
            matches!(p, E2apPdu::RicSubscriptionDeleteResponse(_)),
            "{p:?}"
        );
        s
    });
    let (mut node, stats) = E2Node::connect(&rt(), addr, quick_node()).unwrap();
    // Wait for the fake RIC to have sent its two bad PDUs.
    std::thread::sleep(Duration::from_millis(300));
    node.send_report(&sample_report(0, 1)).unwrap();
    let _s = ric.join().unwrap();
    // After the delete, reports are counted lost, not sent.
    std::thread::sleep(Duration::from_millis(100));
    node.send_report(&sample_report(1, 1)).unwrap();
    node.send_report(&sample_report(2, 1)).unwrap();
    node.finish().unwrap();
    let st = stats.snapshot();
    assert_eq!(st.malformed, 2, "{st:?}");
    assert_eq!(st.deletes, 1);
    assert_eq!(st.indications, 1);
    assert_eq!(st.lost_cpis, 2);
}

#[test]
fn a_4_gib_length_prefix_or_a_truncated_frame_closes_the_connection_without_allocating() {
    init_log();
    let (xapp, xstats) = XApp::listen(&rt(), any_port(), XAppConfig::default()).unwrap();
    let mut s = TcpStream::connect(xapp.local_addr()).unwrap();
    s.write_all(&u32::MAX.to_be_bytes()).unwrap();
    s.write_all(&[0u8; 16]).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let mut buf = [0u8; 8];
    assert!(
        matches!(s.read(&mut buf), Ok(0) | Err(_)),
        "closed by the xApp"
    );
    // Truncated: a prefix of 100 with 10 octets, then close.
    let mut s = TcpStream::connect(xapp.local_addr()).unwrap();
    s.write_all(&100u32.to_be_bytes()).unwrap();
    s.write_all(&[0u8; 10]).unwrap();
    drop(s);
    // Garbage APER inside a valid frame is answered with an Error Indication.
    let mut s = TcpStream::connect(xapp.local_addr()).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    write_frame(&mut s, &[0x12, 0x34, 0x56, 0x78, 0x9A]);
    let p = E2apPdu::decode(&read_frame(&mut s).unwrap()).unwrap();
    assert!(matches!(p, E2apPdu::ErrorIndication(_)), "{p:?}");
    std::thread::sleep(Duration::from_millis(200));
    let x = xstats.snapshot();
    assert_eq!(x.framing_errors, 2, "{x:?}");
    assert_eq!(x.malformed, 1);
    xapp.shutdown();
}

#[test]
fn sctp_link_where_the_kernel_offers_it() {
    if let Err(e) = isac_e2::transport::sctp_available() {
        eprintln!("SKIP sctp_link_where_the_kernel_offers_it: this kernel has no SCTP ({e})");
        return;
    }
    let cfg = XAppConfig {
        transport: Transport::Sctp,
        ..Default::default()
    };
    let (mut xapp, _) = XApp::listen(&rt(), any_port(), cfg).unwrap();
    let (mut node, _) = E2Node::connect(
        &rt(),
        xapp.local_addr(),
        NodeConfig {
            transport: Transport::Sctp,
            ..quick_node()
        },
    )
    .unwrap();
    let sent: Vec<_> = (0..10).map(|k| sample_report(k, 3)).collect();
    for r in &sent {
        node.send_report(r).unwrap();
    }
    node.finish().unwrap();
    let mut got = Vec::new();
    while let Some(r) = xapp.next_report().unwrap() {
        got.push(r);
    }
    assert_eq!(got, sent);
}

#[test]
fn tshark_dissects_the_pcap_as_e2ap() {
    if std::process::Command::new("tshark")
        .arg("--version")
        .output()
        .is_err()
    {
        eprintln!("SKIP tshark_dissects_the_pcap_as_e2ap: tshark is not installed (CI installs it: apt-get install -y tshark)");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let pcap = dir.path().join("e2.pcap");
    let (mut xapp, _) = XApp::listen(
        &rt(),
        any_port(),
        XAppConfig {
            pcap: Some(pcap.clone()),
            ..Default::default()
        },
    )
    .unwrap();
    let (mut node, _) = E2Node::connect(&rt(), xapp.local_addr(), quick_node()).unwrap();
    for k in 0..3 {
        node.send_report(&sample_report(k, 2)).unwrap();
    }
    node.finish().unwrap();
    while xapp.next_report().unwrap().is_some() {}
    xapp.shutdown();
    let out = std::process::Command::new("tshark")
        .args([
            "-r",
            pcap.to_str().unwrap(),
            "-T",
            "fields",
            "-e",
            "e2ap.procedureCode",
            "-e",
            "_ws.col.Protocol",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let codes: Vec<&str> = text
        .lines()
        .map(|l| l.split('\t').next().unwrap_or(""))
        .collect();
    assert!(text.lines().all(|l| l.contains("E2AP")), "{text}");
    // setup, setup response, subscription, response, 3 + 1 indications.
    for want in ["1", "8", "5"] {
        assert!(codes.contains(&want), "procedure {want} missing: {text}");
    }
    assert_eq!(codes.iter().filter(|c| **c == "5").count(), 4, "{text}");
}

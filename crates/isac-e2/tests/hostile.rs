//! The xApp against restarts, silent peers, shutdown and corrupted
//! indications, over real loopback sockets (port 0). Every wait is on a
//! condition with a deadline.
use isac_e2::codec::*;
use isac_e2::smsens::{self, IndicationHeader, IndicationMessage, SplitPolicy};
use isac_e2::vectors::sample_report;
use isac_e2::{integrity, E2Node, NodeConfig, XApp, XAppConfig, XAppSource, XAppStats};
use isac_runtime::{DetectionSink, DetectionSource};
use isac_types::DetectionReport;
use rand::{Rng, SeedableRng};
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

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

/// Wait until `cond` holds, at most `limit`; whether it did.
fn wait_for(limit: Duration, mut cond: impl FnMut() -> bool) -> bool {
    let end = Instant::now() + limit;
    while Instant::now() < end {
        if cond() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    cond()
}

/// Reports (with their stream epoch) until the source ends; bounded.
fn drain(xapp: &mut XAppSource, max: usize) -> Vec<(DetectionReport, u64)> {
    let mut got = Vec::new();
    while got.len() < max {
        match xapp.next_report_timeout(Duration::from_secs(10)).unwrap() {
            Some(r) => got.push((r, xapp.stream_epoch())),
            None => break,
        }
    }
    got
}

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

fn read_pdu(s: &mut TcpStream) -> E2apPdu {
    E2apPdu::decode(&read_frame(s).expect("a frame from the xApp")).expect("a valid PDU")
}

/// A hand-driven E2 node on a plain socket: E2 Setup as `gnb_id`; the
/// xApp's answer.
fn fake_node_setup(addr: SocketAddr, gnb_id: u32) -> (TcpStream, E2apPdu) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    let setup = E2apPdu::E2SetupRequest(E2SetupRequest {
        transaction_id: 1,
        node_id: GlobalE2NodeId::gnb(Plmn::TEST, gnb_id, 22),
        ran_functions: vec![RanFunction {
            id: 1,
            definition: smsens::RanFunctionDefinition::default().encode(),
            revision: 1,
            oid: smsens::SM_SENS_OID.into(),
        }],
        components: vec![ComponentConfigAddition {
            interface_type: ComponentInterfaceType::Ng,
            component_id: ComponentId::Ng {
                amf_name: "fake-amf".into(),
            },
            request_part: Vec::new(),
            response_part: Vec::new(),
        }],
    });
    write_frame(&mut s, &setup.encode());
    let answer = read_pdu(&mut s);
    (s, answer)
}

/// Set up and confirm the subscription; its request id.
fn fake_node_subscribed(addr: SocketAddr, gnb_id: u32) -> (TcpStream, RicRequestId) {
    let (mut s, answer) = fake_node_setup(addr, gnb_id);
    assert!(matches!(answer, E2apPdu::E2SetupResponse(_)), "{answer:?}");
    let E2apPdu::RicSubscriptionRequest(req) = read_pdu(&mut s) else {
        panic!("no subscription request")
    };
    let resp = E2apPdu::RicSubscriptionResponse(RicSubscriptionResponse {
        request_id: req.request_id,
        ran_function_id: req.ran_function_id,
        admitted: vec![1],
        not_admitted: None,
    });
    write_frame(&mut s, &resp.encode());
    (s, req.request_id)
}

fn indication(rid: RicRequestId, sn: u16, h: &IndicationHeader, m: &IndicationMessage) -> E2apPdu {
    let header = h.encode();
    let message = integrity::seal(&header, m);
    E2apPdu::RicIndication(RicIndication {
        request_id: rid,
        ran_function_id: 1,
        action_id: 1,
        sn: Some(sn),
        indication_type: RicIndicationType::Report,
        header,
        message,
        call_process_id: None,
    })
}

#[test]
fn a_restarted_node_streaming_from_t0_is_a_new_stream_epoch_and_every_report_arrives() {
    init_log();
    let (mut xapp, xstats) = XApp::listen(&rt(), any_port(), XAppConfig::default()).unwrap();
    let addr = xapp.local_addr();
    let n = 20;
    let (mut node, _) = E2Node::connect(&rt(), addr, quick_node()).unwrap();
    assert!(node.wait_subscribed(Duration::from_secs(10)));
    let sent: Vec<_> = (0..n).map(|k| sample_report(k, 2)).collect();
    for r in &sent {
        node.send_report(r).unwrap();
    }
    let first = drain(&mut xapp, n as usize);
    node.kill(); // crash: no end of stream
                 // The restarted gNB starts over: sequence 0, t = 0.32 s again.
    let (mut node, nstats) = E2Node::connect(&rt(), addr, quick_node()).unwrap();
    assert!(node.wait_subscribed(Duration::from_secs(10)));
    for r in &sent {
        node.send_report(r).unwrap();
    }
    node.finish().unwrap();
    let second = drain(&mut xapp, 2 * n as usize);
    assert!(xapp.is_ended());
    let x = xstats.snapshot();
    let got: Vec<_> = first.iter().map(|(r, _)| r.clone()).collect();
    assert_eq!(got, sent, "the first stream whole");
    let got: Vec<_> = second.iter().map(|(r, _)| r.clone()).collect();
    assert_eq!(got, sent, "the second stream whole");
    assert!(first.iter().all(|(_, e)| *e == 0));
    assert!(
        second.iter().all(|(_, e)| *e == 1),
        "the restart is epoch 1"
    );
    assert_eq!((x.reports, x.lost_cpis, x.restarts), (40, 0, 1), "{x:?}");
    assert_eq!(x.reconnects, 1, "{x:?}");
    assert_eq!(nstats.snapshot().lost_cpis, 0);
    // Within each epoch the consumer's clock only goes forward.
    for stream in [&first, &second] {
        assert!(stream.windows(2).all(|w| w[0].0.t < w[1].0.t));
    }
    assert!(!x.lost_data(), "{x:?}");
    let s = x.summary(None);
    assert_eq!((s.restarts, s.reports), (1, 40));
}

#[test]
fn eight_silent_nodes_after_setup_do_not_lock_out_the_real_one() {
    init_log();
    let cfg = XAppConfig {
        idle_timeout: Duration::from_millis(1500),
        ..XAppConfig::default()
    };
    assert_eq!(cfg.max_connections, 8);
    let (mut xapp, xstats) = XApp::listen(&rt(), any_port(), cfg).unwrap();
    let addr = xapp.local_addr();
    let mut idle: Vec<TcpStream> = (0..8)
        .map(|k| fake_node_subscribed(addr, 100 + k).0)
        .collect();
    assert!(wait_for(Duration::from_secs(10), || xstats
        .snapshot()
        .subscriptions
        == 8));
    // Every slot is taken by a silent peer when the real gNB arrives.
    let (mut node, nstats) = E2Node::connect(&rt(), addr, quick_node()).unwrap();
    assert!(
        node.wait_subscribed(Duration::from_secs(20)),
        "the real node got in: {:?}",
        xstats.snapshot()
    );
    let sent: Vec<_> = (0..30).map(|k| sample_report(k, 3)).collect();
    for r in &sent {
        node.send_report(r).unwrap();
    }
    node.finish().unwrap();
    let got: Vec<_> = drain(&mut xapp, 30).into_iter().map(|(r, _)| r).collect();
    assert_eq!(got, sent, "every CPI of the real node delivered");
    let x = xstats.snapshot();
    assert_eq!((x.lost_cpis, x.reports), (0, 30), "{x:?}");
    assert_eq!(nstats.snapshot().lost_cpis, 0);
    // The first silent peer closed frees the slot the node takes; the
    // others follow within their own timeouts.
    assert!(
        wait_for(Duration::from_secs(10), || xstats.snapshot().closed_idle
            >= 8),
        "the silent peers were closed: {:?}",
        xstats.snapshot()
    );
    assert!(
        x.connections_refused >= 1,
        "the node was refused at first: {x:?}"
    );
    // The silent peers were really closed (EOF after any Error Indication).
    for s in &mut idle {
        let mut buf = [0u8; 256];
        let mut closed = false;
        for _ in 0..16 {
            match s.read(&mut buf) {
                Ok(0) | Err(_) => {
                    closed = true;
                    break;
                }
                Ok(_) => continue,
            }
        }
        assert!(closed);
    }
    let s = xstats.snapshot().summary(None);
    assert!(s.closed_idle >= 8 && s.connections_refused >= 1);
}

#[test]
fn a_second_association_of_one_node_identity_is_refused_with_a_setup_failure() {
    init_log();
    let (_xapp, xstats) = XApp::listen(&rt(), any_port(), XAppConfig::default()).unwrap();
    let addr = _xapp.local_addr();
    let (_held, _) = fake_node_subscribed(addr, 42);
    let (_dup, answer) = fake_node_setup(addr, 42);
    let E2apPdu::E2SetupFailure(f) = answer else {
        panic!("{answer:?}")
    };
    assert_eq!(f.cause, Cause::Misc(CauseMisc::ControlProcessingOverload));
    assert_eq!(f.time_to_wait, Some(TimeToWait::V1s));
    let (_other, answer) = fake_node_setup(addr, 43);
    assert!(matches!(answer, E2apPdu::E2SetupResponse(_)));
    assert!(
        wait_for(Duration::from_secs(10), || xstats.snapshot().setups == 2),
        "{:?}",
        xstats.snapshot()
    );
    assert_eq!(xstats.snapshot().connections_refused, 1);
}

#[test]
fn an_orderly_shutdown_deletes_the_subscription_and_ends_the_source() {
    init_log();
    let (mut xapp, xstats) = XApp::listen(&rt(), any_port(), XAppConfig::default()).unwrap();
    let (mut node, nstats) = E2Node::connect(&rt(), xapp.local_addr(), quick_node()).unwrap();
    assert!(node.wait_subscribed(Duration::from_secs(10)));
    let stop = xapp.shutdown_handle();
    let sent: Vec<_> = (0..5).map(|k| sample_report(k, 1)).collect();
    for r in &sent {
        node.send_report(r).unwrap();
    }
    let consumer = std::thread::spawn(move || {
        let mut got = Vec::new();
        // Bounded: the source ends after the shutdown.
        for _ in 0..100 {
            match xapp.next_report().unwrap() {
                Some(r) => got.push(r),
                None => break,
            }
        }
        (got, xapp.is_ended())
    });
    assert!(wait_for(Duration::from_secs(10), || xstats
        .snapshot()
        .reports
        == 5));
    stop.shutdown(); // as a Ctrl-C handler would
    let (got, ended) = consumer.join().unwrap();
    assert_eq!(got, sent);
    assert!(ended, "the source ended after the shutdown");
    assert!(wait_for(Duration::from_secs(10), || nstats
        .snapshot()
        .deletes
        == 1));
    let x: XAppStats = xstats.snapshot();
    assert_eq!(x.subscriptions_deleted, 1, "{x:?}");
    assert_eq!(x.summary(None).subscriptions_deleted, 1);
    node.kill();
}

#[test]
fn corrupted_indications_are_refused_by_the_codec_or_the_crc_never_delivered_wrong() {
    init_log();
    let (mut xapp, xstats) = XApp::listen(&rt(), any_port(), XAppConfig::default()).unwrap();
    let addr = xapp.local_addr();
    let (mut s, rid) = fake_node_subscribed(addr, 7);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(26);
    let total = 41u64;
    let sent: Vec<_> = (0..total).map(|k| sample_report(k, 4)).collect();
    for (k, r) in sent.iter().enumerate() {
        let parts = smsens::split_report(r, 1, 0, SplitPolicy::default()).unwrap();
        assert_eq!(parts.len(), 1);
        let (h, m) = &parts[0];
        let mut bytes = indication(rid, k as u16, h, m).encode();
        // Overwrite 1..=6 random octets, each with a different value.
        for _ in 0..rng.gen_range(1..=6) {
            let at = rng.gen_range(0..bytes.len());
            bytes[at] ^= rng.gen_range(1..=255u8);
        }
        write_frame(&mut s, &bytes);
    }
    // Then intact reports (the refused ones count as the gap before them)
    // and an intact end of stream.
    let intact: Vec<_> = (total..total + 4).map(|k| sample_report(k, 4)).collect();
    for r in &intact {
        let (h, m) = smsens::split_report(r, 1, 0, SplitPolicy::default())
            .unwrap()
            .remove(0);
        write_frame(&mut s, &indication(rid, r.sequence as u16, &h, &m).encode());
    }
    let (h, _) = smsens::split_report(&sample_report(total + 4, 0), 1, 0, SplitPolicy::default())
        .unwrap()
        .remove(0);
    let end = IndicationMessage::EndOfStream {
        next_sequence: total + 4,
        reports: total + 4,
        lost_cpis: 0,
    };
    write_frame(&mut s, &indication(rid, 999, &h, &end).encode());
    let got = drain(&mut xapp, 2 * total as usize);
    assert!(xapp.is_ended());
    let x = xstats.snapshot();
    let mut seen = std::collections::HashSet::new();
    let (corrupted, tail): (Vec<_>, Vec<_>) = got
        .into_iter()
        .map(|(r, _)| r)
        .partition(|r| r.sequence < total);
    assert_eq!(tail, intact, "the intact reports after them all arrive");
    let got = corrupted;
    for r in &got {
        assert_eq!(
            r, &sent[r.sequence as usize],
            "delivered with a wrong payload"
        );
        assert!(seen.insert(r.sequence), "delivered twice");
    }
    let refused = x.malformed + x.integrity_failures + x.unexpected_pdus;
    eprintln!(
        "delivered {}, malformed {}, integrity {}, unexpected {}",
        got.len(),
        x.malformed,
        x.integrity_failures,
        x.unexpected_pdus
    );
    assert_eq!(got.len() as u64 + refused, total, "{x:?}");
    assert_eq!(
        got.len() as u64 + x.lost_cpis,
        total,
        "every refusal counted lost: {x:?}"
    );
    assert!(
        x.integrity_failures > 0,
        "the CRC caught what the codec let through: {x:?}"
    );
    assert!(x.lost_data() && x.saw_bad_input());
}

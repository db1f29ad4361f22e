//! The node's KPM RAN function against a hand-driven RIC on a loopback
//! socket that behaves as FlexRIC's nearRT-RIC with its KPM monitor does:
//! it accepts both RAN functions, subscribes RAN function 2 with the
//! monitor's action definition (format 4, FlexRIC's dialect), and reads
//! the node's KPM indications. Every PDU the node sends passes the
//! FlexRIC strict check.
use isac_e2::codec::*;
use isac_e2::kpm::message::{IndicationMessage, Record};
use isac_e2::kpm::pyval::flexric_monitor_action;
use isac_e2::kpm::{self, Dialect, EventTrigger, IndicationHeader, RanFunctionDescription};
use isac_e2::vectors::sample_report;
use isac_e2::{E2Node, NodeConfig};
use isac_runtime::DetectionSink;
use std::io::{Read, Write};
use std::net::TcpListener;
use std::time::Duration;

fn read_frame(s: &mut std::net::TcpStream) -> Vec<u8> {
    let mut len = [0u8; 4];
    s.read_exact(&mut len).expect("a frame from the node");
    let mut b = vec![0; u32::from_be_bytes(len) as usize];
    s.read_exact(&mut b).unwrap();
    b
}

fn write_pdu(s: &mut std::net::TcpStream, p: &E2apPdu) {
    let b = p.encode();
    s.write_all(&(b.len() as u32).to_be_bytes()).unwrap();
    s.write_all(&b).unwrap();
}

/// A PDU from the node, refused as FlexRIC's asserting build would.
fn strict(s: &mut std::net::TcpStream) -> E2apPdu {
    let b = read_frame(s);
    E2apPdu::decode_strict(&b, Strictness::FlexRic)
        .unwrap_or_else(|e| panic!("FlexRIC would abort: {e}"))
}

/// colletStartTime as FlexRIC's KPM v03.00 plugin reads it from a format-1
/// header: the 8 octets after the header's first (bit-field) octet,
/// `memcpy`d into a little-endian u64 (`octet_string_to_int_64`), then its
/// `ntohll` (`dec_ric_ind_hdr_frm_1.c`), which byte-swaps each 32-bit half
/// in place.
fn flexric_collect_start(header: &[u8]) -> u64 {
    let x = u64::from_le_bytes(header[1..9].try_into().unwrap());
    let x1 = u32::from_be((x >> 32) as u32) as u64;
    let x2 = u32::from_be(x as u32) as u64;
    x1 << 32 | x2
}

fn unix_us() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_micros() as u64
}

#[test]
fn a_flexric_style_kpm_monitor_subscription_gets_kpm_indications_per_report() {
    monitor_gets_kpm_indications(false);
}

/// `offer_smsens: false` (`isac gnb --kpm-only`): what a stock nearRT-RIC
/// accepts. Its setup handler asserts on a RAN function it has no plugin
/// for, which the default setup (SM-SENS as function 1) hits.
#[test]
fn a_kpm_only_node_offers_what_a_stock_flexric_ric_accepts() {
    monitor_gets_kpm_indications(true);
}

fn monitor_gets_kpm_indications(kpm_only: bool) {
    let rt = isac_runtime::rt::handle().unwrap();
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    let ric = std::thread::spawn(move || {
        let (mut s, _) = listener.accept().unwrap();
        s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
        let E2apPdu::E2SetupRequest(setup) = strict(&mut s) else {
            panic!("E2 Setup first")
        };
        let ids: Vec<(u16, &str)> = setup
            .ran_functions
            .iter()
            .map(|f| (f.id, f.oid.as_str()))
            .collect();
        let stock = check_flexric_stock_ric(&setup);
        if kpm_only {
            assert_eq!(ids, vec![(2, kpm::KPM_OID)]);
            assert_eq!(stock, Ok(()));
        } else {
            assert_eq!(
                ids,
                vec![(1, isac_e2::smsens::SM_SENS_OID), (2, kpm::KPM_OID)]
            );
            let e = stock.unwrap_err();
            assert_eq!(e.function, "accept_ran_func");
            assert!(e.ie.starts_with("RANfunction-Item 1 "), "{e}");
        }
        let def = RanFunctionDescription::decode(&setup.ran_functions.last().unwrap().definition)
            .unwrap();
        assert_eq!(def.short_name, kpm::KPM_SHORT_NAME);
        assert_eq!(
            def.report_styles
                .iter()
                .map(|r| r.style)
                .collect::<Vec<_>>(),
            vec![1, 4]
        );
        write_pdu(
            &mut s,
            &E2apPdu::E2SetupResponse(E2SetupResponse {
                transaction_id: setup.transaction_id,
                ric_id: GlobalRicId {
                    plmn: Plmn::TEST,
                    ric_id: 0xABCDE,
                },
                accepted: setup
                    .ran_functions
                    .iter()
                    .map(|f| (f.id, f.revision))
                    .collect(),
                rejected: vec![],
                component_acks: ComponentConfigAdditionAck::all_succeeded(&setup.components),
            }),
        );
        let rid = RicRequestId {
            requestor: 7,
            instance: 1,
        };
        write_pdu(
            &mut s,
            &E2apPdu::RicSubscriptionRequest(RicSubscriptionRequest {
                request_id: rid,
                ran_function_id: 2,
                event_trigger: EventTrigger { period_ms: 1000 }.encode(),
                actions: vec![RicActionToBeSetup {
                    id: 0,
                    action_type: RicActionType::Report,
                    definition: Some(flexric_monitor_action().encode(Dialect::FlexRic)),
                    subsequent: None,
                }],
            }),
        );
        let E2apPdu::RicSubscriptionResponse(resp) = strict(&mut s) else {
            panic!("a subscription response")
        };
        assert_eq!(
            (resp.request_id, resp.ran_function_id, resp.admitted.clone()),
            (rid, 2, vec![0])
        );
        assert!(resp.not_admitted.is_none());
        // FlexRIC's monitor asks for a 1000 ms reporting period and the
        // reports are 0.64 s apart: the first two CPIs come in one
        // indication, the third at the end of the stream.
        let mut got = Vec::new();
        while got.len() < 2 {
            match strict(&mut s) {
                E2apPdu::RicIndication(ind) => {
                    assert_eq!(
                        (ind.request_id, ind.ran_function_id, ind.action_id),
                        (rid, 2, 0)
                    );
                    let h = IndicationHeader::decode_in(&ind.header, Dialect::FlexRic).unwrap();
                    // Our reading of FlexRIC's octet order is FlexRIC's.
                    assert_eq!(flexric_collect_start(&ind.header), h.collect_start);
                    let IndicationMessage::F3(ues) =
                        IndicationMessage::decode(&ind.message, Dialect::FlexRic).unwrap()
                    else {
                        panic!("format 3 for report style 4");
                    };
                    let items: Vec<_> = ues[0].1.data.iter().map(|d| d.record.clone()).collect();
                    assert_eq!(
                        ues[0].1.granularity_ms,
                        Some(640),
                        "the CPI is the granularity"
                    );
                    got.push((h.collect_start, items));
                }
                other => panic!("unexpected {}", other.name()),
            }
        }
        got
    });
    let cfg = NodeConfig {
        offer_smsens: !kpm_only,
        startup_wait: Duration::from_millis(300),
        backoff_initial: Duration::from_millis(20),
        ..NodeConfig::default()
    }
    .for_scenario(208, 0.64);
    let (mut node, stats) = E2Node::connect(&rt, addr, cfg).unwrap();
    // Wait for the KPM subscription (the node's own wait is SM-SENS's).
    let t0 = std::time::Instant::now();
    while stats.snapshot().kpm_subscriptions == 0 {
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "no KPM subscription"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let reports: Vec<_> = (0..3).map(|k| sample_report(k, k as usize + 1)).collect();
    // The chain's facts for each CPI: 25 ms of PHY, 8000 cells tested.
    let facts = isac_runtime::CpiFacts {
        phy_s: 0.025,
        cells_tested: 8000,
    };
    for r in &reports {
        node.send_report_with(r, facts).unwrap();
    }
    // KPM alone: the node's subscription is the KPM one.
    assert_eq!(node.is_subscribed(), kpm_only);
    node.finish().unwrap();
    let got = ric.join().unwrap();
    assert_eq!(
        got.iter().map(|(_, items)| items.len()).collect::<Vec<_>>(),
        vec![2, 1]
    );
    let now = unix_us();
    for (start_us, _) in &got {
        // Microseconds since the Unix epoch, as FlexRIC's monitor reads them
        // (it prints `now - collectStartTime` as the latency): recent.
        assert!(
            *start_us <= now && now - start_us < 60_000_000,
            "collectStartTime {start_us} read as FlexRIC does, now {now}"
        );
    }
    let records: Vec<_> = got.iter().flat_map(|(_, items)| items.clone()).collect();
    let pfa = reports[0].operating.pfa_nominal;
    for (r, rec) in reports.iter().zip(&records) {
        let n = r.detections.len() as u32;
        assert_eq!(
            rec[..6],
            vec![
                Record::Integer(n),
                Record::Integer(r.crossers as u32),
                Record::Integer(r.dropped as u32),
                Record::Real(pfa),
                Record::Real(r.crossers as f64 / 8000.0),
                Record::Integer(8000),
            ]
        );
        // The latency is the PHY's 25 ms plus the wait in the node (which a
        // loaded machine stretches, but never to 20 s).
        let Record::Real(latency_ms) = rec[6] else {
            panic!("latency is a real: {:?}", rec[6])
        };
        assert!((25.0..20_000.0).contains(&latency_ms), "{latency_ms}");
        assert_eq!(rec[7], Record::Integer(208));
        assert_eq!(rec.len(), 8);
    }
    let st = stats.snapshot();
    // With SM-SENS offered but never subscribed, each CPI is lost to it;
    // with KPM alone, its KPM measurement delivers it.
    let lost = if kpm_only { 0 } else { 3 };
    assert_eq!((st.kpm_indications, st.lost_cpis), (2, lost), "{st:?}");
}

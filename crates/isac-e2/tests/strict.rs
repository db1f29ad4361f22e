//! The FlexRIC strict check: it refuses what FlexRIC's asserting decoder
//! aborts on, naming the IE, and passes every PDU our endpoints send.
use isac_e2::codec::*;
use isac_e2::pcap;
use isac_e2::vectors::sample_report;
use isac_e2::{smsens, E2Node, NodeConfig, XApp, XAppConfig};
use isac_runtime::{DetectionSink, DetectionSource};
use std::time::Duration;

fn setup(request_part: Vec<u8>, response_part: Vec<u8>) -> E2apPdu {
    smsens::setup_request(
        1,
        GlobalE2NodeId::gnb(Plmn::TEST, 1, 22),
        1,
        (request_part, response_part),
    )
}

fn refusal(pdu: &E2apPdu) -> StrictError {
    let bytes = pdu.encode();
    // Valid ASN.1 either way: the plain decoder accepts it.
    assert_eq!(&E2apPdu::decode(&bytes).unwrap(), pdu);
    match E2apPdu::decode_strict(&bytes, Strictness::FlexRic) {
        Err(StrictDecodeError::Refused(e)) => e,
        other => panic!("expected a strict refusal, got {other:?}"),
    }
}

#[test]
fn the_old_e2_setup_with_empty_component_parts_is_refused_naming_the_ie() {
    let e = refusal(&setup(vec![], vec![]));
    assert_eq!(e.message, "E2setupRequest");
    assert_eq!(
        e.ie,
        "E2nodeComponentConfigAddition-Item[0].e2nodeComponentRequestPart"
    );
    assert_eq!(e.function, "e2ap_dec_setup_request");
    assert!(e.to_string().contains("size > 0"), "{e}");
    let e = refusal(&setup(vec![1], vec![]));
    assert_eq!(
        e.ie,
        "E2nodeComponentConfigAddition-Item[0].e2nodeComponentResponsePart"
    );
}

#[test]
fn the_node_e2_setup_passes_and_its_parts_are_sm_sens_encodings() {
    let (req, resp) = smsens::component_configuration();
    let pdu = setup(req.clone(), resp.clone());
    let bytes = pdu.encode();
    assert_eq!(
        E2apPdu::decode_strict(&bytes, Strictness::FlexRic).unwrap(),
        pdu
    );
    assert_eq!(
        smsens::RanFunctionDefinition::decode(&req).unwrap(),
        smsens::RanFunctionDefinition::default()
    );
    assert_eq!(
        smsens::ActionDefinition::decode(&resp).unwrap(),
        smsens::ActionDefinition::default()
    );
}

#[test]
fn other_flexric_rules_are_refused_with_their_ie() {
    // A RAN function id FlexRIC accepts at setup but aborts on later.
    let mut s = setup(vec![1], vec![1]);
    if let E2apPdu::E2SetupRequest(m) = &mut s {
        m.ran_functions[0].id = 300;
    }
    let e = refusal(&s);
    assert_eq!(e.ie, "RANfunction-Item[0].ranFunctionID");
    assert_eq!(e.function, "e2ap_dec_subscription_response");
    // An NG interface type with an F1 component id.
    let mut s = setup(vec![1], vec![1]);
    if let E2apPdu::E2SetupRequest(m) = &mut s {
        m.components[0].component_id = ComponentId::F1 { gnb_du_id: 7 };
    }
    assert_eq!(refusal(&s).ie, "E2nodeComponentConfigAddition-Item[0]");
    // An empty indication message.
    let ind = E2apPdu::RicIndication(RicIndication {
        request_id: RicRequestId {
            requestor: 1,
            instance: 1,
        },
        ran_function_id: 1,
        action_id: 1,
        sn: Some(3),
        indication_type: RicIndicationType::Report,
        header: vec![1, 2],
        message: vec![],
        call_process_id: None,
    });
    assert_eq!(refusal(&ind).ie, "RICindicationMessage");
    // Not-admitted actions: FlexRIC asserts criticality reject on items
    // the standard marks ignore.
    let resp = E2apPdu::RicSubscriptionResponse(RicSubscriptionResponse {
        request_id: RicRequestId {
            requestor: 1,
            instance: 1,
        },
        ran_function_id: 1,
        admitted: vec![1],
        not_admitted: Some(vec![(
            2,
            Cause::RicRequest(CauseRicRequest::ActionNotSupported),
        )]),
    });
    // We encode those items reject, as FlexRIC does, so ours pass...
    let ours = resp.encode();
    E2apPdu::decode_strict(&ours, Strictness::FlexRic).expect("our not-admitted list passes");
    // ...and the standard's `ignore` is refused: the item's header is its
    // id 16 (two aligned octets) then the criticality in the top two bits
    // of the next (reject 0b00, ignore 0b01).
    let at = ours
        .windows(3)
        .rposition(|w| w == [0x00, 0x10, 0x00])
        .expect("the not-admitted item's id and criticality");
    let mut standard = ours.clone();
    standard[at + 2] = 0x40;
    let Err(e) = E2apPdu::decode_strict(&standard, Strictness::FlexRic) else {
        panic!("the standard's ignore passed the strict check");
    };
    let e = e.to_string();
    assert!(
        e.contains("RICaction-NotAdmitted-Item[0]") && e.contains("criticality ignore"),
        "{e}"
    );
    assert!(E2apPdu::decode(&standard).is_ok(), "the ASN.1 allows it");
    // Messages FlexRIC aborts on whatever they carry.
    let e = refusal(&E2apPdu::ErrorIndication(ErrorIndication {
        cause: Some(Cause::Protocol(CauseProtocol::TransferSyntaxError)),
        ..Default::default()
    }));
    assert_eq!(e.function, "e2ap_dec_error_indication");
    // A rejected RAN function: FlexRIC expects item id 6, the standard 7.
    let rej = E2apPdu::E2SetupResponse(E2SetupResponse {
        transaction_id: 1,
        ric_id: GlobalRicId {
            plmn: Plmn::TEST,
            ric_id: 5,
        },
        accepted: vec![],
        rejected: vec![(
            9,
            Cause::RicService(CauseRicService::RanFunctionNotSupported),
        )],
        component_acks: vec![ComponentConfigAdditionAck {
            interface_type: ComponentInterfaceType::Ng,
            component_id: ComponentId::Ng {
                amf_name: "a".into(),
            },
            outcome: UpdateOutcome::Success,
            failure_cause: None,
        }],
    });
    let e = refusal(&rej);
    assert_eq!(e.ie, "RANfunctionIDcause-Item[0]");
    assert!(e.rule.contains("item IE id 7"), "{e}");
}

#[test]
fn strictness_asn1_is_the_plain_decoder() {
    let bytes = setup(vec![], vec![]).encode();
    assert!(E2apPdu::decode_strict(&bytes, Strictness::Asn1).is_ok());
    let garbage = [0xFFu8; 3];
    assert!(matches!(
        E2apPdu::decode_strict(&garbage, Strictness::FlexRic),
        Err(StrictDecodeError::Decode(_))
    ));
}

#[test]
fn every_pdu_of_a_node_to_xapp_exchange_passes_the_strict_check() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("e2.pcap");
    let rt = isac_runtime::rt::handle().expect("runtime");
    let (mut xapp, _) = XApp::listen(
        &rt,
        "127.0.0.1:0".parse().unwrap(),
        XAppConfig {
            pcap: Some(path.clone()),
            ..Default::default()
        },
    )
    .unwrap();
    let cfg = NodeConfig {
        backoff_initial: Duration::from_millis(20),
        ..NodeConfig::default()
    };
    let (mut node, _) = E2Node::connect(&rt, xapp.local_addr(), cfg).unwrap();
    for k in 0..5 {
        node.send_report(&sample_report(k, 3)).unwrap();
    }
    node.finish().unwrap();
    while xapp.next_report().unwrap().is_some() {}
    xapp.shutdown();
    let recs = pcap::read(&path).unwrap();
    let mut names = Vec::new();
    for (i, r) in recs.iter().enumerate() {
        match E2apPdu::decode_strict(&r.pdu, Strictness::FlexRic) {
            Ok(p) => names.push(p.name()),
            Err(e) => panic!("frame {}: {e}", i + 1),
        }
    }
    for want in [
        "E2setupRequest",
        "E2setupResponse",
        "RICsubscriptionRequest",
        "RICsubscriptionResponse",
        "RICindication",
    ] {
        assert!(names.contains(&want), "no {want} in {names:?}");
    }
}

#[test]
fn a_truncated_or_foreign_pcap_is_an_error_naming_the_byte() {
    assert_eq!(pcap::parse(&[0u8; 10]).unwrap_err().offset, 0);
    let mut b = Vec::new();
    b.extend_from_slice(&0xa1b2_c3d4u32.to_le_bytes());
    b.extend_from_slice(&[0; 16]);
    b.extend_from_slice(&1u32.to_le_bytes()); // Ethernet
    assert_eq!(pcap::parse(&b).unwrap_err().offset, 20);
    b.truncate(20);
    b.extend_from_slice(&252u32.to_le_bytes());
    assert!(pcap::parse(&b).unwrap().is_empty());
    b.extend_from_slice(&[0, 0, 0, 0, 0, 0, 0, 0, 100, 0, 0, 0, 100, 0, 0, 0]);
    let e = pcap::parse(&b).unwrap_err();
    assert_eq!(e.offset, 32, "{e}");
}

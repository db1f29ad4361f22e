//! Sample PDUs of every type this crate emits, with SM-SENS content: the
//! round-trip tests, the fuzz seeds and the pycrate cross-check
//! (`examples/e2_vectors.rs`) use the same set.

use crate::codec::*;
use crate::smsens::{self, ActionDefinition, EventTrigger};
use isac_types::{BistaticGeometry, Detection, DetectionReport, DetectorOperatingData, Vec3};

/// A synthetic report with `n` detections whose fields are all distinct.
pub fn sample_report(sequence: u64, n: usize) -> DetectionReport {
    let g = BistaticGeometry::new(Vec3::new(0.0, 0.0, 25.0), Vec3::new(120.5, -3.25, 1.5));
    let mut r = DetectionReport::empty(
        "gnb-7",
        sequence,
        1000 + sequence,
        0.32 + 0.64 * sequence as f64,
        g,
        DetectorOperatingData::paper_reference(),
    );
    r.crossers = 17 + n;
    r.dropped = sequence as usize % 3;
    r.wall_s = if sequence.is_multiple_of(2) {
        Some(1.765e9 + sequence as f64 * 0.01)
    } else {
        None
    };
    for k in 0..n {
        let x = k as f64;
        r.detections.push(Detection {
            excess_range_m: 12.5 + x * 1.1,
            range_rate_mps: -3.0 + x * 0.1,
            azimuth_deg: -20.0 + x * 0.3,
            elevation_deg: 5.0 + x * 0.01,
            snr_db: 18.0 - x * 0.001,
            power_db: -40.0 + x / 7.0,
            range_bin: 10 + k as u32,
            doppler_bin: (64 + k as u32) % 128,
            resolution: None,
            hover: false,
            unfolded: None,
        });
    }
    r
}

/// (file stem, PDU) for every PDU type.
pub fn sample_pdus() -> Vec<(&'static str, E2apPdu)> {
    let node = GlobalE2NodeId::gnb(Plmn::TEST, 0x00E_1234, 22);
    let node_full = GlobalE2NodeId {
        gnb: node.gnb,
        en_gnb: Some(GlobalGnbId {
            plmn: Plmn([0x21, 0xF3, 0x54]),
            gnb_id: GnbId {
                value: 0xABCDEF01,
                bits: 32,
            },
        }),
        cu_up_id: Some(7),
        du_id: Some((1 << 36) - 2),
    };
    let rid = RicRequestId {
        requestor: 1021,
        instance: 3,
    };
    let report = sample_report(4, 3);
    let parts = smsens::split_report(
        &report,
        1_765_000_000_123_456_789,
        0,
        smsens::SplitPolicy::default(),
    )
    .expect("fits");
    let (h, m) = &parts[0];
    vec![
        (
            "e2setup_request",
            smsens::setup_request(1, node, 1, (vec![], vec![])),
        ),
        (
            "e2setup_request_full",
            E2apPdu::E2SetupRequest(E2SetupRequest {
                transaction_id: 255,
                node_id: node_full,
                ran_functions: vec![
                    RanFunction {
                        id: 4095,
                        definition: vec![1, 2, 3],
                        revision: 4095,
                        oid: "1.3.6.1.4.1.99999.1".into(),
                    },
                    RanFunction {
                        id: 2,
                        definition: vec![],
                        revision: 0,
                        oid: "x".into(),
                    },
                ],
                components: vec![
                    ComponentConfigAddition {
                        interface_type: ComponentInterfaceType::F1,
                        component_id: ComponentId::F1 { gnb_du_id: 99 },
                        request_part: vec![0xAA; 3],
                        response_part: vec![0xBB],
                    },
                    ComponentConfigAddition {
                        interface_type: ComponentInterfaceType::E1,
                        component_id: ComponentId::E1 {
                            gnb_cu_up_id: 1 << 35,
                        },
                        request_part: vec![0x10; 200],
                        response_part: vec![],
                    },
                ],
            }),
        ),
        (
            "e2setup_response",
            E2apPdu::E2SetupResponse(E2SetupResponse {
                transaction_id: 1,
                ric_id: GlobalRicId {
                    plmn: Plmn::TEST,
                    ric_id: 0xABCDE,
                },
                accepted: vec![(1, 1)],
                rejected: vec![(
                    2,
                    Cause::RicService(CauseRicService::RanFunctionNotSupported),
                )],
                component_acks: vec![
                    ComponentConfigAdditionAck {
                        interface_type: ComponentInterfaceType::Ng,
                        component_id: ComponentId::Ng {
                            amf_name: "isac-uav-amf".into(),
                        },
                        outcome: UpdateOutcome::Success,
                        failure_cause: None,
                    },
                    ComponentConfigAdditionAck {
                        interface_type: ComponentInterfaceType::S1,
                        component_id: ComponentId::S1 {
                            mme_name: "mme-1".into(),
                        },
                        outcome: UpdateOutcome::Failure,
                        failure_cause: Some(Cause::E2Node(CauseE2Node::E2nodeComponentUnknown)),
                    },
                ],
            }),
        ),
        (
            "e2setup_failure",
            E2apPdu::E2SetupFailure(E2SetupFailure {
                transaction_id: 9,
                cause: Cause::Misc(CauseMisc::OmIntervention),
                time_to_wait: Some(TimeToWait::V10s),
            }),
        ),
        (
            "ricsubscription_request",
            E2apPdu::RicSubscriptionRequest(RicSubscriptionRequest {
                request_id: rid,
                ran_function_id: 1,
                event_trigger: EventTrigger::EveryCpi.encode(),
                actions: vec![
                    RicActionToBeSetup {
                        id: 1,
                        action_type: RicActionType::Report,
                        definition: Some(
                            ActionDefinition {
                                report_style: 1,
                                max_detections_per_indication: Some(200),
                            }
                            .encode(),
                        ),
                        subsequent: None,
                    },
                    RicActionToBeSetup {
                        id: 2,
                        action_type: RicActionType::Policy,
                        definition: None,
                        subsequent: Some(SubsequentAction {
                            kind: SubsequentActionType::Wait,
                            time_to_wait: RicTimeToWait::W60s,
                        }),
                    },
                ],
            }),
        ),
        (
            "ricsubscription_response",
            E2apPdu::RicSubscriptionResponse(RicSubscriptionResponse {
                request_id: rid,
                ran_function_id: 1,
                admitted: vec![1],
                not_admitted: Some(vec![(
                    2,
                    Cause::RicRequest(CauseRicRequest::ActionNotSupported),
                )]),
            }),
        ),
        (
            "ricsubscription_failure",
            E2apPdu::RicSubscriptionFailure(RicSubscriptionFailure {
                request_id: rid,
                ran_function_id: 1,
                cause: Cause::RicRequest(CauseRicRequest::RanFunctionIdInvalid),
            }),
        ),
        (
            "ricsubscription_delete_request",
            E2apPdu::RicSubscriptionDeleteRequest(RicSubscriptionRef {
                request_id: rid,
                ran_function_id: 1,
            }),
        ),
        (
            "ricsubscription_delete_response",
            E2apPdu::RicSubscriptionDeleteResponse(RicSubscriptionRef {
                request_id: rid,
                ran_function_id: 1,
            }),
        ),
        (
            "ricsubscription_delete_failure",
            E2apPdu::RicSubscriptionDeleteFailure(RicSubscriptionFailure {
                request_id: rid,
                ran_function_id: 1,
                cause: Cause::RicRequest(CauseRicRequest::RequestIdUnknown),
            }),
        ),
        (
            "ricindication",
            E2apPdu::RicIndication(RicIndication {
                request_id: rid,
                ran_function_id: 1,
                action_id: 1,
                sn: Some(77),
                indication_type: RicIndicationType::Report,
                header: h.encode(),
                message: m.encode(),
                call_process_id: None,
            }),
        ),
        (
            "ricindication_large",
            E2apPdu::RicIndication(RicIndication {
                request_id: rid,
                ran_function_id: 4095,
                action_id: 255,
                sn: None,
                indication_type: RicIndicationType::Insert,
                header: vec![0x5A; 300],
                message: (0..20_000u32).map(|i| (i % 251) as u8).collect(),
                call_process_id: Some(vec![1, 2]),
            }),
        ),
        (
            "error_indication",
            E2apPdu::ErrorIndication(ErrorIndication {
                transaction_id: Some(3),
                request_id: Some(rid),
                ran_function_id: Some(1),
                cause: Some(Cause::Protocol(CauseProtocol::TransferSyntaxError)),
            }),
        ),
        (
            "error_indication_empty",
            E2apPdu::ErrorIndication(ErrorIndication::default()),
        ),
        (
            "error_indication_transport",
            E2apPdu::ErrorIndication(ErrorIndication {
                cause: Some(Cause::Transport(
                    CauseTransport::TransportResourceUnavailable,
                )),
                ..Default::default()
            }),
        ),
    ]
}

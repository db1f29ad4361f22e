//! [`E2apPdu::to_pyval`]: the PDU in the shape of pycrate's `get_val()`.

use super::*;
use serde_json::{json, Value};
use Criticality::{Ignore, Reject};

impl E2apPdu {
    /// The PDU in the shape of pycrate's `get_val()`: CHOICE and BIT STRING
    /// values as 2-element arrays, OCTET STRINGs as `"hex:.."`, open types
    /// as `[type name, value]`.
    pub fn to_pyval(&self) -> Value {
        use ie_id::*;
        fn ie(id: u16, crit: Criticality, ty: &str, v: Value) -> Value {
            json!({"id": id, "criticality": crit.asn1_name(), "value": [ty, v]})
        }
        let ies: Vec<Value> = match self {
            E2apPdu::E2SetupRequest(m) => vec![
                ie(
                    TRANSACTION_ID,
                    Reject,
                    "TransactionID",
                    json!(m.transaction_id),
                ),
                ie(
                    GLOBAL_E2NODE_ID,
                    Reject,
                    "GlobalE2node-ID",
                    m.node_id.pyval(),
                ),
                ie(
                    RAN_FUNCTIONS_ADDED,
                    Reject,
                    "RANfunctions-List",
                    m.ran_functions
                        .iter()
                        .map(|f| {
                            ie(
                                RAN_FUNCTION_ITEM,
                                Ignore,
                                "RANfunction-Item",
                                json!({
                                "ranFunctionID": f.id, "ranFunctionDefinition": hex(&f.definition),
                                "ranFunctionRevision": f.revision, "ranFunctionOID": f.oid}),
                            )
                        })
                        .collect(),
                ),
                ie(
                    E2NODE_COMPONENT_CONFIG_ADDITION,
                    Reject,
                    "E2nodeComponentConfigAddition-List",
                    m.components
                        .iter()
                        .map(|c| {
                            ie(
                                E2NODE_COMPONENT_CONFIG_ADDITION_ITEM,
                                Reject,
                                "E2nodeComponentConfigAddition-Item",
                                json!({
                                "e2nodeComponentInterfaceType": c.interface_type.asn1_name(),
                                "e2nodeComponentID": c.component_id.pyval(),
                                "e2nodeComponentConfiguration": {
                                    "e2nodeComponentRequestPart": hex(&c.request_part),
                                    "e2nodeComponentResponsePart": hex(&c.response_part)}}),
                            )
                        })
                        .collect(),
                ),
            ],
            E2apPdu::E2SetupResponse(m) => {
                let mut v = vec![
                    ie(
                        TRANSACTION_ID,
                        Reject,
                        "TransactionID",
                        json!(m.transaction_id),
                    ),
                    ie(
                        GLOBAL_RIC_ID,
                        Reject,
                        "GlobalRIC-ID",
                        json!({
                        "pLMN-Identity": hex(&m.ric_id.plmn.0), "ric-ID": [m.ric_id.ric_id, 20]}),
                    ),
                ];
                if !m.accepted.is_empty() {
                    v.push(ie(
                        RAN_FUNCTIONS_ACCEPTED,
                        Reject,
                        "RANfunctionsID-List",
                        m.accepted
                            .iter()
                            .map(|(id, rev)| {
                                ie(
                                    RAN_FUNCTION_ID_ITEM,
                                    Ignore,
                                    "RANfunctionID-Item",
                                    json!({"ranFunctionID": id, "ranFunctionRevision": rev}),
                                )
                            })
                            .collect(),
                    ));
                }
                if !m.rejected.is_empty() {
                    v.push(ie(
                        RAN_FUNCTIONS_REJECTED,
                        Reject,
                        "RANfunctionsIDcause-List",
                        m.rejected
                            .iter()
                            .map(|(id, c)| {
                                ie(
                                    RAN_FUNCTION_IE_CAUSE_ITEM,
                                    Ignore,
                                    "RANfunctionIDcause-Item",
                                    json!({"ranFunctionID": id, "cause": c.pyval()}),
                                )
                            })
                            .collect(),
                    ));
                }
                v.push(ie(
                    E2NODE_COMPONENT_CONFIG_ADDITION_ACK,
                    Reject,
                    "E2nodeComponentConfigAdditionAck-List",
                    m.component_acks
                        .iter()
                        .map(|a| {
                            let mut ack = serde_json::Map::new();
                            ack.insert("updateOutcome".into(), json!(a.outcome.asn1_name()));
                            if let Some(c) = &a.failure_cause {
                                ack.insert("failureCause".into(), c.pyval());
                            }
                            ie(
                                E2NODE_COMPONENT_CONFIG_ADDITION_ACK_ITEM,
                                Reject,
                                "E2nodeComponentConfigAdditionAck-Item",
                                json!({
                        "e2nodeComponentInterfaceType": a.interface_type.asn1_name(),
                        "e2nodeComponentID": a.component_id.pyval(),
                        "e2nodeComponentConfigurationAck": ack}),
                            )
                        })
                        .collect(),
                ));
                v
            }
            E2apPdu::E2SetupFailure(m) => {
                let mut v = vec![
                    ie(
                        TRANSACTION_ID,
                        Reject,
                        "TransactionID",
                        json!(m.transaction_id),
                    ),
                    ie(CAUSE, Ignore, "Cause", m.cause.pyval()),
                ];
                if let Some(t) = m.time_to_wait {
                    v.push(ie(TIME_TO_WAIT, Ignore, "TimeToWait", json!(t.asn1_name())));
                }
                v
            }
            E2apPdu::RicSubscriptionRequest(m) => vec![
                ie(RIC_REQUEST_ID, Reject, "RICrequestID", m.request_id.pyval()),
                ie(
                    RAN_FUNCTION_ID,
                    Reject,
                    "RANfunctionID",
                    json!(m.ran_function_id),
                ),
                ie(
                    RIC_SUBSCRIPTION_DETAILS,
                    Reject,
                    "RICsubscriptionDetails",
                    json!({
                    "ricEventTriggerDefinition": hex(&m.event_trigger),
                    "ricAction-ToBeSetup-List": m.actions.iter().map(|a| {
                        let mut it = serde_json::Map::new();
                        it.insert("ricActionID".into(), json!(a.id));
                        it.insert("ricActionType".into(), json!(a.action_type.asn1_name()));
                        if let Some(d) = &a.definition {
                            it.insert("ricActionDefinition".into(), hex(d));
                        }
                        if let Some(s) = &a.subsequent {
                            it.insert("ricSubsequentAction".into(), json!({
                                "ricSubsequentActionType": s.kind.asn1_name(),
                                "ricTimeToWait": s.time_to_wait.asn1_name()}));
                        }
                        ie(RIC_ACTION_TO_BE_SETUP_ITEM, Ignore, "RICaction-ToBeSetup-Item", Value::Object(it))
                    }).collect::<Vec<_>>()}),
                ),
            ],
            E2apPdu::RicSubscriptionResponse(m) => {
                let mut v = vec![
                    ie(RIC_REQUEST_ID, Reject, "RICrequestID", m.request_id.pyval()),
                    ie(
                        RAN_FUNCTION_ID,
                        Reject,
                        "RANfunctionID",
                        json!(m.ran_function_id),
                    ),
                    ie(
                        RIC_ACTIONS_ADMITTED,
                        Reject,
                        "RICaction-Admitted-List",
                        m.admitted
                            .iter()
                            .map(|id| {
                                ie(
                                    RIC_ACTION_ADMITTED_ITEM,
                                    Ignore,
                                    "RICaction-Admitted-Item",
                                    json!({"ricActionID": id}),
                                )
                            })
                            .collect(),
                    ),
                ];
                if let Some(na) = &m.not_admitted {
                    v.push(ie(
                        RIC_ACTIONS_NOT_ADMITTED,
                        Reject,
                        "RICaction-NotAdmitted-List",
                        na.iter()
                            .map(|(id, c)| {
                                ie(
                                    RIC_ACTION_NOT_ADMITTED_ITEM,
                                    Reject,
                                    "RICaction-NotAdmitted-Item",
                                    json!({"ricActionID": id, "cause": c.pyval()}),
                                )
                            })
                            .collect(),
                    ));
                }
                v
            }
            E2apPdu::RicSubscriptionFailure(m) | E2apPdu::RicSubscriptionDeleteFailure(m) => {
                let crit = if matches!(self, E2apPdu::RicSubscriptionFailure(_)) {
                    Reject
                } else {
                    Ignore
                };
                vec![
                    ie(RIC_REQUEST_ID, Reject, "RICrequestID", m.request_id.pyval()),
                    ie(
                        RAN_FUNCTION_ID,
                        Reject,
                        "RANfunctionID",
                        json!(m.ran_function_id),
                    ),
                    ie(CAUSE, crit, "Cause", m.cause.pyval()),
                ]
            }
            E2apPdu::RicSubscriptionDeleteRequest(m)
            | E2apPdu::RicSubscriptionDeleteResponse(m) => vec![
                ie(RIC_REQUEST_ID, Reject, "RICrequestID", m.request_id.pyval()),
                ie(
                    RAN_FUNCTION_ID,
                    Reject,
                    "RANfunctionID",
                    json!(m.ran_function_id),
                ),
            ],
            E2apPdu::RicIndication(m) => {
                let mut v = vec![
                    ie(RIC_REQUEST_ID, Reject, "RICrequestID", m.request_id.pyval()),
                    ie(
                        RAN_FUNCTION_ID,
                        Reject,
                        "RANfunctionID",
                        json!(m.ran_function_id),
                    ),
                    ie(RIC_ACTION_ID, Reject, "RICactionID", json!(m.action_id)),
                ];
                if let Some(sn) = m.sn {
                    v.push(ie(RIC_INDICATION_SN, Reject, "RICindicationSN", json!(sn)));
                }
                v.push(ie(
                    RIC_INDICATION_TYPE,
                    Reject,
                    "RICindicationType",
                    json!(m.indication_type.asn1_name()),
                ));
                v.push(ie(
                    RIC_INDICATION_HEADER,
                    Reject,
                    "RICindicationHeader",
                    hex(&m.header),
                ));
                v.push(ie(
                    RIC_INDICATION_MESSAGE,
                    Reject,
                    "RICindicationMessage",
                    hex(&m.message),
                ));
                if let Some(c) = &m.call_process_id {
                    v.push(ie(RIC_CALL_PROCESS_ID, Reject, "RICcallProcessID", hex(c)));
                }
                v
            }
            E2apPdu::ErrorIndication(m) => {
                let mut v = Vec::new();
                if let Some(t) = m.transaction_id {
                    v.push(ie(TRANSACTION_ID, Reject, "TransactionID", json!(t)));
                }
                if let Some(r) = &m.request_id {
                    v.push(ie(RIC_REQUEST_ID, Reject, "RICrequestID", r.pyval()));
                }
                if let Some(f) = m.ran_function_id {
                    v.push(ie(RAN_FUNCTION_ID, Reject, "RANfunctionID", json!(f)));
                }
                if let Some(c) = &m.cause {
                    v.push(ie(CAUSE, Ignore, "Cause", c.pyval()));
                }
                v
            }
        };
        let (choice, code, crit, name) = self.kind();
        let alt = [
            "initiatingMessage",
            "successfulOutcome",
            "unsuccessfulOutcome",
        ][choice as usize];
        json!([alt, {"procedureCode": code, "criticality": crit.asn1_name(), "value": [name, {"protocolIEs": ies}]}])
    }
}

/// An OCTET STRING as pycrate spells it: `"hex:"` and two digits per octet.
fn hex(b: &[u8]) -> Value {
    let mut s = String::with_capacity(4 + 2 * b.len());
    s.push_str("hex:");
    for x in b {
        s.push_str(&format!("{x:02x}"));
    }
    Value::String(s)
}

impl Cause {
    fn pyval(&self) -> Value {
        match self {
            Cause::RicRequest(c) => json!(["ricRequest", c.asn1_name()]),
            Cause::RicService(c) => json!(["ricService", c.asn1_name()]),
            Cause::E2Node(c) => json!(["e2Node", c.asn1_name()]),
            Cause::Transport(c) => json!(["transport", c.asn1_name()]),
            Cause::Protocol(c) => json!(["protocol", c.asn1_name()]),
            Cause::Misc(c) => json!(["misc", c.asn1_name()]),
        }
    }
}

impl GlobalGnbId {
    fn pyval(&self, plmn_key: &str, id_key: &str, alt: &str) -> Value {
        json!({plmn_key: hex(&self.plmn.0), id_key: [alt, [self.gnb_id.value, self.gnb_id.bits]]})
    }
}

impl GlobalE2NodeId {
    fn pyval(&self) -> Value {
        let mut m = serde_json::Map::new();
        m.insert(
            "global-gNB-ID".into(),
            self.gnb.pyval("plmn-id", "gnb-id", "gnb-ID"),
        );
        if let Some(e) = &self.en_gnb {
            m.insert(
                "global-en-gNB-ID".into(),
                e.pyval("pLMN-Identity", "gNB-ID", "gNB-ID"),
            );
        }
        if let Some(v) = self.cu_up_id {
            m.insert("gNB-CU-UP-ID".into(), json!(v));
        }
        if let Some(v) = self.du_id {
            m.insert("gNB-DU-ID".into(), json!(v));
        }
        json!(["gNB", m])
    }
}

impl ComponentId {
    fn pyval(&self) -> Value {
        match self {
            ComponentId::Ng { amf_name } => {
                json!(["e2nodeComponentInterfaceTypeNG", {"amf-name": amf_name}])
            }
            ComponentId::E1 { gnb_cu_up_id } => {
                json!(["e2nodeComponentInterfaceTypeE1", {"gNB-CU-UP-ID": gnb_cu_up_id}])
            }
            ComponentId::F1 { gnb_du_id } => {
                json!(["e2nodeComponentInterfaceTypeF1", {"gNB-DU-ID": gnb_du_id}])
            }
            ComponentId::W1 { ng_enb_du_id } => {
                json!(["e2nodeComponentInterfaceTypeW1", {"ng-eNB-DU-ID": ng_enb_du_id}])
            }
            ComponentId::S1 { mme_name } => {
                json!(["e2nodeComponentInterfaceTypeS1", {"mme-name": mme_name}])
            }
        }
    }
}

impl RicRequestId {
    fn pyval(&self) -> Value {
        json!({"ricRequestorID": self.requestor, "ricInstanceID": self.instance})
    }
}

//! E2SM-KPM values in the shape of pycrate's `get_val()`, and sample
//! values of every type in both dialects (`testkit`: the pycrate
//! cross-check in `tests/python/test_kpm_pycrate.py` and the round trips).

use super::action::{
    ActionDefinition, ActionFormat, TestCond, TestValue, UeCondition, TEST_EXPRESSIONS, TEST_TYPES,
};
use super::message::{DataItem, Format1 as MsgFormat1, IndicationMessage, Record};
use super::{
    action, Dialect, EventTrigger, GnbUeId, IndicationHeader, MeasInfo, MeasType,
    RanFunctionDescription,
};
use crate::per::DResult;
use serde_json::{json, Map, Value};

fn hex(b: &[u8]) -> Value {
    let s: String = b.iter().map(|x| format!("{x:02x}")).collect();
    Value::String(format!("hex:{s}"))
}

/// A REAL as pycrate's (mantissa, base, exponent), mantissa odd, base 2.
fn real(x: f64) -> Value {
    if x == 0.0 {
        return json!([0, 2, 0]);
    }
    let bits = x.to_bits();
    let raw = ((bits >> 52) & 0x7FF) as i64;
    let frac = bits & ((1u64 << 52) - 1);
    let (mut m, mut e) = if raw == 0 {
        (frac, -1074)
    } else {
        (frac | (1 << 52), raw - 1075)
    };
    let tz = m.trailing_zeros();
    m >>= tz;
    e += tz as i64;
    let m = if x < 0.0 { -(m as i64) } else { m as i64 };
    json!([m, 2, e])
}

fn meas_info(m: &MeasInfo) -> Value {
    let t = match &m.meas {
        MeasType::Name(n) => json!(["measName", n]),
        MeasType::Id(i) => json!(["measID", i]),
    };
    let labels: Vec<Value> = (0..m.no_labels)
        .map(|_| json!({"measLabel": {"noLabel": "true"}}))
        .collect();
    json!({"measType": t, "labelInfoList": labels})
}

fn action_f1(f: &action::Format1) -> Value {
    json!({"measInfoList": f.measurements.iter().map(meas_info).collect::<Vec<_>>(), "granulPeriod": f.granularity_ms})
}

fn test_cond(t: &TestCond) -> Value {
    let mut o = Map::new();
    o.insert("testType".into(), json!([TEST_TYPES[t.test_type], "true"]));
    if let Some(e) = t.expression {
        o.insert("testExpr".into(), json!(TEST_EXPRESSIONS[e]));
    }
    if let Some(v) = &t.value {
        let v = match v {
            TestValue::Int(i) => json!(["valueInt", i]),
            TestValue::Enum(i) => json!(["valueEnum", i]),
            TestValue::Bool(b) => json!(["valueBool", b]),
            TestValue::Octets(o) => json!(["valueOctS", hex(o)]),
            TestValue::Printable(s) => json!(["valuePrtS", s]),
            TestValue::Real(x) => json!(["valueReal", real(*x)]),
        };
        o.insert("testValue".into(), v);
    }
    Value::Object(o)
}

fn msg_f1(f: &MsgFormat1) -> Value {
    let data: Vec<Value> = f
        .data
        .iter()
        .map(|d| {
            let rec: Vec<Value> = d
                .record
                .iter()
                .map(|r| match r {
                    Record::Integer(v) => json!(["integer", v]),
                    Record::Real(x) => json!(["real", real(*x)]),
                    Record::NoValue => json!(["noValue", 0]),
                })
                .collect();
            let mut o = json!({"measRecord": rec});
            if d.incomplete {
                o["incompleteFlag"] = json!("true");
            }
            o
        })
        .collect();
    let mut o = json!({"measData": data});
    if let Some(i) = &f.info {
        o["measInfoList"] = Value::Array(i.iter().map(meas_info).collect());
    }
    if let Some(g) = f.granularity_ms {
        o["granulPeriod"] = json!(g);
    }
    o
}

fn ue(u: &GnbUeId) -> Value {
    json!(["gNB-UEID", {"amf-UE-NGAP-ID": u.amf_ue_ngap_id, "guami": {
        "pLMNIdentity": hex(&u.plmn), "aMFRegionID": [u.amf_region, 8],
        "aMFSetID": [u.amf_set, 10], "aMFPointer": [u.amf_pointer, 6]}}])
}

/// One value of an E2SM-KPM type.
#[derive(Debug, Clone, PartialEq)]
pub enum KpmValue {
    /// E2SM-KPM-RANfunction-Description.
    RanFunction(RanFunctionDescription),
    /// E2SM-KPM-EventTriggerDefinition.
    Trigger(EventTrigger),
    /// E2SM-KPM-ActionDefinition.
    Action(ActionDefinition),
    /// E2SM-KPM-IndicationHeader.
    Header(IndicationHeader),
    /// E2SM-KPM-IndicationMessage.
    Message(IndicationMessage),
}

impl KpmValue {
    /// The ASN.1 type name.
    pub fn type_name(&self) -> &'static str {
        match self {
            KpmValue::RanFunction(_) => "E2SM-KPM-RANfunction-Description",
            KpmValue::Trigger(_) => "E2SM-KPM-EventTriggerDefinition",
            KpmValue::Action(_) => "E2SM-KPM-ActionDefinition",
            KpmValue::Header(_) => "E2SM-KPM-IndicationHeader",
            KpmValue::Message(_) => "E2SM-KPM-IndicationMessage",
        }
    }
    /// APER encoding in `d`.
    pub fn encode(&self, d: Dialect) -> Vec<u8> {
        match self {
            KpmValue::RanFunction(v) => v.encode(),
            KpmValue::Trigger(v) => v.encode(),
            KpmValue::Action(v) => v.encode(d),
            KpmValue::Header(v) => v.encode(),
            KpmValue::Message(v) => v.encode(d),
        }
    }
    /// Decode `bytes` as `type_name` in `d`; `None` for an unknown type.
    pub fn decode(type_name: &str, d: Dialect, bytes: &[u8]) -> Option<DResult<KpmValue>> {
        Some(match type_name {
            "E2SM-KPM-RANfunction-Description" => {
                RanFunctionDescription::decode(bytes).map(KpmValue::RanFunction)
            }
            "E2SM-KPM-EventTriggerDefinition" => EventTrigger::decode(bytes).map(KpmValue::Trigger),
            "E2SM-KPM-ActionDefinition" => ActionDefinition::decode(bytes, d).map(KpmValue::Action),
            "E2SM-KPM-IndicationHeader" => IndicationHeader::decode(bytes).map(KpmValue::Header),
            "E2SM-KPM-IndicationMessage" => {
                IndicationMessage::decode(bytes, d).map(KpmValue::Message)
            }
            _ => return None,
        })
    }
    /// The value in pycrate's shape.
    pub fn to_pyval(&self) -> Value {
        match self {
            KpmValue::RanFunction(f) => {
                let mut o = json!({"ranFunction-Name": {"ranFunction-ShortName": f.short_name,
                    "ranFunction-E2SM-OID": f.oid, "ranFunction-Description": f.description}});
                if !f.event_trigger_styles.is_empty() {
                    o["ric-EventTriggerStyle-List"] = f
                        .event_trigger_styles
                        .iter()
                        .map(|(t, n, fmt)| json!({"ric-EventTriggerStyle-Type": t, "ric-EventTriggerStyle-Name": n, "ric-EventTriggerFormat-Type": fmt}))
                        .collect();
                }
                if !f.report_styles.is_empty() {
                    o["ric-ReportStyle-List"] = f.report_styles.iter().map(|s| json!({
                        "ric-ReportStyle-Type": s.style, "ric-ReportStyle-Name": s.name,
                        "ric-ActionFormat-Type": s.action_format,
                        "measInfo-Action-List": s.measurements.iter().map(|m| json!({"measName": m})).collect::<Vec<_>>(),
                        "ric-IndicationHeaderFormat-Type": s.header_format,
                        "ric-IndicationMessageFormat-Type": s.message_format})).collect();
                }
                o
            }
            KpmValue::Trigger(t) => {
                json!({"eventDefinition-formats": ["eventDefinition-Format1", {"reportingPeriod": t.period_ms}]})
            }
            KpmValue::Action(a) => {
                let f = match &a.format {
                    ActionFormat::F1(f) => json!(["actionDefinition-Format1", action_f1(f)]),
                    ActionFormat::F4 {
                        conditions,
                        subscription,
                    } => {
                        let c: Vec<Value> = conditions
                            .iter()
                            .map(|c| {
                                let mut o = json!({"testCondInfo": test_cond(&c.test)});
                                if c.or {
                                    o["logicalOR"] = json!("true");
                                }
                                o
                            })
                            .collect();
                        json!(["actionDefinition-Format4", {"matchingUeCondList": c, "subscriptionInfo": action_f1(subscription)}])
                    }
                };
                json!({"ric-Style-Type": a.style, "actionDefinition-formats": f})
            }
            KpmValue::Header(h) => {
                let mut f = json!({"colletStartTime": hex(&h.collect_start.to_be_bytes())});
                for (k, v) in [
                    ("senderName", &h.sender_name),
                    ("senderType", &h.sender_type),
                    ("vendorName", &h.vendor_name),
                ] {
                    if let Some(v) = v {
                        f[k] = json!(v);
                    }
                }
                json!({"indicationHeader-formats": ["indicationHeader-Format1", f]})
            }
            KpmValue::Message(m) => {
                let f = match m {
                    IndicationMessage::F1(f) => json!(["indicationMessage-Format1", msg_f1(f)]),
                    IndicationMessage::F3(v) => {
                        let l: Vec<Value> = v
                            .iter()
                            .map(|(u, f)| json!({"ueID": ue(u), "measReport": msg_f1(f)}))
                            .collect();
                        json!(["indicationMessage-Format3", {"ueMeasReportList": l}])
                    }
                };
                json!({"indicationMessage-formats": f})
            }
        }
    }
}

/// The action definition FlexRIC's KPM monitor sends (format 4, report
/// style 4, S-NSSAI equal to 1, its seven 3GPP measurements, 1000 ms).
pub fn flexric_monitor_action() -> ActionDefinition {
    let names = [
        "DRB.PdcpSduVolumeDL",
        "DRB.PdcpSduVolumeUL",
        "DRB.RlcSduDelayDl",
        "DRB.UEThpDl",
        "DRB.UEThpUl",
        "RRU.PrbTotDl",
        "RRU.PrbTotUl",
    ];
    ActionDefinition {
        style: 4,
        format: ActionFormat::F4 {
            conditions: vec![UeCondition {
                test: TestCond {
                    test_type: 10,
                    expression: Some(0),
                    value: Some(TestValue::Int(1)),
                },
                or: false,
            }],
            subscription: action::Format1 {
                measurements: names.iter().map(|n| MeasInfo::named(n)).collect(),
                granularity_ms: 1000,
            },
        },
    }
}

/// Sample values of every type (named), each to be encoded in both dialects.
pub fn samples() -> Vec<(&'static str, KpmValue)> {
    let ue1 = super::serve::sensing_ue([0x00, 0xF1, 0x10]);
    let f1 = MsgFormat1 {
        data: vec![
            DataItem {
                record: vec![
                    Record::Integer(3),
                    Record::Integer(u32::MAX),
                    Record::Real(-0.75),
                    Record::Real(1e-6),
                    Record::NoValue,
                ],
                incomplete: false,
            },
            DataItem {
                record: vec![Record::Real(6.02e23)],
                incomplete: true,
            },
        ],
        info: Some(vec![
            MeasInfo::named("ISAC.DetPerCpi"),
            MeasInfo {
                meas: MeasType::Id(65536),
                no_labels: 2,
            },
        ]),
        granularity_ms: Some(640),
    };
    let bare = MsgFormat1 {
        data: vec![DataItem {
            record: vec![Record::Integer(0)],
            incomplete: false,
        }],
        info: None,
        granularity_ms: None,
    };
    let conditions = vec![
        UeCondition {
            test: TestCond {
                test_type: 0,
                expression: None,
                value: None,
            },
            or: true,
        },
        UeCondition {
            test: TestCond {
                test_type: 7,
                expression: Some(1),
                value: Some(TestValue::Real(12.5)),
            },
            or: false,
        },
        UeCondition {
            test: TestCond {
                test_type: 5,
                expression: Some(4),
                value: Some(TestValue::Octets(vec![1, 2, 3])),
            },
            or: false,
        },
        UeCondition {
            test: TestCond {
                test_type: 9,
                expression: Some(2),
                value: Some(TestValue::Printable("qci 9".into())),
            },
            or: false,
        },
        UeCondition {
            test: TestCond {
                test_type: 2,
                expression: Some(3),
                value: Some(TestValue::Bool(true)),
            },
            or: false,
        },
        UeCondition {
            test: TestCond {
                test_type: 3,
                expression: Some(0),
                value: Some(TestValue::Enum(-200)),
            },
            or: false,
        },
    ];
    vec![
        (
            "kpm_ranfunction",
            KpmValue::RanFunction(RanFunctionDescription::node()),
        ),
        (
            "kpm_trigger",
            KpmValue::Trigger(EventTrigger { period_ms: 1000 }),
        ),
        (
            "kpm_trigger_max",
            KpmValue::Trigger(EventTrigger {
                period_ms: u32::MAX,
            }),
        ),
        (
            "kpm_action_f4_flexric_monitor",
            KpmValue::Action(flexric_monitor_action()),
        ),
        (
            "kpm_action_f4_conditions",
            KpmValue::Action(ActionDefinition {
                style: 4,
                format: ActionFormat::F4 {
                    conditions,
                    subscription: action::Format1 {
                        measurements: vec![MeasInfo::named("ISAC.PfaNominal")],
                        granularity_ms: 1,
                    },
                },
            }),
        ),
        (
            "kpm_action_f1",
            KpmValue::Action(ActionDefinition {
                style: 1,
                format: ActionFormat::F1(action::Format1 {
                    measurements: super::serve::KPIS
                        .iter()
                        .map(|k| MeasInfo::named(k.name))
                        .collect(),
                    granularity_ms: u32::MAX,
                }),
            }),
        ),
        (
            "kpm_header",
            KpmValue::Header(IndicationHeader {
                collect_start: 1_766_000_000_123_456,
                sender_name: Some("isac-uav".into()),
                sender_type: Some("gNB".into()),
                vendor_name: Some("isac".into()),
            }),
        ),
        (
            "kpm_header_bare",
            KpmValue::Header(IndicationHeader {
                collect_start: u64::MAX,
                sender_name: None,
                sender_type: None,
                vendor_name: None,
            }),
        ),
        (
            "kpm_message_f1",
            KpmValue::Message(IndicationMessage::F1(f1.clone())),
        ),
        (
            "kpm_message_f1_bare",
            KpmValue::Message(IndicationMessage::F1(bare.clone())),
        ),
        (
            "kpm_message_f3",
            KpmValue::Message(IndicationMessage::F3(vec![
                (ue1, f1),
                (
                    GnbUeId {
                        amf_ue_ngap_id: (1 << 40) - 1,
                        ..ue1
                    },
                    bare,
                ),
            ])),
        ),
    ]
}

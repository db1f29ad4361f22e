//! SM-SENS sample values and their pycrate-shaped JSON, for the check of our
//! SM-SENS APER against pycrate compiling the module in docs/sm-sens.md
//! (`examples/e2_vectors.rs sens-write` / `sens-decode`,
//! `tests/python/test_smsens_pycrate.py`).
//!
//! The JSON shape is pycrate's `get_val()`: a SEQUENCE is an object keyed by
//! the ASN.1 field names (absent OPTIONAL fields left out), a CHOICE is
//! `[alternative, value]`, NULL is 0, an OCTET STRING (every `Float64`) is
//! `"hex:<big-endian bytes>"`. A sealed message's `crc32` is an integer
//! field of its alternative.

use crate::integrity::SealedMessage;
use crate::per::DResult;
use crate::smsens::{
    ActionDefinition, EventTrigger, IndicationHeader, IndicationMessage, RanFunctionDefinition,
};
use crate::vectors::sample_report;
use isac_types::{CellResolution, DetectorOperatingData, NmsMode, NmsWindow, Vec3};
use serde_json::{json, Map, Value};

/// One SM-SENS value of any of the module's top-level types.
#[derive(Debug, Clone, PartialEq)]
pub enum SensValue {
    /// E2SM-SENS-RANfunction-Definition.
    RanFunction(RanFunctionDefinition),
    /// E2SM-SENS-EventTriggerDefinition.
    Trigger(EventTrigger),
    /// E2SM-SENS-ActionDefinition.
    Action(ActionDefinition),
    /// E2SM-SENS-IndicationHeader.
    Header(Box<IndicationHeader>),
    /// E2SM-SENS-IndicationMessage, with or without its `crc32`.
    Message(SealedMessage),
}

/// The ASN.1 type names, as `sens-decode` takes them.
pub const SENS_TYPES: [&str; 5] = [
    "E2SM-SENS-RANfunction-Definition",
    "E2SM-SENS-EventTriggerDefinition",
    "E2SM-SENS-ActionDefinition",
    "E2SM-SENS-IndicationHeader",
    "E2SM-SENS-IndicationMessage",
];

fn hex(v: f64) -> Value {
    let s: String = v
        .to_bits()
        .to_be_bytes()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    Value::String(format!("hex:{s}"))
}

fn vec3(v: Vec3) -> Value {
    json!({"x": hex(v.x), "y": hex(v.y), "z": hex(v.z)})
}

fn styles(s: &[(u8, String)]) -> Value {
    s.iter()
        .map(|(t, n)| json!({"ric-Style-Type": t, "ric-Style-Name": n}))
        .collect()
}

fn operating(o: &DetectorOperatingData) -> Value {
    let mut v = json!({
        "notchHalfwidth": hex(o.notch_halfwidth_mps),
        "pfaNominal": hex(o.pfa_nominal),
        "rangeResolution": hex(o.range_resolution_m),
        "rangeBin": hex(o.range_bin_m),
        "rangeRateResolution": hex(o.range_rate_resolution_mps),
        "rangeRateBin": hex(o.range_rate_bin_mps),
        "rangeGateMin": hex(o.range_gate_m[0]),
        "rangeGateMax": hex(o.range_gate_m[1]),
        "sigmaRange": hex(o.sigmas.range_m),
        "sigmaRangeRate": hex(o.sigmas.range_rate_mps),
        "sigmaAzimuth": hex(o.sigmas.azimuth_deg),
        "sigmaElevation": hex(o.sigmas.elevation_deg),
        "arrayRows": o.array.rows,
        "arrayColumns": o.array.columns,
        "arraySpacing": hex(o.array.spacing_m),
        "arrayWavelength": hex(o.array.wavelength_m),
    });
    if let Some(n) = &o.nms {
        let rule = match n.rule {
            NmsMode::LocalMax => "localMax",
            NmsMode::Greedy => "greedy",
            NmsMode::Lobe => "lobe",
        };
        v["nms"] = json!({
            "rangeBins": n.range_bins,
            "dopplerBins": n.doppler_bins,
            "rule": rule,
            "lobeMargin": hex(n.lobe_margin_db),
        });
    }
    if let Some(i) = o.range_rate_interval_mps {
        v["rangeRateInterval"] = json!(hex(i));
    }
    v
}

impl SensValue {
    /// The ASN.1 type name.
    pub fn type_name(&self) -> &'static str {
        match self {
            SensValue::RanFunction(_) => SENS_TYPES[0],
            SensValue::Trigger(_) => SENS_TYPES[1],
            SensValue::Action(_) => SENS_TYPES[2],
            SensValue::Header(_) => SENS_TYPES[3],
            SensValue::Message(_) => SENS_TYPES[4],
        }
    }

    /// APER encoding (the crate's own encoder).
    pub fn encode(&self) -> Vec<u8> {
        match self {
            SensValue::RanFunction(v) => v.encode(),
            SensValue::Trigger(v) => v.encode(),
            SensValue::Action(v) => v.encode(),
            SensValue::Header(v) => v.encode(),
            SensValue::Message(v) => v.encode(),
        }
    }

    /// Decode `bytes` as the named type; `None` for an unknown name.
    pub fn decode(type_name: &str, bytes: &[u8]) -> Option<DResult<SensValue>> {
        Some(match type_name {
            n if n == SENS_TYPES[0] => RanFunctionDefinition::decode(bytes).map(Self::RanFunction),
            n if n == SENS_TYPES[1] => EventTrigger::decode(bytes).map(Self::Trigger),
            n if n == SENS_TYPES[2] => ActionDefinition::decode(bytes).map(Self::Action),
            n if n == SENS_TYPES[3] => {
                IndicationHeader::decode(bytes).map(|h| Self::Header(Box::new(h)))
            }
            n if n == SENS_TYPES[4] => SealedMessage::decode(bytes).map(Self::Message),
            _ => return None,
        })
    }

    /// The value in pycrate's `get_val()` shape (module doc).
    pub fn to_pyval(&self) -> Value {
        match self {
            SensValue::RanFunction(d) => json!({
                "ranFunction-Name": {
                    "ranFunction-ShortName": d.short_name,
                    "ranFunction-E2SM-OID": d.oid,
                    "ranFunction-Description": d.description,
                },
                "ric-EventTriggerStyle-List": styles(&d.event_trigger_styles),
                "ric-ReportStyle-List": styles(&d.report_styles),
            }),
            SensValue::Trigger(EventTrigger::EveryCpi) => json!(["everyCpi", 0]),
            SensValue::Action(a) => {
                let mut m = Map::new();
                m.insert("ric-Style-Type".into(), json!(a.report_style));
                if let Some(n) = a.max_detections_per_indication {
                    m.insert("maxDetectionsPerIndication".into(), json!(n));
                }
                Value::Object(m)
            }
            SensValue::Header(h) => {
                let mut m = Map::new();
                m.insert("schemaVersion".into(), json!(h.schema_version));
                m.insert("nodeId".into(), json!(h.node_id));
                m.insert("sequence".into(), json!(h.sequence));
                m.insert("cpiIndex".into(), json!(h.cpi));
                m.insert("sensorTime".into(), hex(h.sensor_time_s));
                if let Some(t) = h.wall_time_s {
                    m.insert("wallTime".into(), hex(t));
                }
                m.insert("handoffTime".into(), json!(h.handoff_unix_ns));
                m.insert("firstSequence".into(), json!(h.first_sequence));
                m.insert("part".into(), json!(h.part));
                m.insert("parts".into(), json!(h.parts));
                let g = &h.geometry;
                let mut geometry = json!({
                    "gnb": vec3(g.gnb_m),
                    "ue": vec3(g.ue_m),
                    "boresight": vec3(g.array.boresight),
                    "columnAxis": vec3(g.array.column_axis),
                    "rowAxis": vec3(g.array.row_axis),
                });
                if let Some(p) = h.pair {
                    geometry["pairId"] = json!(p);
                }
                m.insert("geometry".into(), geometry);
                m.insert("operating".into(), operating(&h.operating));
                Value::Object(m)
            }
            SensValue::Message(sealed) => {
                let (alternative, mut v) = match &sealed.message {
                    IndicationMessage::Detections {
                        crossers,
                        dropped,
                        detections,
                    } => (
                        "detections",
                        json!({
                            "crossers": crossers,
                            "dropped": dropped,
                            "detections": detections.iter().map(|d| {
                                let mut v = json!({
                                    "excessRange": hex(d.excess_range_m),
                                    "rangeRate": hex(d.range_rate_mps),
                                    "azimuth": hex(d.azimuth_deg),
                                    "elevation": hex(d.elevation_deg),
                                    "snr": hex(d.snr_db),
                                    "power": hex(d.power_db),
                                    "rangeBin": d.range_bin,
                                    "dopplerBin": d.doppler_bin,
                                });
                                if let Some(c) = &d.resolution {
                                    v["resolution"] = json!({
                                        "sources": c.sources,
                                        "residual": hex(c.residual_db),
                                    });
                                }
                                if d.hover {
                                    v["hover"] = json!(true);
                                }
                                if let Some(u) = &d.unfolded {
                                    v["unfolded"] = json!({
                                        "rangeRate": hex(u.range_rate_mps),
                                        "fold": u.fold,
                                        "margin": hex(u.margin),
                                    });
                                }
                                v
                            }).collect::<Vec<_>>(),
                        }),
                    ),
                    IndicationMessage::EndOfStream {
                        next_sequence,
                        reports,
                        lost_cpis,
                    } => (
                        "endOfStream",
                        json!({
                            "nextSequence": next_sequence,
                            "reports": reports,
                            "lostCpis": lost_cpis,
                        }),
                    ),
                };
                if let Some(c) = sealed.crc32 {
                    v["crc32"] = json!(c);
                }
                json!([alternative, v])
            }
        }
    }
}

/// One header of a report, as a node sends its first part.
fn header_of(
    seq: u64,
    handoff_unix_ns: u64,
    part: u16,
    parts: u16,
    nms: Option<NmsWindow>,
) -> IndicationHeader {
    let mut r = sample_report(seq, 0);
    r.operating.nms = nms;
    IndicationHeader {
        schema_version: r.schema_version,
        node_id: r.node_id,
        sequence: r.sequence,
        cpi: r.cpi,
        sensor_time_s: r.t,
        wall_time_s: r.wall_s,
        handoff_unix_ns,
        first_sequence: 3,
        part,
        parts,
        geometry: r.geometry,
        pair: r.pair,
        operating: r.operating,
    }
}

/// The sample whose encoding the `*_sealed` samples' `crc32` covers.
pub const SEALED_FOR: &str = "sens_header_wall";

fn sealed_header() -> IndicationHeader {
    header_of(
        4,
        1_765_000_000_123_456_789,
        0,
        1,
        Some(NmsWindow {
            range_bins: 14,
            doppler_bins: 5,
            rule: NmsMode::Lobe,
            lobe_margin_db: 3.0,
        }),
    )
}

/// Every top-level SM-SENS type, with the optional fields both present and
/// absent and the integer fields at their bounds.
pub fn sample_sens() -> Vec<(&'static str, SensValue)> {
    let r = sample_report(5, 3);
    let detections = IndicationMessage::Detections {
        crossers: r.crossers as u64,
        dropped: r.dropped as u64,
        detections: r.detections,
    };
    let mut resolved = sample_report(6, 3).detections;
    resolved[0].resolution = Some(CellResolution {
        sources: 2,
        residual_db: 3.25,
    });
    resolved[2].resolution = Some(CellResolution {
        sources: u32::MAX,
        residual_db: -0.0,
    });
    // The `hover` addition alone (resolved[1]) and beside `resolution` (resolved[2]).
    resolved[1].hover = true;
    resolved[1].range_rate_mps = 0.0;
    resolved[1].doppler_bin = 0;
    resolved[2].hover = true;
    // The `unfolded` addition beside `resolution` (resolved[0]) and beside
    // both others (resolved[2]), its fold at the bounds.
    resolved[0].unfolded = Some(isac_types::UnfoldedRate {
        range_rate_mps: -13.75,
        fold: -32768,
        margin: 0.5,
    });
    resolved[2].unfolded = Some(isac_types::UnfoldedRate {
        range_rate_mps: 22.5,
        fold: 32767,
        margin: 1.0,
    });
    let end = IndicationMessage::EndOfStream {
        next_sequence: 12,
        reports: 9,
        lost_cpis: 1,
    };
    vec![
        (
            "sens_ranfunction",
            SensValue::RanFunction(RanFunctionDefinition::default()),
        ),
        ("sens_trigger", SensValue::Trigger(EventTrigger::EveryCpi)),
        (
            "sens_action",
            SensValue::Action(ActionDefinition {
                report_style: 1,
                max_detections_per_indication: Some(4096),
            }),
        ),
        (
            "sens_action_nomax",
            SensValue::Action(ActionDefinition::default()),
        ),
        (
            "sens_header_wall",
            SensValue::Header(Box::new(sealed_header())),
        ),
        (
            "sens_header_nowall",
            SensValue::Header(Box::new({
                // Neither operating addition: no extension at all.
                let mut h = header_of(5, u64::MAX, 65534, 65535, None);
                h.operating.range_rate_interval_mps = None;
                h
            })),
        ),
        (
            "sens_header_interval_only",
            SensValue::Header(Box::new(header_of(7, 1, 0, 1, None))),
        ),
        (
            // The geometry's addition `pairId` (one of several bistatic pairs).
            "sens_header_pair",
            SensValue::Header(Box::new({
                let mut h = header_of(8, 2, 0, 1, None);
                h.pair = Some(3);
                h
            })),
        ),
        (
            "sens_header_pair_max",
            SensValue::Header(Box::new({
                let mut h = header_of(9, 3, 0, 1, None);
                h.pair = Some(crate::smsens::MAX_PAIRS as u16);
                h.operating.range_rate_interval_mps = None;
                h
            })),
        ),
        (
            "sens_header_localmax",
            SensValue::Header(Box::new(header_of(
                6,
                0,
                1,
                2,
                Some(NmsWindow {
                    range_bins: u32::MAX,
                    doppler_bins: 0,
                    rule: NmsMode::LocalMax,
                    lobe_margin_db: 0.0,
                }),
            ))),
        ),
        (
            "sens_detections",
            SensValue::Message(SealedMessage {
                message: detections.clone(),
                crc32: None,
            }),
        ),
        (
            "sens_detections_sealed",
            SensValue::Message(SealedMessage::seal(&sealed_header().encode(), detections)),
        ),
        (
            // The extension addition `resolution` on some detections.
            "sens_detections_resolved",
            SensValue::Message(SealedMessage {
                message: IndicationMessage::Detections {
                    crossers: 7,
                    dropped: 0,
                    detections: resolved,
                },
                crc32: Some(17),
            }),
        ),
        (
            "sens_detections_empty",
            SensValue::Message(SealedMessage {
                message: IndicationMessage::Detections {
                    crossers: 0,
                    dropped: u64::MAX,
                    detections: vec![],
                },
                crc32: Some(u32::MAX),
            }),
        ),
        (
            "sens_end",
            SensValue::Message(SealedMessage {
                message: end.clone(),
                crc32: Some(0),
            }),
        ),
        (
            "sens_end_sealed",
            SensValue::Message(SealedMessage::seal(&sealed_header().encode(), end)),
        ),
        (
            "sens_end_root",
            SensValue::Message(SealedMessage {
                message: IndicationMessage::EndOfStream {
                    next_sequence: 1,
                    reports: 1,
                    lost_cpis: 0,
                },
                crc32: None,
            }),
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_sample_round_trips_through_our_codec() {
        for (name, v) in sample_sens() {
            let b = v.encode();
            let back = SensValue::decode(v.type_name(), &b)
                .expect("known type")
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(back, v, "{name}");
        }
        // The sealed samples verify against the header they name.
        let all = sample_sens();
        let header = &all.iter().find(|(n, _)| *n == SEALED_FOR).unwrap().1;
        for (name, v) in &all {
            if let SensValue::Message(m) = v {
                let ok = m.verify(&header.encode(), true).is_ok();
                assert_eq!(ok, name.ends_with("_sealed"), "{name}");
            }
        }
        assert!(SensValue::decode("E2SM-SENS-Nothing", &[]).is_none());
    }

    #[test]
    fn pyval_spells_floats_as_big_endian_octets() {
        assert_eq!(hex(1.0), json!("hex:3ff0000000000000"));
        let v = SensValue::Action(ActionDefinition::default()).to_pyval();
        assert_eq!(v, json!({"ric-Style-Type": 1}));
    }
}

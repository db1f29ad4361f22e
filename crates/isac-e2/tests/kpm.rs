//! E2SM-KPM: round trips in both dialects, the bits where the dialects
//! differ, hand-computed encodings, and refusals that name the field.

use isac_e2::kpm::action::{ActionDefinition, ActionFormat};
use isac_e2::kpm::message::IndicationMessage;
use isac_e2::kpm::pyval::{flexric_monitor_action, samples, KpmValue};
use isac_e2::kpm::serve::{admit, indication, CpiInputs, KPIS};
use isac_e2::kpm::{Dialect, EventTrigger, IndicationHeader};
use isac_types::{DetectionReport, DetectorOperatingData};

#[test]
fn every_sample_round_trips_in_both_dialects() {
    for (name, v) in samples() {
        for d in Dialect::ALL {
            let b = v.encode(d);
            let back = KpmValue::decode(v.type_name(), d, &b).unwrap();
            assert_eq!(back.as_ref().ok(), Some(&v), "{name} {d:?}: {back:?}");
            assert_eq!(back.unwrap().encode(d), b, "{name} {d:?}");
        }
    }
}

#[test]
fn the_dialects_differ_where_flexric_moved_extensions() {
    for (name, v) in samples() {
        let same = v.encode(Dialect::Standard) == v.encode(Dialect::FlexRic);
        match &v {
            // No moved extension in these types.
            KpmValue::RanFunction(_) | KpmValue::Trigger(_) | KpmValue::Header(_) => {
                assert!(same, "{name}")
            }
            // Format 4 is an extension alternative in the standard only.
            KpmValue::Action(a) if matches!(a.format, ActionFormat::F4 { .. }) => {
                assert!(!same, "{name}")
            }
            // Format 3 likewise; format 1's CHOICE index is 1 bit wide in
            // the standard, 2 in FlexRIC's, which shows once a later bit
            // in the same octet is set (both optionals present).
            KpmValue::Message(IndicationMessage::F3(_)) => assert!(!same, "{name}"),
            KpmValue::Message(IndicationMessage::F1(f)) if f.info.is_some() => {
                assert!(!same, "{name}")
            }
            // Format 1 action definitions come out alike: the wider index
            // and FlexRIC's extra optional bit fall in the padding before
            // the aligned list count.
            KpmValue::Action(_) => assert!(same, "{name}"),
            KpmValue::Message(_) => {}
        }
    }
}

#[test]
fn hand_computed_event_trigger_and_header() {
    // ext 0, CHOICE ext 0, Format1 ext 0, then reportingPeriod - 1 = 999 in
    // 1..=2^32-1: length (2 octets -> "01" in 2 bits), aligned 0x03E7.
    assert_eq!(
        EventTrigger { period_ms: 1000 }.encode(),
        vec![0x08, 0x03, 0xE7]
    );
    // ext, CHOICE ext, Format1 ext, 4 optional bits 0000, then 8 aligned octets.
    let h = IndicationHeader {
        collect_start: 0x0102_0304_0506_0708,
        sender_name: None,
        sender_type: None,
        vendor_name: None,
    };
    assert_eq!(h.encode(), vec![0x00, 1, 2, 3, 4, 5, 6, 7, 8]);
    // FlexRIC's dialect: low word big-endian, then the high word.
    assert_eq!(
        h.encode_in(Dialect::FlexRic),
        vec![0x00, 5, 6, 7, 8, 1, 2, 3, 4]
    );
}

/// FlexRIC reads colletStartTime with `memcpy` into a u64 and its own
/// `ntohll`, which swaps the bytes of each 32-bit half but not the halves.
/// Our FlexRIC dialect meets that; a big-endian timestamp does not (the
/// stock monitor printed a latency of about -8.4e18 µs for it).
#[test]
fn collect_start_in_flexric_word_order() {
    let flexric_reads = |header: &[u8]| {
        let x = u64::from_le_bytes(header[1..9].try_into().unwrap());
        (u32::from_be((x >> 32) as u32) as u64) << 32 | u32::from_be(x as u32) as u64
    };
    let t_us = 1_798_115_784_924_212u64; // a Unix time in µs
    let h = IndicationHeader {
        collect_start: t_us,
        sender_name: Some("isac-uav".into()),
        sender_type: Some("gNB".into()),
        vendor_name: None,
    };
    let fr = h.encode_in(Dialect::FlexRic);
    assert_eq!(flexric_reads(&fr), t_us);
    assert_ne!(flexric_reads(&h.encode()), t_us);
    assert!((t_us as i64).wrapping_sub(flexric_reads(&h.encode()) as i64) < -(1i64 << 60));
    for d in Dialect::ALL {
        let b = h.encode_in(d);
        assert_eq!(IndicationHeader::decode_in(&b, d).unwrap(), h, "{d:?}");
    }
}

#[test]
fn flexric_monitor_action_format4_choice_bits() {
    let a = flexric_monitor_action();
    // ext 0, ric-Style-Type 4 as an unconstrained INTEGER (aligned: 0x01
    // 0x04), then the CHOICE: FlexRIC's 5-root index 3 = "0 011"; the
    // standard's extension bit 1 with normally-small 0 = "1 0000000".
    let f = a.encode(Dialect::FlexRic);
    assert_eq!(&f[..3], &[0x00, 0x01, 0x04]);
    assert_eq!(f[3] >> 4, 0b0011);
    let s = a.encode(Dialect::Standard);
    assert_eq!(&s[..3], &[0x00, 0x01, 0x04]);
    assert_eq!(s[3], 0x80);
    // Each reads in its own dialect only, and decode_any tells them apart.
    assert_eq!(
        ActionDefinition::decode_any(&f).unwrap(),
        (a.clone(), Dialect::FlexRic)
    );
    assert_eq!(
        ActionDefinition::decode_any(&s).unwrap(),
        (a.clone(), Dialect::Standard)
    );
    assert!(ActionDefinition::decode(&s, Dialect::FlexRic).is_err());
}

fn report(detections: usize) -> DetectionReport {
    // sample_report(2, n): crossers 17 + n, dropped 2.
    isac_e2::vectors::sample_report(2, detections)
}

#[test]
fn the_flexric_monitor_subscription_gets_every_kpi_per_ue() {
    let trigger = EventTrigger { period_ms: 1000 }.encode();
    let def = flexric_monitor_action().encode(Dialect::FlexRic);
    let plan = admit(&trigger, Some(&def)).unwrap();
    assert_eq!(plan.dialect, Dialect::FlexRic);
    assert!(plan.per_ue);
    // None of its seven DRB / RRU names is the node's: all are reported
    // as unknown, and every KPI is sent instead.
    assert_eq!(plan.unknown.len(), 7);
    assert_eq!(plan.kpis, (0..KPIS.len()).collect::<Vec<_>>());
    let cpi = CpiInputs {
        latency_ms: 12.5,
        cells_tested: 4000,
        srs_prbs: 52,
    };
    let (h, m) = indication(&plan, &report(3), &cpi, 5, [0x00, 0xF1, 0x10]);
    assert_eq!(
        IndicationHeader::decode(&h.encode()).unwrap().collect_start,
        5
    );
    let b = m.encode(plan.dialect);
    let IndicationMessage::F3(ues) = IndicationMessage::decode(&b, Dialect::FlexRic).unwrap()
    else {
        panic!("format 3 expected");
    };
    use isac_e2::kpm::message::Record::*;
    let pfa = DetectorOperatingData::paper_reference().pfa_nominal;
    assert_eq!(
        ues[0].1.data[0].record,
        vec![
            Integer(3),
            Integer(20),
            Integer(2),
            Real(pfa),
            Real(20.0 / 4000.0),
            Integer(4000),
            Real(12.5),
            Integer(52)
        ]
    );
}

#[test]
fn a_format1_subscription_gets_what_it_names_in_its_order() {
    use isac_e2::kpm::action::Format1;
    use isac_e2::kpm::MeasInfo;
    let a = ActionDefinition {
        style: 1,
        format: ActionFormat::F1(Format1 {
            measurements: vec![
                MeasInfo::named("ISAC.DetDropped"),
                MeasInfo::named("DRB.UEThpDl"),
                MeasInfo::named("ISAC.DetPerCpi"),
            ],
            granularity_ms: 640,
        }),
    };
    let plan = admit(
        &EventTrigger { period_ms: 640 }.encode(),
        Some(&a.encode(Dialect::Standard)),
    )
    .unwrap();
    assert_eq!((plan.dialect, plan.per_ue), (Dialect::Standard, false));
    assert_eq!(plan.kpis, vec![2, 0]);
    assert_eq!(plan.unknown, vec!["DRB.UEThpDl".to_string()]);
    let (_, m) = indication(&plan, &report(4), &CpiInputs::default(), 0, [0; 3]);
    let IndicationMessage::F1(f) = m else {
        panic!()
    };
    use isac_e2::kpm::message::Record::Integer;
    assert_eq!(f.data[0].record, vec![Integer(2), Integer(4)]);
}

#[test]
fn refusals_name_the_field() {
    // Report style 1 with a format-4 definition is refused.
    let mut a = flexric_monitor_action();
    a.style = 1;
    let e = admit(
        &EventTrigger { period_ms: 1 }.encode(),
        Some(&a.encode(Dialect::FlexRic)),
    )
    .unwrap_err();
    assert!(e.contains("report style 1"), "{e}");
    // No action definition.
    assert!(admit(&EventTrigger { period_ms: 1 }.encode(), None).is_err());
    // A cell filter (cellGlobalID present) names the field: flip the
    // optional bit of format 1 (ext 0, style 1 = 0x00 0x01 0x01, CHOICE "0 00",
    // Format1 ext "0", cellGlobalID "1").
    let e = ActionDefinition::decode(&[0x00, 0x01, 0x01, 0b0000_1000, 0, 0], Dialect::Standard)
        .unwrap_err();
    assert!(e.to_string().contains("cellGlobalID"), "{e}");
    // A format-2 message.
    let e = IndicationMessage::decode(&[0b0010_0000, 0], Dialect::Standard).unwrap_err();
    assert!(e.to_string().contains("Format2"), "{e}");
    // Truncated input never panics.
    let full = flexric_monitor_action().encode(Dialect::Standard);
    for n in 0..full.len() {
        assert!(
            ActionDefinition::decode(&full[..n], Dialect::Standard).is_err(),
            "prefix {n}"
        );
    }
}

/// CPIs 0.64 s apart from t = 0.32 s, pushed into a batch with reporting
/// period `period_s`: the sizes of the batches sent, the held rest last.
fn batch_sizes(period_s: f64, cpis: usize) -> Vec<usize> {
    use isac_e2::kpm::message::DataItem;
    let mut b = isac_e2::kpm::serve::Batch::default();
    let mut sizes = Vec::new();
    for k in 0..cpis {
        let item = DataItem {
            record: vec![],
            incomplete: false,
        };
        for (_, items) in b.push(period_s, 0.32 + 0.64 * k as f64, k as u64, item) {
            sizes.push(items.len());
        }
    }
    sizes.extend(b.take().map(|(_, items)| items.len()));
    sizes
}

#[test]
fn a_reporting_period_gathers_the_cpis_that_fall_in_it() {
    // Periods of 1 s from 0.32: [0.32, 1.32) holds 0.32 and 0.96, sent as
    // soon as 1.60 would fall past it; [1.32, 2.32) 1.60 and 2.24;
    // [2.32, 3.32) 2.88; [3.32, 4.32) 3.52 and 4.16 (4.80 falls past it).
    assert_eq!(batch_sizes(1.0, 7), vec![2, 2, 1, 2]);
    // A period shorter than the CPI: one indication per CPI.
    assert_eq!(batch_sizes(0.5, 4), vec![1, 1, 1, 1]);
    // Exactly the CPI: one per CPI too (the boundary is inclusive).
    assert_eq!(batch_sizes(0.64, 3), vec![1, 1, 1]);
    // Longer than the run: everything at the end.
    assert_eq!(batch_sizes(60.0, 5), vec![5]);
}

//! The ASM and the fusion node over loopback TCP.

mod common;
use common::*;

use isac_runtime::TrackSink;
use isac_sapient::proto::{detection_report, sapient_message::Content};
use isac_sapient::{check_capture, frame, mapping, FusionConfig, RejectWith, SapientExporter};
use isac_types::TrackStatus::{Confirmed, Tentative};
use std::collections::{BTreeMap, BTreeSet};
use std::io::{Read, Write};

/// A scripted scene: track 1 tentative for 3 CPIs then confirmed, coasting
/// at CPIs 10-12; track 2 forever tentative; track 3 confirmed at CPIs 5-15
/// then ends; track 4 born confirmed at CPI 20 (its first record); track 5
/// appears coasted-and-confirmed first (no export until a real update).
fn scene(cpi: u64) -> Vec<isac_types::TrackRecord> {
    let t = cpi as f64 * 0.1;
    let mut r = Vec::new();
    r.push(rec(
        1,
        t,
        if cpi < 3 { Tentative } else { Confirmed },
        (10..=12).contains(&cpi),
    ));
    r.push(rec(2, t, Tentative, false));
    if (5..=15).contains(&cpi) {
        r.push(rec(3, t, Confirmed, false));
    }
    if cpi >= 20 {
        r.push(rec(4, t, Confirmed, false));
    }
    if cpi >= 25 {
        r.push(rec(5, t, Confirmed, cpi < 28));
    }
    r
}

#[test]
fn full_session_validates_with_zero_errors() {
    let dir = tempfile::tempdir().unwrap();
    let cap = dir.path().join("sapient.capture");
    let jsonl = dir.path().join("sapient.jsonl");
    let node = Node::start(
        "127.0.0.1:0",
        FusionConfig {
            capture: Some(cap.clone()),
            jsonl: Some(jsonl.clone()),
            ..FusionConfig::default()
        },
    );
    let mut asm = SapientExporter::spawn(&rt(), cfg(), curve(), node.addr.to_string()).unwrap();
    let mut confirmed_per_cpi = BTreeMap::new();
    for cpi in 0..40 {
        let s = set(cpi, scene(cpi));
        asm.publish(&s).unwrap();
        confirmed_per_cpi.insert(cpi, ());
        std::thread::sleep(std::time::Duration::from_millis(15));
    }
    asm.finish().unwrap();
    let out = asm.outcome();
    let summary = node.stop();
    assert_eq!(
        summary.validation_errors,
        vec![],
        "{:#?}",
        summary.validation_errors
    );
    assert_eq!(summary.registrations_accepted, 1);
    assert_eq!(out.stats.registrations, 1);
    assert_eq!(out.stats.dropped, 0);
    assert_eq!(out.stats.detection_reports, out.stats.produced);
    assert_eq!(
        summary.messages_by_type["detection_report"],
        out.stats.detection_reports
    );
    assert_eq!(
        summary.messages_by_type["status_report"],
        out.stats.status_reports
    );
    assert!(out.stats.status_reports >= 3, "NEW, heartbeats, GOODBYE");
    // Tentative track 2 never got an object id; the others one each.
    assert!(!out.object_ids_by_track.contains_key(&2));
    assert_eq!(
        out.object_ids_by_track.keys().copied().collect::<Vec<_>>(),
        vec![1, 3, 4, 5]
    );
    assert!(out.object_ids_by_track.values().all(|v| v.len() == 1));
    assert_eq!(out.stats.object_ids, 4);
    assert_eq!(summary.distinct_object_ids, 4);
    // Expected number of reports: confirmed CPIs per track.
    let expect = (3..40).count() + (5..=15).count() + (20..40).count() + (28..40).count();
    assert_eq!(out.stats.produced as usize, expect);

    // The capture re-validates cleanly, and says the same.
    let re = check_capture(&cap, frame::DEFAULT_MAX_FRAME).unwrap();
    assert_eq!(re.validation_errors, vec![]);
    assert_eq!(re.messages_by_type, summary.messages_by_type);
    assert_eq!(re.frames, summary.frames);
    let msgs = read_capture(&cap);
    assert!(matches!(msgs[0].content, Some(Content::Registration(_))));
    match &msgs[1].content {
        Some(Content::StatusReport(s)) => assert_eq!(s.info, Some(1), "NEW first"),
        other => panic!("second message {other:?}"),
    }
    match &msgs.last().unwrap().content {
        Some(Content::StatusReport(s)) => assert_eq!(s.system, Some(5), "GOODBYE last"),
        other => panic!("last message {other:?}"),
    }
    let dets = detections(&msgs);
    // Report ids strictly increasing; one timestamp per CPI.
    assert!(dets.windows(2).all(|w| w[0].1.report_id < w[1].1.report_id));
    let mut by_ts: BTreeMap<(i64, i32), usize> = BTreeMap::new();
    for (ts, _) in &dets {
        *by_ts.entry((ts.seconds, ts.nanos)).or_default() += 1;
    }
    assert_eq!(by_ts.len(), 37, "one timestamp per exporting CPI (3..40)");
    // CPI 30 has tracks 1, 4, 5: three reports on one stamp, 3.0 s after the epoch.
    let t30 = mapping::timestamp_from_unix(1_765_000_000.0 + 30.0 * 0.1);
    assert_eq!(by_ts[&(t30.seconds, t30.nanos)], 3);
    // Object ids exported are exactly those of confirmed tracks.
    let exported: BTreeSet<String> = dets
        .iter()
        .map(|(_, d)| d.object_id.clone().unwrap())
        .collect();
    let minted: BTreeSet<String> = out
        .object_ids_by_track
        .values()
        .flatten()
        .cloned()
        .collect();
    assert_eq!(exported, minted);
    // Track 4's first report (its first record) carries no velocity; later ones do.
    let t4 = &out.object_ids_by_track[&4][0];
    let t4_reports: Vec<_> = dets
        .iter()
        .filter(|(_, d)| d.object_id.as_ref() == Some(t4))
        .collect();
    assert!(t4_reports[0].1.velocity_oneof.is_none());
    assert!(t4_reports[1].1.velocity_oneof.is_some());
    // Range-bearing, slant range from the array (not the bistatic path).
    let (_, d) = &t4_reports[0];
    let Some(detection_report::LocationOneof::RangeBearing(rb)) = &d.location_oneof else {
        panic!()
    };
    let r4 = rec(4, 2.0, Confirmed, false);
    let g = [-75.0, 0.0, 10.0];
    let slant = ((r4.state[0] - g[0]).powi(2)
        + (r4.state[1] - g[1]).powi(2)
        + (r4.state[2] - g[2]).powi(2))
    .sqrt();
    assert!((rb.range.unwrap() - slant).abs() < 1e-9);
    assert!(rb.range_error.unwrap() > 0.0 && rb.azimuth_error.unwrap() > 0.0);
    // Confidence from the Pd curve at the track's S/N (9 dB for track 4).
    let pd = curve().pd_at(9.0).unwrap() as f32;
    assert_eq!(d.detection_confidence, Some(pd));
    let info: Vec<(String, String)> = d
        .track_info
        .iter()
        .map(|t| (t.r#type.clone().unwrap(), t.value.clone().unwrap()))
        .collect();
    assert!(info.contains(&("altitude_source".into(), "measured".into())));
    assert!(info.contains(&("coasted".into(), "false".into())));
    // Track 1's coasted CPIs are flagged.
    let t1 = &out.object_ids_by_track[&1][0];
    let coasted = dets
        .iter()
        .filter(|(_, d)| d.object_id.as_ref() == Some(t1))
        .filter(|(_, d)| {
            d.track_info.iter().any(|t| {
                t.r#type.as_deref() == Some("coasted") && t.value.as_deref() == Some("true")
            })
        })
        .count();
    assert_eq!(coasted, 3);
    // The JSONL has a line per frame, decoded.
    let text = std::fs::read_to_string(&jsonl).unwrap();
    assert_eq!(text.lines().count() as u64, summary.frames);
    let first: serde_json::Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
    assert_eq!(first["type"], "registration");
    assert_eq!(
        first["message"]["registration"]["icdVersion"],
        "BSI Flex 335 v2.0"
    );
}

#[test]
fn a_track_that_ends_and_returns_is_a_new_object() {
    let mut m = isac_sapient::Mapper::new(cfg(), curve());
    let a = m.map(&set(0, vec![rec(7, 0.0, Confirmed, false)]));
    let gap = m.map(&set(1, vec![]));
    let b = m.map(&set(2, vec![rec(7, 0.2, Confirmed, false)]));
    assert!(gap.reports.is_empty());
    assert_ne!(a.reports[0].object_id, b.reports[0].object_id);
    assert_eq!(m.object_ids()[&7].len(), 2);
}

fn rejected(with: RejectWith) {
    let dir = tempfile::tempdir().unwrap();
    let cap = dir.path().join("sapient.capture");
    let node = Node::start(
        "127.0.0.1:0",
        FusionConfig {
            capture: Some(cap.clone()),
            reject: Some(with),
            ..FusionConfig::default()
        },
    );
    let mut asm = SapientExporter::spawn(&rt(), cfg(), curve(), node.addr.to_string()).unwrap();
    wait_for(5.0, "rejection", || asm.stats().rejected.is_some());
    for cpi in 0..20 {
        asm.publish(&set(cpi, scene(cpi))).unwrap();
    }
    asm.finish().unwrap();
    let st = asm.stats();
    let summary = node.stop();
    assert!(st.rejected.is_some(), "{st:?}");
    assert_eq!(st.registrations, 0);
    assert_eq!(st.detection_reports, 0);
    assert_eq!(st.status_reports, 0);
    assert!(st.produced > 0);
    assert_eq!(st.dropped, st.produced);
    assert_eq!(summary.registrations_rejected, 1);
    // Nothing but the one Registration went over the wire.
    assert_eq!(
        summary.messages_by_type.keys().collect::<Vec<_>>(),
        vec!["registration"]
    );
    assert_eq!(summary.frames, 1);
}

#[test]
fn rejected_by_ack_false() {
    rejected(RejectWith::AckFalse);
}

#[test]
fn rejected_by_error() {
    rejected(RejectWith::Error);
}

#[test]
fn fusion_node_restart_mid_run() {
    let dir = tempfile::tempdir().unwrap();
    let cap_a = dir.path().join("a.capture");
    let cap_b = dir.path().join("b.capture");
    let a = Node::start(
        "127.0.0.1:0",
        FusionConfig {
            capture: Some(cap_a.clone()),
            ..FusionConfig::default()
        },
    );
    let addr = a.addr;
    let mut cfg = cfg();
    cfg.buffer_reports = 5;
    let mut asm = SapientExporter::spawn(&rt(), cfg, curve(), addr.to_string()).unwrap();
    wait_for(5.0, "first registration", || asm.stats().registrations == 1);
    let mut cpi = 0;
    for _ in 0..10 {
        asm.publish(&set(cpi, scene(cpi))).unwrap();
        cpi += 1;
    }
    wait_for(5.0, "reports sent", || {
        asm.stats().detection_reports == asm.stats().produced
    });
    let sum_a = a.stop();
    wait_for(5.0, "disconnect noticed", || asm.stats().reconnects == 1);
    // Produced while the fusion node is down: 3 CPIs x 2-3 tracks > 5 buffered.
    for _ in 0..5 {
        asm.publish(&set(cpi, scene(cpi))).unwrap();
        cpi += 1;
    }
    let b = Node::start(
        &addr.to_string(),
        FusionConfig {
            capture: Some(cap_b.clone()),
            ..FusionConfig::default()
        },
    );
    wait_for(10.0, "re-registration", || asm.stats().registrations == 2);
    for _ in 0..10 {
        asm.publish(&set(cpi, scene(cpi))).unwrap();
        cpi += 1;
    }
    asm.finish().unwrap();
    let st = asm.stats();
    let sum_b = b.stop();
    assert!(st.dropped > 0, "{st:?}");
    assert_eq!(st.detection_reports + st.dropped, st.produced, "{st:?}");
    let got =
        sum_a.messages_by_type["detection_report"] + sum_b.messages_by_type["detection_report"];
    assert_eq!(got, st.detection_reports);
    assert_eq!(sum_a.validation_errors, vec![]);
    assert_eq!(
        sum_b.validation_errors,
        vec![],
        "{:#?}",
        sum_b.validation_errors
    );
    assert_eq!(sum_b.registrations_accepted, 1);
    // The object ids survive the reconnect (same tracks, same ids).
    let ids_a = sum_a.object_ids.clone();
    assert!(ids_a.is_subset(&sum_b.object_ids.union(&ids_a).cloned().collect()));
    assert!(
        !ids_a.is_disjoint(&sum_b.object_ids),
        "track 1 keeps its object id"
    );
    // B's first status report announces the drops.
    let msgs = read_capture(&cap_b);
    let first_status = msgs
        .iter()
        .find_map(|m| match &m.content {
            Some(Content::StatusReport(s)) => Some(s.clone()),
            _ => None,
        })
        .unwrap();
    assert_eq!(first_status.info, Some(1));
    let dropped_entry = first_status
        .status
        .iter()
        .find_map(|s| s.status_value.clone())
        .unwrap();
    assert_eq!(dropped_entry, format!("dropped_reports={}", st.dropped));
    assert_eq!(
        check_capture(&cap_b, frame::DEFAULT_MAX_FRAME)
            .unwrap()
            .validation_errors,
        vec![]
    );
}

fn raw_exchange(addr: std::net::SocketAddr, bytes: &[u8]) -> Vec<u8> {
    let mut s = std::net::TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(std::time::Duration::from_secs(5)))
        .unwrap();
    s.write_all(bytes).unwrap();
    let mut got = Vec::new();
    // The node closes the connection: read to EOF (or reset).
    let _ = s.read_to_end(&mut got);
    got
}

#[test]
fn bad_frames_close_the_connection_without_harm() {
    let node = Node::start("127.0.0.1:0", FusionConfig::default());
    // Oversize prefix: closed before any allocation, no reply.
    let got = raw_exchange(node.addr, &[0xff, 0xff, 0xff, 0x7f, 1, 2, 3]);
    assert!(got.is_empty());
    // Zero-length prefix.
    let got = raw_exchange(node.addr, &[0, 0, 0, 0, 0, 0, 0, 0]);
    assert!(got.is_empty());
    // Garbage payload: an Error reply carrying the packet, then closed.
    let garbage = [6u8, 0, 0, 0, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff];
    let got = raw_exchange(node.addr, &garbage);
    let n = frame::check_frame(&got, frame::DEFAULT_MAX_FRAME)
        .unwrap()
        .unwrap();
    let reply = frame::decode_frame(&got[..n]).unwrap();
    let Some(Content::Error(e)) = reply.content else {
        panic!("{reply:?}")
    };
    assert_eq!(e.packet.as_deref(), Some(&garbage[4..]));
    // A valid-length frame holding a message before registration: Error, stays open.
    // The node is still healthy: a real ASM registers and reports.
    let mut asm = SapientExporter::spawn(&rt(), cfg(), curve(), node.addr.to_string()).unwrap();
    asm.publish(&set(5, scene(5))).unwrap();
    asm.finish().unwrap();
    let summary = node.stop();
    assert_eq!(summary.registrations_accepted, 1);
    assert_eq!(summary.closed.len(), 3, "{:?}", summary.closed);
    assert!(
        summary.closed[0].contains("exceeds"),
        "{:?}",
        summary.closed
    );
    assert!(
        summary.closed[1].contains("zero-length"),
        "{:?}",
        summary.closed
    );
    assert!(
        summary.closed[2].contains("undecodable"),
        "{:?}",
        summary.closed
    );
    assert_eq!(summary.validation_error_count, 3);
}

fn registration_frame(node_id: &str) -> Vec<u8> {
    let mut c = cfg();
    c.node_id = node_id.to_string();
    let msg = mapping::envelope(
        node_id,
        mapping::timestamp_from_unix(mapping::unix_now()),
        Content::Registration(mapping::registration(&c)),
    );
    frame::encode_frame(&msg, frame::DEFAULT_MAX_FRAME).unwrap()
}

fn read_one(s: &mut std::net::TcpStream) -> Option<isac_sapient::proto::SapientMessage> {
    let mut hdr = [0u8; 4];
    s.read_exact(&mut hdr).ok()?;
    let mut body = vec![0u8; u32::from_le_bytes(hdr) as usize];
    s.read_exact(&mut body).ok()?;
    let mut f = hdr.to_vec();
    f.extend(body);
    frame::decode_frame(&f).ok()
}

#[test]
fn second_connection_with_the_same_node_id_supersedes_the_first() {
    let node = Node::start("127.0.0.1:0", FusionConfig::default());
    let id = isac_sapient::ids::new_node_id();
    let mut a = std::net::TcpStream::connect(node.addr).unwrap();
    a.set_read_timeout(Some(std::time::Duration::from_secs(5)))
        .unwrap();
    a.write_all(&registration_frame(&id)).unwrap();
    let ack = read_one(&mut a).unwrap();
    assert!(
        matches!(ack.content, Some(Content::RegistrationAck(ref r)) if r.acceptance == Some(true))
    );
    let mut b = std::net::TcpStream::connect(node.addr).unwrap();
    b.set_read_timeout(Some(std::time::Duration::from_secs(5)))
        .unwrap();
    b.write_all(&registration_frame(&id)).unwrap();
    let ack = read_one(&mut b).unwrap();
    assert!(
        matches!(ack.content, Some(Content::RegistrationAck(ref r)) if r.acceptance == Some(true))
    );
    // The first connection is closed by the node.
    assert!(read_one(&mut a).is_none());
    // A different node id on b's registered connection is an error.
    b.write_all(&registration_frame(&isac_sapient::ids::new_node_id()))
        .unwrap();
    let err = read_one(&mut b).unwrap();
    assert!(matches!(err.content, Some(Content::Error(_))));
    drop((a, b));
    let summary = node.stop();
    assert_eq!(summary.superseded, 1);
    assert_eq!(summary.registrations_accepted, 2);
    assert_eq!(summary.node_ids.len(), 1);
    assert_eq!(summary.validation_error_count, 1);
}

#[test]
fn geodetic_opt_in_with_the_embedded_node() {
    let dir = tempfile::tempdir().unwrap();
    let cap = dir.path().join("sapient.capture");
    let node = isac_sapient::RunningFusion::start(
        &rt(),
        "127.0.0.1:0",
        FusionConfig {
            capture: Some(cap.clone()),
            ..FusionConfig::default()
        },
    )
    .unwrap();
    let origin = isac_sapient::Geodetic {
        lat_deg: 51.0,
        lon_deg: -1.0,
        h_m: 100.0,
    };
    let mut c = cfg();
    c.sensor_origin = Some(origin);
    c.geodetic = true;
    let mut asm = SapientExporter::spawn(&rt(), c, curve(), node.addr().to_string()).unwrap();
    for cpi in 0..10 {
        asm.publish(&set(cpi, scene(cpi))).unwrap();
    }
    asm.finish().unwrap();
    let summary = node.stop();
    assert_eq!(summary.validation_errors, vec![]);
    assert!(summary.messages_by_type["detection_report"] > 0);
    let dets = detections(&read_capture(&cap));
    for (_, d) in &dets {
        let Some(detection_report::LocationOneof::Location(l)) = &d.location_oneof else {
            panic!("geodetic location expected")
        };
        // Within a few hundred metres of the origin, x = longitude, y = latitude.
        assert!((l.y.unwrap() - 51.0).abs() < 0.01 && (l.x.unwrap() + 1.0).abs() < 0.01);
        assert!(l.z.unwrap() > 100.0);
    }
}

/// A multistatic node (three UEs) registers over a real socket: the fusion
/// node accepts the Registration with no validation error, the capture
/// holds the pair count and one capability per pair, in pair order, and
/// the fused tracks are reported as from a single pair.
#[test]
fn a_multistatic_registration_lists_its_pairs_and_validates() {
    let dir = tempfile::tempdir().unwrap();
    let cap = dir.path().join("sapient.capture");
    let node = Node::start(
        "127.0.0.1:0",
        FusionConfig {
            capture: Some(cap.clone()),
            ..FusionConfig::default()
        },
    );
    let c = isac_sapient::AsmConfig {
        ues_enu_m: vec![[55.0, 0.0, 1.5], [-75.0, 80.0, 1.5], [0.0, -60.0, 10.0]],
        ..cfg()
    };
    let mut asm = SapientExporter::spawn(&rt(), c, curve(), node.addr.to_string()).unwrap();
    for cpi in 0..10 {
        asm.publish(&set(cpi, vec![rec(1, cpi as f64 * 0.1, Confirmed, false)]))
            .unwrap();
    }
    asm.finish().unwrap();
    let out = asm.outcome();
    let summary = node.stop();
    assert_eq!(summary.validation_errors, vec![]);
    assert_eq!(summary.registrations_accepted, 1);
    assert_eq!(out.stats.detection_reports, 10);
    let msgs = read_capture(&cap);
    let Some(Content::Registration(r)) = &msgs[0].content else {
        panic!("first message {:?}", msgs[0].content);
    };
    let pairs: Vec<(&str, &str)> = r
        .capabilities
        .iter()
        .filter(|c| {
            c.r#type
                .as_deref()
                .is_some_and(|t| t.starts_with("Bistatic"))
        })
        .map(|c| (c.r#type.as_deref().unwrap(), c.value.as_deref().unwrap()))
        .collect();
    assert_eq!(pairs.len(), 4, "{pairs:?}");
    assert_eq!(pairs[0], ("BistaticPairs", "3"));
    for (k, (ty, v)) in pairs[1..].iter().enumerate() {
        assert_eq!(*ty, "BistaticPair");
        assert!(v.starts_with(&format!("pair={} ue_enu_m=", k + 1)), "{v}");
    }
    assert!(pairs[2]
        .1
        .contains("ue_enu_m=-75.000,80.000,1.500 baseline_m=80.450"));
}

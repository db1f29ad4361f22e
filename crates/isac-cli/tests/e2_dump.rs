//! `isac e2 dump` decodes every frame of a run's e2.pcap, and every PDU of
//! `isac run scenarios/paper-3uav.toml --e2 tcp` passes the FlexRIC strict
//! check.

use isac_e2::codec::{E2apPdu, Strictness};
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn isac() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_isac"));
    c.current_dir(root());
    c
}

#[test]
fn dump_decodes_every_frame_of_a_paper_run_and_each_passes_the_strict_check() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let run = isac()
        .args(["run", "scenarios/paper-3uav.toml", "--seed", "1", "-q"])
        .args(["--e2", "tcp", "--c2", "none", "--out"])
        .arg(&out)
        .output()
        .expect("spawn isac run");
    assert!(
        run.status.success(),
        "run failed: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    let pcap = out.join("e2.pcap");
    let recs = isac_e2::pcap::read(&pcap).unwrap();
    assert!(recs.len() > 60, "{} frames", recs.len());
    for (i, r) in recs.iter().enumerate() {
        if let Err(e) = E2apPdu::decode_strict(&r.pdu, Strictness::FlexRic) {
            panic!("frame {}: {e}", i + 1);
        }
    }

    let dump = isac()
        .args(["e2", "dump", "--strict"])
        .arg(&pcap)
        .output()
        .expect("spawn isac e2 dump");
    let text = String::from_utf8_lossy(&dump.stdout);
    assert!(
        dump.status.success(),
        "dump failed: {}\n{text}",
        String::from_utf8_lossy(&dump.stderr)
    );
    let n = recs.len();
    assert!(
        text.ends_with(&format!(
            "{n} frames, {n} decoded, 0 undecodable, 0 refused by the FlexRIC strict check\n"
        )),
        "{}",
        &text[text.len().saturating_sub(300)..]
    );
    let frames = text.lines().filter(|l| l.starts_with("frame ")).count();
    assert_eq!(frames, n);
    assert_eq!(text.matches("flexric-strict: ok").count(), n);
    // The SM-SENS payloads are decoded, E2 Setup's component parts too.
    assert!(
        text.contains("requestPart ("),
        "{}",
        &text[..2000.min(text.len())]
    );
    assert!(text.contains("responsePart ("));
    assert!(text.contains("header (") && text.contains("message ("));
    assert!(!text.contains("not SM-SENS"));
}

#[test]
fn dump_of_a_file_that_is_not_an_e2_pcap_names_the_byte() {
    let tmp = tempfile::tempdir().unwrap();
    let f = tmp.path().join("x.pcap");
    std::fs::write(&f, b"not a pcap at all, just text").unwrap();
    let out = isac().args(["e2", "dump"]).arg(&f).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("pcap byte 0"), "{err}");
}

/// A capture of the node serving a FlexRIC-style KPM monitor: E2 Setup
/// with both RAN functions, a KPM subscription (format 4, FlexRIC's
/// dialect), its response and one KPM indication (format 3).
#[test]
fn dump_decodes_kpm_payloads_by_the_ran_function_the_setup_named() {
    use isac_e2::codec::*;
    use isac_e2::kpm::{self, Dialect, EventTrigger};
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("kpm.pcap");
    let (node, ric): (std::net::SocketAddr, std::net::SocketAddr) = (
        "127.0.0.1:40000".parse().unwrap(),
        "127.0.0.1:36421".parse().unwrap(),
    );
    let mut setup = isac_e2::smsens::setup_request(
        1,
        GlobalE2NodeId::gnb(Plmn::TEST, 1, 22),
        1,
        isac_e2::smsens::component_configuration(),
    );
    if let E2apPdu::E2SetupRequest(s) = &mut setup {
        s.ran_functions.push(kpm::serve::ran_function(2));
    }
    // FlexRIC's stock KPM monitor's subscription (format 4, its dialect).
    let def = isac_e2::kpm::pyval::flexric_monitor_action();
    let rid = RicRequestId {
        requestor: 7,
        instance: 1,
    };
    let req = RicSubscriptionRequest {
        request_id: rid,
        ran_function_id: 2,
        event_trigger: EventTrigger { period_ms: 1000 }.encode(),
        actions: vec![RicActionToBeSetup {
            id: 0,
            action_type: RicActionType::Report,
            definition: Some(def.encode(Dialect::FlexRic)),
            subsequent: None,
        }],
    };
    let (resp, sub) = kpm::serve::answer(&req);
    let report = isac_types::DetectionReport::empty(
        "gnb-1",
        0,
        0,
        0.32,
        isac_types::BistaticGeometry::new(
            isac_types::Vec3::ZERO,
            isac_types::Vec3::new(100.0, 0.0, 0.0),
        ),
        isac_types::DetectorOperatingData::paper_reference(),
    );
    let ind = kpm::serve::indication_pdu(
        &sub.expect("admitted"),
        &report,
        &kpm::serve::CpiInputs::default(),
        1,
        1_766_000_000_000_000,
        Plmn::TEST.0,
    );
    {
        let w = isac_e2::pcap::PcapWriter::create(&path).unwrap();
        w.record(node, ric, &setup.encode());
        w.record(ric, node, &E2apPdu::RicSubscriptionRequest(req).encode());
        w.record(node, ric, &resp.encode());
        w.record(node, ric, &ind.encode());
    }
    let out = isac()
        .args(["e2", "dump", "--strict"])
        .arg(&path)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("ranFunctionDefinition ("), "{text}");
    assert_eq!(text.matches(", E2SM-KPM): ").count(), 5, "{text}");
    assert!(
        text.contains("(flexric dialect) ActionDefinition { style: 4"),
        "{text}"
    );
    assert!(text.contains("(flexric dialect) F3("), "{text}");
    // The header's timestamp is read in the message's dialect: the value
    // the indication was built with, not its 32-bit halves swapped.
    assert!(
        text.contains("(flexric dialect) IndicationHeader { collect_start: 1766000000000000,"),
        "{text}"
    );
    assert!(text.contains("ISAC.DetPerCpi"), "{text}");
    assert!(
        !text.contains("not SM-SENS") && !text.contains("not E2SM-KPM"),
        "{text}"
    );
    assert!(
        text.contains("4 frames, 4 decoded, 0 undecodable, 0 refused"),
        "{text}"
    );
}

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

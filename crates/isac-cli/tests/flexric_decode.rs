//! Every PDU of `e2.pcap` of `isac run scenarios/paper-3uav.toml --e2 tcp`
//! decodes in FlexRIC's own E2AP v2.03 decoding: asn1c's APER decoder and
//! constraint checker, and FlexRIC's asserting message decoder
//! (tools/flexric-check). Needs a FlexRIC checkout and build, named by
//! `ISAC_FLEXRIC_SRC` and `ISAC_FLEXRIC_BUILD`; without them the test says
//! so and passes (CI has no FlexRIC: it is not on a package registry).

use std::path::Path;
use std::process::Command;

#[test]
fn every_frame_of_e2_pcap_decodes_in_flexric() {
    let (Ok(src), Ok(build)) = (
        std::env::var("ISAC_FLEXRIC_SRC"),
        std::env::var("ISAC_FLEXRIC_BUILD"),
    ) else {
        eprintln!(
            "skipped: set ISAC_FLEXRIC_SRC (a FlexRIC checkout) and ISAC_FLEXRIC_BUILD (its build) to run"
        );
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let o = Command::new(env!("CARGO_BIN_EXE_isac"))
        .args([
            "run",
            "scenarios/paper-3uav.toml",
            "--e2",
            "tcp",
            "-q",
            "--out",
        ])
        .arg(&run)
        .current_dir(&repo)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = Command::new(repo.join("tools/flexric-check/check.sh"))
        .args([&src, &build])
        .arg(run.join("e2.pcap"))
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let last = out.lines().last().unwrap_or_default();
    let n: usize = last.split(' ').next().unwrap().parse().unwrap();
    assert!(n >= 60, "{last}");
    assert_eq!(last, format!("{n} frames, {n} passed, 0 failed"));
}

//! FlexRIC's own nearRT-RIC (default, asserting build) and its stock KPM
//! monitor xApp against `isac gnb` over SCTP, in a QEMU guest whose kernel
//! has SCTP: `tools/flexric-qemu/run.sh`, which fails naming what failed
//! (a FlexRIC abort, no accepted setup, no indication at the monitor).
//!
//! Needs `ISAC_FLEXRIC_BUILD` (a build made by
//! `tools/flexric-qemu/build-flexric.sh`) and `qemu-system-x86_64`; skips
//! with the reason otherwise. CI has neither (FlexRIC's source is not
//! fetched there), so it skips there too.

use std::path::{Path, PathBuf};
use std::process::Command;

fn on_path(name: &str) -> bool {
    std::env::var("PATH")
        .unwrap_or_default()
        .split(':')
        .any(|d| Path::new(d).join(name).is_file())
}

#[test]
fn flexric_ric_accepts_our_setup_and_its_monitor_gets_our_kpm_indications() {
    let Some(build) = std::env::var_os("ISAC_FLEXRIC_BUILD").map(PathBuf::from) else {
        eprintln!("skipped: set ISAC_FLEXRIC_BUILD (a FlexRIC build from tools/flexric-qemu/build-flexric.sh) to run");
        return;
    };
    if !on_path("qemu-system-x86_64") {
        eprintln!("skipped: no qemu-system-x86_64 on PATH (apt-get install qemu-system-x86)");
        return;
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tools/flexric-qemu/run.sh");
    let out = Command::new("bash")
        .arg(&script)
        .env("ISAC_FLEXRIC_BUILD", &build)
        .env("ISAC_BIN", env!("CARGO_BIN_EXE_isac"))
        .output()
        .expect("run tools/flexric-qemu/run.sh");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    eprintln!("{stdout}{stderr}");
    assert!(out.status.success(), "run.sh failed: {stderr}");
    // The summary's own lines, beyond the exit code.
    assert!(stdout.contains("RIC alive after monitor: yes"), "{stdout}");
    assert!(stdout.contains("ISAC.DetPerCpi"), "{stdout}");
    assert!(stdout.contains("flexric-qemu: OK"), "{stdout}");
}

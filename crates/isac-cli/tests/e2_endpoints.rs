//! `isac gnb` and `isac xapp` as two processes over loopback TCP give the
//! same tracks as the in-process `isac run` of the same scenario and seed.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn isac() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_isac"));
    c.current_dir(root());
    c
}

/// The xApp announces its bound address on stderr, after at most the
/// transport line: (address, the lines before it).
fn listening_addr(xapp: &mut std::process::Child) -> (String, Vec<String>) {
    let mut err = BufReader::new(xapp.stderr.take().unwrap());
    let mut before = Vec::new();
    for _ in 0..4 {
        let mut line = String::new();
        if err.read_line(&mut line).unwrap() == 0 {
            break;
        }
        if let Some(a) = line.trim().strip_prefix("xapp listening on ") {
            // Keep draining stderr so the xApp never blocks on a full pipe.
            std::thread::spawn(move || std::io::copy(&mut err, &mut std::io::sink()));
            return (a.to_string(), before);
        }
        before.push(line);
    }
    panic!("no 'xapp listening on' line; stderr began {before:?}");
}

/// The one line `auto` prints when it falls back to the TCP framing.
const FALLBACK: &str = "E2 over TCP with a 4-byte length framing";

fn kernel_has_sctp() -> bool {
    isac_e2::transport::sctp_available().is_ok()
}

const SCENE: &str = "scenarios/paper-3uav.toml";
/// 10.24 s of the transit (16 CPIs): tracks are born and confirmed.
const SHORT: &str = "scene.duration_s=10.24";

#[test]
fn gnb_and_xapp_processes_track_like_the_in_process_run() {
    let tmp = tempfile::tempdir().unwrap();
    let xapp_out = tmp.path().join("xapp");
    let mut xapp = isac()
        .args(["xapp", "--e2-listen", "127.0.0.1:0", "--scenario", SCENE])
        .args(["--set", SHORT, "--out"])
        .arg(&xapp_out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn isac xapp");
    let (addr, _) = listening_addr(&mut xapp);

    let gnb = isac()
        .args(["gnb", SCENE, "--seed", "1", "--set", SHORT, "--ric", &addr])
        .output()
        .expect("spawn isac gnb");
    assert!(
        gnb.status.success(),
        "gnb failed: {}",
        String::from_utf8_lossy(&gnb.stderr)
    );
    let node: serde_json::Value = serde_json::from_slice(&gnb.stdout).expect("gnb stats JSON");

    let xapp_done = xapp.wait_with_output().expect("xapp exits");
    assert!(xapp_done.status.success(), "xapp failed");
    let xs: serde_json::Value = serde_json::from_slice(&xapp_done.stdout).expect("xapp JSON");
    assert_eq!(xs["lost_cpis"], 0, "xapp summary: {xs}");
    assert!(node.is_object(), "gnb stats: {node}");

    let run_out = tmp.path().join("run");
    let run = isac()
        .args(["run", SCENE, "--seed", "1", "--set", SHORT, "--c2", "none"])
        .arg("--out")
        .arg(&run_out)
        .output()
        .expect("spawn isac run");
    assert!(
        run.status.success(),
        "run failed: {}",
        String::from_utf8_lossy(&run.stderr)
    );

    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(run_out.join("summary.json")).unwrap()).unwrap();
    let cpis = &summary["counts"]["detection_reports"];
    assert_eq!(cpis, 16, "{summary}");
    // Small reports: one indication per CPI, plus the SM-SENS end-of-stream one.
    assert_eq!(
        xs["indications"].as_u64(),
        cpis.as_u64().map(|n| n + 1),
        "xapp summary: {xs}"
    );

    let over_e2 = std::fs::read_to_string(xapp_out.join("tracks.csv")).unwrap();
    let in_process = std::fs::read_to_string(run_out.join("tracks.csv")).unwrap();
    assert!(over_e2.lines().count() > 1, "no tracks over E2:\n{over_e2}");
    assert_eq!(
        over_e2, in_process,
        "tracks differ between E2 and in-process"
    );
    assert!(xapp_out.join("e2.pcap").metadata().unwrap().len() > 0);
}

/// The stderr of `isac gnb --e2-transport TRANSPORT` to a dead address,
/// which must exit non-zero.
fn gnb_refusal(transport: &str) -> String {
    let out = isac()
        .args([
            "gnb",
            SCENE,
            "--ric",
            "127.0.0.1:9",
            "--e2-transport",
            transport,
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn gnb_refuses_an_unknown_transport_in_one_line() {
    let err = gnb_refusal("udp");
    assert!(
        err.contains("--e2-transport") && err.contains("udp"),
        "{err}"
    );
}

#[test]
fn xapp_defaults_to_sctp_and_says_in_one_line_when_it_falls_back() {
    let tmp = tempfile::tempdir().unwrap();
    let mut xapp = isac()
        .args(["xapp", "--e2-listen", "127.0.0.1:0", "--out"])
        .arg(tmp.path().join("x"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn isac xapp");
    let (_, before) = listening_addr(&mut xapp);
    xapp.kill().unwrap();
    xapp.wait().unwrap();
    let fallbacks: Vec<_> = before.iter().filter(|l| l.contains(FALLBACK)).collect();
    if kernel_has_sctp() {
        assert!(fallbacks.is_empty(), "{before:?}");
    } else {
        assert_eq!(fallbacks.len(), 1, "{before:?}");
        assert!(
            fallbacks[0].starts_with("isac xapp: ") && fallbacks[0].contains("SCTP"),
            "{before:?}"
        );
    }
}

#[test]
fn gnb_to_an_unreachable_ric_warns_and_exits_non_zero() {
    // A port that was just free: nothing listens there.
    let addr = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .to_string();
    let out = isac()
        .args(["gnb", SCENE, "--seed", "1", "--set", SHORT, "--ric", &addr])
        .output()
        .expect("spawn isac gnb");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "exit 0 with no RIC: {err}");
    assert!(
        err.contains("warning: no subscription from the RIC at"),
        "{err}"
    );
    assert!(err.contains("no E2 Setup with"), "{err}");
    let fallbacks = err.lines().filter(|l| l.contains(FALLBACK)).count();
    assert_eq!(fallbacks, usize::from(!kernel_has_sctp()), "{err}");
    // The node's counters still reach stdout.
    let st: serde_json::Value = serde_json::from_slice(&out.stdout).expect("gnb stats JSON");
    assert_eq!(st["setups"], 0, "{st}");
    assert_eq!(st["lost_cpis"], 16, "{st}");
}

#[test]
fn gnb_with_explicit_sctp_where_the_kernel_lacks_it_says_so() {
    if kernel_has_sctp() {
        eprintln!(
            "SKIP gnb_with_explicit_sctp_where_the_kernel_lacks_it_says_so: this kernel has SCTP"
        );
        return;
    }
    let err = gnb_refusal("sctp");
    assert!(
        err.contains("this kernel offers no SCTP sockets") && err.contains("--e2-transport tcp"),
        "{err}"
    );
}

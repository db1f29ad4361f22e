//! Soak: ten minutes of sensor time over real processes while every peer
//! restarts, ending with the books balanced.
//!
//! * E2: `isac gnb` and `isac xapp` over loopback TCP. The xApp is replaced
//!   mid-stream (SIGTERM, a new one on the same address), then the gNB is
//!   stopped (SIGTERM) and later killed (SIGKILL) and started again. For every
//!   node that printed its counts, its reports equal what the xApps delivered
//!   plus what the node itself could not send, and each xApp that saw a
//!   stream's end accounts every CPI of it (delivered + lost).
//! * SAPIENT: `isac run --live --c2` into an external `isac c2` that is
//!   replaced mid-run. The run is paced (a minute of sensor time at
//!   `SAPIENT_SPEED` times real time) because the reference scene's targets
//!   leave the surveillance volume within the first minute: unpaced, the whole
//!   run's detection reports are sent before a replacement could be up. The exporter's books balance (produced = sent +
//!   dropped), it reconnected, and the two fusion nodes together received no
//!   more than it sent.
//!
//! Every wait is on a condition, bounded in time; every port is bound to 0.

use serde_json::Value;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

const SCENE: &str = "scenarios/paper-3uav.toml";
/// Ten minutes of sensor time: 937 whole CPIs of 0.64 s.
const TEN_MINUTES: &str = "scene.duration_s=600";
const CPIS: u64 = 937;
/// The SAPIENT soak: one minute of sensor time, 93 whole CPIs, paced.
const ONE_MINUTE: &str = "scene.duration_s=60";
const SAPIENT_CPIS: u64 = 93;
/// Pace of the SAPIENT soak: 60 s of sensor time take 20 s.
const SAPIENT_SPEED: &str = "3";
/// The longest any one wait may take (a debug build on a loaded machine).
const WAIT_S: f64 = 300.0;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn isac() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_isac"));
    c.current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

/// A child whose stderr is read on a thread: lines carrying `marker` are sent
/// on, the rest kept for the failure message.
struct Peer {
    name: &'static str,
    child: Child,
    announced: mpsc::Receiver<String>,
}

fn spawn(name: &'static str, cmd: &mut Command, marker: &'static str) -> Peer {
    let mut child = cmd.spawn().unwrap_or_else(|e| panic!("spawn {name}: {e}"));
    let stderr = child.stderr.take().unwrap();
    let (tx, announced) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if let Some(rest) = line.split(marker).nth(1) {
                let _ = tx.send(rest.split_whitespace().next().unwrap_or("").to_string());
            }
        }
    });
    Peer {
        name,
        child,
        announced,
    }
}

impl Peer {
    fn address(&self) -> String {
        self.announced
            .recv_timeout(Duration::from_secs(60))
            .unwrap_or_else(|_| panic!("{} did not say where it listens", self.name))
    }

    fn signal(&self, sig: i32) {
        // SAFETY: kill(2) on our own child's pid.
        assert_eq!(unsafe { libc::kill(self.child.id() as i32, sig) }, 0);
    }

    /// Wait (bounded) for the exit; its code (None: killed) and stdout.
    fn wait(mut self) -> (Option<i32>, String) {
        let t0 = Instant::now();
        let status = loop {
            if let Some(st) = self.child.try_wait().unwrap() {
                break st;
            }
            if t0.elapsed().as_secs_f64() > WAIT_S {
                let _ = self.child.kill();
                panic!("{} did not exit within {WAIT_S} s", self.name);
            }
            std::thread::sleep(Duration::from_millis(50));
        };
        let mut out = String::new();
        self.child
            .stdout
            .take()
            .unwrap()
            .read_to_string(&mut out)
            .unwrap();
        (status.code(), out)
    }

    /// Stop with `sig` and parse the JSON the peer prints on the way out.
    fn stop_json(self, sig: i32) -> (Option<i32>, Value) {
        self.signal(sig);
        let name = self.name;
        let (code, out) = self.wait();
        let v = serde_json::from_str(&out)
            .unwrap_or_else(|e| panic!("{name}: no JSON summary on stdout ({e}): {out:?}"));
        (code, v)
    }
}

fn wait_for(what: &str, mut f: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !f() {
        assert!(
            t0.elapsed().as_secs_f64() < WAIT_S,
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn size(p: &Path) -> u64 {
    std::fs::metadata(p).map(|m| m.len()).unwrap_or(0)
}

fn xapp(out: &Path, listen: &str) -> Peer {
    let mut c = isac();
    c.args(["xapp", "--e2-listen", listen, "--scenario", SCENE, "--out"])
        .arg(out);
    spawn("isac xapp", &mut c, "xapp listening on ")
}

fn gnb(ric: &str) -> Peer {
    let mut c = isac();
    c.args([
        "gnb",
        SCENE,
        "--seed",
        "1",
        "--set",
        TEN_MINUTES,
        "--ric",
        ric,
    ]);
    spawn("isac gnb", &mut c, "\u{0}")
}

fn u(v: &Value, k: &str) -> u64 {
    v[k].as_u64()
        .unwrap_or_else(|| panic!("no counter {k} in {v}"))
}

/// The xApp's account of one stream: (delivered, lost, ended).
fn stream(x: &Value, epoch: u64) -> (u64, u64, bool) {
    let s = x["streams"]
        .as_array()
        .unwrap_or_else(|| panic!("no streams in {x}"))
        .iter()
        .find(|s| s["epoch"] == epoch)
        .unwrap_or_else(|| panic!("no stream epoch {epoch} in {x}"));
    (u(s, "reports"), u(s, "lost_cpis"), s["ended"] == true)
}

/// Wait until `p` (a file the peer writes as it goes) holds `bytes` more.
fn progress(p: &Path, bytes: u64) {
    let start = size(p);
    wait_for(&format!("{} to grow", p.display()), || {
        size(p) >= start + bytes
    });
}

#[test]
fn e2_peers_restart_and_every_stream_balances() {
    let tmp = tempfile::tempdir().unwrap();
    let (d1, d2, d3) = (
        tmp.path().join("x1"),
        tmp.path().join("x2"),
        tmp.path().join("x3"),
    );

    // 1. The xApp is replaced mid-stream: the node reconnects to the new one.
    let x1 = xapp(&d1, "127.0.0.1:0");
    let addr = x1.address();
    let g1 = gnb(&addr);
    progress(&d1.join("tracks.jsonl"), 64 << 10);
    let (code, s1) = x1.stop_json(libc::SIGTERM);
    assert_eq!(code, Some(143), "{s1}");
    assert_eq!(u(&s1, "subscriptions_deleted"), 1, "{s1}");
    let x2 = xapp(&d2, &addr);
    assert_eq!(x2.address(), addr);
    progress(&d2.join("tracks.jsonl"), 64 << 10);

    // 2. The node is stopped: it ends its stream, the xApp sees the end.
    let (code, n1) = g1.stop_json(libc::SIGTERM);
    assert!(
        code.is_some_and(|c| c != 0),
        "a gNB that lost CPIs exits non-zero: {n1}"
    );
    let (_, out2) = x2.wait();
    let s2: Value = serde_json::from_str(&out2).unwrap();
    let (a_del, a_lost, a_ended) = stream(&s1, 0);
    let (b_del, b_lost, b_ended) = stream(&s2, 0);
    assert!(!a_ended && b_ended, "{s1} {s2}");
    assert!(u(&n1, "reconnects") >= 1 && u(&n1, "setups") >= 2, "{n1}");
    let taken = u(&n1, "reports");
    assert!(taken < CPIS, "the stop landed mid-stream: {n1}");
    // Each xApp accounts the node's stream from its first sequence: the
    // one that saw the end covers all of it (what went to the other xApp
    // is lost to it), the one replaced covers up to its last report.
    assert_eq!(taken, b_del + b_lost, "xapp 2 {s2}\nnode {n1}");
    assert!(a_del + a_lost < taken, "xapp 1 {s1}");
    // Across both, every CPI the node took was delivered once or counted
    // lost by the node itself.
    assert_eq!(
        taken,
        a_del + b_del + u(&n1, "lost_cpis"),
        "node {n1}\nxapp 1 {s1}\nxapp 2 {s2}"
    );
    assert!(a_del > 0 && b_del > 0);

    // 3. The node is killed and a new instance starts: a new stream epoch at
    // the same xApp, which runs the full ten minutes.
    let x3 = xapp(&d3, "127.0.0.1:0");
    let addr3 = x3.address();
    let g2 = gnb(&addr3);
    progress(&d3.join("tracks.jsonl"), 64 << 10);
    g2.signal(libc::SIGKILL);
    let (code, _) = g2.wait();
    assert_eq!(code, None, "killed");
    let g3 = gnb(&addr3);
    let (code, out3) = g3.wait();
    let n3: Value = serde_json::from_str(&out3).unwrap();
    let (_, out_x3) = x3.wait();
    let s3: Value = serde_json::from_str(&out_x3).unwrap();
    assert_eq!(u(&n3, "reports"), CPIS, "{n3}");
    assert_eq!(u(&s3, "restarts"), 1, "{s3}");
    let (k_del, _, k_ended) = stream(&s3, 0);
    assert!(k_del > 0 && !k_ended, "the killed node's stream: {s3}");
    let (c_del, c_lost, c_ended) = stream(&s3, 1);
    assert!(c_ended, "{s3}");
    assert_eq!(CPIS, c_del + c_lost, "xapp {s3}");
    assert_eq!(CPIS, c_del + u(&n3, "lost_cpis"), "node {n3}\nxapp {s3}");
    // The exit says whether the new node lost anything.
    assert_eq!(code == Some(0), u(&n3, "lost_cpis") == 0, "{n3}");
}

#[test]
fn a_replaced_fusion_node_leaves_the_exporters_books_balanced() {
    let tmp = tempfile::tempdir().unwrap();
    let c2 = |capture: &Path, listen: &str| {
        let mut c = isac();
        c.args(["c2", "--json", "--listen", listen, "--capture"])
            .arg(capture);
        spawn("isac c2", &mut c, "listening on ")
    };
    let (cap1, cap2) = (tmp.path().join("c1.capture"), tmp.path().join("c2.capture"));
    let f1 = c2(&cap1, "127.0.0.1:0");
    let addr = f1.address();
    let out = tmp.path().join("run");
    let mut r = isac();
    r.args([
        "run",
        SCENE,
        "--seed",
        "1",
        "--set",
        ONE_MINUTE,
        "--live",
        "--speed",
        SAPIENT_SPEED,
    ])
    .args(["--c2", &addr, "--out"])
    .arg(&out);
    let run = spawn("isac run", &mut r, "\u{0}");
    // About a sixth of the detection reports the run sends (some 60 KiB
    // before its targets leave the surveillance volume), so the node is
    // replaced while reports still flow.
    progress(&cap1, 10 << 10);
    let (code, v1) = f1.stop_json(libc::SIGTERM);
    assert_eq!(code, Some(143), "{v1}");
    let f2 = c2(&cap2, &addr);
    assert_eq!(f2.address(), addr);
    let (run_code, _) = run.wait();
    let (_, v2) = f2.stop_json(libc::SIGTERM);
    let summary: Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let sp = &summary["sapient"];
    let (produced, sent, dropped) = (
        u(sp, "produced"),
        u(sp, "detection_reports"),
        u(sp, "dropped"),
    );
    assert_eq!(produced, sent + dropped, "{sp}");
    assert!(u(sp, "reconnects") >= 1, "{sp}");
    let got = |v: &Value| {
        v["messages_by_type"]["detection_report"]
            .as_u64()
            .unwrap_or(0)
    };
    let (g1, g2) = (got(&v1), got(&v2));
    assert!(g1 > 0 && g2 > 0, "both nodes heard the run: {v1} {v2}");
    assert!(g1 + g2 <= sent, "received {g1} + {g2} of {sent} sent: {sp}");
    assert_eq!(u(&summary, "cpis"), SAPIENT_CPIS);
    // What the run knows it could not deliver makes its exit non-zero.
    if dropped > 0 {
        assert_ne!(run_code, Some(0), "{sp}");
    }
    eprintln!(
        "sapient: produced {produced}, sent {sent}, dropped {dropped}; received {g1} + {g2}; run exit {run_code:?}"
    );
}

//! `isac c2` as a process over loopback: the recording survives SIGTERM and
//! SIGINT (exit 143 / 130), a failing write is counted and fails the exit,
//! and `--check` refuses an empty or cut capture naming the byte offset.

use isac_sapient::proto::sapient_message::Content;
use isac_sapient::{frame, mapping, AsmConfig};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_isac");

/// Start `isac c2` on port 0 with `args`; the child and its address.
fn start(args: &[&str]) -> (Child, SocketAddr) {
    let mut child = Command::new(BIN)
        .args(["c2", "--listen", "127.0.0.1:0"])
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if let Some(rest) = line.split("listening on ").nth(1) {
                let _ = tx.send(rest.split_whitespace().next().unwrap().to_string());
            }
        }
    });
    let addr = rx
        .recv_timeout(Duration::from_secs(30))
        .expect("isac c2 did not say where it listens");
    (child, addr.parse().unwrap())
}

/// Register as an ASM and read the ack; the open stream.
fn register(addr: SocketAddr) -> TcpStream {
    let cfg = AsmConfig::default();
    let msg = mapping::envelope(
        &cfg.node_id,
        mapping::timestamp_from_unix(mapping::unix_now()),
        Content::Registration(mapping::registration(&cfg)),
    );
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    s.write_all(&frame::encode_frame(&msg, frame::DEFAULT_MAX_FRAME).unwrap())
        .unwrap();
    let mut hdr = [0u8; 4];
    s.read_exact(&mut hdr).unwrap();
    let mut body = vec![0u8; u32::from_le_bytes(hdr) as usize];
    s.read_exact(&mut body).unwrap();
    s
}

fn wait_for(secs: f64, what: &str, mut f: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !f() {
        assert!(
            t0.elapsed().as_secs_f64() < secs,
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Signal the child and wait (bounded) for its exit code and stdout.
fn stop(mut child: Child, sig: i32) -> (i32, String) {
    // SAFETY: kill(2) on our own child's pid.
    assert_eq!(unsafe { libc::kill(child.id() as i32, sig) }, 0);
    let t0 = Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break st;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "isac c2 did not stop"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut out = String::new();
    child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut out)
        .unwrap();
    (status.code().expect("exited, not killed"), out)
}

fn lines(p: &Path) -> usize {
    std::fs::read_to_string(p)
        .map(|t| t.lines().count())
        .unwrap_or(0)
}

#[test]
fn a_signal_leaves_the_recording_and_summary_written_with_130_or_143() {
    for (sig, code) in [(libc::SIGTERM, 143), (libc::SIGINT, 130)] {
        let dir = tempfile::tempdir().unwrap();
        let (cap, jsonl, sum) = (
            dir.path().join("sapient.capture"),
            dir.path().join("sapient.jsonl"),
            dir.path().join("summary.json"),
        );
        let (child, addr) = start(&[
            "--capture",
            cap.to_str().unwrap(),
            "--jsonl",
            jsonl.to_str().unwrap(),
            "--summary",
            sum.to_str().unwrap(),
        ]);
        let conn = register(addr);
        // Flushed per frame: on disk while the node still runs.
        wait_for(10.0, "the registration on disk", || lines(&jsonl) == 1);
        assert!(std::fs::metadata(&cap).unwrap().len() > 4);
        let (got, out) = stop(child, sig);
        drop(conn);
        assert_eq!(got, code, "{out}");
        assert!(out.contains("frames 1"), "{out}");
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&sum).unwrap()).unwrap();
        assert_eq!(s["frames"], 1);
        assert_eq!(s["registrations_accepted"], 1);
        let check = Command::new(BIN)
            .args(["c2", "--check", cap.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(check.status.success(), "{check:?}");
    }
}

#[test]
fn a_failing_write_is_counted_and_fails_the_exit() {
    let (child, addr) = start(&["--jsonl", "/dev/full", "--json"]);
    let conn = register(addr);
    drop(conn);
    let (got, out) = stop(child, libc::SIGTERM);
    assert_ne!(got, 0, "{out}");
    assert_ne!(
        got, 143,
        "a write error must not look like a clean signal stop"
    );
    let s: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(s["write_errors"].as_u64().unwrap() >= 1, "{s}");
    assert!(
        s["first_write_error"]
            .as_str()
            .unwrap()
            .contains("/dev/full"),
        "{s}"
    );
}

#[test]
fn check_refuses_an_empty_or_cut_capture_naming_the_offset() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty.capture");
    std::fs::write(&empty, b"").unwrap();
    let out = Command::new(BIN)
        .args(["c2", "--check", empty.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("empty"), "{err}");
    // A whole registration frame, then the first 10 bytes of a second one.
    let cfg = AsmConfig::default();
    let msg = mapping::envelope(
        &cfg.node_id,
        mapping::timestamp_from_unix(mapping::unix_now()),
        Content::Registration(mapping::registration(&cfg)),
    );
    let f = frame::encode_frame(&msg, frame::DEFAULT_MAX_FRAME).unwrap();
    let mut bytes = f.clone();
    bytes.extend_from_slice(&f[..10]);
    let cut = dir.path().join("cut.capture");
    std::fs::write(&cut, &bytes).unwrap();
    let out = Command::new(BIN)
        .args(["c2", "--check", cut.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!("truncated frame at byte offset {}", f.len())),
        "{err}"
    );
}

//! Issue 26, items 4 and 10, through the built `isac` binary: a track store
//! that stalls mid-run costs bounded seconds, keeps the run and makes the
//! exit non-zero naming the store; store settings and output directories
//! that could only fail late are refused before anything is computed.

use isac_store::server::{RedisServer, StallingProxy};
use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn scenario() -> String {
    format!(
        "{}/../../scenarios/paper-3uav.toml",
        env!("CARGO_MANIFEST_DIR")
    )
}

fn isac_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_isac"))
        .args(args)
        .current_dir(dir)
        .env_remove("ISAC_LOG")
        .output()
        .expect("spawn isac")
}

fn text(o: &Output) -> String {
    format!(
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Failed with `code` and every one of `needles` on stderr.
fn fails_with(o: &Output, code: i32, needles: &[&str]) {
    assert_eq!(o.status.code(), Some(code), "{}", text(o));
    let e = String::from_utf8_lossy(&o.stderr);
    for n in needles {
        assert!(e.contains(n), "expected `{n}` in: {}", text(o));
    }
}

#[test]
fn a_redis_that_stalls_mid_run_keeps_the_run_and_fails_the_exit() {
    let Some(server) = RedisServer::start_for_test() else {
        return;
    };
    // The handshake and the first few CPIs' writes go through (their
    // replies are about 30 bytes, then 9 per record), then nothing answers.
    let proxy =
        StallingProxy::stalling_after(([127, 0, 0, 1], server.port()).into(), 150).expect("proxy");
    let tmp = tempfile::tempdir().unwrap();
    let url = proxy.url();
    let t0 = Instant::now();
    let o = isac_in(
        tmp.path(),
        &[
            "run",
            &scenario(),
            "--set",
            "scene.duration_s=12.8",
            "--links",
            "in-process",
            "--store",
            &url,
            "--store-timeout-s",
            "0.3",
            "--out",
            "r",
        ],
    );
    assert!(t0.elapsed() < Duration::from_secs(60), "{:?}", t0.elapsed());
    let sink = format!("track store {url}");
    fails_with(&o, 1, &[&sink, "the run is written to"]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains(&format!("{sink} failed at CPI")),
        "{}",
        text(&o)
    );
    // The run is committed whole, and its summary names the store.
    let run = isac_record::RunDir::open(&tmp.path().join("r")).expect("committed");
    let v: serde_json::Value = run.read_json(isac_record::RunFile::Summary).unwrap();
    assert_eq!(v["sinks_failed"][0]["sink"], sink, "{}", v["sinks_failed"]);
    assert!(v["sinks_failed"][0]["writes_lost"].as_u64().unwrap() > 0);
    for f in [
        "tracks.csv",
        "detections.jsonl",
        "truth.csv",
        "metrics_per_cpi.csv",
    ] {
        assert!(tmp.path().join("r").join(f).is_file(), "{f}");
    }
}

#[test]
fn store_settings_redis_cannot_keep_are_refused_at_the_command_line() {
    let tmp = tempfile::tempdir().unwrap();
    for (flag, value) in [
        ("--store-ttl-s", "1e308"),
        ("--store-ttl-s", "0"),
        ("--store-ttl-s", "nan"),
        ("--store-timeout-s", "0"),
    ] {
        let o = isac_in(
            tmp.path(),
            &[
                "run",
                &scenario(),
                "--store",
                "redis://127.0.0.1:1",
                flag,
                value,
                "--out",
                "r",
            ],
        );
        // clap's usage error: nothing ran.
        fails_with(&o, 2, &[flag, value]);
        assert!(!tmp.path().join("r").exists());
    }
}

#[test]
fn outputs_that_could_only_fail_at_the_end_are_refused_at_the_start() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("file"), "mine").unwrap();
    let sc = scenario();
    let run = |out: &str, extra: &[&str]| {
        let mut args = vec![
            "run",
            sc.as_str(),
            "--set",
            "scene.duration_s=1.28",
            "--out",
            out,
        ];
        args.extend_from_slice(extra);
        let t0 = Instant::now();
        let o = isac_in(tmp.path(), &args);
        (o, t0.elapsed())
    };
    // An --out that is a file, one under a file, one where nothing can be made.
    let (o, _) = run("file", &["--force"]);
    fails_with(&o, 1, &["file", "not a directory"]);
    assert_eq!(
        std::fs::read_to_string(tmp.path().join("file")).unwrap(),
        "mine"
    );
    let (o, _) = run("file/r", &[]);
    fails_with(&o, 1, &["file", "not a directory"]);
    let (o, _) = run("/proc/isac-test/r", &[]);
    fails_with(&o, 1, &["/proc/isac-test"]);
    // A mount point: the commit's rename onto it would fail after the run.
    if Path::new("/proc").is_dir() {
        for mode in [&["--force"][..], &["--force", "--live", "--speed", "1000"]] {
            let (o, _) = run("/proc", mode);
            fails_with(&o, 1, &["/proc", "mount point"]);
        }
    }
    // The xApp's directory, written in place, is checked before it listens.
    let o = isac_in(
        tmp.path(),
        &[
            "xapp",
            "--e2-listen",
            "127.0.0.1:0",
            "--out",
            "/proc/isac-test/x",
        ],
    );
    fails_with(&o, 1, &["/proc/isac-test"]);
}

//! 200 concurrent `/api/frame/{cpi}` requests over loopback: a fixed pool
//! computes them, the excess is answered 503 with Retry-After, and the
//! process does not grow a thread per request. (Alone in its test binary so
//! the thread count is the server's.)

use isac_dashboard::ServerLimits;
use isac_pipeline::run::{C2Link, RunOptions};
use std::io::{BufRead, BufReader, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

/// The process's one runtime, which the server spawns onto.
fn rt() -> isac_runtime::rt::Handle {
    isac_runtime::rt::handle().expect("runtime")
}

fn threads() -> usize {
    std::fs::read_dir("/proc/self/task").unwrap().count()
}

#[test]
fn two_hundred_frame_requests_run_on_a_fixed_pool() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let scenario = format!(
        "{}/../../scenarios/paper-3uav.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut o = RunOptions::new(scenario, 1);
    o.overrides = isac_scenario::Overrides::parse(&["scene.duration_s=6.4"]).unwrap();
    o.out_dir = Some(dir.clone());
    o.c2 = C2Link::Off;
    isac_pipeline::run::run(&o).unwrap();
    let limits = ServerLimits {
        frame_workers: 2,
        frame_queue: 4,
        ..ServerLimits::default()
    };
    let d = isac_dashboard::serve_run_dir_with_limits(
        &rt(),
        &dir,
        "127.0.0.1:0".parse().unwrap(),
        limits,
    )
    .unwrap();
    let before = threads();
    let t0 = Instant::now();
    // Every request written before any answer is read; CPIs vary so the
    // one-map cache does not answer them.
    let conns: Vec<TcpStream> = (0..200)
        .map(|i| {
            let mut s = TcpStream::connect(d.addr()).unwrap();
            s.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
            write!(
                s,
                "GET /api/frame/{} HTTP/1.1\r\nHost: t\r\nConnection: close\r\n\r\n",
                i % 10
            )
            .unwrap();
            s
        })
        .collect();
    let mut peak = threads();
    let (mut ok, mut busy) = (0, 0);
    for s in conns {
        let mut r = BufReader::new(s);
        let mut line = String::new();
        r.read_line(&mut line).unwrap();
        let mut headers = String::new();
        loop {
            let mut h = String::new();
            if r.read_line(&mut h).unwrap() == 0 || h == "\r\n" {
                break;
            }
            headers.push_str(&h.to_ascii_lowercase());
        }
        match line.split_whitespace().nth(1) {
            Some("200") => ok += 1,
            Some("503") => {
                assert!(headers.contains("retry-after: 1"), "{headers}");
                busy += 1;
            }
            other => panic!("unexpected status {other:?}: {line}"),
        }
        peak = peak.max(threads());
        assert!(t0.elapsed() < Duration::from_secs(120), "too slow");
    }
    assert_eq!(ok + busy, 200);
    assert!(ok >= 2, "ok {ok} busy {busy}");
    assert!(busy > 0, "the queue bound was never reached");
    // The frame pool's threads start with the server, before `before` is
    // counted; requests only queue for them, so none is added.
    assert!(peak <= before, "threads {before} -> {peak}");
    let st = d.server_stats();
    assert_eq!(st.frames_refused, busy as u64, "{st:?}");
    assert_eq!(st.frames_in_flight, 0, "{st:?}");
    d.stop();
}

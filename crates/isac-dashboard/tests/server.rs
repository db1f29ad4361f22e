//! The dashboard over real loopback sockets: a live run's event stream, a
//! slow client dropped and counted, and a finished run served by CPI.

use isac_dashboard::{Dashboard, Hub, LiveObserver};
use isac_pipeline::run::{run_observed, C2Link, RunOptions};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// The process's one runtime, which the server spawns onto.
fn rt() -> isac_runtime::rt::Handle {
    isac_runtime::rt::handle().expect("runtime")
}

fn scenario(name: &str) -> String {
    format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn opts(dir: &Path) -> RunOptions {
    let mut o = RunOptions::new(scenario("paper-3uav.toml"), 1);
    o.overrides = isac_scenario::Overrides::parse(&["scene.duration_s=6.4"]).unwrap();
    o.out_dir = Some(dir.to_path_buf());
    o.c2 = C2Link::Embedded;
    o
}

/// A plain HTTP/1.1 GET; returns status, headers (lower-case) and the body
/// with any chunked encoding removed.
fn get(addr: SocketAddr, path: &str) -> (u16, String, Vec<u8>) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: t\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut r = BufReader::new(s);
    let mut line = String::new();
    r.read_line(&mut line).unwrap();
    let status: u16 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
    let mut headers = String::new();
    loop {
        line.clear();
        r.read_line(&mut line).unwrap();
        if line == "\r\n" || line.is_empty() {
            break;
        }
        headers.push_str(&line.to_ascii_lowercase());
    }
    let mut body = Vec::new();
    if headers.contains("transfer-encoding: chunked") {
        loop {
            line.clear();
            r.read_line(&mut line).unwrap();
            let n = usize::from_str_radix(line.trim(), 16).unwrap();
            if n == 0 {
                break;
            }
            let mut chunk = vec![0u8; n + 2];
            r.read_exact(&mut chunk).unwrap();
            body.extend_from_slice(&chunk[..n]);
        }
    } else {
        r.read_to_end(&mut body).unwrap();
    }
    (status, headers, body)
}

/// SSE body -> (event, data) pairs.
fn events(body: &[u8]) -> Vec<(String, serde_json::Value)> {
    let text = String::from_utf8(body.to_vec()).unwrap();
    text.split("\n\n")
        .filter(|m| !m.trim().is_empty())
        .map(|m| {
            let mut ev = String::new();
            let mut data = String::new();
            for l in m.lines() {
                if let Some(v) = l.strip_prefix("event: ") {
                    ev = v.into();
                } else if let Some(v) = l.strip_prefix("data: ") {
                    data = v.into();
                }
            }
            (ev, serde_json::from_str(&data).unwrap())
        })
        .collect()
}

/// `a` and `b` are the same JSON, numbers within `tol`.
fn assert_json_near(a: &serde_json::Value, b: &serde_json::Value, tol: f64, at: &str) {
    use serde_json::Value::{Array, Number, Object};
    match (a, b) {
        (Number(x), Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!((x - y).abs() <= tol, "{at}: {x} vs {y}");
        }
        (Array(x), Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}: lengths");
            for (i, (x, y)) in x.iter().zip(y).enumerate() {
                assert_json_near(x, y, tol, &format!("{at}[{i}]"));
            }
        }
        (Object(x), Object(y)) => {
            assert_eq!(
                x.keys().collect::<Vec<_>>(),
                y.keys().collect::<Vec<_>>(),
                "{at}: keys"
            );
            for (k, x) in x {
                assert_json_near(x, &y[k], tol, &format!("{at}.{k}"));
            }
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}

/// One finished run directory, shared.
fn finished_run() -> &'static Path {
    static DIR: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    &DIR.get_or_init(|| {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("run");
        isac_pipeline::run::run(&opts(&dir)).unwrap();
        (tmp, dir)
    })
    .1
}

#[test]
fn a_live_run_streams_every_cpi_with_metrics_map_and_sapient_counters() {
    let tmp = tempfile::tempdir().unwrap();
    // A queue longer than the run, so this reader is never the slow one.
    let hub = Hub::new(1024, 1024);
    let d = Dashboard::start(&rt(), "127.0.0.1:0".parse().unwrap(), hub.clone(), None).unwrap();
    let addr = d.addr();
    let reader = std::thread::spawn(move || get(addr, "/events"));
    // The reader is subscribed before the first CPI.
    let t0 = Instant::now();
    while hub.stats().subscribed == 0 {
        assert!(t0.elapsed() < Duration::from_secs(30), "no subscription");
        std::thread::sleep(Duration::from_millis(5));
    }
    // The page's open stream counts as a client (the handler counts it
    // right after subscribing).
    while hub.stats().streams_open != 1 {
        assert!(t0.elapsed() < Duration::from_secs(30), "{:?}", hub.stats());
        std::thread::sleep(Duration::from_millis(5));
    }
    let mut obs = LiveObserver::new(
        hub.clone(),
        isac_eval::detector::characterization::default_pd_curve(),
    );
    let out = run_observed(&opts(&tmp.path().join("run")), &mut obs).unwrap();
    // The stream ends by itself after `done`, and stops counting.
    let (status, headers, body) = reader.join().unwrap();
    let t1 = Instant::now();
    while hub.stats().streams_open != 0 {
        assert!(t1.elapsed() < Duration::from_secs(30), "{:?}", hub.stats());
        std::thread::sleep(Duration::from_millis(5));
    }
    assert_eq!(status, 200);
    assert!(
        headers.contains("content-type: text/event-stream"),
        "{headers}"
    );
    let ev = events(&body);
    assert_eq!(ev[0].0, "scene");
    assert_eq!(ev[0].1["name"], "paper-3uav");
    // An unpaced run says so (the header reads "batch run").
    assert_eq!(ev[0].1["mode"], "batch");
    assert_eq!(ev[0].1["truth_paths"].as_array().unwrap().len(), 3);
    // The live scene (the manifest's scene and the truth oracle) is the one
    // `isac view` draws from the finished directory, mode aside; truth.csv
    // keeps positions to the micrometre.
    let view: serde_json::Value = serde_json::from_str(
        isac_dashboard::RunView::load(&out.dir)
            .unwrap()
            .scene_json(),
    )
    .unwrap();
    let mut live = ev[0].1.clone();
    assert_eq!(view["mode"], "view");
    live["mode"] = view["mode"].clone();
    assert_json_near(&live, &view, 1e-6, "scene");
    let frames: Vec<&serde_json::Value> =
        ev.iter().filter(|e| e.0 == "frame").map(|e| &e.1).collect();
    assert_eq!(frames.len() as u64, out.cpis, "one frame per CPI");
    for (k, f) in frames.iter().enumerate() {
        assert_eq!(f["cpi"], k as u64);
        assert!(f["metrics"].is_object(), "CPI {k} has its metric row");
    }
    assert!(frames[0]["rd"].is_object(), "the first CPI carries a map");
    let last = frames[frames.len() - 1];
    assert_eq!(last["done"], true);
    // The last frame (what a late joiner gets) carries a map and the trails.
    assert!(last["rd"].is_object());
    assert!(!last["trails"].as_object().unwrap().is_empty());
    // The last frame's incremental row is the recorded metrics_per_cpi row.
    let rows = isac_plot::rundir::read_metrics(&out.dir.join("metrics_per_cpi.csv")).unwrap();
    let row: isac_eval::PerCpiRow = serde_json::from_value(last["metrics"].clone()).unwrap();
    assert_eq!(&row, rows.last().unwrap());
    // SAPIENT counters and object ids reach the track table.
    assert!(last["sapient"]["detection_reports"].as_u64().unwrap() > 0);
    assert!(frames.iter().any(|f| f["tracks"]
        .as_array()
        .unwrap()
        .iter()
        .any(|t| t["status"] == "confirmed" && t["object_id"].is_string())));
    assert_eq!(ev.last().unwrap().0, "done");
    let s = hub.stats();
    assert_eq!(s.dropped_slow, 0);
    d.stop();
}

#[test]
fn a_slow_client_is_dropped_and_counted_and_others_are_served() {
    let hub = Hub::new(4, 16);
    hub.set_scene("{\"name\":\"slow\"}");
    let d = Dashboard::start(&rt(), "127.0.0.1:0".parse().unwrap(), hub.clone(), None).unwrap();
    // A client that asks for the stream and never reads it.
    let mut slow = TcpStream::connect(d.addr()).unwrap();
    write!(slow, "GET /events HTTP/1.1\r\nHost: t\r\n\r\n").unwrap();
    let t0 = Instant::now();
    while hub.stats().subscribed == 0 {
        assert!(t0.elapsed() < Duration::from_secs(30), "no subscription");
        std::thread::sleep(Duration::from_millis(5));
    }
    // 256 KiB frames until the socket buffers and the 4-deep queue are full.
    let big = format!("{{\"pad\":\"{}\"}}", "x".repeat(256 * 1024));
    let mut sent = 0;
    while hub.stats().dropped_slow == 0 && sent < 2000 {
        hub.publish_frame(&big, None);
        sent += 1;
        std::thread::sleep(Duration::from_millis(2));
    }
    let s = hub.stats();
    assert_eq!(s.dropped_slow, 1, "after {sent} frames: {s:?}");
    assert_eq!(s.clients, 0);
    // The server still answers others.
    let (status, _, body) = get(d.addr(), "/api/stats");
    assert_eq!(status, 200);
    let v: serde_json::Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(v["dropped_slow"], 1);
    drop(slow);
    d.stop();
}

#[test]
fn a_finished_run_is_served_by_cpi() {
    let d = isac_dashboard::serve_run_dir(&rt(), finished_run(), "127.0.0.1:0".parse().unwrap())
        .unwrap();
    let addr = d.addr();
    let (status, headers, body) = get(addr, "/");
    assert_eq!(status, 200);
    assert!(headers.contains("text/html"));
    assert!(String::from_utf8_lossy(&body).contains("id=\"tracks\""));
    let (status, _, body) = get(addr, "/app.js");
    assert_eq!(status, 200);
    assert!(String::from_utf8_lossy(&body).contains("EventSource"));
    let (_, _, body) = get(addr, "/api/scene");
    let scene: serde_json::Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(scene["mode"], "view");
    assert_eq!(scene["cpi_count"], 10);
    let (status, _, body) = get(addr, "/api/frame/4");
    assert_eq!(status, 200);
    let f: serde_json::Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(f["cpi"], 4);
    assert_eq!(f["truth"].as_array().unwrap().len(), 3);
    // The run directory kept no maps, and the server runs no second chain
    // to make one: the frame says so instead.
    assert!(f["rd"].is_null(), "{}", f["rd"]);
    assert_eq!(f["rd_absent"], isac_dashboard::frame::NO_MAPS_KEPT);
    assert!(f["trails"].is_object());
    let (status, _, body) = get(addr, "/api/frame/10");
    assert_eq!(status, 400);
    assert!(String::from_utf8_lossy(&body).contains("cpi 10"));
    let (status, _, body) = get(addr, "/api/frame/x");
    assert_eq!(status, 400);
    assert!(String::from_utf8_lossy(&body).contains("`x`"));
    // The event stream of a finished run: scene, history, last frame, done, end.
    let (_, _, body) = get(addr, "/events");
    let kinds: Vec<String> = events(&body).into_iter().map(|e| e.0).collect();
    assert_eq!(kinds, ["scene", "history", "frame", "done"]);
    d.stop();
}

/// The staged chain keeps its PHY behind E2: the observer gets no PHY
/// product, runs no second chain for one, and its frames say so; the
/// in-process chain hands its own PHY's map of the last CPI over.
#[test]
fn maps_come_from_the_runs_own_phy_only() {
    use isac_pipeline::live::{run_live_observed, Links, LiveOptions};
    let last_frame = |hub: &Hub| -> serde_json::Value {
        let last = hub.last_frame().expect("a last frame");
        let data = last.lines().find_map(|l| l.strip_prefix("data: ")).unwrap();
        serde_json::from_str(data).unwrap()
    };
    let tmp = tempfile::tempdir().unwrap();
    let hub = Hub::new(1024, 1024);
    let mut obs = LiveObserver::new(
        hub.clone(),
        isac_eval::detector::characterization::default_pd_curve(),
    );
    let live = LiveOptions {
        links: Links::InProcess,
        ..LiveOptions::default()
    };
    let (out, _) = run_live_observed(&opts(&tmp.path().join("staged")), &live, &mut obs).unwrap();
    let f = last_frame(&hub);
    assert_eq!(f["cpi"], out.cpis - 1);
    assert!(f["rd"].is_null(), "{}", f["rd"]);
    assert_eq!(f["rd_absent"], isac_dashboard::frame::NO_MAP_STAGED);

    let hub = Hub::new(1024, 1024);
    let mut obs = LiveObserver::new(
        hub.clone(),
        isac_eval::detector::characterization::default_pd_curve(),
    );
    let dir = tmp.path().join("in-process");
    let out = run_observed(&opts(&dir), &mut obs).unwrap();
    let f = last_frame(&hub);
    let rd = &f["rd"];
    assert!(rd.is_object(), "no map in the last frame");
    assert!(f["rd_absent"].is_null());
    // The last CPI always gets its own map, from the run's PHY.
    assert_eq!(rd["cpi"], out.cpis - 1);
    assert!(rd["rows"].as_u64().unwrap() > 0 && rd["cols"].as_u64().unwrap() > 0);
    // Its detections are the ones the run recorded for that CPI.
    let text = std::fs::read_to_string(dir.join("detections.jsonl")).unwrap();
    let report: serde_json::Value = serde_json::from_str(text.lines().last().unwrap()).unwrap();
    assert_eq!(report["cpi"], out.cpis - 1);
    assert_eq!(
        rd["detections"].as_array().unwrap().len(),
        report["detections"].as_array().unwrap().len()
    );
}

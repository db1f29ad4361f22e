//! The staged chain (`isac run --links real` / `--live`): it scores exactly
//! as the one-loop run, the Redis store and the embedded store give the same
//! run, a stop drains the stages through the normal end-of-run writing, and
//! a slow fusion node is throttled and counted rather than buffered.

use isac_pipeline::engine::{Observer, Quiet};
use isac_pipeline::live::{run_live, Links, LiveOptions};
use isac_pipeline::run::{run, C2Link, RunOptions};
use isac_store::server::RedisServer;
use isac_store::StoreSpec;
use isac_types::DetectionReport;
use serde_json::Value;
use std::path::Path;
use std::sync::atomic::Ordering;

fn scenario_path(name: &str) -> String {
    format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn opts(dir: &Path, c2: C2Link) -> RunOptions {
    RunOptions {
        scenario_file: scenario_path("paper-3uav.toml"),
        scenario_text: None,
        overrides: isac_scenario::Overrides::parse(&["scene.duration_s=6.4"]).unwrap(),
        seed: 1,
        out_dir: Some(dir.to_path_buf()),
        progress: false,
        e2: Default::default(),
        c2,
        pd_curve: None,
        force: false,
        budget: Default::default(),
        threads: 1,
    }
}

fn unpaced(links: Links, store: StoreSpec) -> LiveOptions {
    LiveOptions {
        links,
        store,
        ..LiveOptions::default()
    }
}

fn detections(d: &Path) -> Vec<DetectionReport> {
    isac_record::read_reports(&d.join("detections.jsonl"))
        .unwrap()
        .into_iter()
        .map(|r| DetectionReport { wall_s: None, ..r })
        .collect()
}

fn summary(d: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap()
}

/// The summary without what depends on the wall clock or on random ids.
fn deterministic(mut v: Value) -> Value {
    let o = v.as_object_mut().unwrap();
    for k in [
        "realtime_factor",
        "stage_ms_per_cpi",
        "e2",
        "sapient",
        "live",
    ] {
        o.remove(k);
    }
    v
}

fn same_files(a: &Path, b: &Path) {
    assert_eq!(detections(a), detections(b));
    for f in [
        "tracks.csv",
        "tracks.jsonl",
        "truth.csv",
        "metrics_per_cpi.csv",
    ] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f} differs"
        );
    }
}

#[test]
fn the_staged_chain_scores_exactly_as_the_one_loop_run() {
    let dir = tempfile::tempdir().unwrap();
    let base = run(&opts(&dir.path().join("loop"), C2Link::Off)).unwrap();
    let (staged, report) = run_live(
        &opts(&dir.path().join("staged"), C2Link::Off),
        &unpaced(Links::InProcess, StoreSpec::Memory),
        &mut Quiet,
    )
    .unwrap();
    same_files(&base.dir, &staged.dir);
    assert_eq!(staged.summary, base.summary);
    assert!(!report.interrupted);
    assert_eq!(report.cpis, 10);
    let v = summary(&staged.dir);
    assert_eq!(v["interrupted"], false);
    assert_eq!(v["cpis"], 10);
    assert!(v["realtime_factor"].as_f64().unwrap() > 0.0);
    for stage in [
        "channel", "phy", "e2", "tracker", "export", "record", "paced",
    ] {
        assert!(
            v["stage_ms_per_cpi"][stage].as_f64().is_some(),
            "no {stage} in {}",
            v["stage_ms_per_cpi"]
        );
    }
    // The one-loop run writes the speed block too.
    let b = summary(&base.dir);
    assert!(b["realtime_factor"].as_f64().unwrap() > 0.0);
    assert!(b["stage_ms_per_cpi"]["phy"].as_f64().unwrap() > 0.0);
}

#[test]
fn redis_and_embedded_stores_give_identical_runs_over_real_links() {
    let Some(server) = RedisServer::start_for_test() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (mem, mem_r) = run_live(
        &opts(&dir.path().join("memory"), C2Link::Embedded),
        &unpaced(Links::Real, StoreSpec::Memory),
        &mut Quiet,
    )
    .unwrap();
    let (red, red_r) = run_live(
        &opts(&dir.path().join("redis"), C2Link::Embedded),
        &unpaced(Links::Real, StoreSpec::Redis(server.url())),
        &mut Quiet,
    )
    .unwrap();
    same_files(&mem.dir, &red.dir);
    assert_eq!(
        deterministic(summary(&mem.dir)),
        deterministic(summary(&red.dir))
    );
    // The store saw the same writes and expiries, and SAPIENT exported the same.
    assert_eq!(mem_r.store_stats.puts, red_r.store_stats.puts);
    assert_eq!(mem_r.store_stats.expired, red_r.store_stats.expired);
    assert!(mem_r.store_stats.puts > 0);
    let (ms, rs) = (summary(&mem.dir), summary(&red.dir));
    for k in ["produced", "detection_reports", "dropped", "registrations"] {
        assert_eq!(ms["sapient"][k], rs["sapient"][k], "sapient {k}");
    }
    assert!(ms["sapient"]["detection_reports"].as_u64().unwrap() > 0);
    assert_eq!(ms["sapient"]["fusion_node"]["validation_error_count"], 0);
    assert_eq!(ms["e2"]["lost_cpis"], 0);
    assert!(red.dir.join("e2.pcap").metadata().unwrap().len() > 0);
    // The Redis run left the documented keys behind for an outside reader.
    let client = redis::Client::open(server.url()).unwrap();
    let mut con = client.get_connection().unwrap();
    let meta: String = redis::cmd("GET")
        .arg("isac:paper-3uav-seed1:meta")
        .query(&mut con)
        .unwrap();
    assert!(meta.contains("\"ttl_s\":5.0"), "{meta}");
}

/// Raises the stop flag after `after` CPIs, as Ctrl-C does.
struct StopAfter {
    after: u64,
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    seen: u64,
}

impl Observer for StopAfter {
    fn cpi_done(&mut self, _cpi: u64, _total: u64) {
        self.seen += 1;
        if self.seen == self.after {
            self.stop.store(true, Ordering::SeqCst);
        }
    }
}

#[test]
fn a_stop_drains_the_stages_and_writes_a_marked_run() {
    let dir = tempfile::tempdir().unwrap();
    let live = LiveOptions {
        // Paced fast enough to be short, slow enough for the stop to land.
        speed: Some(20.0),
        ..unpaced(Links::Real, StoreSpec::Memory)
    };
    // A scene far longer than the stop point: however far the sensing side
    // runs ahead of the recorder on a loaded machine (bounded queues), the
    // stop lands before its end.
    let mut o = opts(&dir.path().join("stopped"), C2Link::Embedded);
    o.overrides = isac_scenario::Overrides::parse(&["scene.duration_s=64"]).unwrap();
    let mut obs = StopAfter {
        after: 3,
        stop: live.stop.clone(),
        seen: 0,
    };
    let (out, report) = run_live(&o, &live, &mut obs).unwrap();
    assert!(report.interrupted);
    assert!(
        (3..100).contains(&report.cpis),
        "stopped at {} CPIs",
        report.cpis
    );
    let v = summary(&out.dir);
    assert_eq!(v["interrupted"], true);
    assert_eq!(v["cpis"], report.cpis);
    // Every CPI that was sensed is recorded and scored, nothing more.
    assert_eq!(detections(&out.dir).len() as u64, report.cpis);
    let rows = std::fs::read_to_string(out.dir.join("metrics_per_cpi.csv")).unwrap();
    assert_eq!(rows.lines().count() as u64, 1 + report.cpis);
    assert_eq!(v["counts"]["frames"], report.cpis, "{}", v["counts"]);
    // The links were closed in order: GOODBYE reached the fusion node.
    assert!(v["sapient"]["status_reports"].as_u64().unwrap() >= 2);
}

/// A fusion node that takes the registration but answers it only when
/// `release` is raised (a C2 too slow even to accept the sensor), then reads
/// 1 KiB per millisecond through a small receive buffer. Returns its address and the bytes
/// it read in all.
fn slow_fusion_node(
    release: std::sync::Arc<std::sync::atomic::AtomicBool>,
) -> (std::net::SocketAddr, std::thread::JoinHandle<usize>) {
    use isac_sapient::proto::{sapient_message::Content, RegistrationAck, SapientMessage};
    use std::io::{Read, Write};
    let sock = socket2::Socket::new(socket2::Domain::IPV4, socket2::Type::STREAM, None).unwrap();
    sock.set_recv_buffer_size(2048).unwrap();
    sock.bind(
        &"127.0.0.1:0"
            .parse::<std::net::SocketAddr>()
            .unwrap()
            .into(),
    )
    .unwrap();
    sock.listen(1).unwrap();
    let listener: std::net::TcpListener = sock.into();
    let addr = listener.local_addr().unwrap();
    let h = std::thread::spawn(move || {
        let (mut s, _) = listener.accept().unwrap();
        let mut header = [0u8; 4];
        s.read_exact(&mut header).unwrap();
        let mut reg = vec![0u8; u32::from_le_bytes(header) as usize];
        s.read_exact(&mut reg).unwrap();
        let t0 = std::time::Instant::now();
        while !release.load(Ordering::SeqCst) && t0.elapsed().as_secs() < 120 {
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        let ack = SapientMessage {
            content: Some(Content::RegistrationAck(RegistrationAck {
                acceptance: Some(true),
                ack_response_reason: vec![],
            })),
            ..SapientMessage::default()
        };
        s.write_all(&isac_sapient::frame::encode_frame(&ack, 1 << 20).unwrap())
            .unwrap();
        let (mut total, mut buf) = (0, [0u8; 1024]);
        loop {
            match s.read(&mut buf) {
                Ok(0) | Err(_) => return total,
                Ok(n) => total += n,
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
    });
    (addr, h)
}

/// Releases the slow node once the last CPI is recorded.
struct ReleaseAtEnd(std::sync::Arc<std::sync::atomic::AtomicBool>);

impl Observer for ReleaseAtEnd {
    fn cpi_done(&mut self, cpi: u64, total: u64) {
        if cpi + 1 == total {
            self.0.store(true, Ordering::SeqCst);
        }
    }
}

#[test]
fn a_slow_fusion_node_is_throttled_and_counted_never_buffered() {
    let dir = tempfile::tempdir().unwrap();
    let release = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let (addr, node) = slow_fusion_node(release.clone());
    let mut o = opts(&dir.path().join("slow"), C2Link::External(addr.to_string()));
    o.scenario_file = scenario_path("swarm-20.toml");
    o.overrides = isac_scenario::Overrides::parse(&["scene.duration_s=6.4"]).unwrap();
    let live = LiveOptions {
        sapient_queue_cpis: 1,
        sapient_channel_cpis: 1,
        sapient_buffer_reports: 4,
        sapient_finish_wait: std::time::Duration::from_secs(20),
        // The node answers the registration only at the run's end: however
        // long a loaded machine takes to get there, the exporter must not
        // give up and reconnect (the node accepts once).
        sapient_ack_timeout: std::time::Duration::from_secs(120),
        ..unpaced(Links::InProcess, StoreSpec::Memory)
    };
    let (out, report) = run_live(&o, &live, &mut ReleaseAtEnd(release)).unwrap();
    assert!(!report.interrupted, "the chain ran to its end");
    let v = summary(&out.dir);
    let sp = &v["sapient"];
    let st = &report.store_stats;
    let (produced, sent, dropped) = (
        sp["produced"].as_u64().unwrap(),
        sp["detection_reports"].as_u64().unwrap(),
        sp["dropped"].as_u64().unwrap(),
    );
    // Whatever the slow node could not take was dropped and counted, at the
    // exporter (its bounded buffer) or before it (views the store could not hand over).
    assert!(
        dropped + st.sapient_throttled_records > 0,
        "no pressure: {sp} {st:?}"
    );
    assert_eq!(produced, sent + dropped, "{sp}");
    assert!(sent > 0, "{sp}");
    // The node read every byte that was sent (the GOODBYE closed the stream).
    assert!(node.join().unwrap() > 0);
    // The chain itself is untouched by the slow consumer.
    let (plain, _) = run_live(
        &RunOptions {
            c2: C2Link::Off,
            out_dir: Some(dir.path().join("plain")),
            ..o.clone()
        },
        &unpaced(Links::InProcess, StoreSpec::Memory),
        &mut Quiet,
    )
    .unwrap();
    same_files(&out.dir, &plain.dir);
}

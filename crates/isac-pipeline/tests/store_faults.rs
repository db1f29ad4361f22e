//! A track store that fails mid-run (Redis stalled or killed) is given up
//! after its bounded retries: the run's own files are still written and
//! committed, and `summary.json` names the store and what it lost. A store
//! that cannot even be reached, or a TTL Redis cannot keep, is refused
//! before the run directory exists.

use isac_pipeline::engine::{Observer, Quiet};
use isac_pipeline::live::{run_live, Links, LiveOptions};
use isac_pipeline::run::{C2Link, RunOptions};
use isac_store::server::{RedisServer, SilentServer, StallingProxy};
use isac_store::{RedisLimits, StoreSpec};
use serde_json::Value;
use std::path::Path;
use std::time::{Duration, Instant};

fn opts(dir: &Path, c2: C2Link) -> RunOptions {
    RunOptions {
        scenario_file: format!(
            "{}/../../scenarios/paper-3uav.toml",
            env!("CARGO_MANIFEST_DIR")
        ),
        scenario_text: None,
        overrides: isac_scenario::Overrides::parse(&["scene.duration_s=12.8"]).unwrap(),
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

/// In-process links, one-CPI queues (the tracker runs at most a CPI or two
/// ahead of the recorder) and short Redis limits.
fn live(store: StoreSpec) -> LiveOptions {
    LiveOptions {
        links: Links::InProcess,
        store,
        queue_cpis: 1,
        store_limits: RedisLimits {
            connect_timeout: Duration::from_millis(300),
            io_timeout: Duration::from_millis(300),
            attempts: 3,
            backoff: Duration::from_millis(20),
            budget: Duration::from_millis(1500),
        },
        ..LiveOptions::default()
    }
}

/// Runs `act` once, after the first CPI is recorded.
struct AfterFirst<F: FnMut()>(Option<F>);

impl<F: FnMut()> Observer for AfterFirst<F> {
    fn cpi_done(&mut self, _cpi: u64, _total: u64) {
        if let Some(mut f) = self.0.take() {
            f();
        }
    }
}

/// The run finished and was committed with every file of its own, and its
/// summary names `url`'s store as failed, with records lost.
fn kept_and_named(dir: &Path, url: &str, cpis: u64) -> Value {
    let run = isac_record::RunDir::open(dir).expect("the run directory is committed");
    let v: Value = run.read_json(isac_record::RunFile::Summary).unwrap();
    let failed = v["sinks_failed"].as_array().expect("sinks_failed");
    assert_eq!(failed.len(), 1, "{failed:?}");
    let f = &failed[0];
    assert_eq!(f["sink"], format!("track store {url}"), "{f}");
    assert!(f["error"].as_str().unwrap().contains("gave up"), "{f}");
    assert!(f["writes_lost"].as_u64().unwrap() > 0, "{f}");
    assert!(f["cpis_lost"].as_u64().unwrap() >= 1, "{f}");
    assert!(f["at_cpi"].as_u64().unwrap() < cpis, "{f}");
    // The run's own outputs cover every CPI.
    let dets = isac_record::read_reports(&dir.join("detections.jsonl")).unwrap();
    assert_eq!(dets.len() as u64, cpis);
    let tracks = std::fs::read_to_string(dir.join("tracks.csv")).unwrap();
    assert!(tracks.lines().count() > 1, "tracks.csv has rows");
    v
}

#[test]
fn a_redis_killed_mid_run_keeps_the_run_and_names_the_store() {
    let Some(server) = RedisServer::start_for_test() else {
        return;
    };
    let url = server.url();
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("killed");
    let server = std::sync::Mutex::new(server);
    let mut obs = AfterFirst(Some(|| server.lock().unwrap().kill()));
    let t0 = Instant::now();
    let (out, report) = run_live(
        &opts(&out_dir, C2Link::Off),
        &live(StoreSpec::Redis(url.clone())),
        &mut obs,
    )
    .expect("a failed store does not fail the run");
    assert!(t0.elapsed() < Duration::from_secs(60), "{:?}", t0.elapsed());
    assert!(!report.interrupted);
    assert_eq!(out.sinks_failed.len(), 1);
    kept_and_named(&out.dir, &url, out.cpis);
    // What the store wrote before it died, plus what it lost, is all that
    // was published: nothing uncounted.
    let tracks_published: u64 = std::fs::read_to_string(out.dir.join("tracks.jsonl"))
        .unwrap()
        .lines()
        .count() as u64;
    assert_eq!(
        report.store_stats.puts + out.sinks_failed[0].writes_lost,
        tracks_published
    );
}

#[test]
fn a_redis_that_stalls_mid_run_keeps_the_run_and_names_the_store() {
    let Some(server) = RedisServer::start_for_test() else {
        return;
    };
    let proxy = StallingProxy::start(([127, 0, 0, 1], server.port()).into()).unwrap();
    let url = proxy.url();
    let dir = tempfile::tempdir().unwrap();
    let mut obs = AfterFirst(Some(|| proxy.stall()));
    let t0 = Instant::now();
    let (out, _) = run_live(
        &opts(&dir.path().join("stalled"), C2Link::Embedded),
        &live(StoreSpec::Redis(url.clone())),
        &mut obs,
    )
    .expect("a stalled store does not fail the run");
    // One command's timeouts and retries (about 1.5 s), not forever.
    assert!(t0.elapsed() < Duration::from_secs(60), "{:?}", t0.elapsed());
    let v = kept_and_named(&out.dir, &url, out.cpis);
    // SAPIENT still said GOODBYE: the export finished.
    assert!(v["sapient"]["status_reports"].as_u64().unwrap() >= 1, "{v}");
}

#[test]
fn a_redis_that_never_answers_is_refused_before_the_run_in_bounded_time() {
    let silent = SilentServer::start().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("never");
    let t0 = Instant::now();
    let e = run_live(
        &opts(&out_dir, C2Link::Off),
        &live(StoreSpec::Redis(silent.url())),
        &mut Quiet,
    )
    .expect_err("no store, no run");
    assert!(t0.elapsed() < Duration::from_secs(10), "{:?}", t0.elapsed());
    let msg = format!("{e:#}");
    assert!(
        msg.contains(&silent.url()) && msg.contains("gave up"),
        "{msg}"
    );
    assert!(!out_dir.exists(), "nothing is left behind");
}

#[test]
fn a_ttl_redis_cannot_keep_is_refused_before_anything_exists() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("ttl");
    for store in [
        StoreSpec::Memory,
        StoreSpec::Redis("redis://127.0.0.1:1".into()),
    ] {
        let lo = LiveOptions {
            store_ttl_s: 1e308,
            ..live(store)
        };
        let e = run_live(&opts(&out_dir, C2Link::Off), &lo, &mut Quiet)
            .expect_err("1e308 s is refused");
        // The library names the setting and the value; the CLI adds its flag.
        let msg = format!("{e:#}");
        assert!(
            msg.contains("store TTL") && msg.contains("1e308") && !msg.contains("--"),
            "{msg}"
        );
        assert!(!out_dir.exists());
    }
}

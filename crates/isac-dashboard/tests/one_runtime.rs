//! One tokio runtime per process: the staged chain over real links (E2 node
//! and xApp on loopback, the embedded SAPIENT fusion node and the ASM) with
//! the live dashboard serving it, all in this test's process, builds exactly
//! one runtime, and no thread of a service-owned runtime ever appears.
//! (Its own test binary, so no other test shares the process's counter.)

use isac_dashboard::{Dashboard, LiveObserver};
use isac_pipeline::live::{run_live_observed, Links, LiveOptions};
use isac_pipeline::run::{C2Link, RunOptions};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The names of this process's threads now, by thread id.
fn threads() -> BTreeMap<u64, String> {
    let mut out = BTreeMap::new();
    let Ok(dir) = std::fs::read_dir("/proc/self/task") else {
        return out;
    };
    for e in dir.flatten() {
        let Some(tid) = e.file_name().to_str().and_then(|s| s.parse().ok()) else {
            continue;
        };
        if let Ok(name) = std::fs::read_to_string(e.path().join("comm")) {
            out.insert(tid, name.trim().to_string());
        }
    }
    out
}

#[test]
fn the_chain_with_every_service_on_builds_one_runtime() {
    let dir = tempfile::tempdir().unwrap();
    let mut opts = RunOptions::new(
        format!(
            "{}/../../scenarios/paper-3uav.toml",
            env!("CARGO_MANIFEST_DIR")
        ),
        1,
    );
    opts.overrides = isac_scenario::Overrides::parse(&["scene.duration_s=6.4"]).unwrap();
    opts.out_dir = Some(dir.path().join("run"));
    opts.c2 = C2Link::Embedded;
    let live = LiveOptions {
        links: Links::Real,
        ..LiveOptions::default()
    };

    // Every thread seen while the services run (sampled; bounded in count
    // and time).
    let done = Arc::new(AtomicBool::new(false));
    let sampler = {
        let done = done.clone();
        std::thread::spawn(move || {
            let mut seen = BTreeMap::new();
            let t0 = Instant::now();
            for _ in 0..20_000 {
                seen.extend(threads());
                if done.load(Ordering::SeqCst) || t0.elapsed() > Duration::from_secs(120) {
                    break;
                }
                std::thread::sleep(Duration::from_millis(2));
            }
            seen
        })
    };

    let rt = isac_runtime::rt::handle().unwrap();
    let hub = isac_dashboard::live_hub();
    let dash = Dashboard::start(&rt, "127.0.0.1:0".parse().unwrap(), hub.clone(), None).unwrap();
    let mut observer = LiveObserver::new(
        hub,
        isac_eval::detector::characterization::default_pd_curve(),
    );
    let (out, report) = run_live_observed(&opts, &live, &mut observer).unwrap();
    dash.stop();
    done.store(true, Ordering::SeqCst);
    let seen = sampler.join().unwrap();

    // Every service was on and carried the run.
    assert_eq!(report.links, Links::Real);
    assert!(out.cpis > 0);
    let e2 = out.blocks.e2.as_ref().expect("an e2 block over real links");
    assert!(e2.indications >= out.cpis, "every CPI crossed E2: {e2:?}");
    let sapient = out.blocks.sapient_finished().expect("a SAPIENT block");
    assert!(
        sapient.detection_reports > 0,
        "tracks reached the fusion node"
    );
    assert!(
        sapient.fusion_node.is_some(),
        "the embedded fusion node ran"
    );

    assert_eq!(isac_runtime::rt::runtimes_built(), 1);
    // No runtime but the application's ran: tokio's default thread name
    // and the names the services' own runtimes used never appear, and the
    // application's threads stay within its bounds.
    let foreign: Vec<_> = seen
        .values()
        .filter(|n| {
            n.starts_with("tokio-runtime")
                || [
                    "e2-node",
                    "e2-xapp",
                    "sapient-fusion",
                    "sapient-asm",
                    "dashboard",
                ]
                .contains(&n.as_str())
        })
        .collect();
    assert!(foreign.is_empty(), "threads of other runtimes: {foreign:?}");
    let ours = seen
        .values()
        .filter(|n| n.as_str() == isac_runtime::rt::THREAD_NAME)
        .count();
    assert!(ours >= isac_runtime::rt::WORKER_THREADS, "{seen:?}");
    assert!(
        ours <= isac_runtime::rt::WORKER_THREADS + isac_runtime::rt::MAX_BLOCKING_THREADS,
        "{ours} runtime threads"
    );
}

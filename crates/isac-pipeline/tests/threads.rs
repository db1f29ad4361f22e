//! `isac run --threads N`: the sensing threads make consecutive CPIs side by
//! side, and the run's outputs are the one-thread run's, bit for bit (the
//! wall clock aside).

use isac_pipeline::run::{run, RunOptions};
use std::path::Path;

fn run_with_threads(dir: &Path, threads: usize) -> std::path::PathBuf {
    let mut o = RunOptions::new(
        format!(
            "{}/../../scenarios/paper-3uav.toml",
            env!("CARGO_MANIFEST_DIR")
        ),
        1,
    );
    // 10 CPIs: not a multiple of 3, so the last batch is a short one.
    o.overrides = isac_scenario::Overrides::parse(&["scene.duration_s=6.4"]).unwrap();
    o.out_dir = Some(dir.join(format!("threads-{threads}")));
    o.threads = threads;
    run(&o).unwrap().dir
}

/// A file's text with every `"wall_s":<number>` (the wall clock) blanked.
fn without_wall_clock(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let mut out = String::with_capacity(text.len());
    let mut rest = text.as_str();
    while let Some(i) = rest.find("\"wall_s\":") {
        out.push_str(&rest[..i + 9]);
        rest = &rest[i + 9..];
        let end = rest.find([',', '}']).unwrap_or(rest.len());
        rest = &rest[end..];
    }
    out.push_str(rest);
    out
}

#[test]
fn several_sensing_threads_give_the_one_thread_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let one = run_with_threads(dir.path(), 1);
    for threads in [2, 3] {
        let many = run_with_threads(dir.path(), threads);
        for file in [
            "detections.jsonl",
            "tracks.csv",
            "tracks.jsonl",
            "metrics_per_cpi.csv",
        ] {
            assert_eq!(
                without_wall_clock(&one.join(file)),
                without_wall_clock(&many.join(file)),
                "{file} with {threads} threads"
            );
        }
        let summary = |d: &Path| {
            let mut v: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap())
                    .unwrap();
            let o = v.as_object_mut().unwrap();
            o.remove("realtime_factor");
            o.remove("stage_ms_per_cpi");
            v
        };
        assert_eq!(
            summary(&one),
            summary(&many),
            "summary with {threads} threads"
        );
    }
}

#[test]
fn threaded_sensing_out_of_order_is_the_one_thread_sensing() {
    use isac_pipeline::engine::{Sensing, StageSeconds};
    let s = paper_3uav_short();
    let mut one = Sensing::new(&s, 4).unwrap();
    let mut two = Sensing::with_threads(&s, 4, 2).unwrap();
    assert_eq!(two.threads(), 2);
    let mut t = StageSeconds::default();
    // In order, a jump back, a jump forward, the last CPI and one past the run.
    for cpi in [0, 1, 2, 1, 7, 8, 9, 10] {
        let mut a = one.step(cpi, &mut t).unwrap();
        let mut b = two.step(cpi, &mut t).unwrap();
        (a.wall_s, b.wall_s) = (None, None);
        assert_eq!(
            serde_json::to_string(&a).unwrap(),
            serde_json::to_string(&b).unwrap(),
            "cpi {cpi}"
        );
        assert_eq!(
            one.phy().last_stats().direct_bin,
            two.phy().last_stats().direct_bin
        );
    }
}

#[test]
fn threaded_sensing_starts_its_first_cpis_at_once_and_any_first_step_is_exact() {
    use isac_pipeline::engine::{Sensing, StageSeconds};
    let s = paper_3uav_short();
    let mut one = Sensing::new(&s, 4).unwrap();
    let mut t = StageSeconds::default();
    for threads in [2, 3] {
        let mut many = Sensing::with_threads(&s, 4, threads).unwrap();
        // A worker stays at hand while the first CPIs are made.
        assert_eq!(
            serde_json::to_string(&many.channel().manifest()).unwrap(),
            serde_json::to_string(&one.channel().manifest()).unwrap()
        );
        // The first step is not at the CPIs made ahead: they are dropped.
        for cpi in [5, 6, 0, 1, 9] {
            let mut a = one.step(cpi, &mut t).unwrap();
            let mut b = many.step(cpi, &mut t).unwrap();
            (a.wall_s, b.wall_s) = (None, None);
            b.sequence = a.sequence;
            assert_eq!(
                serde_json::to_string(&a).unwrap(),
                serde_json::to_string(&b).unwrap(),
                "cpi {cpi} with {threads} threads"
            );
        }
    }
}

/// paper-3uav shortened to 6.4 s (10 CPIs).
fn paper_3uav_short() -> isac_scenario::Scenario {
    let (s, _) = isac_scenario::catalog::load_or_text(
        &format!(
            "{}/../../scenarios/paper-3uav.toml",
            env!("CARGO_MANIFEST_DIR")
        ),
        None,
        &isac_scenario::Overrides::parse(&["scene.duration_s=6.4"]).unwrap(),
    )
    .unwrap();
    s
}

//! `eval.oracle`: one tracker per target, fed by the truth. Checked against
//! the plain tracker on detections filtered by hand (one target), and its
//! feed counts against the scorer's own availability (three targets).

use isac_eval::nearest_detections;
use isac_eval::{EvalSettings, Oracle};
use isac_experiment::oracle::ID_STRIDE;
use isac_experiment::replay::{read_run, replay_records};
use isac_pipeline::run::{run, RunOptions};
use isac_types::{DetectionReport, Vec3};
use std::path::Path;

fn run_to(scene: &str, dir: &Path, seed: u64) {
    let file = format!("{}/../../scenarios/{scene}", env!("CARGO_MANIFEST_DIR"));
    run(&RunOptions {
        overrides: isac_scenario::Overrides::parse(&["scene.duration_s=12.8"]).unwrap(),
        out_dir: Some(dir.to_path_buf()),
        ..RunOptions::new(file, seed)
    })
    .unwrap();
}

fn with_oracle(o: Oracle) -> EvalSettings {
    EvalSettings {
        oracle: o,
        ..EvalSettings::default()
    }
}

#[test]
fn one_target_oracle_is_the_tracker_on_its_own_detections() {
    let tmp = tempfile::tempdir().unwrap();
    let rd = tmp.path().join("run");
    run_to("single-target.toml", &rd, 4);
    let rec = read_run(&rd).unwrap();
    let (s, _) = rec.scenario(&Default::default()).unwrap();
    assert_eq!(s.targets.len(), 1);
    let sig = isac_scenario::scoring::scoring_settings(&s.tracker).sigmas;
    // The target's nearest gating detection, kept by hand; everything else dropped.
    let mut dropped = 0;
    let filtered: Vec<DetectionReport> = rec
        .reports
        .iter()
        .map(|r| {
            let states: Vec<(Vec3, Vec3)> =
                s.targets[0].trajectory.state_at(r.t).into_iter().collect();
            let k = nearest_detections(&states, r, &sig, s.tracker.range_bias_m, s.tracker.gate)
                .first()
                .copied()
                .flatten();
            dropped += r.detections.len() - usize::from(k.is_some());
            DetectionReport {
                detections: k.map(|k| r.detections[k]).into_iter().collect(),
                ..r.clone()
            }
        })
        .collect();
    assert!(
        dropped > 0,
        "the run has no detection to drop; the check is void"
    );
    let plain = replay_records(&s, &filtered, &EvalSettings::default()).unwrap();
    assert!(!plain.tracks.is_empty());
    for mode in [Oracle::Own, Oracle::Nearest] {
        let o = replay_records(&s, &rec.reports, &with_oracle(mode)).unwrap();
        let shifted: Vec<_> = plain
            .tracks
            .iter()
            .cloned()
            .map(|mut t| {
                t.id += ID_STRIDE;
                t
            })
            .collect();
        assert_eq!(o.tracks, shifted, "{mode:?}");
        let c = o.tracker.as_ref().and_then(|c| c.oracle()).unwrap();
        assert_eq!(c.oracle, mode);
        assert_eq!(c.unused, dropped as u64, "{mode:?}");
        assert_eq!(c.shared, 0);
        // Same tracks, same truth: the scores agree too.
        assert_eq!(o.summary.coverage, plain.summary.coverage);
        assert_eq!(o.summary.idf1, plain.summary.idf1);
    }
}

#[test]
fn own_feeds_every_available_target_cpi_and_nearest_at_least_as_many() {
    let tmp = tempfile::tempdir().unwrap();
    let rd = tmp.path().join("run");
    run_to("paper-3uav.toml", &rd, 2);
    let rec = read_run(&rd).unwrap();
    let (s, _) = rec.scenario(&Default::default()).unwrap();
    let own = replay_records(&s, &rec.reports, &with_oracle(Oracle::Own)).unwrap();
    let near = replay_records(&s, &rec.reports, &with_oracle(Oracle::Nearest)).unwrap();
    let counts = |o: &isac_experiment::replay::ReplayResult| {
        o.tracker.as_ref().and_then(|c| c.oracle()).unwrap().clone()
    };
    let (own_c, near_c) = (counts(&own), counts(&near));
    // The run's availability, from the same assignment: available target-CPIs.
    let rows: serde_json::Value =
        serde_json::from_slice(&std::fs::read(rd.join("detection_summary.json")).unwrap()).unwrap();
    let available: f64 = rows
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["availability"].as_f64().unwrap() * t["live_cpis"].as_f64().unwrap())
        .sum();
    assert!(available > 10.0, "{available}");
    assert_eq!(own_c.fed as f64, available.round());
    assert_eq!(own_c.target_cpis, 3 * rec.reports.len() as u64);
    assert_eq!(own_c.shared, 0);
    assert!(near_c.fed >= own_c.fed);
    let total: u64 = rec.reports.iter().map(|r| r.detections.len() as u64).sum();
    assert_eq!(own_c.fed + own_c.unused, total);
    // Every track belongs to one of the three targets' trackers.
    for o in [&own, &near] {
        assert!(!o.tracks.is_empty());
        for t in &o.tracks {
            let target = t.id / ID_STRIDE;
            assert!(
                (1..=3).contains(&target) && t.id % ID_STRIDE > 0,
                "id {}",
                t.id
            );
        }
    }
}

//! Batch and incremental scoring agree byte for byte, snapshots do not
//! consume the scorer, and the refactor left every pre-existing number as it
//! was (`tests/data/pre_refactor_summaries.tsv` was written by the one-function
//! scorer this crate had before the generators, on the scenes below).

use isac_eval::bench::synthetic_run;
use isac_eval::{
    score, score_with_table, CpiInput, DistanceMode, EvalConfig, IncrementalScorer, RunData,
    ScoringSettings,
};
use isac_types::{
    AltitudeSource, BistaticGeometry, DetectionReport, TrackRecord, TrackStatus, TruthSample,
};
use serde_json::Value;

type Scene = (
    String,
    EvalConfig,
    Vec<TruthSample>,
    Vec<TrackRecord>,
    Vec<DetectionReport>,
    BistaticGeometry,
);

/// The scenes the pre-refactor summaries were written for: synthetic runs with
/// tentative, coasted, withheld, prior-altitude and re-numbered records.
fn scenes() -> Vec<Scene> {
    let mut v = vec![];
    for (i, &(f, t, k)) in [(60, 3, 4), (40, 2, 5), (30, 4, 2), (50, 1, 3)]
        .iter()
        .enumerate()
    {
        for (name, cfg) in [
            ("default", EvalConfig::default()),
            (
                "3d",
                EvalConfig {
                    distance: DistanceMode::ThreeD,
                    ..EvalConfig::default()
                },
            ),
            (
                "tentative",
                EvalConfig {
                    include_tentative: true,
                    scoring_gate_m: 8.0,
                    ..EvalConfig::default()
                },
            ),
        ] {
            let (truth, mut recs, reps, g) = synthetic_run(f, t, k, 100 + i as u64);
            for (n, r) in recs.iter_mut().enumerate() {
                match n % 7 {
                    0 => r.status = TrackStatus::Tentative,
                    1 => r.coasted = true,
                    2 => r.altitude_source = AltitudeSource::Withheld,
                    3 => r.altitude_source = AltitudeSource::Prior,
                    4 => r.id += 100 * (n as u64 % 3),
                    _ => {}
                }
            }
            v.push((format!("{name}-{i}"), cfg, truth, recs, reps, g));
        }
    }
    v
}

/// Keys added after the pre-refactor files were written.
fn strip_new_keys(v: &mut Value) {
    let o = v.as_object_mut().unwrap();
    o.remove("track_quality");
    // Present when a report states its range-rate interval and a sample is covered.
    o.remove("range_rate_unfolded_fraction");
    let g = o["gospa"].as_object_mut().unwrap();
    for k in ["switches_per_frame", "switching_m", "mean_with_switching_m"] {
        assert!(g.remove(k).is_some(), "gospa.{k}");
    }
    for t in o["targets"].as_object_mut().unwrap().values_mut() {
        let t = t.as_object_mut().unwrap();
        t.remove("range_rate_unfolded_fraction");
        for k in [
            "establishment_cpis",
            "establishment_latency_s",
            "breaks",
            "break_cpis",
            "redundant_cpis",
        ] {
            assert!(t.remove(k).is_some(), "targets.*.{k}");
        }
    }
}

#[test]
fn every_pre_refactor_number_is_unchanged() {
    let golden = include_str!("data/pre_refactor_summaries.tsv");
    let scenes = scenes();
    assert_eq!(golden.lines().count(), scenes.len());
    let scoring = ScoringSettings::default();
    for ((name, cfg, truth, recs, reps, g), line) in scenes.iter().zip(golden.lines()) {
        let (gname, json) = line.split_once('\t').unwrap();
        assert_eq!(gname, name);
        let data = RunData {
            truth,
            tracks: recs,
            detections: reps,
            geometry: g,
            scoring: &scoring,
        };
        let mut now = serde_json::to_value(score(&data, cfg).unwrap()).unwrap();
        strip_new_keys(&mut now);
        let before: Value = serde_json::from_str(json).unwrap();
        // Bit-exact: float_roundtrip parses every number back to the same f64,
        // and JSON numbers compare as those f64 values.
        assert_eq!(now, before, "{name}");
    }
}

/// One CPI's records: time, truth, tracks, report.
type Cpi = (
    f64,
    Vec<TruthSample>,
    Vec<TrackRecord>,
    Option<DetectionReport>,
);

/// The records of each CPI, in time order (synthetic CPIs share exact times).
fn by_cpi(truth: &[TruthSample], recs: &[TrackRecord], reps: &[DetectionReport]) -> Vec<Cpi> {
    let mut times: Vec<f64> = truth
        .iter()
        .map(|s| s.t)
        .chain(recs.iter().map(|r| r.t))
        .chain(reps.iter().map(|r| r.t))
        .collect();
    times.sort_by(f64::total_cmp);
    times.dedup();
    times
        .into_iter()
        .map(|t| {
            (
                t,
                truth.iter().filter(|s| s.t == t).cloned().collect(),
                // Reversed, so the scorer's own ordering is exercised.
                recs.iter().rev().filter(|r| r.t == t).cloned().collect(),
                reps.iter().find(|r| r.t == t).cloned(),
            )
        })
        .collect()
}

#[test]
fn batch_and_incremental_give_byte_identical_summaries_and_rows() {
    let scoring = ScoringSettings::default();
    for (name, cfg, truth, recs, reps, g) in scenes() {
        let data = RunData {
            truth: &truth,
            tracks: &recs,
            detections: &reps,
            geometry: &g,
            scoring: &scoring,
        };
        let (batch, batch_rows) = score_with_table(&data, &cfg).unwrap();
        let cpis = by_cpi(&truth, &recs, &reps);
        let mut inc = IncrementalScorer::new(&cfg, &scoring, &g).unwrap();
        let mut rows = vec![];
        let half = cpis.len() / 2;
        for (k, (t, tr, rc, rp)) in cpis.iter().enumerate() {
            let cpi = CpiInput {
                t: *t,
                truth: tr,
                tracks: rc,
                report: rp.as_ref(),
            };
            rows.push(inc.observe(&cpi).unwrap());
            if k + 1 == half {
                // A snapshot is the batch score of the run so far, and leaves
                // the scorer running.
                let cut = *t;
                let tr: Vec<_> = truth.iter().filter(|s| s.t <= cut).cloned().collect();
                let rc: Vec<_> = recs.iter().filter(|r| r.t <= cut).cloned().collect();
                let rp: Vec<_> = reps.iter().filter(|r| r.t <= cut).cloned().collect();
                let prefix = RunData {
                    truth: &tr,
                    tracks: &rc,
                    detections: &rp,
                    geometry: &g,
                    scoring: &scoring,
                };
                assert_eq!(
                    serde_json::to_string(&inc.snapshot()).unwrap(),
                    serde_json::to_string(&score(&prefix, &cfg).unwrap()).unwrap(),
                    "{name} snapshot"
                );
            }
        }
        assert_eq!(inc.frames(), cpis.len() as u64);
        assert_eq!(
            serde_json::to_string(&inc.finish()).unwrap(),
            serde_json::to_string(&batch).unwrap(),
            "{name}"
        );
        assert_eq!(rows, batch_rows, "{name}");
    }
}

#[test]
fn incremental_input_errors_name_the_cpi_and_record() {
    let (truth, recs, _, g) = synthetic_run(3, 2, 2, 1);
    let scoring = ScoringSettings::default();
    let mut inc = IncrementalScorer::new(&EvalConfig::default(), &scoring, &g).unwrap();
    let (t0, t1) = (truth[0].t, truth[2].t);
    let tr: Vec<_> = truth.iter().filter(|s| s.t == t1).cloned().collect();
    let rc: Vec<_> = recs.iter().filter(|r| r.t == t1).cloned().collect();
    let twice = vec![tr[0].clone(), tr[0].clone()];
    let dup = vec![rc[0].clone(), rc[0].clone()];
    fn cpi<'a>(t: f64, truth: &'a [TruthSample], tracks: &'a [TrackRecord]) -> CpiInput<'a> {
        CpiInput {
            t,
            truth,
            tracks,
            report: None,
        }
    }
    inc.observe(&cpi(t1, &tr, &rc)).unwrap();
    let e = inc.observe(&cpi(t0, &tr, &rc)).unwrap_err().to_string();
    assert!(e.contains("cpi 1") && e.contains("`t`"), "{e}");
    let e = inc
        .observe(&cpi(t1 + 1.0, &twice, &[]))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("cpi 1 truth[1]") && e.contains("duplicate"),
        "{e}"
    );
    let e = inc
        .observe(&cpi(t1 + 1.0, &[], &dup))
        .unwrap_err()
        .to_string();
    assert!(e.contains("cpi 1 tracks[1]"), "{e}");
    // Errors leave the scorer as it was: one CPI in.
    assert_eq!(inc.frames(), 1);
    let bad = ScoringSettings {
        gate: 0.0,
        ..scoring
    };
    let e = IncrementalScorer::new(&EvalConfig::default(), &bad, &g)
        .unwrap_err()
        .to_string();
    assert!(e.contains("scoring.gate"), "{e}");
}

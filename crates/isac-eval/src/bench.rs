//! Benchmark functions: each builds a deterministic synthetic workload from a
//! seed, times the call under test, and returns a serializable result (no
//! timing in unit tests). Run them with `cargo run --release -p isac-eval --example bench_eval`.

use crate::campaign::campaign_summary;
use crate::config::EvalConfig;
use crate::score::{score, RunData};
use crate::stats::{sign_flip, StatsConfig};
use isac_types::{
    AltitudeSource, BistaticGeometry, Detection, DetectionReport, TrackRecord, TrackStatus,
    TruthSample, Vec3,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Result of one benchmark.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BenchResult {
    /// What was timed.
    pub name: String,
    /// Workload size in the benchmark's own unit (frames, patterns, runs).
    pub items: u64,
    /// Wall time of the timed call, seconds.
    pub elapsed_s: f64,
    /// `items / elapsed_s`.
    pub items_per_s: f64,
}

fn result(name: &str, items: u64, elapsed_s: f64) -> BenchResult {
    BenchResult {
        name: name.to_string(),
        items,
        elapsed_s,
        items_per_s: items as f64 / elapsed_s.max(1e-12),
    }
}

/// A synthetic run: `targets` targets, `tracks` tracks near them (noisy), four
/// detections per CPI, `frames` CPIs.
pub fn synthetic_run(
    frames: usize,
    targets: usize,
    tracks: usize,
    seed: u64,
) -> (
    Vec<TruthSample>,
    Vec<TrackRecord>,
    Vec<DetectionReport>,
    BistaticGeometry,
) {
    let g = BistaticGeometry::new(Vec3::new(-75.0, 0.0, 10.0), Vec3::new(55.0, 0.0, 1.5));
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut truth, mut recs, mut reps) = (vec![], vec![], vec![]);
    for k in 0..frames {
        let t = 0.315 + 0.64 * k as f64;
        let pos: Vec<Vec3> = (0..targets)
            .map(|i| {
                Vec3::new(
                    -40.0 + 30.0 * i as f64,
                    -50.0 + 1.5 * k as f64 * 0.64,
                    30.0 + 10.0 * i as f64,
                )
            })
            .collect();
        for (i, p) in pos.iter().enumerate() {
            truth.push(TruthSample {
                t,
                target: format!("T{i}"),
                position_m: *p,
                velocity_mps: Vec3::new(0.0, 2.0, 0.0),
            });
        }
        for j in 0..tracks {
            let p = pos[j % targets]
                + Vec3::new(
                    rng.gen_range(-15.0..15.0),
                    rng.gen_range(-15.0..15.0),
                    rng.gen_range(-5.0..5.0),
                );
            let mut cov = [[0.0; 6]; 6];
            for (d, row) in cov.iter_mut().enumerate() {
                row[d] = 25.0;
            }
            recs.push(TrackRecord {
                t,
                id: (j + 10 * (k / 50)) as u64,
                state: [p.x, p.y, p.z, 0.0, 2.0, 0.0],
                covariance: cov,
                status: TrackStatus::Confirmed,
                coasted: rng.gen_bool(0.2),
                altitude_source: AltitudeSource::Measured,
                last_snr_db: 20.0,
            });
        }
        let detections = (0..4)
            .map(|i| {
                let m = g.measure(pos[i % targets], Vec3::new(0.0, 2.0, 0.0));
                Detection {
                    excess_range_m: m.total_range_m - g.baseline_m() + rng.gen_range(-5.0..5.0),
                    range_rate_mps: m.range_rate_mps,
                    azimuth_deg: m.azimuth_rad.to_degrees() + rng.gen_range(-5.0..5.0),
                    elevation_deg: m.elevation_rad.to_degrees(),
                    snr_db: 20.0,
                    power_db: 0.0,
                    range_bin: 0,
                    doppler_bin: 0,
                    resolution: None,
                    hover: false,
                    unfolded: None,
                }
            })
            .collect();
        reps.push(DetectionReport {
            schema_version: isac_types::DETECTION_SCHEMA_VERSION,
            node_id: "gnb-1".to_string(),
            sequence: k as u64,
            cpi: k as u64,
            t,
            detections,
            crossers: 0,
            dropped: 0,
            geometry: g,
            pair: None,
            operating: isac_types::DetectorOperatingData::paper_reference(),
            wall_s: None,
        });
    }
    (truth, recs, reps, g)
}

/// Time [`score`] on a synthetic run (frames per second).
pub fn bench_score(frames: usize, targets: usize, tracks: usize, seed: u64) -> BenchResult {
    let (truth, recs, reps, g) = synthetic_run(frames, targets, tracks, seed);
    let tr = crate::ScoringSettings::default();
    let data = RunData {
        truth: &truth,
        tracks: &recs,
        detections: &reps,
        geometry: &g,
        scoring: &tr,
    };
    let start = Instant::now();
    let s = score(&data, &EvalConfig::default());
    let elapsed = start.elapsed().as_secs_f64();
    debug_assert!(s.is_ok());
    result(
        &format!("score {frames} frames x {targets} targets x {tracks} tracks"),
        frames as u64,
        elapsed,
    )
}

/// Time the exact sign-flip test at `n` pairs (sign patterns per second).
pub fn bench_sign_flip(n: usize, seed: u64) -> BenchResult {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let d: Vec<f64> = (0..n).map(|_| rng.gen_range(-1.0..1.0)).collect();
    let start = Instant::now();
    let p = sign_flip(&d, &StatsConfig::default());
    let elapsed = start.elapsed().as_secs_f64();
    debug_assert!(p.is_some());
    result(&format!("sign-flip exact n = {n}"), 1u64 << n, elapsed)
}

/// Time a paired campaign summary of `runs` seeds per arm (runs per second).
pub fn bench_campaign(runs: usize, seed: u64) -> BenchResult {
    let tr = crate::ScoringSettings::default();
    let arm = |base: u64| -> Vec<(u64, crate::Summary)> {
        (0..runs as u64)
            .map(|s| {
                let (truth, recs, reps, g) = synthetic_run(100, 3, 4, base + s);
                let data = RunData {
                    truth: &truth,
                    tracks: &recs,
                    detections: &reps,
                    geometry: &g,
                    scoring: &tr,
                };
                (
                    s,
                    score(&data, &EvalConfig::default())
                        .unwrap_or_else(|e| panic!("synthetic run: {e}")),
                )
            })
            .collect()
    };
    let (a, b) = (arm(seed), arm(seed + 1000));
    let start = Instant::now();
    let c = campaign_summary(&a, Some(&b), true);
    let elapsed = start.elapsed().as_secs_f64();
    debug_assert!(c.is_ok());
    result(
        &format!("campaign_summary paired, {runs} seeds per arm"),
        runs as u64,
        elapsed,
    )
}

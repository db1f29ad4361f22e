//! Swarm figures on the tracker's synthetic swarm (`synth::swarm`, detections
//! drawn from the measurement model with the paper profile's characterized
//! sigmas 3.4 m / 0.031 m/s / 1.6 / 4.1 deg, which every report also declares
//! as the detector's characterization; P_D 0.9, 3 false alarms per CPI),
//! scored with the evaluation crate:
//!
//! `cargo run --release -p isac-tracker --example swarm_eval -- [TARGETS] [SEEDS] [CPIS]`
//!
//! Prints per preset: coverage, IDF1, identifiers per target, swaps per run,
//! GOSPA, JPDA clusters over the exact-event budget (track-CPIs), step time.

use isac_eval::{score, EvalConfig, RunData, ScoringSettings};
use isac_tracker::synth::{generate, swarm, SynthConfig};
use isac_tracker::{Sigmas, Tracker, TrackerConfig};
use isac_types::{MeasurementSigmas, TrackRecord, TruthSample};
use std::time::Instant;

/// `isac calibrate` on the paper profile (scenarios/paper-3uav.toml).
const CHARACTERIZED: MeasurementSigmas = MeasurementSigmas {
    range_m: 3.4,
    range_rate_mps: 0.031,
    azimuth_deg: 1.6,
    elevation_deg: 4.1,
};

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("numbers: TARGETS SEEDS CPIS"))
        .collect();
    let targets = args.first().copied().unwrap_or(50);
    let seeds = args.get(1).copied().unwrap_or(10) as u64;
    let cpis = args.get(2).copied().unwrap_or(64);
    for (label, cfg) in [
        ("default", TrackerConfig::default()),
        ("paper", TrackerConfig::paper()),
    ] {
        let mut rows: Vec<[f64; 8]> = Vec::new();
        for seed in 1..=seeds {
            let flights = swarm(targets, seed);
            let mut sc = SynthConfig::paper(0.9, 3.0, seed);
            sc.cpis = cpis;
            sc.sigmas = Sigmas::from(CHARACTERIZED);
            let mut run = generate(&sc, &flights);
            for r in &mut run.reports {
                r.operating.sigmas = CHARACTERIZED;
            }
            let mut tracker = Tracker::new(&cfg).expect("preset is valid");
            let mut tracks: Vec<TrackRecord> = Vec::new();
            let mut times = Vec::new();
            for (t, r) in run.times_s.iter().zip(&run.reports) {
                let start = Instant::now();
                let recs = tracker.step(*t, r).expect("monotonic time");
                times.push(start.elapsed().as_secs_f64() * 1e3);
                tracks.extend(recs);
            }
            let mut truth = Vec::new();
            for (t, states) in run.times_s.iter().zip(&run.truth) {
                for (f, st) in flights.iter().zip(states) {
                    if let Some((p, v)) = st {
                        truth.push(TruthSample {
                            t: *t,
                            target: f.name.clone(),
                            position_m: *p,
                            velocity_mps: *v,
                        });
                    }
                }
            }
            let scoring = ScoringSettings::default();
            let data = RunData {
                truth: &truth,
                tracks: &tracks,
                detections: &run.reports,
                geometry: &sc.geometry,
                scoring: &scoring,
            };
            let s = score(&data, &EvalConfig::default()).expect("scorable run");
            let mean_ms = times.iter().sum::<f64>() / times.len().max(1) as f64;
            let max_ms = times.iter().cloned().fold(0.0, f64::max);
            rows.push([
                s.coverage.unwrap_or(f64::NAN),
                s.idf1.unwrap_or(f64::NAN),
                s.identifiers_per_target.unwrap_or(f64::NAN),
                s.track_quality.swaps as f64,
                s.gospa.mean_m.unwrap_or(f64::NAN),
                tracker.stats().tracks.inexact_associations as f64,
                mean_ms,
                max_ms,
            ]);
        }
        let n = rows.len() as f64;
        let mean = |k: usize| rows.iter().map(|r| r[k]).sum::<f64>() / n;
        let max = |k: usize| rows.iter().map(|r| r[k]).fold(0.0, f64::max);
        println!(
            "{label}: {targets} targets, {seeds} seeds x {cpis} CPIs: coverage {:.3}, IDF1 {:.3}, \
             ids/target {:.2}, swaps/run {:.2}, GOSPA {:.2} m, over-budget track-CPIs {:.0} \
             (max {:.0}), step mean {:.3} ms (worst {:.3} ms)",
            mean(0),
            mean(1),
            mean(2),
            mean(3),
            mean(4),
            mean(5),
            max(5),
            mean(6),
            max(7)
        );
    }
}

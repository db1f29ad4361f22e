//! Tracker speed: wall time of one `Tracker::step` per CPI on synthetic
//! detections (3 UAVs of the paper scene; a swarm), for each association
//! mode, plus one EKF predict + update. Returns a serializable record.

use crate::config::{AssociationConfig, AssociationKind, TrackerConfig};
use crate::measurement::{Bistatic3d, BistaticModel};
use crate::motion::{ConstantVelocity, Predictor};
use crate::state::{GaussianState, Matrix, Vector};
use crate::synth::{generate, paper_three_uav, swarm, SynthConfig};
use crate::tracker::Tracker;
use crate::updater::{ExtendedKalmanUpdater, Updater};
use crate::MeasurementModel;
use serde::Serialize;
use std::time::Instant;

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchConfig {
    /// CPIs per scene.
    pub cpis: usize,
    /// Swarm size.
    pub swarm_targets: usize,
    /// Detection probability of the synthetic detector.
    pub pd: f64,
    /// Mean false alarms per CPI.
    pub false_alarms_per_cpi: f64,
    /// RNG seed.
    pub seed: u64,
    /// Repetitions of the single EKF update timing.
    pub ekf_repetitions: usize,
}

impl Default for BenchConfig {
    fn default() -> Self {
        BenchConfig {
            cpis: 64,
            swarm_targets: 50,
            pd: 0.9,
            false_alarms_per_cpi: 3.0,
            seed: 1,
            ekf_repetitions: 20_000,
        }
    }
}

/// Timing of one scene under one association mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchCase {
    /// Scene label.
    pub scene: String,
    /// True targets.
    pub targets: usize,
    /// Association mode on the baseline config, or `preset=NAME`.
    pub association: String,
    /// CPIs stepped.
    pub cpis: usize,
    /// Mean step time, microseconds.
    pub mean_step_us: f64,
    /// Median step time, microseconds.
    pub median_step_us: f64,
    /// Slowest step, microseconds.
    pub max_step_us: f64,
    /// Mean CPU time of the stepping thread per step, microseconds: the
    /// step's cost on one core, not inflated by other processes sharing it
    /// (equal to the wall time where the platform has no thread clock).
    pub cpu_mean_step_us: f64,
    /// Mean detections per CPI.
    pub mean_detections: f64,
    /// Mean live tracks per CPI.
    pub mean_live_tracks: f64,
    /// Tracks that reached confirmation.
    pub confirmed_tracks: u64,
    /// Track-CPIs whose JPDA cluster exceeded the event budget.
    pub inexact_associations: u64,
}

/// The benchmark record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchReport {
    /// One entry per scene and association mode.
    pub cases: Vec<BenchCase>,
    /// Mean time of one 3-D EKF predict + measurement prediction + update, microseconds.
    pub ekf_update_us: f64,
    /// The paper's Python EKF update, milliseconds (for comparison).
    pub paper_python_ekf_update_ms: f64,
    /// Whether this build had debug assertions on (timings of a debug build are not representative).
    pub debug_build: bool,
}

fn time_case(
    scene: &str,
    cfg: &BenchConfig,
    targets: &[crate::synth::SynthTarget],
    label: &str,
    tc: &TrackerConfig,
) -> BenchCase {
    let mut sc = SynthConfig::paper(cfg.pd, cfg.false_alarms_per_cpi, cfg.seed);
    sc.cpis = cfg.cpis;
    let run = generate(&sc, targets);
    let mut tracker = Tracker::new(tc).expect("preset configs are valid");
    let mut times = Vec::with_capacity(run.reports.len());
    let (mut dets, mut live) = (0usize, 0usize);
    let mut cpu_us = 0.0;
    for (t, r) in run.times_s.iter().zip(&run.reports) {
        let start = Instant::now();
        let cpu0 = thread_cpu_s();
        let recs = tracker.step(*t, r).expect("monotonic synthetic time");
        let cpu1 = thread_cpu_s();
        times.push(start.elapsed().as_secs_f64() * 1e6);
        cpu_us += match (cpu0, cpu1) {
            (Some(a), Some(b)) => (b - a) * 1e6,
            _ => times[times.len() - 1],
        };
        dets += r.detections.len();
        live += recs.len();
    }
    let n = times.len().max(1) as f64;
    let mean = times.iter().sum::<f64>() / n;
    let max = times.iter().cloned().fold(0.0, f64::max);
    times.sort_by(f64::total_cmp);
    let stats = tracker.stats();
    BenchCase {
        scene: scene.to_string(),
        targets: targets.len(),
        association: label.to_string(),
        cpis: run.reports.len(),
        mean_step_us: mean,
        median_step_us: times.get(times.len() / 2).copied().unwrap_or(0.0),
        max_step_us: max,
        cpu_mean_step_us: cpu_us / n,
        mean_detections: dets as f64 / n,
        mean_live_tracks: live as f64 / n,
        confirmed_tracks: stats.tracks.confirmed,
        inexact_associations: stats.tracks.inexact_associations,
    }
}

/// CPU time consumed by the calling thread, s (`None` where unavailable).
#[cfg(unix)]
fn thread_cpu_s() -> Option<f64> {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; the call only writes it.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    (rc == 0).then_some(ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9)
}

/// No thread clock on this platform: the caller falls back to wall time.
#[cfg(not(unix))]
fn thread_cpu_s() -> Option<f64> {
    None
}

fn time_ekf(reps: usize) -> f64 {
    let cfg = TrackerConfig::baseline();
    let model = Bistatic3d::new(crate::synth::paper_geometry(), &cfg);
    let cv = ConstantVelocity {
        sigma_accel_mps2: 0.5,
    };
    let ekf = ExtendedKalmanUpdater::plain(true);
    let x = Vector::<6>::from_column_slice(&[27.0, 0.0, 55.0, 0.0, 2.0, 0.0]);
    let mut s = GaussianState::new(x, Matrix::<6, 6>::identity() * 25.0, 0.0);
    let z = model.function(&x);
    let start = Instant::now();
    for k in 0..reps {
        let pred = cv.predict(&s, (k + 1) as f64 * 0.64);
        let Ok(mp) = ekf.predict_measurement(&pred, &model) else {
            continue;
        };
        let nu = model.residual(&z, &mp.mean);
        s = ekf.update(&pred, &mp, &nu, &model);
        s.mean = x;
    }
    std::hint::black_box(&s);
    start.elapsed().as_secs_f64() * 1e6 / reps.max(1) as f64
}

/// Run the benchmark: the paper's 3 UAVs and a `swarm_targets` swarm, each
/// through GNN, PDA, JPDA and MHT on the baseline config and through both presets.
pub fn bench(cfg: &BenchConfig) -> BenchReport {
    let scenes = [
        ("paper-3uav", paper_three_uav()),
        ("swarm", swarm(cfg.swarm_targets, cfg.seed)),
    ];
    let mut cases = Vec::new();
    for (name, targets) in &scenes {
        for kind in [
            AssociationKind::Gnn,
            AssociationKind::Pda,
            AssociationKind::Jpda,
            AssociationKind::Mht,
        ] {
            let tc = TrackerConfig {
                association: AssociationConfig::of_kind(kind),
                ..TrackerConfig::baseline()
            };
            let label = format!("{kind:?}").to_lowercase();
            cases.push(time_case(name, cfg, targets, &label, &tc));
        }
        for (label, tc) in [
            ("preset=paper", TrackerConfig::paper()),
            ("preset=default", TrackerConfig::default()),
        ] {
            cases.push(time_case(name, cfg, targets, label, &tc));
        }
    }
    BenchReport {
        cases,
        ekf_update_us: time_ekf(cfg.ekf_repetitions),
        paper_python_ekf_update_ms: 0.58,
        debug_build: cfg!(debug_assertions),
    }
}

/// A whole synthetic run through a fresh tracker, set up once: `targets`
/// UAVs of a swarm on the paper geometry (P_D 0.9, 2 false alarms per CPI,
/// 24 CPIs, seed 7) under one association on the baseline config. The case
/// `cargo bench -p isac-tracker` times with criterion (per step) and `isac
/// bench kernels` times in-process, so both time the same steps.
pub struct StepCase {
    cfg: TrackerConfig,
    run: crate::synth::SynthRun,
    kind: AssociationKind,
    targets: usize,
}

impl StepCase {
    /// The case of `targets` UAVs under `kind`.
    pub fn new(targets: usize, kind: AssociationKind) -> StepCase {
        let mut sc = SynthConfig::paper(0.9, 2.0, 7);
        sc.cpis = 24;
        StepCase {
            cfg: TrackerConfig {
                association: AssociationConfig::of_kind(kind),
                ..TrackerConfig::baseline()
            },
            run: generate(&sc, &swarm(targets, 7)),
            kind,
            targets,
        }
    }

    /// The criterion benchmark's id: `tracker step/<association>/<targets>`.
    pub fn name(&self) -> String {
        format!(
            "tracker step/{}/{}",
            format!("{:?}", self.kind).to_lowercase(),
            self.targets
        )
    }

    /// Tracker steps in one [`StepCase::run`].
    pub fn steps(&self) -> usize {
        self.run.reports.len()
    }

    /// Step a fresh tracker through the whole run.
    pub fn run(&self) {
        let mut tr = Tracker::new(&self.cfg).expect("the baseline config is valid");
        for (t, r) in self.run.times_s.iter().zip(&self.run.reports) {
            std::hint::black_box(tr.step(*t, r).expect("the synthetic run is monotonic"));
        }
    }
}

//! Monte Carlo over drawn trajectories (paper sec assoc:availability): how often
//! are jointly reportable intervals contested, and how often does elevation
//! decide, when the geometry is sampled rather than designed?
//!
//! A scene draw keeps the scenario's gNB, UE, waveform, stage configs and target
//! count, and replaces every trajectory by a level straight transit drawn from
//! the paper's envelope: uniform heading, altitude uniform in 15..120 m AGL,
//! speed uniform in 1.5..3.5 m/s, along the full chord of the scene boundary
//! through a point drawn uniformly inside it, all starting at t = 0.
//!
//! Per CPI, with the definitions of [`crate::design`]: a pair is **jointly
//! reportable** when both targets are live and outside the notch; it is
//! **contested** when the detector resolves it (resolvable and not NMS-merged:
//! two detections) but range, rate and azimuth cannot associate them
//! (`d2 < gate`); it is **elevation-decided** when it is contested and adding
//! elevation clears the gate. An interval (CPI) is jointly reportable /
//! contested / elevation-decided when some pair is. Both rates are quoted over
//! jointly reportable intervals, the unconditional rate as the paper does.

use crate::design::Cells;
use crate::design_look::Look;
use crate::trajectory::Trajectory;
use crate::validate::Scenario;
use isac_types::Vec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;

/// The envelope trajectories are drawn from.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Envelope {
    /// Altitude range above ground, m.
    pub altitude_m: (f64, f64),
    /// Speed range, m/s.
    pub speed_mps: (f64, f64),
}

impl Default for Envelope {
    fn default() -> Self {
        Envelope {
            altitude_m: (15.0, 120.0),
            speed_mps: (1.5, 3.5),
        }
    }
}

/// Counts from one or more drawn scenes.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct McCounts {
    /// Jointly reportable intervals.
    pub reportable: u64,
    /// Contested intervals.
    pub contested: u64,
    /// Elevation-decided intervals.
    pub elevation_decided: u64,
}

impl McCounts {
    fn add(self, o: McCounts) -> McCounts {
        McCounts {
            reportable: self.reportable + o.reportable,
            contested: self.contested + o.contested,
            elevation_decided: self.elevation_decided + o.elevation_decided,
        }
    }
}

/// One independent draw of `scenes` scenes.
#[derive(Debug, Clone, Serialize)]
pub struct McDraw {
    /// Draw index.
    pub draw: usize,
    /// Pooled counts.
    pub counts: McCounts,
    /// Contested / jointly reportable.
    pub contested_fraction: f64,
    /// Elevation-decided / jointly reportable.
    pub elevation_decisive_fraction: f64,
}

/// Monte Carlo result with its spread over draws.
#[derive(Debug, Clone, Serialize)]
pub struct McReport {
    /// Scenario the draws are based on.
    pub scenario: String,
    /// Targets per drawn scene.
    pub targets_per_scene: usize,
    /// Scenes per draw.
    pub scenes_per_draw: usize,
    /// Seed.
    pub seed: u64,
    /// Envelope.
    pub envelope: Envelope,
    /// Per draw.
    pub draws: Vec<McDraw>,
    /// Mean contested fraction over draws.
    pub contested_fraction_mean: f64,
    /// Min / max contested fraction over draws.
    pub contested_fraction_range: (f64, f64),
    /// Mean elevation-decisive fraction over draws.
    pub elevation_decisive_fraction_mean: f64,
    /// Min / max elevation-decisive fraction over draws.
    pub elevation_decisive_fraction_range: (f64, f64),
}

/// Draw one level straight transit inside the scene boundary.
pub fn draw_trajectory(s: &Scenario, env: &Envelope, rng: &mut ChaCha8Rng) -> Trajectory {
    let sc = &s.scene;
    loop {
        let x = rng.gen_range(sc.x_min_m..sc.x_max_m);
        let y = rng.gen_range(sc.y_min_m..sc.y_max_m);
        let z = rng
            .gen_range(env.altitude_m.0..env.altitude_m.1)
            .min(sc.z_max_m);
        let hdg: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
        let speed = rng.gen_range(env.speed_mps.0..env.speed_mps.1);
        let (dy, dx) = hdg.sin_cos();
        // Distance to the boundary forwards (t_hi) and backwards (t_lo).
        let span = |p: f64, d: f64, lo: f64, hi: f64| -> (f64, f64) {
            if d.abs() < 1e-12 {
                (f64::NEG_INFINITY, f64::INFINITY)
            } else {
                let a = (lo - p) / d;
                let b = (hi - p) / d;
                (a.min(b), a.max(b))
            }
        };
        let (ax, bx) = span(x, dx, sc.x_min_m, sc.x_max_m);
        let (ay, by) = span(y, dy, sc.y_min_m, sc.y_max_m);
        let t_lo = ax.max(ay);
        let t_hi = bx.min(by);
        if t_hi - t_lo < 10.0 {
            continue; // a corner graze: too short to be a transit
        }
        let a = Vec3::new(x + dx * t_lo, y + dy * t_lo, z);
        let b = Vec3::new(x + dx * t_hi, y + dy * t_hi, z);
        return Trajectory::new(vec![a, b], speed, 0.0);
    }
}

/// Count the intervals of one drawn scene.
pub fn scene_counts(s: &Scenario, cells: &Cells, trajs: &[Trajectory]) -> McCounts {
    let g = s.geometry();
    let end = trajs.iter().map(|t| t.end_time_s()).fold(0.0, f64::max);
    let n_cpi = (end / s.waveform.cpi_duration_s).floor() as u64;
    let mut c = McCounts::default();
    let mut live = Vec::with_capacity(trajs.len());
    for k in 0..n_cpi {
        let t = s.cpi_time_s(k);
        live.clear();
        live.extend(
            trajs
                .iter()
                .filter_map(|tr| tr.state_at(t))
                .map(|(p, v)| Look::of(&g, p, v))
                .filter(|l| !cells.in_notch(l)),
        );
        let (mut rep, mut con, mut eld) = (false, false, false);
        for i in 0..live.len() {
            for j in i + 1..live.len() {
                let (a, b) = (&live[i], &live[j]);
                rep = true;
                let two = cells.resolvable(a, b) && !cells.nms_merged(a, b);
                let d2 = cells.d2_no_elevation(a, b);
                if two && d2 < cells.gate {
                    con = true;
                    let d2e = d2 + ((a.elevation_deg - b.elevation_deg) / cells.sigma[3]).powi(2);
                    eld |= d2e >= cells.gate;
                }
            }
        }
        c.reportable += rep as u64;
        c.contested += con as u64;
        c.elevation_decided += eld as u64;
    }
    c
}

/// Run `draws` independent draws of `scenes_per_draw` scenes each, on all
/// cores; `progress` is called once per finished scene. Deterministic given
/// `seed` (each scene has its own ChaCha stream).
pub fn monte_carlo(
    s: &Scenario,
    env: &Envelope,
    scenes_per_draw: usize,
    draws: usize,
    seed: u64,
    progress: &(dyn Fn() + Sync),
) -> McReport {
    let cells = Cells::of(s);
    let n_t = s.targets.len().max(2);
    let per_draw: Vec<McCounts> = (0..draws)
        .map(|d| {
            (0..scenes_per_draw)
                .into_par_iter()
                .map(|i| {
                    let stream = (d * scenes_per_draw + i) as u64;
                    let mut rng = ChaCha8Rng::seed_from_u64(seed);
                    rng.set_stream(stream);
                    let trajs: Vec<Trajectory> = (0..n_t)
                        .map(|_| draw_trajectory(s, env, &mut rng))
                        .collect();
                    let c = scene_counts(s, &cells, &trajs);
                    progress();
                    c
                })
                .reduce(McCounts::default, McCounts::add)
        })
        .collect();
    let fr = |n: u64, d: u64| if d == 0 { 0.0 } else { n as f64 / d as f64 };
    let draws_out: Vec<McDraw> = per_draw
        .iter()
        .enumerate()
        .map(|(i, c)| McDraw {
            draw: i,
            counts: *c,
            contested_fraction: fr(c.contested, c.reportable),
            elevation_decisive_fraction: fr(c.elevation_decided, c.reportable),
        })
        .collect();
    let stats = |f: fn(&McDraw) -> f64| {
        let v: Vec<f64> = draws_out.iter().map(f).collect();
        let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (mean, (lo, hi))
    };
    let (cm, cr) = stats(|d| d.contested_fraction);
    let (em, er) = stats(|d| d.elevation_decisive_fraction);
    McReport {
        scenario: s.name.clone(),
        targets_per_scene: n_t,
        scenes_per_draw,
        seed,
        envelope: *env,
        draws: draws_out,
        contested_fraction_mean: cm,
        contested_fraction_range: cr,
        elevation_decisive_fraction_mean: em,
        elevation_decisive_fraction_range: er,
    }
}

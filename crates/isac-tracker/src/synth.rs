//! Deterministic synthetic detections drawn from the measurement model
//! itself (truth + Gaussian noise with the filter's own sigmas, Bernoulli
//! detection, Poisson false alarms), for tests, the contract test and the
//! benchmark. Not a channel simulation: the real chain is channel -> PHY.

use crate::measurement::Sigmas;
use isac_types::{BistaticGeometry, Detection, DetectionReport, Vec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal, Poisson};

/// A straight constant-velocity flight.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthTarget {
    /// Label.
    pub name: String,
    /// Position at `start_s`, ENU m.
    pub start_m: Vec3,
    /// Velocity, m/s.
    pub velocity_mps: Vec3,
    /// First time present, s.
    pub start_s: f64,
    /// Last time present, s.
    pub end_s: f64,
    /// Mean detection SNR, dB.
    pub snr_db: f64,
}

impl SynthTarget {
    /// Flight from `a` to `b` at `speed_mps` starting at t = 0.
    pub fn transit(name: &str, a: Vec3, b: Vec3, speed_mps: f64, snr_db: f64) -> Self {
        let d = b - a;
        SynthTarget {
            name: name.to_string(),
            start_m: a,
            velocity_mps: d.unit() * speed_mps,
            start_s: 0.0,
            end_s: d.norm() / speed_mps,
            snr_db,
        }
    }

    /// Position and velocity at `t_s`, `None` outside the flight.
    pub fn state_at(&self, t_s: f64) -> Option<(Vec3, Vec3)> {
        (t_s >= self.start_s && t_s <= self.end_s).then(|| {
            (
                self.start_m + self.velocity_mps * (t_s - self.start_s),
                self.velocity_mps,
            )
        })
    }
}

/// Noise and clutter of a synthetic run.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthConfig {
    /// The bistatic pair.
    pub geometry: BistaticGeometry,
    /// Measurement noise sigmas.
    pub sigmas: Sigmas,
    /// Per-CPI detection probability of each target.
    pub pd: f64,
    /// Mean false alarms per CPI (Poisson), uniform in the clutter box.
    pub false_alarms_per_cpi: f64,
    /// CPI period, s.
    pub cpi_s: f64,
    /// Number of CPIs.
    pub cpis: usize,
    /// Range under-read injected into every reported excess range, m (the
    /// paper's chain under-reads by 7.5 m; the tracker's `range_bias_m` undoes it).
    pub range_under_read_m: f64,
    /// SNR scatter around each target's mean, dB.
    pub snr_sigma_db: f64,
    /// RNG seed (ChaCha8).
    pub seed: u64,
}

impl SynthConfig {
    /// Paper geometry, the paper's filter sigmas, 64 CPIs of 0.64 s.
    pub fn paper(pd: f64, false_alarms_per_cpi: f64, seed: u64) -> Self {
        SynthConfig {
            geometry: paper_geometry(),
            sigmas: Sigmas {
                range_m: 6.0,
                range_rate_mps: 0.89,
                azimuth_rad: 6.2f64.to_radians(),
                elevation_rad: 9.3f64.to_radians(),
            },
            pd,
            false_alarms_per_cpi,
            cpi_s: 0.64,
            cpis: 64,
            range_under_read_m: 0.0,
            snr_sigma_db: 1.5,
            seed,
        }
    }
}

/// A generated run: one report per CPI and the truth behind it.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthRun {
    /// CPI times, s.
    pub times_s: Vec<f64>,
    /// One report per CPI.
    pub reports: Vec<DetectionReport>,
    /// `truth[cpi][target]`: position and velocity when present.
    pub truth: Vec<Vec<Option<(Vec3, Vec3)>>>,
    /// `origin[cpi][k]`: the target index behind detection `k`, `None` for a false alarm.
    pub origin: Vec<Vec<Option<usize>>>,
}

impl SynthRun {
    /// Push every report through a fresh tracker built from `cfg`; the
    /// records it published, one list per CPI.
    ///
    /// # Errors
    /// An invalid configuration or non-monotonic report times.
    pub fn run_tracker(
        &self,
        cfg: &crate::config::TrackerConfig,
    ) -> Result<Vec<Vec<isac_types::TrackRecord>>, crate::TrackerError> {
        let mut t = crate::Tracker::new(cfg)?;
        self.times_s
            .iter()
            .zip(&self.reports)
            .map(|(ts, r)| t.step(*ts, r))
            .collect()
    }

    /// Remove every detection slower than `notch_mps` in range rate (and its
    /// origin), as the detector's zero-Doppler notch blanks it.
    pub fn blank_notch(&mut self, notch_mps: f64) {
        for (rep, origin) in self.reports.iter_mut().zip(self.origin.iter_mut()) {
            let keep: Vec<bool> = rep
                .detections
                .iter()
                .map(|d| d.range_rate_mps.abs() >= notch_mps)
                .collect();
            let mut k = keep.iter();
            rep.detections.retain(|_| *k.next().unwrap_or(&true));
            let mut k = keep.iter();
            origin.retain(|_| *k.next().unwrap_or(&true));
        }
    }

    /// The identifiers of the confirmed tracks nearest to target `target`
    /// (horizontally, within `gate_m`) at each CPI from `from_cpi` on while
    /// it is present: one identifier is one unbroken track of it.
    pub fn confirmed_ids_near(
        &self,
        out: &[Vec<isac_types::TrackRecord>],
        target: usize,
        gate_m: f64,
        from_cpi: usize,
    ) -> std::collections::BTreeSet<u64> {
        let mut ids = std::collections::BTreeSet::new();
        for (cpi, recs) in out.iter().enumerate().skip(from_cpi) {
            let Some((p, _)) = self.truth[cpi][target] else {
                continue;
            };
            let best = recs
                .iter()
                .filter(|r| r.status == isac_types::TrackStatus::Confirmed)
                .map(|r| ((r.state[0] - p.x).hypot(r.state[1] - p.y), r.id))
                .filter(|(d, _)| *d < gate_m)
                .min_by(|a, b| a.0.total_cmp(&b.0));
            if let Some((_, id)) = best {
                ids.insert(id);
            }
        }
        ids
    }
}

/// A zero-mean normal draw with covariance `cov` (`L z`, `L` its Cholesky
/// factor, `z` standard normal drawn in element order), for Monte Carlo
/// truth and measurement noise; `None` when `cov` is not positive definite.
pub fn draw_gaussian<const D: usize>(
    rng: &mut impl Rng,
    cov: &crate::Matrix<D, D>,
) -> Option<crate::Vector<D>> {
    let l = nalgebra::Cholesky::new(*cov)?.l();
    Some(l * crate::Vector::<D>::from_fn(|_, _| rng.sample(rand_distr::StandardNormal)))
}

/// gNB (-75, 0, 10), UE (55, 0, 1.5), boresight +x (DESIGN.md section 2).
pub fn paper_geometry() -> BistaticGeometry {
    BistaticGeometry::new(Vec3::new(-75.0, 0.0, 10.0), Vec3::new(55.0, 0.0, 1.5))
}

/// The three UAVs of `scenarios/paper-3uav.toml`, SNRs spaced like their RCS.
pub fn paper_three_uav() -> Vec<SynthTarget> {
    vec![
        SynthTarget::transit(
            "UAV-A",
            Vec3::new(27.0, -40.0, 55.0),
            Vec3::new(27.0, 42.0, 55.0),
            2.0,
            26.0,
        ),
        SynthTarget::transit(
            "UAV-B",
            Vec3::new(-37.0, -51.0, 50.0),
            Vec3::new(-37.0, 51.0, 50.0),
            3.0,
            20.0,
        ),
        SynthTarget::transit(
            "UAV-C",
            Vec3::new(60.0, -50.0, 30.0),
            Vec3::new(60.0, 55.0, 30.0),
            2.5,
            15.0,
        ),
    ]
}

/// UAV-A alone (the single-target reference).
pub fn single_target() -> Vec<SynthTarget> {
    paper_three_uav().into_iter().take(1).collect()
}

/// `n` targets on random straight flights in front of the array
/// (x 0..200, y -150..150, z 20..120 m, 2..8 m/s horizontal), seeded.
pub fn swarm(n: usize, seed: u64) -> Vec<SynthTarget> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|i| {
            let p = Vec3::new(
                rng.gen_range(0.0..200.0),
                rng.gen_range(-150.0..150.0),
                rng.gen_range(20.0..120.0),
            );
            let heading: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
            let speed = rng.gen_range(2.0..8.0);
            SynthTarget {
                name: format!("S{i}"),
                start_m: p,
                velocity_mps: Vec3::new(heading.cos() * speed, heading.sin() * speed, 0.0),
                start_s: 0.0,
                end_s: f64::INFINITY,
                snr_db: rng.gen_range(12.0..30.0),
            }
        })
        .collect()
}

/// Generate the run.
///
/// # Panics
/// When a sigma is negative or not finite (a caller contract).
pub fn generate(cfg: &SynthConfig, targets: &[SynthTarget]) -> SynthRun {
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let std = Normal::new(0.0, 1.0).expect("unit normal");
    let g = &cfg.geometry;
    let l = g.baseline_m();
    let mut run = SynthRun {
        times_s: Vec::new(),
        reports: Vec::new(),
        truth: Vec::new(),
        origin: Vec::new(),
    };
    for cpi in 0..cfg.cpis {
        let t = cpi as f64 * cfg.cpi_s;
        let mut dets: Vec<(Detection, Option<usize>)> = Vec::new();
        let truth: Vec<Option<(Vec3, Vec3)>> = targets.iter().map(|tg| tg.state_at(t)).collect();
        for (k, st) in truth.iter().enumerate() {
            let Some((p, v)) = st else { continue };
            if rng.gen::<f64>() >= cfg.pd {
                continue;
            }
            let m = g.measure(*p, *v);
            let s = &cfg.sigmas;
            let mut n = || std.sample(&mut rng);
            let det = Detection {
                excess_range_m: m.total_range_m - l + s.range_m * n() - cfg.range_under_read_m,
                range_rate_mps: m.range_rate_mps + s.range_rate_mps * n(),
                azimuth_deg: (m.azimuth_rad + s.azimuth_rad * n()).to_degrees(),
                elevation_deg: (m.elevation_rad + s.elevation_rad * n()).to_degrees(),
                snr_db: targets[k].snr_db + cfg.snr_sigma_db * n(),
                power_db: 0.0,
                range_bin: 0,
                doppler_bin: 0,
                resolution: None,
                hover: false,
                unfolded: None,
            };
            dets.push((det, Some(k)));
        }
        let fa = if cfg.false_alarms_per_cpi > 0.0 {
            Poisson::new(cfg.false_alarms_per_cpi)
                .expect("positive mean")
                .sample(&mut rng) as usize
        } else {
            0
        };
        for _ in 0..fa {
            let det = Detection {
                excess_range_m: rng.gen_range(0.0..150.0),
                range_rate_mps: rng.gen_range(-8.0..8.0),
                azimuth_deg: rng.gen_range(-60.0..60.0),
                elevation_deg: rng.gen_range(-10.0..60.0),
                snr_db: rng.gen_range(12.0..18.0),
                power_db: 0.0,
                range_bin: 0,
                doppler_bin: 0,
                resolution: None,
                hover: false,
                unfolded: None,
            };
            dets.push((det, None));
        }
        dets.sort_by(|a, b| b.0.snr_db.total_cmp(&a.0.snr_db));
        run.times_s.push(t);
        run.origin.push(dets.iter().map(|d| d.1).collect());
        run.reports.push(DetectionReport {
            schema_version: isac_types::DETECTION_SCHEMA_VERSION,
            node_id: "gnb-1".to_string(),
            sequence: cpi as u64,
            cpi: cpi as u64,
            t,
            detections: dets.into_iter().map(|d| d.0).collect(),
            crossers: 0,
            dropped: 0,
            geometry: *g,
            pair: None,
            operating: isac_types::DetectorOperatingData::paper_reference(),
            wall_s: None,
        });
        run.truth.push(truth);
    }
    run
}

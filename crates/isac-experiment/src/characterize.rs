//! `isac characterize`: the detector characterization of the paper's appendix.
//!
//! * **Realized Pfa** on the target-absent scene: raw CFAR crossers divided by
//!   cells tested (gate columns x Doppler rows outside the notch), over every
//!   CPI of the scene (>= 200) and every seed. In that scene every crosser is
//!   false.
//! * **Pd sweep** on the single-target scene with the target's RCS overridden
//!   to each of the levels (default 5 levels over 40 dB, -40 .. 0 dBsm: on our
//!   ideal point-scatterer channel the paper's +20 .. -20 span is all at Pd 1,
//!   so the default is moved down to cover the Pd transition) and
//!   seeds (default 3). A CPI counts when the target is *observable*: live at
//!   the CPI reference time and outside the zero-Doppler notch
//!   (`|range rate| >= notch_halfwidth_mps`). It is *detected* when some
//!   detection lies within the Pd gate of the truth (`|d excess range| <=
//!   gate_excess_range_m` and `|d range rate| <= gate_range_rate_mps`).
//!   `pd = detected / observable`; `snr_db_median` is the median cell SNR of
//!   the matched detections (the nearest in the gate), which makes the curve
//!   `Pd` against both RCS and cell SNR.
//! * **Operating point**: the same measurement at the scene's own RCS.
//!
//! The result is written as JSON ([`write_characterization`]) for the SAPIENT
//! exporter's confidence model ([`read_characterization`]).

use anyhow::{Context, Result};
use isac_eval::detector::characterization::{Characterization, PdPoint};
use isac_phy::PhyStage;
use isac_pipeline::engine::{Chain, CpiView, Discard, Observer, Sensing, Source};
use isac_scenario::Scenario;
use rayon::prelude::*;

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct CharacterizeOptions {
    /// Target-absent scenario file.
    pub absent_scenario: String,
    /// Single-target scenario file (its first target is swept).
    pub target_scenario: String,
    /// `--set` overrides applied to both scenarios.
    pub overrides: isac_scenario::Overrides,
    /// RCS levels of the sweep, dBsm.
    pub rcs_levels_dbsm: Vec<f64>,
    /// Channel seeds (each level and the absent scene run once per seed).
    pub seeds: Vec<u64>,
    /// Pd gate in excess range, m (default 10 m: wide enough for the diffuse
    /// sphere's under-read of the paper profile, up to 2 r = 6 m for a 3 m sphere).
    pub gate_excess_range_m: f64,
    /// Pd gate in range rate, m/s.
    pub gate_range_rate_mps: f64,
}

impl Default for CharacterizeOptions {
    fn default() -> Self {
        CharacterizeOptions {
            absent_scenario: "scenarios/target-absent.toml".into(),
            target_scenario: "scenarios/single-target.toml".into(),
            overrides: Default::default(),
            rcs_levels_dbsm: vec![20.0, 10.0, 0.0, -10.0, -20.0],
            seeds: vec![1, 2, 3],
            gate_excess_range_m: 10.0,
            gate_range_rate_mps: 0.35,
        }
    }
}

#[derive(Default)]
struct Tally {
    crossers: u64,
    cells: u64,
    cpis: u64,
    detections: u64,
    observable: u64,
    detected: u64,
    snrs: Vec<f64>,
}

/// Tallies each CPI of a detector-only chain: the PHY's raw counters and
/// whether the first target (if any) is observable and detected.
struct Tallier<'a> {
    s: &'a Scenario,
    g: isac_types::BistaticGeometry,
    opts: &'a CharacterizeOptions,
    t: Tally,
}

impl Observer for Tallier<'_> {
    fn wants_views(&self) -> bool {
        true
    }

    fn cpi_view(&mut self, v: &CpiView<'_>) {
        let (s, opts, t) = (self.s, self.opts, &mut self.t);
        if let Some(phy) = v.phy {
            let st = phy.last_stats();
            t.crossers += st.crossers as u64;
            t.cells += st.cells_tested as u64;
        }
        t.cpis += 1;
        t.detections += v.report.detections.len() as u64;
        let tc = s.cpi_time_s(v.cpi);
        let Some(target) = s.targets.first() else {
            return;
        };
        let Some((p, vel)) = target.trajectory.state_at(tc) else {
            return;
        };
        let (dr, rr) = (self.g.excess_range_m(p), self.g.range_rate_mps(p, vel));
        if rr.abs() < s.detector.notch_halfwidth_mps {
            return;
        }
        t.observable += 1;
        let best = v
            .report
            .detections
            .iter()
            .filter(|d| {
                (d.excess_range_m - dr).abs() <= opts.gate_excess_range_m
                    && (d.range_rate_mps - rr).abs() <= opts.gate_range_rate_mps
            })
            .min_by(|a, b| {
                let da = (a.excess_range_m - dr).abs() / opts.gate_excess_range_m
                    + (a.range_rate_mps - rr).abs() / opts.gate_range_rate_mps;
                let db = (b.excess_range_m - dr).abs() / opts.gate_excess_range_m
                    + (b.range_rate_mps - rr).abs() / opts.gate_range_rate_mps;
                da.total_cmp(&db)
            });
        if let Some(d) = best {
            t.detected += 1;
            t.snrs.push(d.snr_db);
        }
    }
}

/// Run channel -> PHY over every CPI of `s` with `seed` (the engine, no
/// tracker), scoring the first target (if any).
fn run_one(s: &Scenario, seed: u64, opts: &CharacterizeOptions) -> Result<Tally> {
    // The tally reads each CPI's first report: pair 1's alone would be scored.
    s.single_pair("isac characterize")?;
    let sensing = Sensing::new(s, seed).with_context(|| format!("sensing for `{}`", s.name))?;
    let mut chain = Chain::new(Source::Sensing(Box::new(sensing)));
    chain.scenario = Some(s);
    let mut tallier = Tallier {
        s,
        g: s.geometry(),
        opts,
        t: Tally::default(),
    };
    chain.run(&mut Discard, &mut tallier)?;
    Ok(tallier.t)
}

fn median(v: &mut [f64]) -> Option<f64> {
    isac_types::special::median(v)
}

fn point(rcs_dbsm: f64, tallies: Vec<Tally>) -> PdPoint {
    let observable: u64 = tallies.iter().map(|t| t.observable).sum();
    let detected: u64 = tallies.iter().map(|t| t.detected).sum();
    let mut snrs: Vec<f64> = tallies.into_iter().flat_map(|t| t.snrs).collect();
    PdPoint {
        rcs_dbsm,
        snr_db_median: median(&mut snrs),
        pd: if observable > 0 {
            detected as f64 / observable as f64
        } else {
            0.0
        },
        observable_cpis: observable,
        detected_cpis: detected,
    }
}

/// Load the two scenario files of `opts` and characterize.
pub fn characterize(opts: &CharacterizeOptions) -> Result<Characterization> {
    // Files or embedded scenario names, so the defaults work from any directory.
    let (absent, _) = isac_scenario::catalog::load(&opts.absent_scenario, &opts.overrides)?;
    let (target, _) = isac_scenario::catalog::load(&opts.target_scenario, &opts.overrides)?;
    characterize_scenarios(&absent, &target, opts)
}

/// Characterize with already loaded scenarios (the target scene must have a target).
pub fn characterize_scenarios(
    absent: &Scenario,
    target: &Scenario,
    opts: &CharacterizeOptions,
) -> Result<Characterization> {
    anyhow::ensure!(
        !target.targets.is_empty(),
        "scenario `{}` has no target to sweep",
        target.name
    );
    anyhow::ensure!(
        !opts.seeds.is_empty(),
        "characterize needs at least one seed"
    );
    anyhow::ensure!(
        opts.gate_excess_range_m > 0.0 && opts.gate_range_rate_mps > 0.0,
        "the Pd gate must be positive"
    );
    let own_rcs = target.targets[0].rcs_dbsm;
    // Jobs: (level index or None for absent / usize::MAX for the operating point, seed).
    let mut levels: Vec<f64> = opts.rcs_levels_dbsm.clone();
    levels.sort_by(f64::total_cmp);
    let mut scenes: Vec<Scenario> = Vec::with_capacity(levels.len() + 1);
    for &rcs in levels.iter().chain(std::iter::once(&own_rcs)) {
        let mut s = target.clone();
        s.targets[0].rcs_dbsm = rcs;
        scenes.push(s);
    }
    let jobs: Vec<(Option<usize>, u64)> = opts
        .seeds
        .iter()
        .flat_map(|&seed| {
            std::iter::once((None, seed)).chain((0..scenes.len()).map(move |i| (Some(i), seed)))
        })
        .collect();
    let results: Vec<Result<(Option<usize>, Tally)>> = jobs
        .par_iter()
        .map(|&(which, seed)| {
            let s = match which {
                None => absent,
                Some(i) => &scenes[i],
            };
            run_one(s, seed, opts).map(|t| (which, t))
        })
        .collect();
    let mut absent_t: Vec<Tally> = Vec::new();
    let mut per_scene: Vec<Vec<Tally>> = (0..scenes.len()).map(|_| Vec::new()).collect();
    for r in results {
        let (which, t) = r?;
        match which {
            None => absent_t.push(t),
            Some(i) => per_scene[i].push(t),
        }
    }
    let false_crossers: u64 = absent_t.iter().map(|t| t.crossers).sum();
    let cells_tested: u64 = absent_t.iter().map(|t| t.cells).sum();
    let absent_cpis: u64 = absent_t.iter().map(|t| t.cpis).sum();
    let false_dets: u64 = absent_t.iter().map(|t| t.detections).sum();
    let op_tallies = per_scene.pop().unwrap_or_default();
    let pd_curve: Vec<PdPoint> = levels
        .iter()
        .zip(per_scene)
        .map(|(&rcs, t)| point(rcs, t))
        .collect();
    let phy = PhyStage::new(&absent.phy_settings())?;
    Ok(Characterization {
        pfa_nominal: absent.detector.pfa,
        pfa_realized: if cells_tested > 0 {
            false_crossers as f64 / cells_tested as f64
        } else {
            0.0
        },
        false_crossers,
        cells_tested,
        absent_cpis,
        false_detections_per_cpi: if absent_cpis > 0 {
            false_dets as f64 / absent_cpis as f64
        } else {
            0.0
        },
        cfar_offset_db: absent.detector.cfar_offset_db,
        cfar_multiplier: phy.cfar_multiplier(),
        pd_curve,
        operating_point: point(own_rcs, op_tallies),
        gate_excess_range_m: opts.gate_excess_range_m,
        gate_range_rate_mps: opts.gate_range_rate_mps,
        seeds: opts.seeds.clone(),
        scenarios: [absent.name.clone(), target.name.clone()],
    })
}

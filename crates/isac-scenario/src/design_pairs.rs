//! Design screens of a scene with several UEs: each UE is a bistatic pair
//! with its own ellipsoids of constant range and its own Doppler notch, so a
//! target one pair cannot see (in its notch) or cannot split from another
//! (same range and range rate) another pair usually can.
//!
//! Every screen is evaluated at the reference times of pair 1's CPIs, each
//! pair with its own geometry, unambiguous interval, notch and resolution
//! cells ([`crate::design::Cells`] of [`Scenario::pair`]):
//!
//! * per pair and target: the fraction of live CPIs in that pair's notch;
//! * per target across the set: **seen** (outside the notch in at least one
//!   pair) and **seen twice** (in at least two: a position from bistatic
//!   ranges, not only angles), and the median number of pairs that see it;
//! * per target pair: the fraction of joint CPIs each pair resolves in range
//!   or Doppler, and the fraction some pair resolves.

use crate::design::Cells;
use crate::design_look::{median, Look};
use crate::srs_resource::SrsResource;
use crate::validate::Scenario;
use serde::Serialize;

/// The multistatic screens (absent from a one-UE design report).
#[derive(Debug, Clone, Serialize)]
pub struct PairsScreen {
    /// One entry per UE (bistatic pair), pair 1 first.
    pub ues: Vec<PairScreen>,
    /// Per target, across the pairs.
    pub targets: Vec<TargetAcross>,
    /// Per pair of targets live together, across the pairs.
    pub target_pairs: Vec<TargetPairAcross>,
}

/// One bistatic pair's screens.
#[derive(Debug, Clone, Serialize)]
pub struct PairScreen {
    /// Pair number (1 = the first UE).
    pub pair: usize,
    /// UE position, ENU m.
    pub ue_position_m: [f64; 3],
    /// Its SRS resource.
    pub resource: SrsResource,
    /// Baseline gNB-UE, m.
    pub baseline_m: f64,
    /// Unambiguous range-rate half-interval of its period, m/s.
    pub unambiguous_range_rate_mps: f64,
    /// Per target ever live: fraction of its live CPIs in this pair's notch.
    pub notch_fraction: Vec<NamedFraction>,
}

/// A target's fraction (0..1).
#[derive(Debug, Clone, Serialize)]
pub struct NamedFraction {
    /// Target name.
    pub name: String,
    /// The fraction.
    pub fraction: f64,
}

/// One target across the pairs.
#[derive(Debug, Clone, Serialize)]
pub struct TargetAcross {
    /// Target name.
    pub name: String,
    /// Live CPIs (pair 1's timeline).
    pub live_cpis: u64,
    /// Live CPIs outside the notch in at least one pair (0..1).
    pub seen_fraction: f64,
    /// Live CPIs outside the notch in at least two pairs (0..1).
    pub seen_twice_fraction: f64,
    /// Median number of pairs it is outside the notch in.
    pub pairs_seeing_median: f64,
}

/// Two targets live together, across the pairs.
#[derive(Debug, Clone, Serialize)]
pub struct TargetPairAcross {
    /// First target.
    pub a: String,
    /// Second target.
    pub b: String,
    /// CPIs with both live.
    pub joint_cpis: u64,
    /// Per pair: joint CPIs it resolves in range or Doppler (0..1).
    pub resolvable_per_pair: Vec<f64>,
    /// Joint CPIs some pair resolves (0..1).
    pub resolvable_by_any_fraction: f64,
}

/// `n / d` for `d > 0` (callers skip empty denominators).
fn frac(n: u64, d: u64) -> f64 {
    n as f64 / d.max(1) as f64
}

/// The screens of `s` when it declares several UEs.
pub fn screen(s: &Scenario) -> Option<PairsScreen> {
    if s.pair_count() < 2 {
        return None;
    }
    let pairs: Vec<&Scenario> = (0..s.pair_count()).filter_map(|k| s.pair(k)).collect();
    let cells: Vec<Cells> = pairs.iter().map(|p| Cells::of(p)).collect();
    let geoms: Vec<_> = pairs.iter().map(|p| p.geometry()).collect();
    // looks[target][cpi][pair]
    let looks: Vec<Vec<Option<Vec<Look>>>> = s
        .targets
        .iter()
        .map(|t| {
            (0..s.cpi_count)
                .map(|k| {
                    let (p, v) = t.trajectory.state_at(s.cpi_time_s(k))?;
                    Some(geoms.iter().map(|g| Look::of(g, p, v)).collect())
                })
                .collect()
        })
        .collect();
    let seen =
        |l: &[Look]| -> usize { l.iter().zip(&cells).filter(|(l, c)| !c.in_notch(l)).count() };
    let mut per_pair: Vec<PairScreen> = pairs
        .iter()
        .zip(&s.ues)
        .enumerate()
        .map(|(k, (p, u))| PairScreen {
            pair: k + 1,
            ue_position_m: u.position_m.to_array(),
            resource: u.resource,
            baseline_m: (u.position_m - s.gnb.position_m).norm(),
            unambiguous_range_rate_mps: p.waveform.range_rate_nyquist_mps,
            notch_fraction: Vec::new(),
        })
        .collect();
    let mut targets = Vec::new();
    for (t, ls) in s.targets.iter().zip(&looks) {
        let live: Vec<&Vec<Look>> = ls.iter().flatten().collect();
        let n = live.len() as u64;
        if n == 0 {
            continue;
        }
        for (k, ps) in per_pair.iter_mut().enumerate() {
            let inn = live.iter().filter(|l| cells[k].in_notch(&l[k])).count() as u64;
            ps.notch_fraction.push(NamedFraction {
                name: t.name.clone(),
                fraction: frac(inn, n),
            });
        }
        let counts: Vec<usize> = live.iter().map(|l| seen(l)).collect();
        let c_f: Vec<f64> = counts.iter().map(|&c| c as f64).collect();
        targets.push(TargetAcross {
            name: t.name.clone(),
            live_cpis: n,
            seen_fraction: frac(counts.iter().filter(|&&c| c >= 1).count() as u64, n),
            seen_twice_fraction: frac(counts.iter().filter(|&&c| c >= 2).count() as u64, n),
            pairs_seeing_median: median(&c_f),
        });
    }
    let mut target_pairs = Vec::new();
    for a in 0..s.targets.len() {
        for b in a + 1..s.targets.len() {
            let joint: Vec<(&Vec<Look>, &Vec<Look>)> = looks[a]
                .iter()
                .zip(&looks[b])
                .filter_map(|(x, y)| Some((x.as_ref()?, y.as_ref()?)))
                .collect();
            let n = joint.len() as u64;
            if n == 0 {
                continue;
            }
            let per: Vec<f64> = (0..pairs.len())
                .map(|k| {
                    let r = joint
                        .iter()
                        .filter(|(x, y)| cells[k].resolvable(&x[k], &y[k]))
                        .count();
                    frac(r as u64, n)
                })
                .collect();
            let any = joint
                .iter()
                .filter(|(x, y)| (0..pairs.len()).any(|k| cells[k].resolvable(&x[k], &y[k])))
                .count();
            target_pairs.push(TargetPairAcross {
                a: s.targets[a].name.clone(),
                b: s.targets[b].name.clone(),
                joint_cpis: n,
                resolvable_per_pair: per,
                resolvable_by_any_fraction: frac(any as u64, n),
            });
        }
    }
    Some(PairsScreen {
        ues: per_pair,
        targets,
        target_pairs,
    })
}

//! Coverage family: coverage (gated and ungated), track continuity,
//! fragmentations and mostly / partly / lost tracked. Counters only.

use super::{per_target, ratio, slot};
use crate::config::EvalConfig;
use crate::incremental::{CpiFrameView, MetricGenerator, TargetIndex};
use isac_types::{BistaticGeometry, Vec3};

/// Whether a track state `[x y z vx vy vz]` has the truth's range rate on
/// the right fold: its bistatic range rate within half the unambiguous
/// interval `interval_mps` of the truth's (both from `geometry`).
pub fn unfolded(
    geometry: &BistaticGeometry,
    interval_mps: f64,
    truth_position_m: Vec3,
    truth_velocity_mps: Vec3,
    state: &[f64; 6],
) -> bool {
    let truth = geometry
        .measure(truth_position_m, truth_velocity_mps)
        .range_rate_mps;
    let track = geometry
        .measure(
            Vec3::new(state[0], state[1], state[2]),
            Vec3::new(state[3], state[4], state[5]),
        )
        .range_rate_mps;
    (track - truth).abs() < 0.5 * interval_mps
}

#[derive(Debug, Clone, Default)]
struct Acc {
    present: u64,
    gated: u64,
    attributed: u64,
    nc: u64,
    tracked_before: bool,
    in_gap: bool,
    fragments: u64,
    /// Covered samples whose track's range rate was checked against the
    /// truth's (a report stating its unambiguous interval).
    rate_checked: u64,
    /// Of those, the track's rate within half an interval of the truth's.
    rate_unfolded: u64,
}

/// Coverage and fragmentation counters per target.
#[derive(Debug, Clone)]
pub struct CoverageGenerator {
    mostly_tracked_ratio: f64,
    mostly_lost_ratio: f64,
    acc: Vec<Acc>,
}

/// Per-target coverage values.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetCoverage {
    /// Covered samples over samples.
    pub coverage: Option<f64>,
    /// Attributed samples over samples.
    pub coverage_ungated: Option<f64>,
    /// Nearest-consistent samples over samples.
    pub continuity: Option<f64>,
    /// Covered -> uncovered -> covered cycles.
    pub fragmentations: u64,
    /// Frames the target is present in.
    pub frames_present: u64,
    /// Covered samples whose track's range rate is on the truth's fold
    /// (within half the report's unambiguous interval of it), over covered
    /// samples with a report stating the interval.
    pub range_rate_unfolded_fraction: Option<f64>,
}

/// The coverage part of the summary.
#[derive(Debug, Clone, PartialEq)]
pub struct CoveragePart {
    /// Pooled coverage.
    pub coverage: Option<f64>,
    /// Pooled ungated coverage.
    pub coverage_ungated: Option<f64>,
    /// Pooled continuity.
    pub continuity: Option<f64>,
    /// Fragmentations, summed.
    pub fragmentations: u64,
    /// Mostly tracked targets.
    pub mostly_tracked: u64,
    /// Partly tracked targets.
    pub partly_tracked: u64,
    /// Mostly lost targets.
    pub mostly_lost: u64,
    /// Pooled range-rate unfolded fraction.
    pub range_rate_unfolded_fraction: Option<f64>,
    /// Per target, in target-index order.
    pub per_target: Vec<TargetCoverage>,
}

impl CoverageGenerator {
    /// With the config's mostly-tracked / mostly-lost ratios.
    pub fn new(config: &EvalConfig) -> Self {
        CoverageGenerator {
            mostly_tracked_ratio: config.mostly_tracked_ratio,
            mostly_lost_ratio: config.mostly_lost_ratio,
            acc: Vec::new(),
        }
    }
}

impl MetricGenerator for CoverageGenerator {
    type Part = CoveragePart;

    fn observe(&mut self, cpi: &CpiFrameView<'_>) {
        let m = cpi.matching;
        for (a, &ti) in cpi.targets.iter().enumerate() {
            let t = slot(&mut self.acc, ti);
            t.present += 1;
            // Fragmentation: a covered -> uncovered -> covered cycle counts once.
            if m.covered[a] {
                t.gated += 1;
                if t.in_gap {
                    t.fragments += 1;
                    t.in_gap = false;
                }
                t.tracked_before = true;
            } else if t.tracked_before {
                t.in_gap = true;
            }
            t.attributed += u64::from(m.attribution[a].is_some());
            t.nc += u64::from(m.nearest_consistent[a]);
            // On the fold in every pair whose report states its interval
            // (one pair: that pair's).
            let intervals = cpi.reports.iter().filter_map(|r| {
                r.operating
                    .range_rate_interval_mps
                    .map(|i| (&r.geometry, i))
            });
            if let (true, Some(j)) = (m.covered[a], m.attribution[a]) {
                let mut checked = false;
                let mut on_fold = true;
                for (g, i) in intervals {
                    checked = true;
                    on_fold &= unfolded(
                        g,
                        i,
                        cpi.truth[a].position_m,
                        cpi.truth[a].velocity_mps,
                        &cpi.tracks[j].state,
                    );
                }
                if checked {
                    t.rate_checked += 1;
                    t.rate_unfolded += u64::from(on_fold);
                }
            }
        }
    }

    fn snapshot(&self, targets: &TargetIndex) -> CoveragePart {
        let (mut mt, mut pt, mut ml) = (0, 0, 0);
        for t in &self.acc {
            if let Some(c) = ratio(t.gated, t.present) {
                if c >= self.mostly_tracked_ratio {
                    mt += 1;
                } else if c < self.mostly_lost_ratio {
                    ml += 1;
                } else {
                    pt += 1;
                }
            }
        }
        let sum = |f: fn(&Acc) -> u64| self.acc.iter().map(f).sum::<u64>();
        let present = sum(|t| t.present);
        CoveragePart {
            coverage: ratio(sum(|t| t.gated), present),
            coverage_ungated: ratio(sum(|t| t.attributed), present),
            continuity: ratio(sum(|t| t.nc), present),
            fragmentations: sum(|t| t.fragments),
            mostly_tracked: mt,
            partly_tracked: pt,
            mostly_lost: ml,
            range_rate_unfolded_fraction: ratio(sum(|t| t.rate_unfolded), sum(|t| t.rate_checked)),
            per_target: per_target(&self.acc, targets.len(), |t| TargetCoverage {
                coverage: ratio(t.gated, t.present),
                coverage_ungated: ratio(t.attributed, t.present),
                continuity: ratio(t.nc, t.present),
                fragmentations: t.fragments,
                frames_present: t.present,
                range_rate_unfolded_fraction: ratio(t.rate_unfolded, t.rate_checked),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::unfolded;
    use isac_types::{BistaticGeometry, Vec3};

    #[test]
    fn unfolded_by_hand() {
        // gNB at the origin, UE 100 m east; a target on the east axis beyond
        // the UE moving east at v has range rate 2 v (both unit vectors +x).
        let g = BistaticGeometry::new(Vec3::new(0.0, 0.0, 0.0), Vec3::new(100.0, 0.0, 0.0));
        let p = Vec3::new(200.0, 0.0, 0.0);
        let truth_v = Vec3::new(6.0, 0.0, 0.0); // 12 m/s
        let at = |vx: f64| [200.0, 0.0, 0.0, vx, 0.0, 0.0];
        // I = 9: the track at 12.8 m/s is right, at 12 - 9 = 3 m/s a fold off.
        assert!(unfolded(&g, 9.0, p, truth_v, &at(6.4)));
        assert!(!unfolded(&g, 9.0, p, truth_v, &at(1.5)));
        // 4.4 m/s off is inside half the interval, 4.6 outside.
        assert!(unfolded(&g, 9.0, p, truth_v, &at(8.2)));
        assert!(!unfolded(&g, 9.0, p, truth_v, &at(8.3)));
    }
}

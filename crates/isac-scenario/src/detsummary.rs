//! The detector-side evaluation ([`isac_eval::detector`]) of a scenario's
//! run: its inputs built from the scenario (targets and RCS, the detector's
//! NMS facts, the tracker's scoring settings, the live truth per report).

use crate::Scenario;
use isac_eval::detector::{
    DetectionSummary, DetectorFacts, NmsRule, SummaryTarget, ARRAY_FLOOR_DB,
};
use isac_phy::{NmsMode, ResolveMode};
use isac_types::DetectionReport;

/// An empty detection summary for the scenario's targets and detector.
pub fn for_scenario(s: &Scenario) -> DetectionSummary {
    let targets: Vec<SummaryTarget> = s
        .targets
        .iter()
        .map(|t| SummaryTarget {
            name: t.name.clone(),
            rcs_dbsm: t.rcs_dbsm,
        })
        .collect();
    let d = &s.detector;
    let facts = DetectorFacts {
        nms_range_bins: d.nms_range_bins,
        nms_doppler_bins: d.nms_doppler_bins,
        doppler_fft_size: s.waveform.doppler_fft_size,
        rule: match (d.resolve, d.nms_mode) {
            (ResolveMode::Clean, _) => NmsRule::Clean,
            (_, NmsMode::Lobe) => NmsRule::Lobe {
                margin_db: d.nms_lobe_margin_db,
            },
            (_, NmsMode::LocalMax | NmsMode::Greedy) => NmsRule::Window,
        },
        array_floor_db: match d.resolve {
            ResolveMode::LocalMax => None,
            ResolveMode::Angle | ResolveMode::Clean => Some(ARRAY_FLOOR_DB),
        },
    };
    DetectionSummary::new(
        &targets,
        facts,
        crate::scoring::scoring_settings(&s.tracker),
    )
}

/// Add one CPI's report, with the scenario's truth at the report's time.
pub fn add(sum: &mut DetectionSummary, s: &Scenario, report: &DetectionReport) {
    let (live, states) = s.live_states_at(report.t);
    sum.add(report, &live, &states);
}

#[cfg(test)]
mod tests {
    use super::*;
    use isac_types::DetectorOperatingData;

    fn report_at(s: &Scenario, t: f64) -> DetectionReport {
        DetectionReport::empty(
            "gnb-1",
            0,
            0,
            t,
            s.geometry(),
            DetectorOperatingData::paper_reference(),
        )
    }

    /// The diagonal scene at 9.9 s, where UAV-A and UAV-B cross (the merge
    /// the tracker's unresolved-target tests build from seed 2's tracks):
    /// B inside A's NMS window, A the stronger echo (-8 against -14 dBsm);
    /// UAV-C far from both. At 2 s all three are apart.
    #[test]
    fn the_weaker_of_the_diagonal_merge_is_not_resolvable() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/paper-3uav-diagonal.toml"
        );
        let s = Scenario::load(path, &crate::Overrides::default()).unwrap();
        let mut sum = for_scenario(&s);
        add(&mut sum, &s, &report_at(&s, 9.9));
        let rows = sum.rows();
        let by = |n: &str| rows.iter().find(|r| r.name == n).unwrap();
        assert_eq!(by("UAV-A").resolvable, 1.0);
        assert_eq!(by("UAV-B").resolvable, 0.0);
        assert_eq!(by("UAV-C").resolvable, 1.0);
        // No detections in the report: nothing is available, and the
        // availability of resolvable CPIs is 0 where defined, NaN where not.
        assert_eq!(by("UAV-A").availability_when_resolvable, 0.0);
        assert!(by("UAV-B").availability_when_resolvable.is_nan());
        add(&mut sum, &s, &report_at(&s, 2.0));
        let rows = sum.rows();
        let b = rows.iter().find(|r| r.name == "UAV-B").unwrap();
        assert_eq!((b.live_cpis, b.resolvable), (2, 0.5));
    }
}

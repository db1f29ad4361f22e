//! Several bistatic pairs (one report per pair per CPI, tracks fused): the
//! detection-side metrics per pair and fused, the fused contention, and the
//! RMSE of covered target-CPIs split by how many pairs had the target
//! available, each against counts written out by hand.

mod common;

use common::{t, track, tracker, truth};
use isac_eval::detector::{DetectionSummary, DetectorFacts, NmsRule, SummaryTarget};
use isac_eval::{
    score, CpiPairsInput, EvalConfig, EvalError, IncrementalScorer, RunData, ScoringSettings,
    Summary,
};
use isac_types::{
    BistaticGeometry, Detection, DetectionReport, DetectorOperatingData, MeasurementSigmas,
    TrackRecord, TruthSample, Vec3,
};

const VEL: Vec3 = common::VEL;

/// Pair `k` (1-based): the paper's gNB with UE 1 on the x axis, UE 2 north,
/// UE 3 south-west.
fn pair(k: u16) -> BistaticGeometry {
    let gnb = Vec3::new(-75.0, 0.0, 10.0);
    let ue = match k {
        1 => Vec3::new(55.0, 0.0, 1.5),
        2 => Vec3::new(0.0, 80.0, 1.5),
        _ => Vec3::new(-20.0, -90.0, 1.5),
    };
    BistaticGeometry::new(gnb, ue)
}

/// A detection exactly at the true state, in pair `k`'s own geometry.
fn det(k: u16, p: Vec3) -> Detection {
    let g = pair(k);
    let m = g.measure(p, VEL);
    Detection {
        excess_range_m: m.total_range_m - g.baseline_m(),
        range_rate_mps: m.range_rate_mps,
        azimuth_deg: m.azimuth_rad.to_degrees(),
        elevation_deg: m.elevation_rad.to_degrees(),
        snr_db: 10.0 + f64::from(k),
        power_db: 0.0,
        range_bin: 0,
        doppler_bin: 0,
        resolution: None,
        hover: false,
        unfolded: None,
    }
}

/// Pair `k`'s report of CPI `cpi` (sequence counted over the node's
/// reports, as the chain numbers them).
fn report(k: u16, pairs: u16, cpi: usize, dets: Vec<Detection>) -> DetectionReport {
    let seq = cpi as u64 * u64::from(pairs) + u64::from(k - 1);
    let mut r = DetectionReport::empty(
        "gnb-1",
        seq,
        cpi as u64,
        t(cpi),
        pair(k),
        DetectorOperatingData::paper_reference(),
    );
    r.pair = Some(k);
    r.detections = dets;
    r
}

fn run(truth: &[TruthSample], tracks: &[TrackRecord], reports: &[DetectionReport]) -> Summary {
    score(
        &RunData {
            truth,
            tracks,
            detections: reports,
            geometry: &pair(1),
            scoring: &tracker(),
        },
        &EvalConfig::default(),
    )
    .expect("scores")
}

/// UAV-A and UAV-B 67 m apart; each tracked exactly.
fn two_far_targets(cpis: usize) -> (Vec<TruthSample>, Vec<TrackRecord>) {
    let mut tr = vec![];
    let mut tk = vec![];
    for k in 0..cpis {
        tr.push(truth("UAV-A", k, common::pos_a(k)));
        tr.push(truth("UAV-B", k, common::pos_b(k)));
        tk.push(track(1, k, common::pos_a(k), 1.0));
        tk.push(track(2, k, common::pos_b(k), 1.0));
    }
    (tr, tk)
}

/// CPI 0: pair 1 sees A only, pair 2 sees B only. CPI 1: pair 1 sees
/// nothing, pair 2 both. Fused, both are available at both CPIs; pair 1
/// has A 1 of 2 and B 0 of 2, pair 2 A 1 of 2 and B 2 of 2.
#[test]
fn a_target_available_in_pair_2_only_counts_fused() {
    let (tr, tk) = two_far_targets(2);
    let (a, b) = (common::pos_a, common::pos_b);
    let reports = vec![
        report(1, 2, 0, vec![det(1, a(0))]),
        report(2, 2, 0, vec![det(2, b(0))]),
        report(1, 2, 1, vec![]),
        report(2, 2, 1, vec![det(2, a(1)), det(2, b(1))]),
    ];
    let s = run(&tr, &tk, &reports);
    assert_eq!(s.targets["UAV-A"].availability, Some(1.0));
    assert_eq!(s.targets["UAV-B"].availability, Some(1.0));
    assert_eq!(s.targets["UAV-B"].served_fraction, Some(1.0));
    assert_eq!(s.counts.detection_reports, 4);
    // Two CPIs with two targets, not four reports.
    assert_eq!(s.counts.contention_frames, 2);
    let m = s.multistatic.as_ref().expect("two pairs: the block");
    // In pair 1, A's detection also gates B (total ranges 173.1 and 161.2 m,
    // 2 sigma; cone angles -5.1 and -10.6 deg; elevations 23.7 and 47.7
    // deg, 2.6 sigma: d^2 about 11 < 20), so it is both targets' nearest:
    // pair 1 contests CPI 0, and pair 2, which has no detection gating A
    // then (B's total range is 56 m off A's there), does not separate
    // them: CPI 0 is contested fused. At CPI 1 pair 2 separates them.
    assert_eq!(s.contested_fraction, Some(0.5));
    assert_eq!(m.pairs["1"].contested_fraction, Some(0.5));
    assert_eq!(m.pairs["2"].contested_fraction, Some(0.0));
    assert_eq!(m.availability, Some(1.0));
    let p1 = &m.pairs["1"];
    let p2 = &m.pairs["2"];
    assert_eq!(p1.targets["UAV-A"].availability, Some(0.5));
    assert_eq!(p1.targets["UAV-B"].availability, Some(0.0));
    assert_eq!(p2.targets["UAV-A"].availability, Some(0.5));
    assert_eq!(p2.targets["UAV-B"].availability, Some(1.0));
    assert_eq!(p1.availability, Some(0.25));
    assert_eq!(p2.availability, Some(0.75));
    assert_eq!((p1.detection_reports, p2.detection_reports), (2, 2));
    assert_eq!((p1.contention_frames, p2.contention_frames), (2, 2));
    // Pair 1's reports alone: B is never available (what a single-pair
    // scorer would say).
    let alone: Vec<DetectionReport> = reports
        .iter()
        .filter(|r| r.pair == Some(1))
        .cloned()
        .collect();
    let s1 = run(&tr, &tk, &alone);
    assert_eq!(s1.targets["UAV-B"].availability, Some(0.0));
    assert_eq!(s1.targets["UAV-A"].availability, Some(0.5));
    assert!(s1.multistatic.is_none(), "one pair: no block");
    let json = serde_json::to_string(&s1).unwrap();
    assert!(!json.contains("multistatic"), "{json}");
    // Flattened (campaigns, reports): pairs keyed by their index.
    let flat = isac_eval::flatten_summary(&s);
    assert_eq!(
        flat.get("multistatic.pairs.2.targets.UAV-B.availability"),
        Some(&1.0)
    );
}

/// Two targets a metre apart. CPI 0: pair 1 has one detection (on C),
/// gating both; pair 2 one on each, so it separates them: contested in pair
/// 1 only, not fused. CPI 1: both pairs one detection on C: contested in
/// both and fused. Fused 1 of 2, pair 1 2 of 2, pair 2 1 of 2.
#[test]
fn contention_is_fused_only_when_no_pair_separates() {
    let c = |_: usize| Vec3::new(27.0, 0.0, 55.0);
    let d = |_: usize| Vec3::new(27.0, 1.0, 55.0);
    let mut tr = vec![];
    let mut tk = vec![];
    for k in 0..2 {
        tr.push(truth("C", k, c(k)));
        tr.push(truth("D", k, d(k)));
        tk.push(track(1, k, c(k), 1.0));
    }
    let reports = vec![
        report(1, 2, 0, vec![det(1, c(0))]),
        report(2, 2, 0, vec![det(2, c(0)), det(2, d(0))]),
        report(1, 2, 1, vec![det(1, c(1))]),
        report(2, 2, 1, vec![det(2, c(1))]),
    ];
    let s = run(&tr, &tk, &reports);
    assert_eq!(s.counts.contention_frames, 2);
    assert_eq!(s.contested_fraction, Some(0.5));
    let m = s.multistatic.unwrap();
    assert_eq!(m.pairs["1"].contested_fraction, Some(1.0));
    assert_eq!(m.pairs["2"].contested_fraction, Some(0.5));
    // D: its own detection in pair 2 at CPI 0 only (one detection serves one).
    assert_eq!(m.pairs["2"].targets["D"].availability, Some(0.5));
    assert_eq!(m.pairs["1"].targets["D"].availability, Some(0.0));
    assert_eq!(s.targets["D"].availability, Some(0.5));
}

/// One target, five CPIs, three pairs; the track is off the truth by a
/// known error at each CPI and the target is available in a known number
/// of pairs:
///
/// | CPI | pairs with it | error (m) | horizontal | 3-D |
/// |-----|---------------|-----------|------------|-----|
/// | 0   | 1 (pair 1)    | (3, 4, 0) | 5          | 5   |
/// | 1   | 2 (1, 2)      | (0, 0, 2) | 0          | 2   |
/// | 2   | 2 (1, 2)      | (1, 0, 0) | 1          | 1   |
/// | 3   | 3             | (0, 6, 8) | 6          | 10  |
/// | 4   | 0             | (2, 0, 0) | 2          | 2   |
///
/// Buckets: 0 -> 2 / 2 m; 1 -> 5 / 5 m; 2 -> 3-D sqrt(5/2), horizontal
/// sqrt(1/2); 3+ -> 10 / 6 m.
#[test]
fn rmse_by_the_number_of_pairs_by_hand() {
    let p = |k: usize| Vec3::new(27.0, -10.0 + 1.28 * k as f64, 55.0);
    let errors = [
        Vec3::new(3.0, 4.0, 0.0),
        Vec3::new(0.0, 0.0, 2.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.0, 6.0, 8.0),
        Vec3::new(2.0, 0.0, 0.0),
    ];
    let seen_by: [&[u16]; 5] = [&[1], &[1, 2], &[1, 2], &[1, 2, 3], &[]];
    let mut tr = vec![];
    let mut tk = vec![];
    let mut reports = vec![];
    for k in 0..5 {
        tr.push(truth("UAV-A", k, p(k)));
        tk.push(track(7, k, p(k) + errors[k], 1.0));
        for pr in 1..=3u16 {
            let dets = if seen_by[k].contains(&pr) {
                vec![det(pr, p(k))]
            } else {
                vec![]
            };
            reports.push(report(pr, 3, k, dets));
        }
    }
    let s = run(&tr, &tk, &reports);
    let m = s.multistatic.as_ref().unwrap();
    let b = |k: &str| &m.rmse_by_pairs[k];
    let close = |x: Option<f64>, y: f64| (x.unwrap() - y).abs() < 1e-12;
    assert_eq!(b("0").samples, 1);
    assert!(close(b("0").position_rmse_m, 2.0) && close(b("0").horizontal_rmse_m, 2.0));
    assert_eq!(b("1").samples, 1);
    assert!(close(b("1").position_rmse_m, 5.0) && close(b("1").horizontal_rmse_m, 5.0));
    assert_eq!(b("2").samples, 2);
    assert!(close(b("2").position_rmse_m, 2.5f64.sqrt()));
    assert!(close(b("2").horizontal_rmse_m, 0.5f64.sqrt()));
    assert_eq!(b("3+").samples, 1);
    assert!(close(b("3+").position_rmse_m, 10.0) && close(b("3+").horizontal_rmse_m, 6.0));
    // Availability: fused 4 of 5; pair 1 4, pair 2 3, pair 3 1 of 5.
    assert_eq!(s.targets["UAV-A"].availability, Some(0.8));
    assert_eq!(m.availability, Some(0.8));
    assert_eq!(m.pairs["1"].availability, Some(0.8));
    assert_eq!(m.pairs["2"].availability, Some(0.6));
    assert_eq!(m.pairs["3"].availability, Some(0.2));
    // One target: no contention anywhere.
    assert_eq!(m.pairs["3"].contested_fraction, None);
    // The batch scorer sorts a CPI's reports by pair: handed in reverse
    // order, the same summary.
    let mut reversed = reports.clone();
    reversed.reverse();
    assert_eq!(
        serde_json::to_string(&run(&tr, &tk, &reversed)).unwrap(),
        serde_json::to_string(&s).unwrap()
    );
    // The live scorer, fed every pair's report of a CPI at once (in any
    // order), gives the batch summary byte for byte.
    let mut live = IncrementalScorer::new(&EvalConfig::default(), &tracker(), &pair(1)).unwrap();
    for k in 0..5 {
        let mut reps: Vec<&DetectionReport> =
            reports.iter().filter(|r| r.cpi == k as u64).collect();
        reps.reverse();
        live.observe_pairs(&CpiPairsInput {
            t: t(k),
            truth: &tr[k..k + 1],
            tracks: &tk[k..k + 1],
            reports: &reps,
        })
        .unwrap();
    }
    assert_eq!(
        serde_json::to_string(&live.finish()).unwrap(),
        serde_json::to_string(&s).unwrap()
    );
}

#[test]
fn two_reports_of_one_pair_in_one_cpi_are_refused_naming_the_pair() {
    let (tr, tk) = two_far_targets(1);
    let reports = vec![
        report(1, 2, 0, vec![]),
        report(2, 2, 0, vec![]),
        report(2, 2, 0, vec![]),
    ];
    let err = score(
        &RunData {
            truth: &tr,
            tracks: &tk,
            detections: &reports,
            geometry: &pair(1),
            scoring: &tracker(),
        },
        &EvalConfig::default(),
    )
    .unwrap_err();
    match &err {
        EvalError::Duplicate { record, message } => {
            assert_eq!(record, "detections[2]");
            assert!(message.contains("pair 2"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    let mut live = IncrementalScorer::new(&EvalConfig::default(), &tracker(), &pair(1)).unwrap();
    let refs: Vec<&DetectionReport> = reports.iter().collect();
    let err = live
        .observe_pairs(&CpiPairsInput {
            t: t(0),
            truth: &tr,
            tracks: &tk,
            reports: &refs,
        })
        .unwrap_err();
    assert!(err.to_string().contains("pair 2"), "{err}");
}

/// The detector summary fed pair by pair. A and C far apart; CPI 0: pair 1
/// has A, pair 2 has C; CPI 1: pair 1 has both, pair 2 nothing. Fused both
/// are available at both CPIs (2 live CPIs each, not 4); pair 1 has A 2 of
/// 2 and C 1 of 2, pair 2 A 0 of 2 and C 1 of 2.
#[test]
fn detection_summary_fuses_per_cpi_and_lists_pairs() {
    let a = Vec3::new(27.0, 10.0, 55.0);
    let c = Vec3::new(-20.0, -60.0, 40.0);
    let states = [(a, VEL), (c, VEL)];
    let mut sum = DetectionSummary::new(
        &[
            SummaryTarget {
                name: "A".into(),
                rcs_dbsm: 0.0,
            },
            SummaryTarget {
                name: "C".into(),
                rcs_dbsm: 0.0,
            },
        ],
        DetectorFacts {
            nms_range_bins: 14,
            nms_doppler_bins: 5,
            doppler_fft_size: 128,
            rule: NmsRule::Window,
            array_floor_db: None,
        },
        ScoringSettings::new(MeasurementSigmas::PAPER, 0.0, 20.0),
    );
    sum.add(&report(1, 2, 0, vec![det(1, a)]), &[0, 1], &states);
    sum.add(&report(2, 2, 0, vec![det(2, c)]), &[0, 1], &states);
    sum.add(
        &report(1, 2, 1, vec![det(1, a), det(1, c)]),
        &[0, 1],
        &states,
    );
    sum.add(&report(2, 2, 1, vec![]), &[0, 1], &states);
    let rows = sum.rows();
    let (ra, rc) = (&rows[0], &rows[1]);
    assert_eq!((ra.live_cpis, rc.live_cpis), (2, 2));
    assert_eq!((ra.availability, rc.availability), (1.0, 1.0));
    // Pooled medians over every pair's own detections: A's two in pair 1
    // (11 dB); C's one in pair 2 (12 dB) and one in pair 1 (11 dB).
    assert_eq!(ra.snr_db_median, 11.0);
    assert_eq!(rc.snr_db_median, 11.5);
    let av = |r: &isac_eval::detector::TargetDetections| {
        r.pairs
            .iter()
            .map(|p| (p.pair, p.live_cpis, p.availability))
            .collect::<Vec<_>>()
    };
    assert_eq!(av(ra), vec![(1, 2, 1.0), (2, 2, 0.0)]);
    assert_eq!(av(rc), vec![(1, 2, 0.5), (2, 2, 0.5)]);
    assert_eq!(rc.pairs[1].snr_db_median, 12.0);
    assert!(ra.pairs[1].snr_db_median.is_nan());
    let json = serde_json::to_value(&rows).unwrap();
    assert_eq!(json[1]["pairs"][0]["availability"], 0.5);
    // One pair: no per-pair list, and the JSON has no `pairs` key.
    let mut one = DetectionSummary::new(
        &[SummaryTarget {
            name: "A".into(),
            rcs_dbsm: 0.0,
        }],
        DetectorFacts {
            nms_range_bins: 14,
            nms_doppler_bins: 5,
            doppler_fft_size: 128,
            rule: NmsRule::Window,
            array_floor_db: None,
        },
        ScoringSettings::new(MeasurementSigmas::PAPER, 0.0, 20.0),
    );
    let mut single = report(1, 1, 0, vec![det(1, a)]);
    single.pair = None;
    one.add(&single, &[0], &[(a, VEL)]);
    let rows = one.rows();
    assert!(rows[0].pairs.is_empty());
    assert!(!serde_json::to_string(&rows).unwrap().contains("pairs"));
}

/// A single-pair run scores the same whether its reports say `pair: 1` or
/// nothing (a single-pair scene), byte for byte, with no multistatic block.
#[test]
fn pair_one_and_no_pair_score_alike() {
    let (tr, tk) = two_far_targets(3);
    let with: Vec<DetectionReport> = (0..3)
        .map(|k| report(1, 1, k, vec![det(1, common::pos_a(k))]))
        .collect();
    let without: Vec<DetectionReport> = with
        .iter()
        .cloned()
        .map(|mut r| {
            r.pair = None;
            r
        })
        .collect();
    let (a, b) = (run(&tr, &tk, &with), run(&tr, &tk, &without));
    assert!(a.multistatic.is_none());
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
    assert_eq!(a.targets["UAV-A"].availability, Some(1.0));
    assert_eq!(a.targets["UAV-B"].availability, Some(0.0));
}

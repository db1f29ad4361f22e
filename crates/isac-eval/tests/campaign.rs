//! Campaign aggregation: shard merging, paired and unpaired comparisons, report.

mod common;
use common::*;
use isac_eval::{
    campaign_summary, flatten, report_markdown, score, EvalConfig, ReportOptions, ReportSource,
    RunData, Summary,
};
use isac_types::Vec3;

/// A run whose UAV-A track sits `offset` metres east of the truth on every frame.
fn summary_with_offset(offset: f64) -> Summary {
    let truth: Vec<_> = (0..8)
        .flat_map(|k| [truth("UAV-A", k, pos_a(k)), truth("UAV-B", k, pos_b(k))])
        .collect();
    let tracks: Vec<_> = (0..8)
        .map(|k| track(1, k, pos_a(k) + Vec3::new(offset, 0.0, 0.0), 4.0))
        .collect();
    let dets: Vec<_> = (0..8)
        .map(|k| report(k, vec![detection_at(pos_a(k))]))
        .collect();
    let g = geometry();
    let tr = tracker();
    let data = RunData {
        truth: &truth,
        tracks: &tracks,
        detections: &dets,
        geometry: &g,
        scoring: &tr,
    };
    score(&data, &EvalConfig::default()).unwrap()
}

fn arm(seeds: &[u64], base: f64) -> Vec<(u64, Summary)> {
    seeds
        .iter()
        .map(|&s| (s, summary_with_offset(base + s as f64)))
        .collect()
}

#[test]
fn flatten_gives_dotted_names() {
    let s = summary_with_offset(3.0);
    let f = flatten(&serde_json::to_value(&s).unwrap());
    assert!((f["gospa.mean_m"] - s.gospa.mean_m.unwrap()).abs() < 1e-15);
    assert_eq!(f["targets.UAV-A.availability"], 1.0);
    assert_eq!(f["targets.UAV-A.position_rmse_m"], 3.0);
    // Undefined metrics are absent, labels are not metrics.
    assert!(!f.contains_key("targets.UAV-B.position_rmse_m"));
    assert!(!f.contains_key("targets.UAV-A.primary_identity"));
}

#[test]
fn merged_shards_equal_the_unsharded_campaign() {
    let seeds: Vec<u64> = (0..7).collect();
    let all = arm(&seeds, 1.0);
    let vs = arm(&seeds, 2.5);
    let whole = campaign_summary(&all, Some(&vs), true).unwrap();
    // Shards 0/3, 1/3, 2/3 (seed % 3), concatenated in a scrambled order and
    // passed through summary.json text, as a merge reads them back.
    let reread = |v: &[(u64, Summary)]| -> Vec<(u64, Summary)> {
        v.iter()
            .map(|(s, x)| {
                (
                    *s,
                    serde_json::from_str(&serde_json::to_string(x).unwrap()).unwrap(),
                )
            })
            .collect()
    };
    let shard = |v: &[(u64, Summary)], k: u64| -> Vec<(u64, Summary)> {
        v.iter().filter(|(s, _)| s % 3 == k).cloned().collect()
    };
    let mut merged_a = vec![];
    let mut merged_b = vec![];
    for k in [2, 0, 1] {
        merged_a.extend(reread(&shard(&all, k)));
        merged_b.extend(reread(&shard(&vs, 2 - k)));
    }
    let merged = campaign_summary(&merged_a, Some(&merged_b), true).unwrap();
    assert_eq!(merged, whole);
    assert_eq!(
        serde_json::to_string(&merged).unwrap(),
        serde_json::to_string(&whole).unwrap()
    );
    // A seed delivered twice by overlapping shards is harmless if identical ...
    let mut twice = all.clone();
    twice.push(all[0].clone());
    assert_eq!(campaign_summary(&twice, None, true).unwrap().runs, 7);
    // ... and an error if not.
    twice.push((0, summary_with_offset(9.0)));
    assert!(campaign_summary(&twice, None, true).is_err());
}

#[test]
fn paired_and_unpaired_comparisons_by_hand() {
    let seeds: Vec<u64> = (0..5).collect();
    // Position RMSE of UAV-A is 1 + s in arm A and 2 + s in arm B.
    let a = arm(&seeds, 1.0);
    let b = arm(&seeds, 2.0);
    let c = campaign_summary(&a, Some(&b), true).unwrap();
    let m = &c.metrics["targets.UAV-A.position_rmse_m"];
    assert!((m.mean - 3.0).abs() < 1e-12);
    assert!((m.sd.unwrap() - 2.5f64.sqrt()).abs() < 1e-12);
    assert_eq!(m.per_seed[&4], 5.0);
    let x = &c.comparison.as_ref().unwrap()["targets.UAV-A.position_rmse_m"];
    assert!((x.diff_mean - 1.0).abs() < 1e-12);
    // Five same-signed differences: 2 of 32 sign patterns are as extreme.
    assert_eq!(x.p_value, Some(2.0 / 32.0));
    assert_eq!(x.test, "sign-flip exact");
    assert_eq!(x.b_greater, Some(5));
    assert!((x.ci_low.unwrap() - 1.0).abs() < 1e-12 && (x.ci_high.unwrap() - 1.0).abs() < 1e-12);
    // Unpaired: (1..5) vs (2..6): t = 1 / sqrt(2.5/5 + 2.5/5) = 1, df = 8.
    let u = campaign_summary(&a, Some(&b), false).unwrap();
    let x = &u.comparison.as_ref().unwrap()["targets.UAV-A.position_rmse_m"];
    assert_eq!(x.test, "welch");
    assert!((x.t.unwrap() - 1.0).abs() < 1e-12);
    assert!((x.df.unwrap() - 8.0).abs() < 1e-12);
    // Student t, 8 dof, |t| = 1: p = I_{8/9}(4, 1/2) = 0.346594 (midpoint-rule integral of the t density).
    assert!(
        (x.p_value.unwrap() - 0.346_594).abs() < 1e-5,
        "{:?}",
        x.p_value
    );
}

#[test]
fn report_has_every_table_with_both_sides() {
    let seeds: Vec<u64> = (0..3).collect();
    let c = campaign_summary(&arm(&seeds, 1.0), Some(&arm(&seeds, 2.0)), true).unwrap();
    let opts = ReportOptions {
        arm_a: "3-D".into(),
        arm_b: "2-D".into(),
        ..ReportOptions::default()
    };
    let md = report_markdown(ReportSource::Campaign(&c), &opts);
    // The published paper's numbers, not its LaTeX labels.
    for h in [
        "Table VI —",
        "Table VII —",
        "Table VIII —",
        "Table IX —",
        "Table XI —",
        "Table IV —",
    ] {
        assert!(md.contains(&format!("## {h}")), "{h}");
    }
    assert!(!md.contains("mt:basecmp"), "no LaTeX labels");
    // Paper and ours side by side: UAV-A position RMSE 8.13 (paper) and 2.00 ± 1.00 (ours).
    let line = md
        .lines()
        .find(|l| l.starts_with("| UAV-A position RMSE"))
        .unwrap();
    assert!(
        line.contains("8.13") && line.contains("2.00 ± 1.00") && line.contains("3.00 ± 1.00"),
        "{line}"
    );
    assert!(line.contains("p 0.250"), "{line}");
    let one = report_markdown(
        ReportSource::Run(&summary_with_offset(1.0)),
        &ReportOptions::default(),
    );
    assert!(
        one.contains("| Coverage (%) | 32.4 ± 8.8 | 41.5 ± 5.5 | 0.004 | 50.0 |"),
        "{one}"
    );
    // Another scenario: no paper values, and paper target rows only by name.
    let other = report_markdown(
        ReportSource::Run(&summary_with_offset(1.0)),
        &ReportOptions {
            targets: vec!["T000".into(), "UAV-B".into()],
            paper_scenario: false,
            ..ReportOptions::default()
        },
    );
    assert!(
        other.contains("| Coverage (%) | — | — | — | 50.0 |"),
        "{other}"
    );
    assert!(!other.contains("T000"), "{other}");
    assert!(!other.contains("UAV-A availability"), "{other}");
    assert!(other.contains("UAV-B availability"), "{other}");
}

#[test]
fn p_is_withheld_where_the_test_is_undefined() {
    // Two seeds per arm, every value the same in each arm: zero spread.
    let seeds: Vec<u64> = (0..2).collect();
    let c = campaign_summary(&arm(&seeds, 0.0), Some(&arm(&seeds, 0.0)), false).unwrap();
    let cmp = &c.comparison.as_ref().unwrap()["coverage"];
    assert_eq!(cmp.p_value, None, "{cmp:?}");
    assert!(
        cmp.p_undefined.as_deref().unwrap().contains("spread"),
        "{cmp:?}"
    );
    let md = report_markdown(ReportSource::Campaign(&c), &ReportOptions::default());
    assert!(!md.contains("p 0.000"), "{md}");
    assert!(md.contains("zero spread"), "{md}");
}

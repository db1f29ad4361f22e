//! The several-UE section of `isac results`: each several-UE scene against
//! its one-UE scene on the same UAVs, seed by seed (`isac campaign compare`,
//! pair 1 of the several-UE scene draws the one-UE scene's streams).

use crate::results_page::{num, paired_cells, stamp, target_mean, Arm};
use isac_eval::CampaignSummary;
use std::fmt::Write as _;

/// One scene measured with one UE (arm A) and with several (arm B).
pub struct PairsComparison {
    /// The several-UE scene's name.
    pub scene: String,
    /// The commands that regenerate it: both campaigns and the comparison.
    pub commands: Vec<String>,
    /// Arm A one UE, arm B several, paired by seed.
    pub summary: CampaignSummary,
}

/// The section: one column pair per scene.
pub fn section(out: &mut String, rows: &[PairsComparison]) {
    if rows.is_empty() {
        return;
    }
    out.push_str("## Several UEs\n\n");
    let _ = writeln!(
        out,
        "Each scene of several UEs (`[[ue]]`, every pair's report fused by one tracker; \
         docs/tracker.md, \"Several bistatic pairs\") against the one-UE scene on the same \
         UAVs, the default tracker, paired by seed ({} seeds for the first scene); p is the \
         exact sign-flip p of the per-seed differences. Availability is the fused one: a \
         target-CPI is available when at least one pair has the target's own detection.\n",
        rows[0].summary.runs
    );
    let mut head = String::from("| metric |");
    let mut rule = String::from("|---|");
    for r in rows {
        let _ = write!(head, " {}: 1 UE | several | p |", r.scene);
        rule.push_str("---|---|---|");
    }
    let _ = writeln!(out, "{head}\n{rule}");
    let metrics: &[(&str, &str, f64, usize)] = &[
        ("coverage %", "coverage", 100.0, 1),
        ("IDF1", "idf1", 1.0, 3),
        ("identifiers / target", "identifiers_per_target", 1.0, 2),
        ("identity switches / run", "identity_switches", 1.0, 1),
        ("GOSPA m", "gospa.mean_m", 1.0, 2),
        ("GOSPA false m", "gospa.false_m", 1.0, 2),
        ("horizontal RMSE m", "horizontal_rmse_m", 1.0, 2),
    ];
    for &(label, key, scale, dp) in metrics {
        let mut line = format!("| {label} |");
        for r in rows {
            line.push_str(&paired_cells(&r.summary, key, scale, dp));
        }
        let _ = writeln!(out, "{line}");
    }
    let mut line = String::from("| mean target availability % |");
    for r in rows {
        let s = &r.summary;
        let pct = |arm| target_mean(s, arm, "availability").map(|v| 100.0 * v);
        let _ = write!(
            line,
            " {} | {} | |",
            num(pct(Arm::A), 1),
            num(pct(Arm::B), 1)
        );
    }
    let _ = writeln!(out, "{line}");
    let cmds: Vec<&str> = rows
        .iter()
        .flat_map(|r| r.commands.iter().map(String::as_str))
        .collect();
    stamp(out, &cmds);
}

#[cfg(test)]
mod tests {
    use super::*;
    use isac_eval::campaign_of_metrics;
    use std::collections::BTreeMap;

    /// Two seeds with hand-set metrics: the table shows each arm's mean and
    /// the paired p, and a missing metric prints `-`.
    #[test]
    fn the_table_shows_both_arms_means_and_the_paired_p() {
        let run = |cov: f64, ids: f64, avail: f64| {
            let mut m = BTreeMap::new();
            m.insert("coverage".to_string(), cov);
            m.insert("identifiers_per_target".to_string(), ids);
            m.insert("targets.A.availability".to_string(), avail);
            m
        };
        let a = vec![(1, run(0.90, 1.2, 0.6)), (2, run(0.92, 1.0, 0.8))];
        let b = vec![(1, run(0.96, 1.0, 1.0)), (2, run(0.98, 1.0, 0.9))];
        let summary = campaign_of_metrics(&a, Some(&b), true, &Default::default()).unwrap();
        let rows = [PairsComparison {
            scene: "x-multistatic".into(),
            commands: vec!["isac campaign A".into(), "isac campaign B".into()],
            summary,
        }];
        let mut out = String::new();
        section(&mut out, &rows);
        assert!(out.contains("| coverage % | 91.0 | 97.0 |"), "{out}");
        assert!(
            out.contains("| identifiers / target | 1.10 | 1.00 |"),
            "{out}"
        );
        assert!(
            out.contains("| mean target availability % | 70.0 | 95.0 | |"),
            "{out}"
        );
        assert!(out.contains("| IDF1 | - | - | - |"), "{out}");
        assert!(out.contains("isac campaign B"), "{out}");
        // Two seeds, both differences positive: the exact sign-flip p is 2/4.
        assert!(out.contains("| 97.0 | 0.500 |"), "{out}");
    }
}

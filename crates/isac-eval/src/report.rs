//! `report.md`: the paper's tables (mt:basecmp, mt:kpi, mt:tracking,
//! mt:heading, cadence, mt:altitude) in the paper's layout, with the paper's
//! printed values and ours side by side.
//!
//! Our columns come from one run (values) or one campaign (mean ± SD over
//! seeds); with a comparison arm, arm B and the test result follow. Which of
//! our arms corresponds to which paper column depends on how the campaign was
//! invoked, so our columns carry the caller's arm labels.

use crate::campaign::{flatten_summary, CampaignSummary, Comparison, MetricStats};
use crate::paper::paper;
use crate::summary::Summary;
use std::collections::BTreeMap;
use std::fmt::Write;

/// What to report on.
#[derive(Debug, Clone, Copy)]
pub enum ReportSource<'a> {
    /// One run's summary.
    Run(&'a Summary),
    /// A campaign (optionally with a comparison arm).
    Campaign(&'a CampaignSummary),
}

/// Labels for the report.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportOptions {
    /// Heading of the report.
    pub title: String,
    /// Label of our arm A (the base configuration).
    pub arm_a: String,
    /// Label of our arm B (the `--vs` configuration).
    pub arm_b: String,
    /// Our target names in the paper's order (UAV-A, UAV-B, UAV-C).
    pub targets: Vec<String>,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            title: "isac-uav report".into(),
            arm_a: "ours A".into(),
            arm_b: "ours B".into(),
            targets: vec!["UAV-A".into(), "UAV-B".into(), "UAV-C".into()],
        }
    }
}

struct View<'a> {
    a: BTreeMap<String, MetricStats>,
    b: Option<&'a BTreeMap<String, MetricStats>>,
    cmp: Option<&'a BTreeMap<String, Comparison>>,
}

impl<'a> View<'a> {
    fn new(src: ReportSource<'a>) -> View<'a> {
        match src {
            ReportSource::Run(s) => View {
                a: flatten_summary(s)
                    .into_iter()
                    .map(|(k, v)| {
                        let st = MetricStats {
                            mean: v,
                            sd: None,
                            n: 1,
                            per_seed: BTreeMap::new(),
                        };
                        (k, st)
                    })
                    .collect(),
                b: None,
                cmp: None,
            },
            ReportSource::Campaign(c) => View {
                a: c.metrics.clone(),
                b: c.metrics_b.as_ref(),
                cmp: c.comparison.as_ref(),
            },
        }
    }
}

/// Format one cell: `mean ± sd` scaled and rounded, `—` when absent.
fn cell(m: Option<&MetricStats>, scale: f64, dp: usize) -> String {
    match m {
        None => "—".into(),
        Some(m) => match m.sd {
            Some(sd) if m.n > 1 => format!("{:.dp$} ± {:.dp$}", m.mean * scale, sd * scale),
            _ => format!("{:.dp$}", m.mean * scale),
        },
    }
}

fn test_cell(c: Option<&Comparison>) -> String {
    match c {
        None => "—".into(),
        Some(c) => {
            let p = c.p_value.map_or("—".into(), |p| format!("{p:.3}"));
            match c.t {
                Some(t) => format!("|t| {:.1}, p {p}", t.abs()),
                None => format!("p {p}"),
            }
        }
    }
}

/// One row: label, our metric key, scale and decimals, and the paper's macros.
struct Row<'k> {
    label: String,
    key: String,
    scale: f64,
    dp: usize,
    paper: Vec<&'k str>,
}

fn row<'k>(
    label: impl Into<String>,
    key: impl Into<String>,
    scale: f64,
    dp: usize,
    paper: &[&'k str],
) -> Row<'k> {
    Row {
        label: label.into(),
        key: key.into(),
        scale,
        dp,
        paper: paper.to_vec(),
    }
}

fn table(out: &mut String, view: &View, opts: &ReportOptions, paper_heads: &[&str], rows: &[Row]) {
    let two = view.b.is_some();
    let mut head = format!("| | {} | {} |", paper_heads.join(" | "), opts.arm_a);
    if two {
        let _ = write!(head, " {} | ours test |", opts.arm_b);
    }
    let cols = 2 + paper_heads.len() + if two { 2 } else { 0 };
    let _ = writeln!(out, "{head}");
    let _ = writeln!(out, "|{}", "---|".repeat(cols));
    for r in rows {
        let paper_cells: Vec<&str> = r
            .paper
            .iter()
            .map(|m| if m.is_empty() { "—" } else { paper(m) })
            .collect();
        let mut line = format!(
            "| {} | {} | {} |",
            r.label,
            paper_cells.join(" | "),
            if r.key.is_empty() {
                "—".into()
            } else {
                cell(view.a.get(&r.key), r.scale, r.dp)
            }
        );
        if let Some(b) = view.b {
            let _ = write!(
                line,
                " {} | {} |",
                cell(b.get(&r.key), r.scale, r.dp),
                test_cell(view.cmp.and_then(|c| c.get(&r.key)))
            );
        }
        let _ = writeln!(out, "{line}");
    }
    let _ = writeln!(out);
}

fn target_key(opts: &ReportOptions, i: usize, field: &str) -> String {
    opts.targets
        .get(i)
        .map_or(String::new(), |t| format!("targets.{t}.{field}"))
}

/// `mostly / partly / lost` totals over seeds (or one run's counts).
fn mota(m: &BTreeMap<String, MetricStats>) -> String {
    let total = |k: &str| -> String {
        m.get(k).map_or("—".into(), |s| {
            if s.per_seed.is_empty() {
                format!("{:.0}", s.mean)
            } else {
                format!("{:.0}", s.per_seed.values().sum::<f64>())
            }
        })
    };
    format!(
        "{} / {} / {}",
        total("mostly_tracked"),
        total("partly_tracked"),
        total("mostly_lost")
    )
}

/// Render the report.
pub fn report_markdown(source: ReportSource, opts: &ReportOptions) -> String {
    let view = View::new(source);
    let mut out = String::new();
    let _ = writeln!(out, "# {}\n", opts.title);
    match source {
        ReportSource::Run(_) => {
            let _ = writeln!(out, "One run; our columns are that run's values.\n");
        }
        ReportSource::Campaign(c) => {
            let _ = writeln!(
                out,
                "Campaign of {} seeds ({}); our columns are mean ± SD over seeds.{}\n",
                c.runs,
                c.seeds
                    .iter()
                    .map(|s| s.to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
                match c.paired {
                    Some(true) =>
                        " Arm B is paired by seed: exact sign-flip p (Monte Carlo above 20 seeds).",
                    Some(false) => " Arm B is unpaired: Welch's t.",
                    None => "",
                }
            );
        }
    }
    let _ = writeln!(
        out,
        "Paper values are the seed paper's macros (N = {} seeds per arm). Fractions are in %.\n",
        paper("MTcampN")
    );
    let pct = 100.0;
    let ab = ["a", "b", "c"];

    let _ = writeln!(
        out,
        "## Table mt:basecmp — 2-D height-prior control vs 3-D elevation\n"
    );
    table(
        &mut out,
        &view,
        opts,
        &["paper 2-D", "paper 3-D", "paper p"],
        &[
            row(
                "Coverage (%)",
                "coverage",
                pct,
                1,
                &["MTbaseCov", "MTcovPooled", "MTpCov"],
            ),
            row(
                "IDF1",
                "idf1",
                1.0,
                3,
                &["MTbaseIdfOne", "MTidfOne", "MTpIdf"],
            ),
            row(
                "Horizontal RMSE (m), 20 m gate",
                "horizontal_rmse_m",
                1.0,
                2,
                &["MTbaseRmse", "MTrmse", "MTpRmse"],
            ),
            row(
                "UAV-C served (%)",
                target_key(opts, 2, "served_fraction"),
                pct,
                1,
                &["MTbaseCservedGtGated", "MTcservedGtGated", "MTpCserved"],
            ),
            row(
                "Primary-identity RMSE (m)",
                "primary_identity_rmse_m",
                1.0,
                2,
                &["MTbasePrimaryRmse", "MTprimaryRmse", "MTpPrimary"],
            ),
            row(
                "Identifiers / target",
                "identifiers_per_target",
                1.0,
                2,
                &["MTbaseIdentifiers", "MTidentifiers", "MTpIdentifiers"],
            ),
            row(
                "Identity switches",
                "identity_switches",
                1.0,
                1,
                &["MTbaseIdsw", "MTidsw", "MTpIdsw"],
            ),
        ],
    );

    let _ = writeln!(
        out,
        "## Set level and failure chain (sec. assoc:results, assoc:availability)\n"
    );
    let mut rows = vec![
        row("GOSPA (m)", "gospa.mean_m", 1.0, 2, &["MTgospa"]),
        row(
            "GOSPA localisation (m)",
            "gospa.localisation_m",
            1.0,
            2,
            &["MTgospaLoc"],
        ),
        row(
            "GOSPA missed (m)",
            "gospa.missed_m",
            1.0,
            2,
            &["MTgospaMissed"],
        ),
        row(
            "GOSPA false (m)",
            "gospa.false_m",
            1.0,
            2,
            &["MTgospaFalse"],
        ),
        row(
            "Contested cells (%)",
            "contested_fraction",
            pct,
            1,
            &["MTcontested"],
        ),
        row(
            "Contested cells, no elevation (%)",
            "contested_fraction_no_elevation",
            pct,
            1,
            &["MTcontestedNoEl"],
        ),
        row(
            "Coverage, gate removed (%)",
            "coverage_ungated",
            pct,
            1,
            &["MTcovUngated"],
        ),
        row(
            "Pooled RMSE, gate removed (m)",
            "horizontal_rmse_ungated_m",
            1.0,
            2,
            &["MTrmseUngated"],
        ),
    ];
    for (i, x) in ab.iter().enumerate() {
        let name = opts.targets.get(i).cloned().unwrap_or_default();
        rows.push(Row {
            label: format!("{name} availability (%)"),
            key: target_key(opts, i, "availability"),
            scale: pct,
            dp: 1,
            paper: vec![match *x {
                "a" => "MTaPd",
                "b" => "MTbPd",
                _ => "MTcPd",
            }],
        });
    }
    table(&mut out, &view, opts, &["paper"], &rows);

    let _ = writeln!(
        out,
        "## Table mt:kpi — horizontal position against the 1–10 m study range\n"
    );
    let kpi = [("MTaPosRmse", 0), ("MTbPosRmse", 1), ("MTcPosRmse", 2)];
    let mut rows: Vec<Row> = kpi
        .iter()
        .map(|(m, i)| {
            let name = opts.targets.get(*i).cloned().unwrap_or_default();
            row(
                format!("{name} position RMSE (m)"),
                target_key(opts, *i, "position_rmse_m"),
                1.0,
                2,
                &[m],
            )
        })
        .collect();
    rows.push(row(
        "Pooled over targets, ungated (m)",
        "horizontal_rmse_ungated_m",
        1.0,
        2,
        &["MTrmseUngated"],
    ));
    rows.push(row(
        "Altitude RMSE (m)",
        "altitude_rmse_m",
        1.0,
        2,
        &["MTaltRmse"],
    ));
    table(&mut out, &view, opts, &["paper"], &rows);
    let hi: f64 = paper("MTkpiHi").parse().unwrap_or(10.0);
    let meets: Vec<String> = rows
        .iter()
        .map(|r| {
            let m = view.a.get(&r.key).map(|m| m.mean);
            format!(
                "{}: {}",
                r.label,
                m.map_or("—", |m| if m <= hi { "yes" } else { "no" })
            )
        })
        .collect();
    let _ = writeln!(
        out,
        "Meets (ours, {}, mean <= {hi} m): {}.\n",
        opts.arm_a,
        meets.join("; ")
    );

    let _ = writeln!(
        out,
        "## Table mt:tracking — per-target accuracy on nearest-consistent pairings\n"
    );
    let mut rows = vec![];
    for (i, x) in ab.iter().enumerate() {
        let name = opts.targets.get(i).cloned().unwrap_or_default();
        let (rcs, rr, cr) = match *x {
            "a" => ("MTaRcs", "MTaRangeRmse", "MTaCrossRmse"),
            "b" => ("MTbRcs", "MTbRangeRmse", "MTbCrossRmse"),
            _ => ("MTcRcs", "MTcRangeRmse", "MTcCrossRmse"),
        };
        rows.push(row(format!("{name} RCS (dBsm)"), "", 1.0, 0, &[rcs]));
        rows.push(row(
            format!("{name} ΔR RMSE (m)"),
            target_key(opts, i, "range_rmse_m"),
            1.0,
            2,
            &[rr],
        ));
        rows.push(row(
            format!("{name} cross-range RMSE (m)"),
            target_key(opts, i, "cross_range_rmse_m"),
            1.0,
            2,
            &[cr],
        ));
    }
    rows.push(row(
        "Primary-identity RMSE (m)",
        "primary_identity_rmse_m",
        1.0,
        2,
        &["MTprimaryRmse"],
    ));
    table(&mut out, &view, opts, &["paper"], &rows);

    let _ = writeln!(
        out,
        "## Table mt:heading — baseline vs diagonal (Welch |t|, unpaired)\n"
    );
    let _ = writeln!(
        out,
        "The manipulation rows are ground-truth design screens (not scored here).\n"
    );
    let mut rows = vec![
        row(
            "A–B azimuth sep. (deg)",
            "",
            1.0,
            1,
            &["MThdgBaseDaz", "MThdgDiagDaz", ""],
        ),
        row(
            "A–B elevation sep. (deg)",
            "",
            1.0,
            1,
            &["MThdgBaseDel", "MThdgDiagDel", ""],
        ),
        row(
            "Neither-separated (%)",
            "",
            1.0,
            1,
            &["MThdgBaseAmb", "MThdgDiagAmb", ""],
        ),
        row(
            "UAV-B notch occ. (%)",
            "",
            1.0,
            1,
            &["MThdgBaseNotch", "MThdgDiagNotch", ""],
        ),
        row(
            "UAV-B reportable (%)",
            "",
            1.0,
            1,
            &["MThdgBaseReport", "MThdgDiagReport", ""],
        ),
        row(
            "Contested cells (%)",
            "contested_fraction",
            pct,
            2,
            &["MThcContestedBase", "MThcContestedDiag", "MThcContestedT"],
        ),
    ];
    for (i, x) in ab.iter().enumerate() {
        let name = opts.targets.get(i).cloned().unwrap_or_default();
        let m: [&str; 3] = match *x {
            "a" => ["MThcPdABase", "MThcPdADiag", "MThcPdAT"],
            "b" => ["MThcPdBBase", "MThcPdBDiag", "MThcPdBT"],
            _ => ["MThcPdCBase", "MThcPdCDiag", "MThcPdCT"],
        };
        rows.push(row(
            format!("{name} avail. (%)"),
            target_key(opts, i, "availability"),
            pct,
            2,
            &m,
        ));
    }
    rows.extend([
        row(
            "IDF1",
            "idf1",
            1.0,
            2,
            &["MThcIdfBase", "MThcIdfDiag", "MThcIdfT"],
        ),
        row(
            "GOSPA (m)",
            "gospa.mean_m",
            1.0,
            2,
            &["MThcGospaBase", "MThcGospaDiag", "MThcGospaT"],
        ),
        row(
            "Identifiers / target",
            "identifiers_per_target",
            1.0,
            2,
            &["MThcIdsBase", "MThcIdsDiag", "MThcIdsT"],
        ),
        row(
            "Identity switches",
            "identity_switches",
            1.0,
            2,
            &["MThcIdswBase", "MThcIdswDiag", "MThcIdswT"],
        ),
    ]);
    table(
        &mut out,
        &view,
        opts,
        &["paper baseline", "paper diagonal", "paper |t|"],
        &rows,
    );

    let _ = writeln!(out, "## Table cadence — wall clock vs sensor timeline\n");
    table(
        &mut out,
        &view,
        opts,
        &["paper wall", "paper sensor"],
        &[
            row(
                "Coverage ceiling (%)",
                "coverage_ceiling",
                pct,
                1,
                &["MTceilingWall", "MTceilingSim"],
            ),
            row(
                "Coverage (%)",
                "coverage",
                pct,
                1,
                &["MTcovWall", "MTcovSim"],
            ),
            row(
                "Fragmentations per transit",
                "fragmentations",
                1.0,
                1,
                &["MTfmWall", "MTfmSim"],
            ),
            row("IDF1", "idf1", 1.0, 2, &["MTidfWall", "MTidfSim"]),
            row(
                "Primary-identity RMSE (m)",
                "primary_identity_rmse_m",
                1.0,
                2,
                &["MTprimaryWall", "MTprimarySim"],
            ),
            row(
                "Horizontal RMSE (m)",
                "horizontal_rmse_m",
                1.0,
                2,
                &["MTrmseWall", "MTrmseSim"],
            ),
            row(
                "Identifiers per target",
                "identifiers_per_target",
                1.0,
                2,
                &["MTidsPerTgtWall", "MTidsPerTgtSim"],
            ),
            row(
                "GOSPA missed (m)",
                "gospa.missed_m",
                1.0,
                2,
                &["MTgospaMissedWall", "MTgospaMissedSim"],
            ),
            row(
                "GOSPA localisation (m)",
                "gospa.localisation_m",
                1.0,
                2,
                &["MTgospaLocWall", "MTgospaLocSim"],
            ),
            row(
                "GOSPA false (m)",
                "gospa.false_m",
                1.0,
                2,
                &["MTgospaFalseWall", "MTgospaFalseSim"],
            ),
        ],
    );
    let mut line = format!(
        "Mostly tracked / partly / lost (totals over target-runs): paper wall {}, paper sensor {}; {} {}",
        paper("MTmotaWall"),
        paper("MTmotaSim"),
        opts.arm_a,
        mota(&view.a)
    );
    if let Some(b) = view.b {
        let _ = write!(line, "; {} {}", opts.arm_b, mota(b));
    }
    let _ = writeln!(out, "{line}.\n");

    let _ = writeln!(
        out,
        "## Table mt:altitude — per target, measured-altitude records\n"
    );
    let mut rows = vec![];
    for (i, x) in ab.iter().enumerate() {
        let name = opts.targets.get(i).cloned().unwrap_or_default();
        let m: [&str; 5] = match *x {
            "a" => ["MTaEl", "MTaZbias", "MTaZsd", "MTaZin", "MTaZsupp"],
            "b" => ["MTbEl", "MTbZbias", "MTbZsd", "MTbZin", "MTbZsupp"],
            _ => ["MTcEl", "MTcZbias", "MTcZsd", "MTcZin", "MTcZsupp"],
        };
        rows.push(row(format!("{name} el (deg)"), "", 1.0, 1, &[m[0]]));
        rows.push(row(
            format!("{name} bias (m)"),
            target_key(opts, i, "altitude_bias_m"),
            1.0,
            1,
            &[m[1]],
        ));
        rows.push(row(
            format!("{name} SD (m)"),
            target_key(opts, i, "altitude_sd_m"),
            1.0,
            1,
            &[m[2]],
        ));
        rows.push(row(
            format!("{name} within 1σ (%)"),
            target_key(opts, i, "altitude_within_1sigma"),
            pct,
            0,
            &[m[3]],
        ));
        rows.push(row(
            format!("{name} suppressed (%)"),
            target_key(opts, i, "altitude_withheld_fraction"),
            pct,
            0,
            &[m[4]],
        ));
    }
    table(&mut out, &view, opts, &["paper"], &rows);
    out
}

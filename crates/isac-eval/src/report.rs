//! `report.md`: the paper's tables (Tables IV, VI, VII, VIII, IX and XI of
//! the published paper, [`PAPER_TABLES`]) in the paper's layout, with the
//! paper's printed values and ours side by side. Paper rows about a target
//! are matched to ours by name (UAV-A, UAV-B, UAV-C) and paper values are
//! shown only for the paper's own scenarios.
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
    /// Our target names (the scenario's); paper rows about a target are
    /// matched by name, rows for a paper target we do not have are left out.
    pub targets: Vec<String>,
    /// Whether the scenario is one of the paper's (`paper-3uav*`): only
    /// then are the paper's values printed beside ours.
    pub paper_scenario: bool,
    /// Our arm A's tracker: its preset and any `tracker.*` overrides, e.g.
    /// `default` or `paper + tracker.association.kind=jpda` (`None`: unknown).
    pub tracker_a: Option<String>,
    /// Arm B's tracker, when a `--vs` arm exists.
    pub tracker_b: Option<String>,
}

/// The sentence naming the trackers compared (the paper's columns come from
/// the paper's own tracker, which is `tracker.preset = "paper"` here).
fn tracker_sentence(opts: &ReportOptions) -> Option<String> {
    let a = opts.tracker_a.as_deref()?;
    let b = match opts.tracker_b.as_deref() {
        Some(b) if b != a => format!(", arm B `{b}`"),
        _ => String::new(),
    };
    let differs = opts.paper_scenario && (a != "paper" || !b.is_empty());
    Some(format!(
        "Our tracker (`tracker.preset` and overrides): `{a}`{b}.{}\n",
        if differs {
            " The paper's columns are the paper's own tracker (`tracker.preset = \"paper\"` \
             here), so where ours is another, a row compares trackers as well as chains; \
             rerun with `--set tracker.preset=paper` to compare like with like."
        } else {
            ""
        }
    ))
}

/// The published paper's tables, in its numbering (the order of the
/// `table` floats in the LaTeX source), with their LaTeX labels.
pub const PAPER_TABLES: &[(&str, &str)] = &[
    ("I", "tab:params"),
    ("II", "tab:simtarget"),
    ("III", "tab:mt:targets"),
    ("IV", "tab:mt:altitude"),
    ("V", "tab:mt:glossary"),
    ("VI", "tab:mt:basecmp"),
    ("VII", "tab:mt:kpi"),
    ("VIII", "tab:mt:tracking"),
    ("IX", "tab:mt:heading"),
    ("X", "tab:measmodel:ablation"),
    ("XI", "tab:cadence"),
    ("XII", "tab:c2:validation"),
];

/// `Table VI` for the LaTeX label `tab:mt:basecmp`.
pub fn paper_table(label: &str) -> String {
    PAPER_TABLES
        .iter()
        .find(|(_, l)| *l == label)
        .map_or_else(|| label.to_string(), |(n, _)| format!("Table {n}"))
}

/// The paper's targets, in its order.
const PAPER_TARGETS: [&str; 3] = ["UAV-A", "UAV-B", "UAV-C"];

/// Whether a scenario name is one of the paper's scenes.
pub fn is_paper_scenario(name: &str) -> bool {
    name.starts_with("paper-3uav")
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            title: "isac-uav report".into(),
            arm_a: "ours A".into(),
            arm_b: "ours B".into(),
            targets: vec!["UAV-A".into(), "UAV-B".into(), "UAV-C".into()],
            paper_scenario: true,
            tracker_a: None,
            tracker_b: None,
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
            let p = match (c.p_value, &c.p_undefined) {
                (Some(p), _) => format!("{p:.3}"),
                (None, Some(why)) => format!("— ({why})"),
                (None, None) => "—".into(),
            };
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
            .map(|m| {
                if m.is_empty() || !opts.paper_scenario {
                    "—"
                } else {
                    paper(m)
                }
            })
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

/// Our key of paper target `i`'s `field`, matched by name (empty when we
/// have no target of that name).
fn target_key(opts: &ReportOptions, i: usize, field: &str) -> String {
    match paper_target(opts, i) {
        Some(t) => format!("targets.{t}.{field}"),
        None => String::new(),
    }
}

/// The paper's target `i` (UAV-A, -B, -C) when our scenario has one of that name.
fn paper_target(opts: &ReportOptions, i: usize) -> Option<String> {
    let name = PAPER_TARGETS.get(i)?;
    opts.targets.iter().find(|t| t == name).cloned()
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
    if opts.paper_scenario {
        let _ = writeln!(
            out,
            "Paper values are the published paper's (N = {} seeds per arm); tables are numbered \
             as in the paper, rows about a target matched by its name. Fractions are in %.\n",
            paper("MTcampN")
        );
    } else {
        let _ = writeln!(
            out,
            "This scenario is not one of the paper's (paper-3uav*), so the paper columns are \
             left empty (—): the paper's values describe other scenes. Fractions are in %.\n"
        );
    }
    if let Some(t) = tracker_sentence(opts) {
        let _ = writeln!(out, "{t}");
    }
    let pct = 100.0;
    let ab = ["a", "b", "c"];

    let _ = writeln!(
        out,
        "## {} — 2-D height-prior control vs 3-D elevation\n",
        paper_table("tab:mt:basecmp")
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
        "## Set level and failure chain (the paper's text on the association results and on availability; no table)\n"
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
        let Some(name) = paper_target(opts, i) else {
            continue;
        };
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
        "## {} — horizontal position against the 1–10 m study range\n",
        paper_table("tab:mt:kpi")
    );
    let kpi = [("MTaPosRmse", 0), ("MTbPosRmse", 1), ("MTcPosRmse", 2)];
    let mut rows: Vec<Row> = kpi
        .iter()
        .filter_map(|(m, i)| {
            let name = paper_target(opts, *i)?;
            Some(row(
                format!("{name} position RMSE (m)"),
                target_key(opts, *i, "position_rmse_m"),
                1.0,
                2,
                &[m],
            ))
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
        "## {} — per-target accuracy on nearest-consistent pairings\n",
        paper_table("tab:mt:tracking")
    );
    let mut rows = vec![];
    for (i, x) in ab.iter().enumerate() {
        let Some(name) = paper_target(opts, i) else {
            continue;
        };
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
        "## {} — baseline vs diagonal (Welch |t|, unpaired)\n",
        paper_table("tab:mt:heading")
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
        let Some(name) = paper_target(opts, i) else {
            continue;
        };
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

    let _ = writeln!(
        out,
        "## {} — wall clock vs sensor timeline\n",
        paper_table("tab:cadence")
    );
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

    multistatic_tables(&mut out, &view, opts);

    let _ = writeln!(
        out,
        "## {} — per target, measured-altitude records\n",
        paper_table("tab:mt:altitude")
    );
    let mut rows = vec![];
    for (i, x) in ab.iter().enumerate() {
        let Some(name) = paper_target(opts, i) else {
            continue;
        };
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

/// The pairs of a multistatic run (`multistatic.pairs.K.*` keys), in pair order.
fn pairs_of(view: &View) -> Vec<String> {
    let mut pairs: Vec<String> = view
        .a
        .keys()
        .filter_map(|k| k.strip_prefix("multistatic.pairs."))
        .filter_map(|k| k.split('.').next())
        .map(String::from)
        .collect();
    pairs.sort_by_key(|p| p.parse::<u32>().unwrap_or(u32::MAX));
    pairs.dedup();
    pairs
}

/// Per-pair tables of a run with several bistatic pairs (nothing for one pair).
fn multistatic_tables(out: &mut String, view: &View, opts: &ReportOptions) {
    let pairs = pairs_of(view);
    if pairs.is_empty() {
        return;
    }
    let pct = 100.0;
    let _ = writeln!(
        out,
        "## Multistatic — per bistatic pair (the paper has one pair; no table)\n"
    );
    let _ = writeln!(
        out,
        "Each pair scored on its own reports; fused: available in at least one pair, \
         contested when some pair gives two targets one nearest detection and no pair \
         separates them.\n"
    );
    let mut rows = vec![
        row(
            "Fused availability (%)",
            "multistatic.availability",
            pct,
            1,
            &[""],
        ),
        row(
            "Fused contested cells (%)",
            "contested_fraction",
            pct,
            1,
            &[""],
        ),
    ];
    for p in &pairs {
        let k = |f: &str| format!("multistatic.pairs.{p}.{f}");
        rows.push(row(
            format!("Pair {p} availability (%)"),
            k("availability"),
            pct,
            1,
            &[""],
        ));
        rows.push(row(
            format!("Pair {p} availability, no elevation (%)"),
            k("availability_no_elevation"),
            pct,
            1,
            &[""],
        ));
        rows.push(row(
            format!("Pair {p} contested cells (%)"),
            k("contested_fraction"),
            pct,
            1,
            &[""],
        ));
        for i in 0..PAPER_TARGETS.len() {
            if let Some(name) = paper_target(opts, i) {
                rows.push(row(
                    format!("Pair {p} {name} availability (%)"),
                    k(&format!("targets.{name}.availability")),
                    pct,
                    1,
                    &[""],
                ));
            }
        }
    }
    table(out, view, opts, &["paper"], &rows);
    let _ = writeln!(
        out,
        "### Accuracy by the number of pairs with the target available (covered target-CPIs)\n"
    );
    let mut rows = vec![];
    for n in ["0", "1", "2", "3+"] {
        let k = |f: &str| format!("multistatic.rmse_by_pairs.{n}.{f}");
        rows.push(row(
            format!("{n} pairs: samples"),
            k("samples"),
            1.0,
            0,
            &[""],
        ));
        rows.push(row(
            format!("{n} pairs: horizontal RMSE (m)"),
            k("horizontal_rmse_m"),
            1.0,
            2,
            &[""],
        ));
        rows.push(row(
            format!("{n} pairs: 3-D position RMSE (m)"),
            k("position_rmse_m"),
            1.0,
            2,
            &[""],
        ));
    }
    table(out, view, opts, &["paper"], &rows);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts(a: Option<&str>, b: Option<&str>, paper: bool) -> ReportOptions {
        ReportOptions {
            tracker_a: a.map(String::from),
            tracker_b: b.map(String::from),
            paper_scenario: paper,
            ..ReportOptions::default()
        }
    }

    #[test]
    fn the_report_names_the_trackers_and_warns_when_they_differ_from_the_papers() {
        assert_eq!(tracker_sentence(&opts(None, None, true)), None);
        let same = tracker_sentence(&opts(Some("paper"), None, true)).unwrap();
        assert_eq!(
            same,
            "Our tracker (`tracker.preset` and overrides): `paper`.\n"
        );
        let other = tracker_sentence(&opts(Some("default"), None, true)).unwrap();
        assert!(other.contains("`default`."), "{other}");
        assert!(other.contains("compares trackers"), "{other}");
        let vs = tracker_sentence(&opts(Some("paper"), Some("default"), true)).unwrap();
        assert!(vs.contains("`paper`, arm B `default`."), "{vs}");
        assert!(vs.contains("compares trackers"), "{vs}");
        // Not the paper's scene: no paper columns to warn about.
        let own = tracker_sentence(&opts(Some("default"), None, false)).unwrap();
        assert!(!own.contains("compares trackers"), "{own}");
    }

    #[test]
    fn per_pair_tables_only_for_several_pairs() {
        let mut a = BTreeMap::new();
        let st = |mean| MetricStats {
            mean,
            sd: None,
            n: 1,
            per_seed: BTreeMap::new(),
        };
        a.insert("multistatic.availability".to_string(), st(0.9));
        a.insert("multistatic.pairs.10.availability".to_string(), st(0.5));
        a.insert("multistatic.pairs.2.availability".to_string(), st(0.75));
        a.insert(
            "multistatic.pairs.2.targets.UAV-B.availability".to_string(),
            st(0.25),
        );
        a.insert(
            "multistatic.rmse_by_pairs.3+.horizontal_rmse_m".to_string(),
            st(1.234),
        );
        let view = View {
            a,
            b: None,
            cmp: None,
        };
        assert_eq!(pairs_of(&view), vec!["2", "10"]);
        let mut out = String::new();
        multistatic_tables(&mut out, &view, &ReportOptions::default());
        assert!(
            out.contains("| Fused availability (%) | — | 90.0 |"),
            "{out}"
        );
        assert!(
            out.contains("| Pair 2 availability (%) | — | 75.0 |"),
            "{out}"
        );
        assert!(
            out.contains("| Pair 2 UAV-B availability (%) | — | 25.0 |"),
            "{out}"
        );
        assert!(
            out.contains("| Pair 10 availability (%) | — | 50.0 |"),
            "{out}"
        );
        assert!(
            out.contains("| 3+ pairs: horizontal RMSE (m) | — | 1.23 |"),
            "{out}"
        );
        assert!(out.find("Pair 2 ").unwrap() < out.find("Pair 10 ").unwrap());
        // One pair: no block.
        let view = View {
            a: BTreeMap::new(),
            b: None,
            cmp: None,
        };
        let mut out = String::new();
        multistatic_tables(&mut out, &view, &ReportOptions::default());
        assert!(out.is_empty());
    }
}

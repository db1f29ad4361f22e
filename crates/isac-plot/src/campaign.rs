//! Campaign figures: with an arm B, the paired differences (B - A per seed,
//! their mean and confidence interval) of the compared metrics; without
//! one, each metric's per-seed values around their mean. Panels are chosen
//! by meaning ([`select_metrics`]): the headline metrics first, metrics
//! that do not vary across seeds left out and counted in the title.

use crate::style::{init_fonts, padded, pe, render, round_tick};
use anyhow::{bail, Context, Result};
use isac_eval::CampaignSummary;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

/// Width of the campaign PNG, px (height grows with the metric count).
pub const CAMPAIGN_WIDTH: u32 = 1200;
/// Height of one row of panels, px.
pub const CAMPAIGN_ROW_HEIGHT: u32 = 150;
/// Panels per row.
const COLS: usize = 3;
/// Most panels drawn.
pub const MAX_PANELS: usize = 24;

/// Read a campaign's `summary.json`.
pub fn read_campaign(dir: &Path) -> Result<CampaignSummary> {
    let p = dir.join(isac_record::RunFile::Summary.name());
    let text =
        std::fs::read_to_string(&p).with_context(|| format!("{}: cannot read", p.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}: not a campaign summary", p.display()))
}

/// One panel: a metric's points, its centre and interval.
struct Panel {
    name: String,
    points: Vec<f64>,
    centre: f64,
    interval: Option<(f64, f64)>,
}

/// Which metrics a campaign figure draws, and which it leaves out.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Selection {
    /// Metrics drawn, headline first.
    pub chosen: Vec<String>,
    /// Metrics left out because they do not vary across seeds.
    pub constant: Vec<String>,
    /// Metrics left out by the panel cap.
    pub capped: Vec<String>,
    /// No metric varies: [`Selection::chosen`] holds the constant headline
    /// metrics instead (so a figure still shows the result).
    pub all_constant: bool,
}

/// Headline metrics in the order they are drawn; a `*` matches a target
/// name (`targets.*.availability`).
const HEADLINE: [&str; 22] = [
    "coverage",
    "idf1",
    "gospa.mean_m",
    "gospa.localisation_m",
    "gospa.missed_m",
    "gospa.false_m",
    "gospa.switching_m",
    "identity_switches",
    "track_quality.swaps",
    "identifiers_per_target",
    "fragmentations",
    "continuity",
    "horizontal_rmse_m",
    "altitude_rmse_m",
    "targets.*.availability",
    "targets.*.coverage",
    "targets.*.identifiers",
    "targets.*.identity_switches",
    "targets.*.position_rmse_m",
    "targets.*.establishment_latency_s",
    "idp",
    "idr",
];

/// The rank of `name` among the headline metrics (`None`: not one).
fn headline_rank(name: &str) -> Option<usize> {
    HEADLINE.iter().position(|p| match p.split_once('*') {
        None => *p == name,
        Some((pre, post)) => {
            name.len() > pre.len() + post.len()
                && name.starts_with(pre)
                && name.ends_with(post)
                && !name[pre.len()..name.len() - post.len()].contains('.')
        }
    })
}

/// Whether `values` are all equal (within a relative 1e-9).
fn is_constant(values: &[f64]) -> bool {
    let Some(first) = values.first() else {
        return true;
    };
    let tol = 1e-9 * first.abs().max(1.0);
    values.iter().all(|v| (v - first).abs() <= tol)
}

/// Choose at most `max` panels from `values` (metric name -> the values
/// drawn, per seed or per pair): headline metrics first in [`HEADLINE`]
/// order, then the rest by name; metrics constant across seeds are left
/// out (and named in [`Selection::constant`]). When none varies, the
/// headline metrics are chosen anyway and [`Selection::all_constant`] set.
pub fn select_metrics(values: &BTreeMap<String, Vec<f64>>, max: usize) -> Selection {
    let mut sel = Selection::default();
    let mut ranked: Vec<(usize, &String)> = Vec::new();
    for (name, v) in values {
        if is_constant(v) {
            sel.constant.push(name.clone());
        } else {
            ranked.push((headline_rank(name).unwrap_or(HEADLINE.len()), name));
        }
    }
    if ranked.is_empty() {
        sel.all_constant = true;
        ranked = values
            .keys()
            .filter_map(|n| headline_rank(n).map(|r| (r, n)))
            .collect();
        sel.constant.retain(|n| headline_rank(n).is_none());
    }
    // Stable: equal ranks (targets, the rest) stay in name order.
    ranked.sort_by_key(|(r, _)| *r);
    for (i, (_, name)) in ranked.into_iter().enumerate() {
        if i < max {
            sel.chosen.push(name.clone());
        } else {
            sel.capped.push(name.clone());
        }
    }
    sel
}

/// The panels a campaign offers (every metric with finite values), by name.
fn candidate_panels(c: &CampaignSummary) -> BTreeMap<String, Panel> {
    let mut panels = BTreeMap::new();
    match (&c.metrics_b, &c.comparison) {
        (Some(b), Some(cmp)) => {
            for (name, k) in cmp {
                let (Some(ma), Some(mb)) = (c.metrics.get(name), b.get(name)) else {
                    continue;
                };
                let points: Vec<f64> = ma
                    .per_seed
                    .iter()
                    .filter_map(|(s, a)| mb.per_seed.get(s).map(|bv| bv - a))
                    .filter(|v| v.is_finite())
                    .collect();
                if points.is_empty() {
                    continue;
                }
                let title = format!(
                    "{name}{}",
                    k.p_value
                        .map(|p| format!(" (p = {p:.3})"))
                        .unwrap_or_default()
                );
                panels.insert(
                    name.clone(),
                    Panel {
                        name: title,
                        points,
                        centre: k.diff_mean,
                        interval: k.ci_low.zip(k.ci_high),
                    },
                );
            }
        }
        _ => {
            for (name, m) in &c.metrics {
                let points: Vec<f64> = m
                    .per_seed
                    .values()
                    .copied()
                    .filter(|v| v.is_finite())
                    .collect();
                if points.is_empty() {
                    continue;
                }
                panels.insert(
                    name.clone(),
                    Panel {
                        name: name.clone(),
                        points,
                        centre: m.mean,
                        interval: m.sd.map(|sd| (m.mean - sd, m.mean + sd)),
                    },
                );
            }
        }
    }
    panels
}

/// Write the campaign figure (SVG or PNG by `path`'s extension); returns
/// the panel count.
pub fn campaign_figure(c: &CampaignSummary, path: &Path) -> Result<usize> {
    let paired = c.metrics_b.is_some() && c.comparison.is_some();
    let mut all = candidate_panels(c);
    if all.is_empty() {
        bail!("the campaign summary has no per-seed metric values");
    }
    let values: BTreeMap<String, Vec<f64>> = all
        .iter()
        .map(|(k, p)| (k.clone(), p.points.clone()))
        .collect();
    let sel = select_metrics(&values, MAX_PANELS);
    if sel.chosen.is_empty() {
        bail!(
            "every one of the campaign's {} metrics is constant across seeds, and none is a \
             headline metric: nothing to plot",
            sel.constant.len()
        );
    }
    tracing::info!(
        drawn = sel.chosen.len(),
        constant = sel.constant.len(),
        capped = sel.capped.len(),
        "campaign figure: panels chosen by meaning; constant metrics left out: {}",
        sel.constant.join(", ")
    );
    let panels: Vec<Panel> = sel.chosen.iter().filter_map(|n| all.remove(n)).collect();
    let mut title = if paired {
        format!(
            "paired differences, arm B - arm A, per seed ({} seeds; bar: {:.0} % CI)",
            c.seeds.len(),
            100.0 * c.stats.confidence
        )
    } else {
        format!("per-seed values ({} seeds; bar: mean +- sd)", c.seeds.len())
    };
    title.push_str(&left_out_note(&sel, paired));
    init_fonts();
    render!(path, campaign_size(panels.len()), root => draw_campaign(&root, &title, &panels, paired));
    Ok(panels.len())
}

/// Size of a campaign figure of `panels` panels, px.
pub fn campaign_size(panels: usize) -> (u32, u32) {
    let rows = panels.div_ceil(COLS) as u32;
    (CAMPAIGN_WIDTH, 60 + rows * CAMPAIGN_ROW_HEIGHT)
}

/// What the figure leaves out, for its title (empty when nothing is).
fn left_out_note(sel: &Selection, paired: bool) -> String {
    let mut parts = Vec::new();
    if sel.all_constant {
        parts.push("every metric is constant across seeds".to_string());
    }
    if !sel.constant.is_empty() {
        let what = if paired {
            "with no difference between arms on any seed"
        } else {
            "constant across seeds"
        };
        let n = sel.constant.len();
        let s = if n == 1 { "" } else { "s" };
        parts.push(format!("not shown: {n} metric{s} {what}"));
    }
    if !sel.capped.is_empty() {
        parts.push(format!(
            "not shown: {} beyond the first {MAX_PANELS}",
            sel.capped.len()
        ));
    }
    if parts.is_empty() {
        String::new()
    } else {
        format!("; {}", parts.join("; "))
    }
}

fn draw_campaign<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    panels: &[Panel],
    paired: bool,
) -> Result<()> {
    root.fill(&WHITE).map_err(pe)?;
    let rows = panels.len().div_ceil(COLS);
    let root = root.titled(title, ("sans-serif", 16)).map_err(pe)?;
    let areas = root.split_evenly((rows, COLS));
    for (area, p) in areas.iter().zip(panels) {
        let (lo, hi) = padded(
            p.points
                .iter()
                .copied()
                .chain([p.centre])
                .chain(p.interval.map(|i| [i.0, i.1]).into_iter().flatten())
                .chain(paired.then_some(0.0)),
            0.1,
        );
        let mut ch = ChartBuilder::on(area)
            .caption(&p.name, ("sans-serif", 13))
            .margin(6)
            .x_label_area_size(24)
            .build_cartesian_2d(lo..hi, -1.0..1.0)
            .map_err(pe)?;
        ch.configure_mesh()
            .disable_mesh()
            .disable_y_axis()
            .x_labels(5)
            .x_label_formatter(&|v| round_tick(*v))
            .label_style(("sans-serif", 11))
            .draw()
            .map_err(pe)?;
        if paired {
            ch.draw_series(std::iter::once(PathElement::new(
                vec![(0.0, -0.9), (0.0, 0.9)],
                RGBColor(160, 160, 160).stroke_width(1),
            )))
            .map_err(pe)?;
        }
        let n = p.points.len().max(1) as f64;
        ch.draw_series(p.points.iter().enumerate().map(|(i, v)| {
            // Spread the seeds vertically so equal values stay visible.
            let y = -0.6 + 1.2 * (i as f64 + 0.5) / n;
            Circle::new((*v, y * 0.5), 3, RGBColor(31, 119, 180).filled())
        }))
        .map_err(pe)?;
        if let Some((a, b)) = p.interval {
            ch.draw_series(std::iter::once(PathElement::new(
                vec![(a, -0.55), (b, -0.55)],
                RGBColor(214, 39, 40).stroke_width(3),
            )))
            .map_err(pe)?;
        }
        ch.draw_series(std::iter::once(TriangleMarker::new(
            (p.centre, -0.55),
            6,
            RGBColor(214, 39, 40).filled(),
        )))
        .map_err(pe)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn campaign(entries: &[(&str, &[f64])]) -> BTreeMap<String, Vec<f64>> {
        entries
            .iter()
            .map(|(n, v)| (n.to_string(), v.to_vec()))
            .collect()
    }

    #[test]
    fn headline_metrics_come_first_and_constant_ones_are_left_out() {
        let v = campaign(&[
            ("altitude_rmse_m", &[4.0, 4.2]),
            ("counts.frames", &[65.0, 65.0]),
            ("coverage", &[0.8, 0.9]),
            ("gospa.mean_m", &[20.0, 22.0]),
            ("gospa.missed_m", &[19.0, 21.0]),
            ("idf1", &[0.7, 0.9]),
            ("identity_switches", &[0.0, 1.0]),
            ("nees.mean", &[13.0, 14.0]),
            ("targets.UAV-A.availability", &[0.7, 0.8]),
            ("targets.UAV-A.breaks", &[1.0, 1.0]),
            ("targets.UAV-B.availability", &[0.5, 0.6]),
            ("tracker.reports", &[65.0, 65.0]),
        ]);
        let s = select_metrics(&v, 24);
        assert_eq!(
            s.chosen,
            [
                "coverage",
                "idf1",
                "gospa.mean_m",
                "gospa.missed_m",
                "identity_switches",
                "altitude_rmse_m",
                "targets.UAV-A.availability",
                "targets.UAV-B.availability",
                "nees.mean",
            ]
        );
        assert_eq!(
            s.constant,
            ["counts.frames", "targets.UAV-A.breaks", "tracker.reports"]
        );
        assert!(s.capped.is_empty() && !s.all_constant);
    }

    #[test]
    fn the_cap_keeps_the_headline_and_counts_the_rest() {
        let v = campaign(&[
            ("a_counter", &[1.0, 2.0]),
            ("coverage", &[0.8, 0.9]),
            ("idf1", &[0.7, 0.9]),
            ("z_counter", &[1.0, 3.0]),
        ]);
        let s = select_metrics(&v, 2);
        assert_eq!(s.chosen, ["coverage", "idf1"]);
        assert_eq!(s.capped, ["a_counter", "z_counter"]);
        let note = left_out_note(&s, false);
        assert!(note.contains("2 beyond the first"), "{note}");
    }

    #[test]
    fn a_campaign_where_nothing_varies_still_shows_its_headline() {
        let v = campaign(&[
            ("counts.frames", &[65.0, 65.0]),
            ("coverage", &[0.9, 0.9]),
            ("idf1", &[0.8, 0.8]),
        ]);
        let s = select_metrics(&v, 24);
        assert!(s.all_constant);
        assert_eq!(s.chosen, ["coverage", "idf1"]);
        assert_eq!(s.constant, ["counts.frames"]);
        let note = left_out_note(&s, false);
        assert!(note.contains("every metric is constant"), "{note}");
        assert!(note.contains("1 metric constant across seeds"), "{note}");
    }

    #[test]
    fn a_target_pattern_matches_one_name_segment_only() {
        assert_eq!(headline_rank("targets.UAV-A.availability"), Some(14));
        assert_eq!(headline_rank("targets.availability"), None);
        assert_eq!(headline_rank("targets.a.b.availability"), None);
        assert_eq!(
            headline_rank("targets.UAV-A.availability_no_elevation"),
            None
        );
    }
}

//! Campaign figures: with an arm B, the paired differences (B - A per seed,
//! their mean and confidence interval) of every compared metric; without
//! one, each metric's per-seed values around their mean.

use crate::style::{init_fonts, padded, pe};
use anyhow::{bail, Context, Result};
use isac_eval::CampaignSummary;
use plotters::prelude::*;
use std::path::Path;

/// Width of the campaign PNG, px (height grows with the metric count).
pub const CAMPAIGN_WIDTH: u32 = 1200;
/// Height of one row of panels, px.
pub const CAMPAIGN_ROW_HEIGHT: u32 = 150;
/// Panels per row.
const COLS: usize = 3;
/// Most metrics drawn (the first in name order).
const MAX_METRICS: usize = 24;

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

/// Write the campaign figure; returns the panel count.
pub fn campaign_figure(c: &CampaignSummary, path: &Path) -> Result<usize> {
    let paired = c.metrics_b.is_some() && c.comparison.is_some();
    let mut panels: Vec<Panel> = Vec::new();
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
                panels.push(Panel {
                    name: format!(
                        "{name}{}",
                        k.p_value
                            .map(|p| format!(" (p = {p:.3})"))
                            .unwrap_or_default()
                    ),
                    points,
                    centre: k.diff_mean,
                    interval: k.ci_low.zip(k.ci_high),
                });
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
                panels.push(Panel {
                    name: name.clone(),
                    points,
                    centre: m.mean,
                    interval: m.sd.map(|sd| (m.mean - sd, m.mean + sd)),
                });
            }
        }
    }
    if panels.is_empty() {
        bail!("the campaign summary has no per-seed metric values");
    }
    panels.truncate(MAX_METRICS);
    init_fonts();
    let rows = panels.len().div_ceil(COLS);
    let size = (CAMPAIGN_WIDTH, 50 + rows as u32 * CAMPAIGN_ROW_HEIGHT);
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(pe)?;
    let title = if paired {
        format!(
            "paired differences, arm B - arm A, per seed ({} seeds; bar: {:.0} % CI)",
            c.seeds.len(),
            100.0 * c.stats.confidence
        )
    } else {
        format!("per-seed values ({} seeds; bar: mean +- sd)", c.seeds.len())
    };
    let root = root.titled(&title, ("sans-serif", 18)).map_err(pe)?;
    let areas = root.split_evenly((rows, COLS));
    for (area, p) in areas.iter().zip(&panels) {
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
    root.present().map_err(pe)?;
    Ok(panels.len())
}

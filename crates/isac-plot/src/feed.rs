//! The SAPIENT feed (the paper's Fig. sapient_feed): every DetectionReport
//! the fusion node received, placed around the gNB from its range-bearing,
//! coloured by object id with the detector-cell confidence as intensity;
//! and the message timeline.

use crate::rundir::RunDir;
use crate::style::{fade, hash_id, id_colour, init_fonts, padded, pe, render};
use anyhow::{bail, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Size of the feed PNG, px.
pub const FEED_SIZE: (u32, u32) = (1200, 520);

/// Write the feed figure; an error if the run has no SAPIENT capture.
pub fn sapient_feed(run: &RunDir, path: &Path) -> Result<()> {
    if run.feed.is_empty() {
        bail!(
            "{}: no sapient.capture (run with the SAPIENT export on)",
            run.dir.display()
        );
    }
    init_fonts();
    render!(path, FEED_SIZE, root => draw_feed(&root, run));
    Ok(())
}

fn draw_feed<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, run: &RunDir) -> Result<()> {
    let g = run.scene.geometry;
    root.fill(&WHITE).map_err(pe)?;
    let (left, right) = root.split_horizontally(560);
    let dets: Vec<_> = run
        .feed
        .iter()
        .filter_map(|m| m.detection.as_ref())
        .collect();
    let pts: Vec<(f64, f64, &str, f64)> = dets
        .iter()
        .filter(|d| d.range_m.is_finite() && d.azimuth_deg.is_finite())
        .map(|d| {
            let (e, n) = d.east_north_m();
            (
                g.gnb_m.x + e,
                g.gnb_m.y + n,
                d.object_id.as_str(),
                d.confidence,
            )
        })
        .collect();
    let (x0, x1) = padded(pts.iter().map(|p| p.0).chain([g.gnb_m.x]), 0.1);
    let (y0, y1) = padded(pts.iter().map(|p| p.1).chain([g.gnb_m.y]), 0.1);
    let mut plan = ChartBuilder::on(&left)
        .caption(
            "SAPIENT reports (range-bearing from the gNB)",
            ("sans-serif", 17),
        )
        .margin(8)
        .x_label_area_size(40)
        .y_label_area_size(46)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(pe)?;
    plan.configure_mesh()
        .x_desc("x (east), m")
        .y_desc("y (north), m")
        .label_style(("sans-serif", 13))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(pe)?;
    plan.draw_series(pts.iter().map(|(x, y, id, conf)| {
        let c = fade(id_colour(hash_id(id)), 0.15 + 0.85 * conf);
        Circle::new((*x, *y), 3, c.filled())
    }))
    .map_err(pe)?;
    plan.draw_series(std::iter::once(TriangleMarker::new(
        (g.gnb_m.x, g.gnb_m.y),
        8,
        BLACK.filled(),
    )))
    .map_err(pe)?;

    // Timeline: one row per message kind, then one per object id.
    let t0 = run
        .feed
        .iter()
        .map(|m| m.unix_s)
        .filter(|t| t.is_finite())
        .fold(f64::INFINITY, f64::min);
    let mut rows: Vec<String> = Vec::new();
    for m in &run.feed {
        let label = match &m.detection {
            Some(d) => format!("obj {}", short(&d.object_id)),
            None => m.kind.clone(),
        };
        if !rows.contains(&label) {
            rows.push(label);
        }
    }
    let n_rows = rows.len();
    let (ta, tb) = padded(run.feed.iter().map(|m| m.unix_s - t0), 0.03);
    let labels = rows.clone();
    let mut tl = ChartBuilder::on(&right)
        .caption("message timeline", ("sans-serif", 17))
        .margin(8)
        .x_label_area_size(40)
        .y_label_area_size(150)
        .build_cartesian_2d(ta..tb, -0.5..(n_rows as f64 - 0.5))
        .map_err(pe)?;
    tl.configure_mesh()
        .x_desc("time since the first message, s")
        .y_labels(n_rows)
        .y_label_formatter(&|v: &f64| {
            let i = v.round();
            if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < labels.len() {
                labels[i as usize].clone()
            } else {
                String::new()
            }
        })
        .label_style(("sans-serif", 12))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(pe)?;
    tl.draw_series(run.feed.iter().filter(|m| m.unix_s.is_finite()).map(|m| {
        let (row, c) = match &m.detection {
            Some(d) => (
                rows.iter()
                    .position(|r| *r == format!("obj {}", short(&d.object_id)))
                    .unwrap_or(0),
                fade(id_colour(hash_id(&d.object_id)), 0.15 + 0.85 * d.confidence),
            ),
            None => (
                rows.iter().position(|r| *r == m.kind).unwrap_or(0),
                RGBColor(40, 40, 40),
            ),
        };
        let x = m.unix_s - t0;
        Rectangle::new(
            [(x, row as f64 - 0.35), (x, row as f64 + 0.35)],
            c.stroke_width(2),
        )
    }))
    .map_err(pe)?;
    Ok(())
}

/// The last 6 characters of an object id (ULIDs share their time prefix).
fn short(id: &str) -> &str {
    let n = id.len();
    &id[n.saturating_sub(6)..]
}

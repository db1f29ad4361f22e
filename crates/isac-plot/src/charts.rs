//! The range-Doppler map of one CPI, the Pd(S/N) curve and the per-CPI
//! metrics over time.

use crate::style::{heat, init_fonts, padded, pe, render, round_tick};
use anyhow::{bail, Result};
use isac_eval::PerCpiRow;
use isac_phy::RdMap;
use isac_types::PdCurve;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Size of the range-Doppler PNG, px.
pub const RD_SIZE: (u32, u32) = (900, 560);
/// Size of the Pd(S/N) PNG, px.
pub const PD_SIZE: (u32, u32) = (720, 460);
/// Size of the per-CPI metrics PNG, px.
pub const METRICS_SIZE: (u32, u32) = (1000, 760);

/// Dynamic range shown in the map, dB below its peak.
const RD_SPAN_DB: f32 = 40.0;

/// Write the range-Doppler heatmap with its CFAR detections circled.
pub fn rd_map(map: &RdMap, title: &str, path: &Path) -> Result<()> {
    if map.rows == 0 || map.cols == 0 {
        bail!("range-Doppler map of CPI {} is empty", map.cpi);
    }
    init_fonts();
    render!(path, RD_SIZE, root => draw_rd(&root, map, title));
    Ok(())
}

fn draw_rd<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    map: &RdMap,
    title: &str,
) -> Result<()> {
    root.fill(&WHITE).map_err(pe)?;
    let (plot, bar) = root.split_horizontally(RD_SIZE.0 - 90);
    let r0 = map.excess_range_m0 - 0.5 * map.excess_range_step_m;
    let r1 = r0 + map.cols as f64 * map.excess_range_step_m;
    let v0 = map.range_rate_mps0 - 0.5 * map.range_rate_step_mps;
    let v1 = v0 + map.rows as f64 * map.range_rate_step_mps;
    let mut ch = ChartBuilder::on(&plot)
        .caption(title, ("sans-serif", 17))
        .margin(8)
        .x_label_area_size(42)
        .y_label_area_size(52)
        .build_cartesian_2d(r0..r1, v0..v1)
        .map_err(pe)?;
    ch.configure_mesh()
        .disable_mesh()
        .x_desc("excess range, m")
        .y_desc("range rate, m/s")
        .label_style(("sans-serif", 13))
        .x_label_formatter(&|v| round_tick(*v))
        .y_label_formatter(&|v| round_tick(*v))
        .draw()
        .map_err(pe)?;
    let (_, hi) = map.db_range();
    let lo = hi - RD_SPAN_DB;
    let cells = (0..map.rows).flat_map(|i| (0..map.cols).map(move |j| (i, j)));
    ch.draw_series(cells.map(|(i, j)| {
        let x = r0 + j as f64 * map.excess_range_step_m;
        let y = v0 + i as f64 * map.range_rate_step_mps;
        let v = ((map.at(i, j) - lo) / RD_SPAN_DB) as f64;
        Rectangle::new(
            [
                (x, y),
                (x + map.excess_range_step_m, y + map.range_rate_step_mps),
            ],
            heat(v).filled(),
        )
    }))
    .map_err(pe)?;
    ch.draw_series(
        map.detections
            .iter()
            .map(|d| Circle::new((d[0], d[1]), 7, RGBColor(255, 60, 60).stroke_width(2))),
    )
    .map_err(pe)?;
    // Colour bar.
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(40)
        .margin_bottom(44)
        .margin_right(8)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..1.0, (lo as f64)..(hi as f64))
        .map_err(pe)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc("dB")
        .label_style(("sans-serif", 12))
        .y_label_formatter(&|v| round_tick(*v))
        .draw()
        .map_err(pe)?;
    let steps = 64;
    cb.draw_series((0..steps).map(|s| {
        let a = lo as f64 + s as f64 / steps as f64 * RD_SPAN_DB as f64;
        let b = a + RD_SPAN_DB as f64 / steps as f64;
        Rectangle::new([(0.0, a), (1.0, b)], heat(s as f64 / steps as f64).filled())
    }))
    .map_err(pe)?;
    Ok(())
}

/// Write the Pd(S/N) curve.
pub fn pd_curve(curve: &PdCurve, title: &str, path: &Path) -> Result<()> {
    if curve.points.is_empty() {
        bail!("the Pd(S/N) curve has no points");
    }
    init_fonts();
    render!(path, PD_SIZE, root => draw_pd(&root, curve, title));
    Ok(())
}

fn draw_pd<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    curve: &PdCurve,
    title: &str,
) -> Result<()> {
    root.fill(&WHITE).map_err(pe)?;
    let (s0, s1) = padded(curve.points.iter().map(|p| p.snr_db), 0.05);
    let mut ch = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 17))
        .margin(10)
        .x_label_area_size(42)
        .y_label_area_size(46)
        .build_cartesian_2d(s0..s1, 0.0..1.05)
        .map_err(pe)?;
    ch.configure_mesh()
        .x_desc("cell S/N, dB (median over the observable CPIs)")
        .y_desc("Pd")
        .label_style(("sans-serif", 13))
        .x_label_formatter(&|v| round_tick(*v))
        .y_label_formatter(&|v| round_tick(*v))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(pe)?;
    let blue = RGBColor(31, 119, 180);
    ch.draw_series(LineSeries::new(
        curve.points.iter().map(|p| (p.snr_db, p.pd)),
        blue.stroke_width(2),
    ))
    .map_err(pe)?;
    ch.draw_series(
        curve
            .points
            .iter()
            .map(|p| Circle::new((p.snr_db, p.pd), 5, blue.filled())),
    )
    .map_err(pe)?;
    Ok(())
}

/// Write GOSPA and its parts, coverage and the track counts against time.
pub fn metrics(rows: &[PerCpiRow], title: &str, path: &Path) -> Result<()> {
    if rows.is_empty() {
        bail!("no per-CPI metric rows (metrics_per_cpi.csv)");
    }
    init_fonts();
    render!(path, METRICS_SIZE, root => draw_metrics(&root, rows, title));
    Ok(())
}

fn draw_metrics<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    rows: &[PerCpiRow],
    title: &str,
) -> Result<()> {
    root.fill(&WHITE).map_err(pe)?;
    let root = root.titled(title, ("sans-serif", 18)).map_err(pe)?;
    let panels = root.split_evenly((3, 1));
    let (t0, t1) = padded(rows.iter().map(|r| r.t_s), 0.0);
    type Series<'a> = (&'a str, RGBColor, Box<dyn Fn(&PerCpiRow) -> f64 + 'a>);
    let blocks: [(&str, Vec<Series>); 3] = [
        (
            "GOSPA (alpha 2), m",
            vec![
                (
                    "GOSPA",
                    RGBColor(0, 0, 0),
                    Box::new(|r: &PerCpiRow| r.gospa_m),
                ),
                (
                    "localisation",
                    RGBColor(31, 119, 180),
                    Box::new(|r: &PerCpiRow| r.localisation_m),
                ),
                (
                    "missed",
                    RGBColor(214, 39, 40),
                    Box::new(|r: &PerCpiRow| r.missed_m),
                ),
                (
                    "false",
                    RGBColor(255, 127, 14),
                    Box::new(|r: &PerCpiRow| r.false_m),
                ),
            ],
        ),
        (
            "coverage",
            vec![(
                "coverage",
                RGBColor(44, 160, 44),
                Box::new(|r: &PerCpiRow| r.coverage.unwrap_or(f64::NAN)),
            )],
        ),
        (
            "count",
            vec![
                (
                    "truths",
                    RGBColor(90, 90, 90),
                    Box::new(|r: &PerCpiRow| r.truths as f64),
                ),
                (
                    "live tracks",
                    RGBColor(148, 103, 189),
                    Box::new(|r: &PerCpiRow| r.live_tracks as f64),
                ),
                (
                    "confirmed tracks",
                    RGBColor(31, 119, 180),
                    Box::new(|r: &PerCpiRow| r.confirmed_tracks as f64),
                ),
            ],
        ),
    ];
    for (area, (ylabel, series)) in panels.iter().zip(blocks.iter()) {
        let vals = series.iter().flat_map(|(_, _, f)| rows.iter().map(f));
        let (mut y0, mut y1) = padded(vals.chain([0.0]), 0.08);
        if *ylabel == "coverage" {
            (y0, y1) = (0.0, 1.05);
        }
        let mut ch = ChartBuilder::on(area)
            .margin(6)
            .x_label_area_size(40)
            .y_label_area_size(52)
            .build_cartesian_2d(t0..t1.max(t0 + 1e-3), y0.min(0.0)..y1)
            .map_err(pe)?;
        ch.configure_mesh()
            .x_desc("sensor time, s")
            .y_desc(*ylabel)
            .label_style(("sans-serif", 12))
            .x_label_formatter(&|v| round_tick(*v))
            .y_label_formatter(&|v| round_tick(*v))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(pe)?;
        for (name, c, f) in series {
            let c = *c;
            // Break the line where the value is undefined (no truth alive).
            let pts: Vec<(f64, f64)> = rows.iter().map(|r| (r.t_s, f(r))).collect();
            for run in pts.split(|p| !p.1.is_finite()).filter(|s| !s.is_empty()) {
                ch.draw_series(LineSeries::new(run.iter().copied(), c.stroke_width(2)))
                    .map_err(pe)?;
            }
            ch.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(pe)?
                .label(*name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2))
                });
        }
        ch.configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(pe)?;
    }
    Ok(())
}

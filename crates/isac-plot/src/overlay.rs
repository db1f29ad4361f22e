//! The track overlay (the paper's Fig. track_overlay): plan view with gNB,
//! UE, ground truth dashed, tracks coloured by identity and detections, and
//! altitude against y (dashed where the altitude is withheld, not
//! measured); also every frame of the transit GIF. Labels are placed beside
//! the markers ([`crate::labels`]), not on them.

use crate::labels::{around, place, PxBox};
use crate::rundir::RunDir;
use crate::style::{id_colour, init_fonts, padded, pe, render, round_tick, truth_colour};
use crate::text::CrispText;
use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

/// Size of the overlay PNG, px.
pub const OVERLAY_SIZE: (u32, u32) = (1200, 560);
/// Size of each GIF frame, px.
pub const GIF_SIZE: (u32, u32) = (640, 300);
/// Most frames in the GIF (CPIs are subsampled beyond it).
pub const GIF_MAX_FRAMES: u64 = 40;

/// Detection positions (ENU m) of every CPI up to `upto`, each on its own
/// pair's measured ellipsoid (a report carries its pair's geometry).
pub fn detection_points(run: &RunDir, upto: Option<u64>) -> Vec<(u64, [f64; 3])> {
    let bias = run.scene.range_bias_m;
    let mut out = Vec::new();
    for r in &run.reports {
        if upto.is_some_and(|k| r.cpi > k) {
            continue;
        }
        let g = r.geometry;
        for d in &r.detections {
            let m = d.to_measurement(&g, bias);
            if let Some(p) = g.position_from(m.total_range_m, m.azimuth_rad, m.elevation_rad) {
                out.push((r.cpi, [p.x, p.y, p.z]));
            }
        }
    }
    out
}

/// Write the overlay of the whole run to `path`.
pub fn track_overlay(run: &RunDir, path: &Path) -> Result<()> {
    init_fonts();
    render!(path, OVERLAY_SIZE, root => draw(&root, run, None, true));
    Ok(())
}

/// Write the transit GIF (truth against estimate, with the altitude panel).
pub fn transit_gif(run: &RunDir, path: &Path) -> Result<()> {
    init_fonts();
    let n = run.scene.cpi_count.max(1);
    let step = n.div_ceil(GIF_MAX_FRAMES).max(1);
    let root = CrispText(BitMapBackend::gif(path, GIF_SIZE, 160).map_err(pe)?).into_drawing_area();
    let mut k = 0;
    while k < n {
        draw(&root, run, Some(k), false)?;
        root.present().map_err(pe)?;
        k += step;
    }
    if !(n - 1).is_multiple_of(step) {
        draw(&root, run, Some(n - 1), false)?;
        root.present().map_err(pe)?;
    }
    Ok(())
}

/// One point of a track: ENU position, m, and whether its altitude is
/// withheld (elevation not measured: `z` is the tracker's assumption).
type TrackPoint = ([f64; 3], bool);

/// Tracks' points by id, confirmed records only, up to `upto`.
fn track_paths(run: &RunDir, upto: Option<u64>) -> BTreeMap<u64, Vec<TrackPoint>> {
    let dt = run.scene.cpi_duration_s;
    let t_end = upto.map(|k| run.scene.cpi_time_s(k) + 0.5 * dt);
    let mut out: BTreeMap<u64, Vec<TrackPoint>> = BTreeMap::new();
    for r in &run.tracks {
        if r.status != isac_types::TrackStatus::Confirmed || t_end.is_some_and(|t| r.t > t) {
            continue;
        }
        let withheld = r.altitude_source == isac_types::AltitudeSource::Withheld;
        out.entry(r.id)
            .or_default()
            .push(([r.state[0], r.state[1], r.state[2]], withheld));
    }
    out
}

/// `path` cut into runs of equal withheld flag; neighbouring runs share
/// their boundary point so the line stays unbroken.
fn runs_by_source(path: &[TrackPoint]) -> Vec<(bool, Vec<[f64; 3]>)> {
    let mut out: Vec<(bool, Vec<[f64; 3]>)> = Vec::new();
    for &(p, w) in path {
        match out.last_mut() {
            Some((lw, pts)) if *lw == w => pts.push(p),
            Some((_, pts)) => {
                let joint = *pts.last().expect("a run is never empty");
                out.push((w, vec![joint, p]));
            }
            None => out.push((w, vec![p])),
        }
    }
    out
}

/// Truth paths by target (in scenario order), up to `upto` if given.
fn truth_paths(run: &RunDir, upto_t: Option<f64>) -> Vec<(String, Vec<[f64; 3]>)> {
    let mut out: Vec<(String, Vec<[f64; 3]>)> = run
        .scene
        .targets
        .iter()
        .map(|t| (t.clone(), Vec::new()))
        .collect();
    for s in &run.truth {
        if upto_t.is_some_and(|t| s.t > t + 1e-9) {
            continue;
        }
        if let Some((_, v)) = out.iter_mut().find(|(n, _)| *n == s.target) {
            v.push([s.position_m.x, s.position_m.y, s.position_m.z]);
        }
    }
    out
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    run: &RunDir,
    upto: Option<u64>,
    full: bool,
) -> Result<()> {
    root.fill(&WHITE).map_err(pe)?;
    let s = &run.scene;
    let g = s.geometry;
    let (w, _) = root.dim_in_pixel();
    let (left, right) = root.split_horizontally((w as f64 * 0.58) as u32);
    let all_truth = truth_paths(run, None);
    let truth = match upto {
        Some(k) => truth_paths(run, Some(s.cpi_time_s(k))),
        None => all_truth.clone(),
    };
    let tracks = track_paths(run, upto);
    let ues: Vec<(f64, f64)> = run
        .pair_geometries()
        .iter()
        .map(|p| (p.ue_m.x, p.ue_m.y))
        .collect();
    let xs = all_truth
        .iter()
        .flat_map(|(_, v)| v.iter().map(|p| p[0]))
        .chain([g.gnb_m.x])
        .chain(ues.iter().map(|u| u.0));
    let ys: Vec<f64> = all_truth
        .iter()
        .flat_map(|(_, v)| v.iter().map(|p| p[1]))
        .chain([g.gnb_m.y])
        .chain(ues.iter().map(|u| u.1))
        .collect();
    let (x0, x1) = padded(xs, 0.08);
    let (y0, y1) = padded(ys.iter().copied(), 0.08);
    let font = if full { 16 } else { 13 };
    let title = match upto {
        Some(k) => format!("{}: plan view, t = {:.2} s", s.name, s.cpi_time_s(k)),
        None => format!("{}: plan view", s.name),
    };
    let mut plan = ChartBuilder::on(&left)
        .caption(title, ("sans-serif", font + 2))
        .margin(8)
        .x_label_area_size(40)
        .y_label_area_size(58)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(pe)?;
    plan.configure_mesh()
        .x_desc("x (east), m")
        .y_desc("y (north), m")
        .x_label_formatter(&|v| round_tick(*v))
        .y_label_formatter(&|v| round_tick(*v))
        .label_style(("sans-serif", font - 2))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(pe)?;
    // Detections (small grey dots).
    let dets = detection_points(run, upto);
    let recent = upto.map(|k| k.saturating_sub(3));
    plan.draw_series(
        dets.iter()
            .filter(|(k, _)| full || recent.is_some_and(|r| *k >= r))
            .map(|(_, p)| Circle::new((p[0], p[1]), 2, RGBColor(150, 150, 150).filled())),
    )
    .map_err(pe)?
    .label("detections")
    .legend(|(x, y)| Circle::new((x + 8, y), 3, RGBColor(150, 150, 150).filled()));
    // Truth: the whole path dashed, and the current position.
    // Labels beside markers: (anchor px, text), and every marker's box.
    let mut labels: Vec<((i32, i32), String)> = Vec::new();
    let mut markers: Vec<PxBox> = Vec::new();
    for (i, (name, path)) in all_truth.iter().enumerate() {
        let c = truth_colour(i);
        plan.draw_series(DashedLineSeries::new(
            path.iter().map(|p| (p[0], p[1])),
            6,
            4,
            c.stroke_width(1),
        ))
        .map_err(pe)?
        .label(format!("{name} truth (x: now)"))
        .legend(move |(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (5, 0)], c.stroke_width(1))
                + PathElement::new(vec![(11, 0), (16, 0)], c.stroke_width(1))
                + Cross::new((8, 0), 4, c.stroke_width(2))
        });
        if let Some(p) = truth[i].1.last() {
            plan.draw_series(std::iter::once(Cross::new(
                (p[0], p[1]),
                5,
                c.stroke_width(2),
            )))
            .map_err(pe)?;
            let at = plan.backend_coord(&(p[0], p[1]));
            markers.push(around(at, 6));
            if full {
                labels.push((at, name.clone()));
            }
        }
    }
    // Tracks by identity.
    for (id, path) in &tracks {
        let c = id_colour(*id);
        plan.draw_series(LineSeries::new(
            path.iter().map(|(p, _)| (p[0], p[1])),
            c.stroke_width(2),
        ))
        .map_err(pe)?
        .label(format!("track {id}"))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2)));
        if let Some((p, _)) = path.last() {
            plan.draw_series(std::iter::once(Circle::new((p[0], p[1]), 4, c.filled())))
                .map_err(pe)?;
            let at = plan.backend_coord(&(p[0], p[1]));
            markers.push(around(at, 5));
            if full {
                labels.push((at, format!("track {id}")));
            }
        }
    }
    markers.push(around(plan.backend_coord(&(g.gnb_m.x, g.gnb_m.y)), 9));
    for u in &ues {
        markers.push(around(plan.backend_coord(u), 7));
    }
    // gNB and UEs (each UE named by its pair when there are several).
    plan.draw_series(std::iter::once(TriangleMarker::new(
        (g.gnb_m.x, g.gnb_m.y),
        8,
        BLACK.filled(),
    )))
    .map_err(pe)?
    .label("gNB")
    .legend(|(x, y)| TriangleMarker::new((x + 8, y), 5, BLACK.filled()));
    let (hx, hy) = (0.006 * (x1 - x0), 0.01 * (y1 - y0));
    plan.draw_series(ues.iter().map(|&(x, y)| {
        Rectangle::new(
            [(x - hx, y - hy), (x + hx, y + hy)],
            RGBColor(200, 0, 0).filled(),
        )
    }))
    .map_err(pe)?
    .label(if ues.len() > 1 { "UEs" } else { "UE" })
    .legend(|(x, y)| {
        Rectangle::new(
            [(x + 4, y - 4), (x + 12, y + 4)],
            RGBColor(200, 0, 0).filled(),
        )
    });
    if full && ues.len() > 1 {
        for (i, u) in ues.iter().enumerate() {
            labels.push((plan.backend_coord(u), format!("UE {}", i + 1)));
        }
    }
    if full {
        plan.configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", font - 3))
            .position(SeriesLabelPosition::LowerLeft)
            .draw()
            .map_err(pe)?;
        let size = f64::from(font - 3);
        let sizes: Vec<(i32, i32)> = labels
            .iter()
            .map(|(_, t)| {
                let (_, w, h) = crate::text::layout(t, size, plotters::style::FontStyle::Normal);
                (w.ceil() as i32, h.ceil() as i32)
            })
            .collect();
        let anchors: Vec<(i32, i32)> = labels.iter().map(|(a, _)| *a).collect();
        let (xr, yr) = plan.plotting_area().get_pixel_range();
        let bounds = (xr.start, yr.start, xr.end, yr.end);
        let at = place(&anchors, &sizes, &markers, bounds);
        for ((_, t), (x, y)) in labels.iter().zip(at) {
            root.draw(&Text::new(
                t.clone(),
                (x, y),
                ("sans-serif", size).into_font(),
            ))
            .map_err(pe)?;
        }
    }

    // Altitude against y.
    let zs = all_truth
        .iter()
        .flat_map(|(_, v)| v.iter().map(|p| p[2]))
        .chain(tracks.values().flat_map(|v| v.iter().map(|(p, _)| p[2])))
        .chain([0.0]);
    let (z0, z1) = padded(zs, 0.1);
    let mut alt = ChartBuilder::on(&right)
        .caption("altitude against y", ("sans-serif", font + 2))
        .margin(8)
        .x_label_area_size(40)
        .y_label_area_size(58)
        .build_cartesian_2d(y0..y1, z0.min(0.0)..z1)
        .map_err(pe)?;
    alt.configure_mesh()
        .x_desc("y (north), m")
        .y_desc("z (up), m")
        .x_label_formatter(&|v| round_tick(*v))
        .y_label_formatter(&|v| round_tick(*v))
        .label_style(("sans-serif", font - 2))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(pe)?;
    for (i, (_, path)) in all_truth.iter().enumerate() {
        let c = truth_colour(i);
        alt.draw_series(DashedLineSeries::new(
            path.iter().map(|p| (p[1], p[2])),
            6,
            4,
            c.stroke_width(1),
        ))
        .map_err(pe)?;
        if let Some(p) = truth[i].1.last() {
            alt.draw_series(std::iter::once(Cross::new(
                (p[1], p[2]),
                5,
                c.stroke_width(2),
            )))
            .map_err(pe)?;
        }
    }
    let mut any_withheld = false;
    for (id, path) in &tracks {
        let c = id_colour(*id);
        for (withheld, pts) in runs_by_source(path) {
            let line = pts.iter().map(|p| (p[1], p[2]));
            if withheld {
                any_withheld = true;
                alt.draw_series(DashedLineSeries::new(line, 3, 4, c.stroke_width(2)))
                    .map_err(pe)?;
            } else {
                alt.draw_series(LineSeries::new(line, c.stroke_width(2)))
                    .map_err(pe)?;
            }
        }
        if let Some((p, withheld)) = path.last() {
            // Hollow: the altitude is the tracker's assumption, not measured.
            let style = if *withheld {
                c.stroke_width(2)
            } else {
                c.filled()
            };
            alt.draw_series(std::iter::once(Circle::new((p[1], p[2]), 4, style)))
                .map_err(pe)?;
        }
    }
    if full {
        let grey = RGBColor(90, 90, 90);
        alt.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(pe)?
            .label("track altitude, measured")
            .legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (12, 0)], grey.stroke_width(2))
                    + Circle::new((16, 0), 4, grey.filled())
            });
        if any_withheld {
            alt.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(pe)?
                .label("altitude withheld (elevation not measured)")
                .legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (3, 0)], grey.stroke_width(2))
                        + PathElement::new(vec![(7, 0), (10, 0)], grey.stroke_width(2))
                        + Circle::new((16, 0), 4, grey.stroke_width(2))
                });
        }
        alt.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(pe)?
            .label("truth")
            .legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (5, 0)], grey.stroke_width(1))
                    + PathElement::new(vec![(11, 0), (16, 0)], grey.stroke_width(1))
                    + Cross::new((8, 0), 4, grey.stroke_width(2))
            });
        alt.configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", font - 3))
            .position(SeriesLabelPosition::LowerLeft)
            .draw()
            .map_err(pe)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn withheld_runs_are_cut_where_the_source_changes_and_stay_joined() {
        let p = |y: f64, w: bool| ([0.0, y, 10.0], w);
        let runs = runs_by_source(&[p(0.0, false), p(1.0, false), p(2.0, true), p(3.0, false)]);
        let flags: Vec<bool> = runs.iter().map(|r| r.0).collect();
        assert_eq!(flags, [false, true, false]);
        let ys: Vec<Vec<f64>> = runs
            .iter()
            .map(|r| r.1.iter().map(|q| q[1]).collect())
            .collect();
        assert_eq!(ys, [vec![0.0, 1.0], vec![1.0, 2.0], vec![2.0, 3.0]]);
        assert!(runs_by_source(&[]).is_empty());
    }
}

//! Every figure from a small real run directory (and a tiny campaign): a
//! valid PNG or GIF of the stated size that is not blank.

use image::AnimationDecoder;
use isac_pipeline::run::{run, C2Link, RunOptions};
use isac_plot::{plot_dir, Figure, PlotOptions};

/// The default figures with the range-Doppler map rebuilt by the engine (as
/// the CLI gives it).
fn with_map() -> PlotOptions {
    PlotOptions {
        rd_map: Some(|run, k, pair| {
            Ok(isac_pipeline::engine::Sensing::map_of_pair_cpi(
                &isac_scenario::Scenario::of_manifest(&run.manifest)?,
                run.seed,
                k,
                pair,
            )?)
        }),
        ..PlotOptions::default()
    }
}
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn scenario(name: &str) -> String {
    format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// One 10-CPI paper-3uav run with the SAPIENT export, shared by the tests.
fn run_dir() -> &'static Path {
    static DIR: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    &DIR.get_or_init(|| {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("run");
        let mut o = RunOptions::new(scenario("paper-3uav.toml"), 1);
        o.overrides = isac_scenario::Overrides::parse(&["scene.duration_s=6.4"]).unwrap();
        o.out_dir = Some(dir.clone());
        o.c2 = C2Link::Embedded;
        run(&o).unwrap();
        (tmp, dir)
    })
    .1
}

/// Share of pixels that are not white, and the number of distinct colours.
fn ink(img: &image::RgbaImage) -> (f64, usize) {
    let mut colours = HashSet::new();
    let mut inked = 0usize;
    for p in img.pixels() {
        colours.insert(p.0);
        if p.0[0] < 245 || p.0[1] < 245 || p.0[2] < 245 {
            inked += 1;
        }
    }
    (
        inked as f64 / (img.width() * img.height()) as f64,
        colours.len(),
    )
}

fn check_png(f: &Figure, min_ink: f64) {
    let bytes = std::fs::read(&f.path).unwrap();
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "{}: PNG signature",
        f.name
    );
    let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
        .unwrap_or_else(|e| panic!("{}: {e}", f.name))
        .to_rgba8();
    assert_eq!((img.width(), img.height()), f.size, "{}", f.name);
    let (share, colours) = ink(&img);
    assert!(
        share > min_ink,
        "{}: only {:.3} of the pixels are drawn",
        f.name,
        share
    );
    assert!(colours > 8, "{}: {colours} colours", f.name);
    // Text was rendered: the embedded font gives anti-aliased grey levels.
    let greys = img
        .pixels()
        .filter(|p| p.0[0] == p.0[1] && p.0[1] == p.0[2] && p.0[0] > 40 && p.0[0] < 215)
        .count();
    assert!(greys > 200, "{}: {greys} grey pixels: no text?", f.name);
}

#[test]
fn every_run_figure_is_a_drawn_image_of_its_size() {
    let out = tempfile::tempdir().unwrap();
    let figs = plot_dir(run_dir(), out.path(), &with_map()).unwrap();
    let names: Vec<&str> = figs.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "track_overlay",
            "sapient_feed",
            "rd_map",
            "pd_curve",
            "metrics",
            "transit"
        ]
    );
    for f in figs.iter().filter(|f| f.name != "transit") {
        // The heatmap fills its axes; the others are line art.
        let min_ink = if f.name == "rd_map" { 0.5 } else { 0.03 };
        check_png(f, min_ink);
    }
    let gif = figs.iter().find(|f| f.name == "transit").unwrap();
    let bytes = std::fs::read(&gif.path).unwrap();
    assert_eq!(&bytes[..6], b"GIF89a");
    let frames = image::codecs::gif::GifDecoder::new(std::io::Cursor::new(bytes))
        .unwrap()
        .into_frames()
        .collect_frames()
        .unwrap();
    // 10 CPIs, fewer than the frame cap: one frame each.
    assert_eq!(frames.len(), 10);
    let first = frames[0].buffer();
    let last = frames[frames.len() - 1].buffer();
    assert_eq!((first.width(), first.height()), gif.size);
    assert!(ink(last).0 > 0.03, "the last GIF frame is blank");
    let changed = first
        .pixels()
        .zip(last.pixels())
        .filter(|(a, b)| a != b)
        .count();
    assert!(
        changed > 500,
        "the transit does not move: {changed} pixels differ"
    );
}

#[test]
fn the_rd_map_of_a_chosen_cpi_and_a_missing_capture_are_handled() {
    let out = tempfile::tempdir().unwrap();
    let opts = PlotOptions {
        rd_cpi: Some(3),
        no_gif: true,
        ..with_map()
    };
    let figs = plot_dir(run_dir(), out.path(), &opts).unwrap();
    assert!(figs.iter().all(|f| f.name != "transit"));
    let rd = figs.iter().find(|f| f.name == "rd_map").unwrap();
    check_png(rd, 0.5);
    // A CPI past the run is refused by name.
    let e = plot_dir(
        run_dir(),
        out.path(),
        &PlotOptions {
            rd_cpi: Some(10_000),
            no_gif: true,
            ..with_map()
        },
    )
    .unwrap_err();
    assert!(format!("{e:#}").contains("cpi 10000"), "{e:#}");
    // A directory that is not a run names what is missing.
    let e = plot_dir(out.path(), out.path(), &opts).unwrap_err();
    assert!(format!("{e:#}").contains("manifest.json"), "{e:#}");
}

#[test]
fn a_campaign_gets_its_paired_difference_figure() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("camp");
    isac_experiment::campaign::campaign(&isac_experiment::campaign::CampaignOptions {
        scenario_file: scenario("paper-3uav.toml"),
        scenario_text: None,
        seeds: 3,
        seed_start: 1,
        out_dir: Some(dir.clone()),
        overrides: isac_scenario::Overrides::parse(&["scene.duration_s=6.4"]).unwrap(),
        vs: isac_scenario::Overrides::parse(&["tracker.coast_bridging=false"]).unwrap(),
        shard: None,
        jobs: Some(1),
        progress: false,
    })
    .unwrap();
    let out = tmp.path().join("fig");
    let figs = plot_dir(&dir, &out, &with_map()).unwrap();
    assert_eq!(figs.len(), 1);
    assert_eq!(figs[0].name, "campaign");
    check_png(&figs[0], 0.02);
}

#[test]
fn svg_figures_are_vector_files_with_real_text() {
    let out = tempfile::tempdir().unwrap();
    let opts = PlotOptions {
        format: isac_plot::Format::Svg,
        no_gif: true,
        ..with_map()
    };
    let figs = plot_dir(run_dir(), out.path(), &opts).unwrap();
    assert!(figs.len() >= 4, "{figs:?}");
    for f in &figs {
        assert_eq!(f.path.extension().unwrap(), "svg", "{}", f.name);
        let text = std::fs::read_to_string(&f.path).unwrap();
        assert!(text.starts_with("<svg"), "{}: not SVG", f.name);
        let dims = format!("width=\"{}\" height=\"{}\"", f.size.0, f.size.1);
        assert!(text.contains(&dims), "{}: not {dims}", f.name);
        // Text stays text (the viewer's font draws it), not pixels.
        assert!(text.contains("<text"), "{}: no text element", f.name);
    }
    assert!(!out.path().join("track_overlay.png").exists());
}

/// A run of several UEs: every pair's detections sit on that pair's own
/// ellipsoid (not pair 1's), every UE is in the plan view's frame, and the
/// range-Doppler map is drawn for a chosen pair, a pair past the scene's
/// refused by name.
#[test]
fn a_several_ue_run_places_each_pairs_detections_and_maps_any_pair() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let mut o = RunOptions::new(scenario("paper-3uav-multistatic.toml"), 1);
    o.overrides = isac_scenario::Overrides::parse(&["scene.duration_s=6.4"]).unwrap();
    o.out_dir = Some(dir.clone());
    run(&o).unwrap();
    let rd = isac_plot::RunDir::load(&dir).unwrap();
    assert_eq!(rd.pair_count(), 3);
    let geoms = rd.pair_geometries();
    assert_eq!(geoms.len(), 3);
    assert!((geoms[1].ue_m.x, geoms[1].ue_m.y) != (geoms[0].ue_m.x, geoms[0].ue_m.y));
    // Each point, in report order, is on its own pair's ellipsoid.
    let pts = isac_plot::overlay::detection_points(&rd, None);
    let mut i = 0;
    let mut off_pair_1 = 0;
    for r in &rd.reports {
        let g = r.geometry;
        for d in &r.detections {
            let m = d.to_measurement(&g, rd.scene.range_bias_m);
            if g.position_from(m.total_range_m, m.azimuth_rad, m.elevation_rad)
                .is_none()
            {
                continue;
            }
            let p = isac_types::Vec3::new(pts[i].1[0], pts[i].1[1], pts[i].1[2]);
            let own = (p - g.gnb_m).norm() + (p - g.ue_m).norm();
            assert!(
                (own - m.total_range_m).abs() < 1e-6,
                "point {i}: {own} vs {}",
                m.total_range_m
            );
            let g1 = geoms[0];
            if ((p - g1.gnb_m).norm() + (p - g1.ue_m).norm() - m.total_range_m).abs() > 1.0 {
                off_pair_1 += 1;
            }
            i += 1;
        }
    }
    assert_eq!(i, pts.len());
    assert!(
        off_pair_1 > 10,
        "pairs 2 and 3 place {off_pair_1} points off pair 1's ellipsoids"
    );
    let out = tmp.path().join("fig");
    let opts = PlotOptions {
        rd_pair: Some(3),
        no_gif: true,
        ..with_map()
    };
    let figs = plot_dir(&dir, &out, &opts).unwrap();
    for f in &figs {
        check_png(f, if f.name == "rd_map" { 0.5 } else { 0.03 });
    }
    assert!(figs.iter().any(|f| f.name == "rd_map"));
    let e = plot_dir(
        &dir,
        &out,
        &PlotOptions {
            rd_pair: Some(4),
            ..opts
        },
    )
    .unwrap_err();
    assert!(format!("{e:#}").contains("pair 4"), "{e:#}");
}

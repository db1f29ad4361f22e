//! `isac view` of a run of several UEs: the scene names every UE, and each
//! CPI's frame places every pair's detections, each on its own pair's
//! ellipsoid.

use isac_dashboard::view::RunView;
use isac_pipeline::run::{run, RunOptions};

#[test]
fn a_several_ue_run_shows_every_ue_and_every_pairs_detections() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let file = format!(
        "{}/../../scenarios/paper-3uav-multistatic.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut o = RunOptions::new(file, 1);
    o.overrides = isac_scenario::Overrides::parse(&["scene.duration_s=6.4"]).unwrap();
    o.out_dir = Some(dir.clone());
    run(&o).unwrap();
    let view = RunView::load(&dir).unwrap();
    let scene: serde_json::Value = serde_json::from_str(view.scene_json()).unwrap();
    let ues = scene["ues_m"].as_array().unwrap();
    assert_eq!(ues.len(), 3, "{scene}");
    assert_eq!(ues[0], scene["ue_m"]);
    let geoms = view.run().pair_geometries();
    for (u, g) in ues.iter().zip(&geoms) {
        assert_eq!(u[0].as_f64().unwrap(), g.ue_m.x);
        assert_eq!(u[1].as_f64().unwrap(), g.ue_m.y);
    }
    let mut from_other_pairs = 0;
    for k in 0..view.cpi_count() {
        let f = view.frame(k).unwrap();
        let reports: Vec<_> = view.run().reports.iter().filter(|r| r.cpi == k).collect();
        assert_eq!(reports.len(), 3, "cpi {k}: one report per pair");
        // Every point lies on the ellipsoid of the report it came from, in
        // report order.
        let mut points = f.detections_m.iter();
        for r in &reports {
            let g = r.geometry;
            for d in &r.detections {
                let m = d.to_measurement(&g, view.run().scene.range_bias_m);
                if g.position_from(m.total_range_m, m.azimuth_rad, m.elevation_rad)
                    .is_none()
                {
                    continue;
                }
                let p = points.next().expect("a point per placeable detection");
                let p = isac_types::Vec3::new(p[0], p[1], p[2]);
                let own = (p - g.gnb_m).norm() + (p - g.ue_m).norm();
                assert!((own - m.total_range_m).abs() < 1e-6, "cpi {k}");
                from_other_pairs += usize::from(r.pair != Some(1));
            }
        }
        assert!(
            points.next().is_none(),
            "cpi {k}: no point without a detection"
        );
    }
    assert!(
        from_other_pairs > 10,
        "{from_other_pairs} points of pairs 2 and 3"
    );
}

//! The runtime seams: what each stage is built from, the configured channel
//! path, the in-force settings in the manifest, and the in-process runner
//! over plain sinks. Each test names the defect it guards against.

use isac_pipeline::engine::{
    Chain, ChainError, CpiSink, Quiet, Sensing, Source, Threading, Tracking,
};
use isac_pipeline::run::{run, RunOptions};
use isac_runtime::Collect;
use isac_scenario::Scenario;
use isac_types::{DetectionReport, TrackSet};
use std::path::Path;

/// Every report that reaches the chain's sink, and whether it was finished.
#[derive(Default)]
struct Reports {
    items: Vec<DetectionReport>,
    finished: bool,
}

impl CpiSink for Reports {
    fn cpi(&mut self, r: &DetectionReport, _: Option<&TrackSet>) -> Result<(), ChainError> {
        self.items.push(r.clone());
        Ok(())
    }
    fn finish(&mut self) -> Result<(), ChainError> {
        self.finished = true;
        Ok(())
    }
}

fn scenario_path(name: &str) -> String {
    format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn load(name: &str, over: &[&str]) -> Scenario {
    let o = isac_scenario::Overrides::parse(over).expect("overrides parse");
    Scenario::load(&scenario_path(name), &o).unwrap()
}

fn run_to(dir: &Path, over: &[&str]) -> isac_pipeline::run::RunOutput {
    run(&RunOptions {
        // The OFDM cross-check exists on the exact channel only.
        scenario_file: scenario_path("paper-3uav-ideal.toml"),
        scenario_text: None,
        overrides: isac_scenario::Overrides::parse(over).unwrap(),
        seed: 1,
        out_dir: Some(dir.to_path_buf()),
        progress: false,
        e2: Default::default(),
        c2: Default::default(),
        pd_curve: None,
        force: false,
        budget: Default::default(),
        threads: 1,
    })
    .unwrap()
}

#[test]
fn the_phy_is_built_from_neither_the_emulators_settings_nor_the_truth() {
    // It used to switch its sync on when the channel had impairments, and
    // derive its default range gate from the targets' waypoints.
    let base = load("paper-3uav.toml", &[]).phy_settings();
    let impaired = load(
        "paper-3uav.toml",
        &[
            "channel.impairments.cfo_sigma_hz=5.0",
            "channel.impairments.timing_sigma_s=2e-9",
        ],
    )
    .phy_settings();
    assert_eq!(base, impaired);
    assert!(!impaired.detector.occasion_sync);
    let lower = load(
        "paper-3uav.toml",
        &[
            "targets.0.waypoints_m=[[27.0, -40.0, 20.0], [27.0, 42.0, 20.0]]",
            "targets.1.waypoints_m=[[-37.0, -51.0, 20.0], [-37.0, 51.0, 20.0]]",
        ],
    )
    .phy_settings();
    assert_eq!(base.range_gate_m, lower.range_gate_m);
}

#[test]
fn the_configured_ofdm_path_is_the_one_that_runs_and_every_stage_is_in_the_manifest() {
    // `channel.ofdm_time_domain = true` was accepted and echoed, but the run
    // called the frequency-domain synthesis anyway.
    let dir = tempfile::tempdir().unwrap();
    let fd = dir.path().join("fd");
    let td = dir.path().join("td");
    run_to(&fd, &["scene.duration_s=1.92"]);
    run_to(
        &td,
        &["scene.duration_s=1.92", "channel.ofdm_time_domain=true"],
    );
    let manifest = |d: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(d.join("manifest.json")).unwrap()).unwrap()
    };
    let (mf, mt) = (manifest(&fd), manifest(&td));
    assert_eq!(mf["stages"]["channel"]["ofdm_time_domain"], false);
    assert_eq!(mt["stages"]["channel"]["ofdm_time_domain"], true);
    for stage in ["channel", "phy", "tracker"] {
        assert!(mt["stages"][stage].is_object(), "{stage} missing");
    }
    assert_eq!(mt["stages"]["phy"]["detector"]["pfa"], 1e-4);
    assert_eq!(mt["stages"]["tracker"]["gate"], 20.0);
    // Two synthesis paths: the same scene, not the same bytes.
    let det = |d: &Path| isac_record::read_reports(&d.join("detections.jsonl")).unwrap();
    let (a, b) = (det(&fd), det(&td));
    assert_eq!(a.len(), b.len());
    assert_ne!(
        a, b,
        "the OFDM run produced the frequency-domain detections"
    );
    for (x, y) in a.iter().zip(&b) {
        let (Some(p), Some(q)) = (x.detections.first(), y.detections.first()) else {
            continue;
        };
        assert!(
            (p.excess_range_m - q.excess_range_m).abs() < 0.5,
            "{p:?} vs {q:?}"
        );
    }
}

#[test]
fn the_runner_feeds_plain_sinks_and_matches_the_recorded_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = run_to(dir.path(), &["scene.duration_s=3.2"]);
    let s = load("paper-3uav-ideal.toml", &["scene.duration_s=3.2"]);
    let mut reports = Reports::default();
    let mut tracks: Collect<TrackSet> = Collect::default();
    let mut chain = Chain::new(Source::Sensing(Box::new(Sensing::new(&s, 1).unwrap())));
    chain.scenario = Some(&s);
    chain.tracking = Some(Box::new(Tracking::new(&s).unwrap()));
    chain.track_sinks.push(Box::new(&mut tracks));
    let stats = chain.run(&mut reports, &mut Quiet).unwrap();
    assert!(reports.finished && tracks.finished);
    assert_eq!(stats.cpis, out.cpis);
    assert_eq!(reports.items.len() as u64, s.cpi_count);
    // Sequence numbers count reports of this node, one per CPI.
    for (k, r) in reports.items.iter().enumerate() {
        assert_eq!((r.sequence, r.cpi), (k as u64, k as u64));
        assert_eq!(r.node_id, "gnb-1");
        assert_eq!(
            r.operating.notch_halfwidth_mps,
            s.detector.notch_halfwidth_mps
        );
    }
    let recorded = isac_record::read_reports(&out.dir.join("detections.jsonl")).unwrap();
    let strip = |v: &[DetectionReport]| -> Vec<DetectionReport> {
        v.iter()
            .map(|r| DetectionReport {
                wall_s: None,
                ..r.clone()
            })
            .collect()
    };
    assert_eq!(strip(&recorded), strip(&reports.items));
    let from_sets: Vec<_> = tracks.items.into_iter().flat_map(|t| t.records).collect();
    let recorded_tracks = isac_record::read_tracks_jsonl(&out.dir.join("tracks.jsonl")).unwrap();
    assert_eq!(from_sets, recorded_tracks);
}

#[test]
fn e2_over_tcp_and_the_sapient_export_leave_the_chain_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    let base = run_to(&dir.path().join("in-process"), &["scene.duration_s=6.4"]);
    let linked = run(&RunOptions {
        scenario_file: scenario_path("paper-3uav-ideal.toml"),
        scenario_text: None,
        overrides: isac_scenario::Overrides::parse(&["scene.duration_s=6.4"]).unwrap(),
        seed: 1,
        out_dir: Some(dir.path().join("linked")),
        progress: false,
        e2: isac_pipeline::run::E2Link::Tcp,
        c2: isac_pipeline::run::C2Link::Embedded,
        pd_curve: None,
        force: false,
        budget: Default::default(),
        threads: 1,
    })
    .unwrap();
    // Same detections (the wall stamp aside), same tracks, same scores.
    let det = |d: &Path| -> Vec<DetectionReport> {
        isac_record::read_reports(&d.join("detections.jsonl"))
            .unwrap()
            .into_iter()
            .map(|r| DetectionReport { wall_s: None, ..r })
            .collect()
    };
    assert_eq!(det(&base.dir), det(&linked.dir));
    assert_eq!(
        std::fs::read(base.dir.join("tracks.csv")).unwrap(),
        std::fs::read(linked.dir.join("tracks.csv")).unwrap()
    );
    assert_eq!(linked.summary, base.summary);
    assert_eq!(linked.blocks.tracker, base.blocks.tracker);
    assert!(base.blocks.e2.is_none() && base.blocks.sapient.is_none());
    // Every CPI went over E2 and is accounted for.
    let e2 = linked.blocks.e2.as_ref().expect("e2 block");
    assert_eq!(e2.lost_cpis, 0);
    assert!(e2.indications >= linked.cpis, "{e2:?}");
    assert!(linked.dir.join("e2.pcap").metadata().unwrap().len() > 0);
    // The SAPIENT feed registered once and validated clean, and the capture
    // re-validates frame by frame.
    let sp = linked.blocks.sapient_finished().expect("sapient block");
    assert_eq!(sp.registrations, 1, "{sp:?}");
    assert_eq!(sp.errors, 0, "{sp:?}");
    assert_eq!(sp.dropped, 0, "{sp:?}");
    let fusion = sp
        .fusion_node
        .as_ref()
        .expect("the embedded node's summary");
    assert_eq!(fusion.validation_error_count, 0, "{sp:?}");
    // summary.json reads back into the typed report and writes the same bytes.
    let text =
        std::fs::read_to_string(linked.dir.join(isac_record::RunFile::Summary.name())).unwrap();
    let report: isac_pipeline::report::RunReport = serde_json::from_str(&text).unwrap();
    assert_eq!(report.summary, linked.summary);
    assert_eq!(report.blocks, linked.blocks);
    assert_eq!(serde_json::to_string_pretty(&report).unwrap() + "\n", text);
    let check = isac_sapient::check_capture(
        &linked.dir.join("sapient.capture"),
        isac_sapient::frame::DEFAULT_MAX_FRAME,
    )
    .unwrap();
    assert_eq!(check.validation_error_count, 0);
    assert!(check.frames > 2);
    // The in-process default of the library writes neither capture.
    assert!(!base.dir.join("sapient.capture").exists());
    assert!(!base.dir.join("e2.pcap").exists());
    assert!(base.dir.join("metrics_per_cpi.csv").exists());
}

#[test]
fn one_engine_gives_the_same_cpis_on_one_thread_and_on_a_thread_per_side() {
    // The batch run and the staged run were two loops that drifted; now
    // both are one engine with a threading choice, which must not change
    // what reaches the sink.
    let s = load("paper-3uav-ideal.toml", &["scene.duration_s=3.2"]);
    let run_with = |threading: Threading| {
        let mut reports = Reports::default();
        let mut tracks: Collect<TrackSet> = Collect::default();
        let mut chain = Chain::new(Source::Sensing(Box::new(Sensing::new(&s, 3).unwrap())));
        chain.scenario = Some(&s);
        chain.tracking = Some(Box::new(Tracking::new(&s).unwrap()));
        chain.track_sinks.push(Box::new(&mut tracks));
        chain.threading = threading;
        let stats = chain.run(&mut reports, &mut Quiet).unwrap();
        assert_eq!(stats.cpis, s.cpi_count);
        assert_eq!(stats.lost_on_link, 0);
        let strip: Vec<DetectionReport> = reports
            .items
            .into_iter()
            .map(|r| DetectionReport { wall_s: None, ..r })
            .collect();
        (strip, tracks.items)
    };
    let (r1, t1) = run_with(Threading::OneThread);
    let (r2, t2) = run_with(Threading::StagePerThread { queue_cpis: 2 });
    assert_eq!(r1, r2);
    assert_eq!(t1, t2);
    assert!(t1.iter().any(|t| !t.records.is_empty()));
    // A chain whose parts do not fit is refused, not run.
    let mut chain = Chain::new(Source::Recorded(r1));
    chain.threading = Threading::StagePerThread { queue_cpis: 2 };
    let e = chain.run(&mut Reports::default(), &mut Quiet).unwrap_err();
    assert!(e.to_string().contains("tracking stage"), "{e}");
}

//! Replay and campaign, end to end through the library (issue 6 items 3-4):
//! replay identity, the wall-clock dilation ceiling, shard merge ==
//! unsharded, resumability, and a paired `--vs tracker.*` comparison. Short
//! scenes (12.8 s = 20 CPIs of the paper scene) keep them fast.

use isac_eval::{EvalSettings, Timeline};
use isac_experiment::campaign::{
    arm_b_kind, campaign, merge, write_report, ArmB, CampaignOptions, Shard,
};
use isac_experiment::replay::{replay, ReplayOptions};
use isac_pipeline::run::{run, RunOptions};
use isac_scenario::Overrides;
use std::fs;
use std::path::{Path, PathBuf};

fn scenario() -> String {
    format!(
        "{}/../../scenarios/paper-3uav-ideal.toml",
        env!("CARGO_MANIFEST_DIR")
    )
}

fn short(extra: &[&str]) -> Overrides {
    let mut v = vec!["scene.duration_s=12.8"];
    v.extend(extra);
    Overrides::parse(&v).unwrap()
}

fn run_to(dir: &Path, seed: u64, overrides: Overrides) -> isac_pipeline::run::RunOutput {
    run(&RunOptions {
        scenario_file: scenario(),
        scenario_text: None,
        overrides,
        seed,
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

fn replay_to(
    run_dir: &Path,
    out: &Path,
    set: &[&str],
    settings: EvalSettings,
) -> isac_experiment::replay::ReplayOutput {
    replay(&ReplayOptions {
        run_dir: run_dir.to_path_buf(),
        overrides: Overrides::parse(set).unwrap(),
        settings,
        out_dir: Some(out.to_path_buf()),
        force: false,
    })
    .unwrap()
}

fn campaign_opts(out: &Path, seeds: u64, vs: &[&str], shard: Option<Shard>) -> CampaignOptions {
    CampaignOptions {
        scenario_file: scenario(),
        scenario_text: None,
        seeds,
        seed_start: 1,
        out_dir: Some(out.to_path_buf()),
        overrides: short(&[]),
        vs: Overrides::parse(vs).unwrap(),
        shard,
        jobs: Some(2),
        progress: false,
    }
}

#[test]
fn sensor_replay_with_nothing_changed_reproduces_the_summary_exactly() {
    let tmp = tempfile::tempdir().unwrap();
    let rd = tmp.path().join("run");
    let r = run_to(&rd, 3, short(&[]));
    let o = replay_to(
        &rd,
        &tmp.path().join("replay"),
        &[],
        EvalSettings::default(),
    );
    assert_eq!(o.result.summary, r.summary);
    assert_eq!(o.result.tracker, r.blocks.tracker);
    // Identical but for the two wall-clock keys (the run's own speed).
    let results = |p: &std::path::Path| {
        let mut v: serde_json::Value =
            serde_json::from_slice(&fs::read(p.join("summary.json")).unwrap()).unwrap();
        let o = v.as_object_mut().unwrap();
        o.remove("realtime_factor");
        o.remove("stage_ms_per_cpi");
        v
    };
    assert_eq!(
        results(&rd),
        results(&o.dir),
        "summary.json results must be identical"
    );
    assert_eq!(
        fs::read(rd.join("tracks.csv")).unwrap(),
        fs::read(o.dir.join("tracks.csv")).unwrap()
    );
    // The sensor timeline has no cap: 0.64 s gaps under a 5 s TTL.
    assert_eq!(o.result.coverage_ceiling, Some(1.0));
    let m = fs::read_to_string(o.dir.join("manifest.json")).unwrap();
    assert!(m.contains("\"replay_of\"") && m.contains(&rd.display().to_string()));

    // A tracker change is a real change; a detector key is refused by name.
    let j = replay_to(
        &rd,
        &tmp.path().join("jpda"),
        &["tracker.association=jpda"],
        EvalSettings::default(),
    );
    assert!(fs::read_to_string(j.dir.join("manifest.json"))
        .unwrap()
        .contains("tracker.association=jpda"));
    let e = replay(&ReplayOptions {
        run_dir: rd.clone(),
        overrides: Overrides::parse(&["detector.pfa=0.001"]).unwrap(),
        settings: EvalSettings::default(),
        out_dir: Some(tmp.path().join("bad")),
        force: false,
    })
    .unwrap_err();
    let e = format!("{e:#}");
    assert!(
        e.contains("detector.pfa") && e.contains("only the tracker"),
        "{e}"
    );

    // A corrupt run file is named with its line.
    let det = rd.join("detections.jsonl");
    let text = fs::read_to_string(&det).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines[4] = "{\"cpi\": 4, \"t\": ";
    fs::write(&det, lines.join("\n")).unwrap();
    let e = replay(&ReplayOptions {
        run_dir: rd.clone(),
        overrides: Overrides::default(),
        settings: EvalSettings::default(),
        out_dir: Some(tmp.path().join("bad2")),
        force: false,
    })
    .unwrap_err();
    let e = format!("{e:#}");
    assert!(
        e.contains("detections.jsonl") && e.contains("line 5"),
        "{e}"
    );
}

#[test]
fn dilated_wall_clock_caps_coverage_under_the_ttl_ceiling() {
    let tmp = tempfile::tempdir().unwrap();
    let rd = tmp.path().join("run");
    // Unbridged, as the paper's multi-target cadence table.
    let r = run_to(&rd, 1, short(&["tracker.coast_bridging=false"]));
    let sensor_cov = r.summary.coverage.unwrap();
    assert!(sensor_cov > 0.0);
    let wall = EvalSettings {
        timeline: Timeline::Wall,
        dilation: Some(17.0),
        ..EvalSettings::default()
    };
    let w = replay_to(&rd, &tmp.path().join("wall"), &[], wall.clone());
    // 0.64 s CPIs x 17 = 10.88 s wall gaps; a 5 s TTL leaves 5 / 10.88.
    let ceiling = w.result.coverage_ceiling.unwrap();
    assert!((ceiling - 5.0 / 10.88).abs() < 1e-9, "{ceiling}");
    assert_eq!(w.result.summary.coverage_ceiling, Some(ceiling));
    // 20 CPIs -> 19 gaps of 10.88 s, polled every second: polls 0..=206.
    assert_eq!(w.result.polls, 207);
    let wall_cov = w.result.summary.coverage.unwrap();
    // A record is visible on at most 5 of every gap's 10 or 11 polls.
    assert!(
        wall_cov <= ceiling + 5.0 / 207.0,
        "wall {wall_cov} vs ceiling {ceiling}"
    );
    assert!(
        wall_cov < sensor_cov,
        "wall {wall_cov} vs sensor {sensor_cov}"
    );
    // Detection-level metrics do not depend on the clock.
    for (name, t) in &w.result.summary.targets {
        assert_eq!(
            t.availability, r.summary.targets[name].availability,
            "{name}"
        );
    }
    // Sensor timeline: the cap is gone.
    let s = replay_to(
        &rd,
        &tmp.path().join("sensor"),
        &[],
        EvalSettings::default(),
    );
    assert_eq!(s.result.coverage_ceiling, Some(1.0));
    assert_eq!(s.result.summary.coverage, Some(sensor_cov));
    // Coast-bridging republishes predictions at the polls and lifts the cap.
    let b = replay_to(
        &rd,
        &tmp.path().join("bridged"),
        &["tracker.coast_bridging=true"],
        wall,
    );
    assert!(b.result.summary.coverage.unwrap() > wall_cov);
    assert!(b.result.tracks.iter().any(|t| t.coasted));
    // The wall replay reports through `isac report` with the cadence table.
    let rep = write_report(&w.dir).unwrap();
    assert!(rep.markdown.contains("## Table XI") && rep.markdown.contains("46.0"));
}

fn bytes(p: PathBuf) -> Vec<u8> {
    fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn merged_shards_equal_the_unsharded_campaign_and_campaigns_resume() {
    let tmp = tempfile::tempdir().unwrap();
    let u = tmp.path().join("unsharded");
    let o = campaign(&campaign_opts(&u, 3, &[], None)).unwrap();
    assert_eq!(o.ran_a, vec![1, 2, 3]);
    let s = o.summary.unwrap();
    assert_eq!((s.runs, s.seeds.clone()), (3, vec![1, 2, 3]));
    assert_eq!(s.metrics["coverage"].per_seed.len(), 3);

    let (s1, s2) = (tmp.path().join("s1"), tmp.path().join("s2"));
    let a = campaign(&campaign_opts(
        &s1,
        3,
        &[],
        Some(Shard { index: 1, count: 2 }),
    ))
    .unwrap();
    let b = campaign(&campaign_opts(
        &s2,
        3,
        &[],
        Some(Shard { index: 2, count: 2 }),
    ))
    .unwrap();
    assert_eq!((a.seeds, b.seeds), (vec![1, 3], vec![2]));
    assert!(a.summary.is_none() && s1.join("shard-1-of-2.json").exists());
    let e = format!("{:#}", merge(std::slice::from_ref(&s1), None).unwrap_err());
    assert!(e.contains("2/2") && e.contains("missing"), "{e}");
    let m = merge(&[s2.clone(), s1.clone()], Some(&tmp.path().join("merged"))).unwrap();
    assert_eq!(m.summary, s);
    assert_eq!(
        bytes(m.dir.join("summary.json")),
        bytes(u.join("summary.json"))
    );

    // Resume: nothing reruns, nothing changes; a larger --seeds runs only the new seed.
    let seed_file = u.join("seeds/2/summary.json");
    let mtime = fs::metadata(&seed_file).unwrap().modified().unwrap();
    let again = campaign(&campaign_opts(&u, 3, &[], None)).unwrap();
    assert!(again.ran_a.is_empty() && again.ran_b.is_empty());
    assert_eq!(fs::metadata(&seed_file).unwrap().modified().unwrap(), mtime);
    assert_eq!(again.summary.unwrap(), s);
    let more = campaign(&campaign_opts(&u, 4, &[], None)).unwrap();
    assert_eq!(more.ran_a, vec![4]);
    assert_eq!(more.summary.unwrap().runs, 4);
    // Other settings in the same directory are refused.
    let mut other = campaign_opts(&u, 3, &[], None);
    other.overrides = other
        .overrides
        .then(&Overrides::parse(&["tracker.gate=16"]).unwrap());
    assert!(format!("{:#}", campaign(&other).unwrap_err()).contains("other settings"));
}

#[test]
fn a_tracker_vs_arm_is_a_paired_replay_with_p_values() {
    assert_eq!(
        arm_b_kind(&Overrides::parse(&["tracker.association=jpda"]).unwrap()).unwrap(),
        Some(ArmB::Replay)
    );
    assert_eq!(
        arm_b_kind(&Overrides::parse(&["eval.timeline=wall"]).unwrap()).unwrap(),
        Some(ArmB::Replay)
    );
    assert_eq!(
        arm_b_kind(&Overrides::parse(&["detector.pfa=0.001"]).unwrap()).unwrap(),
        Some(ArmB::Fresh)
    );
    assert!(
        arm_b_kind(&Overrides::parse(&["detector.pfa=0.001", "eval.ttl_s=2"]).unwrap()).is_err()
    );

    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().join("jpda");
    let o = campaign(&campaign_opts(&d, 3, &["tracker.association=jpda"], None)).unwrap();
    assert_eq!(o.spec.arm_b, Some(ArmB::Replay));
    assert_eq!(o.ran_b, vec![1, 2, 3]);
    let s = o.summary.unwrap();
    assert_eq!(s.paired, Some(true));
    let cmp = s.comparison.as_ref().unwrap();
    for k in ["coverage", "idf1", "gospa.mean_m", "identifiers_per_target"] {
        let c = &cmp[k];
        assert_eq!(c.test, "sign-flip exact", "{k}");
        assert_eq!(c.n_a, 3);
        // Exact sign-flip over 3 pairs: p is a multiple of 1/8, or withheld
        // (with the reason) when the arms are equal on every seed.
        match c.p_value {
            Some(p) => assert!(
                (0.0..=1.0).contains(&p) && (p * 8.0 - (p * 8.0).round()).abs() < 1e-12,
                "{k} {p}"
            ),
            None => assert!(
                c.p_undefined
                    .as_deref()
                    .is_some_and(|w| w.contains("zero spread")),
                "{k} {c:?}"
            ),
        }
        let mb = &s.metrics_b.as_ref().unwrap()[k];
        assert!(
            (c.diff_mean - (mb.mean - s.metrics[k].mean)).abs() < 1e-12,
            "{k}"
        );
    }
    // Arm B really is a replay of arm A's detections.
    assert_eq!(
        bytes(d.join("seeds/2/detections.jsonl")),
        bytes(d.join("vs/seeds/2/detections.jsonl"))
    );
    let rep = write_report(&d).unwrap();
    assert_eq!(rep.kind, "campaign");
    assert!(rep.markdown.contains("tracker.association=jpda"));
}

#[test]
fn a_campaign_of_text_runs_every_seed_from_that_text() {
    let tmp = tempfile::tempdir().unwrap();
    let text = fs::read_to_string(scenario()).unwrap();
    let file_based = campaign(&campaign_opts(&tmp.path().join("file"), 2, &[], None)).unwrap();
    let o = campaign(&CampaignOptions {
        scenario_file: "mine.toml".into(),
        scenario_text: Some(text.clone()),
        ..campaign_opts(&tmp.path().join("text"), 2, &[], None)
    })
    .unwrap();
    let spec: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(o.dir.join("campaign.json")).unwrap()).unwrap();
    assert_eq!(spec["scenario_inline"], true);
    assert_eq!(spec["scenario_source"], text.as_str());
    for seed in [1, 2] {
        let (a, _) = isac_experiment::campaign::seed_dirs(&o.dir, seed);
        let m: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(a.join("manifest.json")).unwrap()).unwrap();
        assert_eq!(m["scenario_file"], "text:mine.toml", "seed {seed}");
    }
    // The same text as the file gives the same campaign.
    assert_eq!(
        serde_json::to_value(&o.summary).unwrap()["metrics"],
        serde_json::to_value(&file_based.summary).unwrap()["metrics"]
    );
    // A file-based campaign.json does not carry the flag.
    let spec_file = fs::read_to_string(file_based.dir.join("campaign.json")).unwrap();
    assert!(!spec_file.contains("scenario_inline"), "{spec_file}");
}

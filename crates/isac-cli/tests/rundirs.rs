//! Issue 10 ("run directories you can trust"): one test per reproduced
//! finding, each driving the built `isac` binary in a temporary directory
//! outside the repository (so it also shows the CLI works from anywhere).

use std::fs;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// A short paper-3uav run: two CPIs.
const SHORT: &str = "scene.duration_s=1.28";

fn isac_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_isac"))
        .args(args)
        .current_dir(dir)
        .env_remove("ISAC_LOG")
        .output()
        .expect("spawn isac")
}

fn text(o: &Output) -> String {
    format!(
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn ok(o: Output) -> Output {
    assert!(o.status.success(), "{}", text(&o));
    o
}

/// Failed with exit status 1 (an error, not an abort) and `needle` on stderr.
fn fails_with(o: &Output, needle: &str) {
    assert_eq!(o.status.code(), Some(1), "{}", text(o));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains(needle), "expected `{needle}` in: {}", text(o));
}

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = match fs::read_dir(dir) {
        Ok(it) => it
            .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
            .collect(),
        Err(_) => vec![],
    };
    v.sort();
    v
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

#[test]
fn no_abort_and_the_size_is_checked_before_anything_exists() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // Was: "memory allocation of 300000000000000 bytes failed", exit 134.
    let o = isac_in(d, &["run", "paper-3uav", "--set", "scene.duration_s=1e12"]);
    fails_with(&o, "scene.duration_s");
    // Was the same abort (9.2e12 bytes) in `isac design`.
    let o = isac_in(
        d,
        &["design", "paper-3uav", "--set", "targets.0.speed_mps=1e-9"],
    );
    fails_with(&o, "speed_mps");
    // Was a silent 5-hour, ~630 MB run: now refused with its projection.
    let o = isac_in(d, &["run", "paper-3uav", "--set", "scene.duration_s=1e6"]);
    fails_with(&o, "--max-cpis");
    assert!(stderr(&o).contains("MB of output"), "{}", text(&o));
    let o = isac_in(
        d,
        &[
            "run",
            "paper-3uav",
            "--set",
            "scene.duration_s=6400",
            "--max-output-mb",
            "1",
        ],
    );
    fails_with(&o, "--max-output-mb");
    assert!(entries(d).is_empty(), "nothing written: {:?}", entries(d));
}

#[test]
fn settings_are_refused_before_the_directory_exists_and_name_their_key() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let o = isac_in(
        d,
        &["run", "paper-3uav", "--set", "tracker.association=pmbm"],
    );
    fails_with(&o, "tracker.association");
    fails_with(&o, "from --set tracker.association=pmbm");
    let o = isac_in(
        d,
        &[
            "run",
            "paper-3uav",
            "--set",
            "detector.cfar_train_range=100000",
        ],
    );
    fails_with(&o, "detector.cfar_train_range");
    assert!(
        !stderr(&o).contains("range_gate_max_m"),
        "names the key that was set: {}",
        text(&o)
    );
    assert!(entries(d).is_empty(), "no directory: {:?}", entries(d));
}

#[test]
fn a_killed_run_leaves_only_a_marked_directory_that_every_reader_refuses() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let mut child = Command::new(env!("CARGO_BIN_EXE_isac"))
        .args([
            "run",
            "paper-3uav",
            "--out",
            "r",
            "--c2",
            "none",
            "--set",
            "scene.duration_s=600",
        ])
        .current_dir(d)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let staging = d.join("r.incomplete");
    let t0 = Instant::now();
    while !staging.join("detections.jsonl").exists() {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the run never started writing"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(300));
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!d.join("r").exists(), "no directory that looks like a run");
    assert!(
        staging.join("INCOMPLETE").exists(),
        "{:?}",
        entries(&staging)
    );
    let s = staging.to_string_lossy().to_string();
    fails_with(&isac_in(d, &["replay", &s]), "did not finish");
    fails_with(&isac_in(d, &["report", &s]), "did not finish");
    let truth = staging.join("truth.csv").to_string_lossy().to_string();
    let tracks = staging.join("tracks.jsonl").to_string_lossy().to_string();
    fails_with(
        &isac_in(
            d,
            &[
                "score",
                "paper-3uav",
                "--truth",
                &truth,
                "--tracks",
                &tracks,
            ],
        ),
        "did not finish",
    );
    fails_with(
        &isac_in(d, &["calibrate", "paper-3uav", &s]),
        "did not finish",
    );
    // A new run of the same name replaces the stale staging directory.
    ok(isac_in(
        d,
        &[
            "run",
            "paper-3uav",
            "--out",
            "r",
            "--c2",
            "none",
            "--set",
            SHORT,
        ],
    ));
    assert!(d.join("r/summary.json").exists() && !staging.exists());
    assert!(!d.join("r/INCOMPLETE").exists());
}

#[test]
fn a_rerun_never_overwrites_silently_and_default_names_carry_the_overrides() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let run = |extra: &[&str]| {
        let mut a = vec!["run", "paper-3uav", "--c2", "none", "--set", SHORT];
        a.extend_from_slice(extra);
        isac_in(d, &a)
    };
    ok(run(&[]));
    let first = entries(&d.join("runs"));
    assert_eq!(first.len(), 1, "{first:?}");
    let first = first[0].clone();
    assert!(first.starts_with("paper-3uav-seed1-set-"), "{first}");
    // Same seed, other settings: its own directory, not the first one's.
    ok(run(&["--set", "tracker.gate=16"]));
    let runs = entries(&d.join("runs"));
    assert_eq!(runs.len(), 2, "{runs:?}");
    assert!(
        runs.iter().all(|r| r.starts_with("paper-3uav-seed1-set-")),
        "{runs:?}"
    );
    // The very same run again: refused, unless --force.
    fails_with(&run(&[]), "--force");
    let marker = d.join("runs").join(&first).join("stale.txt");
    fs::write(&marker, "from before").unwrap();
    ok(run(&["--force"]));
    assert!(!marker.exists(), "--force leaves no stale file");
    // --out into a directory that is not a run: refused even with --force.
    let other = d.join("notes");
    fs::create_dir(&other).unwrap();
    fs::write(other.join("thesis.tex"), "x").unwrap();
    fails_with(&run(&["--out", "notes", "--force"]), "only run directories");
    assert!(other.join("thesis.tex").exists());
    // Replays: the default name carries the replay's --set too.
    let rd = format!("runs/{first}");
    ok(isac_in(d, &["replay", &rd]));
    ok(isac_in(
        d,
        &["replay", &rd, "--set", "tracker.association=jpda"],
    ));
    let runs = entries(&d.join("runs"));
    assert!(runs.contains(&format!("{first}-replay-sensor")), "{runs:?}");
    assert!(
        runs.iter()
            .any(|r| r.starts_with(&format!("{first}-replay-sensor-set-"))),
        "{runs:?}"
    );
    fails_with(&isac_in(d, &["replay", &rd]), "--force");
}

#[test]
fn names_are_sanitised_into_the_output_directory_and_csv_fields_are_quoted() {
    let root = tempfile::tempdir().unwrap();
    let d = root.path().join("work");
    fs::create_dir(&d).unwrap();
    ok(isac_in(
        &d,
        &[
            "run",
            "paper-3uav-ideal",
            "--c2",
            "none",
            "--set",
            SHORT,
            "--set",
            "name=../../escape",
            "--set",
            "targets.0.name=A,B",
        ],
    ));
    assert_eq!(
        entries(root.path()),
        vec!["work".to_string()],
        "nothing outside"
    );
    let runs = entries(&d.join("runs"));
    assert_eq!(runs.len(), 1, "{runs:?}");
    assert!(
        !runs[0].contains('/') && !runs[0].starts_with('.'),
        "{runs:?}"
    );
    let run = d.join("runs").join(&runs[0]);
    let truth = fs::read_to_string(run.join("truth.csv")).unwrap();
    assert!(truth.contains("\"A,B\""), "{truth}");
    // `isac score` reads it back (it could not: the comma split the row).
    let o = ok(isac_in(
        &d,
        &[
            "score",
            "paper-3uav-ideal",
            "--set",
            SHORT,
            "--set",
            "targets.0.name=A,B",
            "--truth",
            &run.join("truth.csv").to_string_lossy(),
            "--tracks",
            &run.join("tracks.jsonl").to_string_lossy(),
        ],
    ));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["targets"].get("A,B").is_some(), "{v}");
}

#[test]
fn campaign_seed_overflow_is_an_error_and_long_names_are_shortened() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // Was: 0 seeds run, exit 0.
    let o = isac_in(
        d,
        &[
            "campaign",
            "paper-3uav",
            "--seed-start",
            "18446744073709551615",
            "--seeds",
            "2",
        ],
    );
    fails_with(&o, "--seed-start");
    assert!(entries(d).is_empty(), "{:?}", entries(d));
    // Six --set and three --vs: was a name too long for the file system.
    let o = isac_in(
        d,
        &[
            "campaign",
            "paper-3uav",
            "--seeds",
            "1",
            "--jobs",
            "1",
            "--set",
            "scene.duration_s=0.64",
            "--set",
            "tracker.gate=20.0000000000",
            "--set",
            "tracker.confirm_m=2",
            "--set",
            "tracker.confirm_n=3",
            "--set",
            "tracker.delete_after_misses=5",
            "--set",
            "detector.pfa=0.0001",
            "--vs",
            "tracker.association=jpda",
            "--vs",
            "tracker.gate=16.000000000000",
            "--vs",
            "tracker.confirm_n=4",
        ],
    );
    ok(o);
    let names = entries(&d.join("campaigns"));
    assert_eq!(names.len(), 1, "{names:?}");
    assert!(
        names[0].len() <= 96,
        "{} bytes: {}",
        names[0].len(),
        names[0]
    );
    assert!(names[0].starts_with("paper-3uav-set-"), "{}", names[0]);
}

/// truth.csv rows of three targets; tracks.jsonl with one track on UAV-A,
/// then on UAV-C from `t_swap`; UAV-B never tracked.
fn swapped_track(truth_csv: &str, t_swap: f64) -> String {
    let mut by_t: std::collections::BTreeMap<String, Vec<(String, [f64; 6])>> = Default::default();
    for line in truth_csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let v: Vec<f64> = f[2..8].iter().map(|x| x.parse().unwrap()).collect();
        by_t.entry(f[0].to_string())
            .or_default()
            .push((f[1].to_string(), [v[0], v[1], v[2], v[3], v[4], v[5]]));
    }
    // In time order, as a run writes tracks.jsonl (the keys sort as text).
    let mut by_t: Vec<_> = by_t
        .into_iter()
        .map(|(t, r)| (t.parse::<f64>().unwrap(), r))
        .collect();
    by_t.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = String::new();
    for (tt, rows) in by_t {
        let want = if tt < t_swap { "UAV-A" } else { "UAV-C" };
        if let Some((_, s)) = rows.iter().find(|(n, _)| n == want) {
            let mut cov = vec![vec![0.0; 6]; 6];
            for (k, row) in cov.iter_mut().enumerate() {
                row[k] = 1.0;
            }
            let rec = serde_json::json!({
                "t": tt, "id": 1, "state": s, "covariance": cov,
                "status": "confirmed", "coasted": false,
                "altitude_source": "measured", "last_snr_db": 20.0
            });
            out.push_str(&rec.to_string());
            out.push('\n');
        }
    }
    out
}

#[test]
fn the_summary_names_track_swaps_and_targets_never_tracked() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // A pinned case, independent of the tracker: truth of the paper scene,
    // one hand-made track that follows UAV-A and then UAV-C.
    ok(isac_in(
        d,
        &[
            "run",
            "paper-3uav-ideal",
            "--out",
            "r",
            "--c2",
            "none",
            "--set",
            "scene.duration_s=25.6",
        ],
    ));
    let truth = fs::read_to_string(d.join("r/truth.csv")).unwrap();
    fs::write(d.join("swap.jsonl"), swapped_track(&truth, 12.8)).unwrap();
    let o = ok(isac_in(
        d,
        &[
            "score",
            "paper-3uav-ideal",
            "--set",
            "scene.duration_s=25.6",
            "--truth",
            "r/truth.csv",
            "--tracks",
            "swap.jsonl",
        ],
    ));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let q = &v["track_quality"];
    assert_eq!(q["swaps"], 1, "{q}");
    assert_eq!(q["never_tracked"], serde_json::json!(["UAV-B"]), "{q}");
    let line = stderr(&o);
    assert!(line.contains("swaps 1 (track 1: UAV-A -> UAV-C)"), "{line}");
    assert!(line.contains("never tracked: UAV-B"), "{line}");
    // Every run writes the per-CPI table.
    let table = fs::read_to_string(d.join("r/metrics_per_cpi.csv")).unwrap();
    assert!(
        table.starts_with("cpi,t,truths,live_tracks,confirmed_tracks,gospa_m"),
        "{table}"
    );
    assert_eq!(table.lines().count(), 1 + 40);
}

#[test]
fn the_report_matches_paper_rows_by_name_numbers_tables_and_withholds_undefined_p() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // A scene that is not the paper's, with targets of other names.
    ok(isac_in(
        d,
        &[
            "run",
            "single-target-ideal",
            "--out",
            "s",
            "--c2",
            "none",
            "--set",
            SHORT,
            "--set",
            "targets.0.name=T000",
        ],
    ));
    ok(isac_in(d, &["report", "s"]));
    let md = fs::read_to_string(d.join("s/report.md")).unwrap();
    assert!(md.contains("## Table VI —"), "{md}");
    assert!(!md.contains("mt:basecmp"), "{md}");
    assert!(
        !md.contains("83.7 ± 2.1"),
        "no paper UAV-A availability: {md}"
    );
    assert!(!md.contains("32.4 ± 8.8"), "no paper values at all: {md}");
    // The paper's scene: its values are there, next to ours.
    ok(isac_in(
        d,
        &[
            "run",
            "paper-3uav-ideal",
            "--out",
            "p",
            "--c2",
            "none",
            "--set",
            SHORT,
        ],
    ));
    ok(isac_in(d, &["report", "p"]));
    let md = fs::read_to_string(d.join("p/report.md")).unwrap();
    assert!(
        md.contains("| UAV-A availability (%) | 83.7 ± 2.1 |"),
        "{md}"
    );
    // Two seeds of a target-free scene: no spread, so no p-value.
    ok(isac_in(
        d,
        &[
            "campaign",
            "target-absent",
            "--seeds",
            "2",
            "--jobs",
            "1",
            "--out",
            "c",
            "--set",
            "scene.duration_s=1.28",
            "--vs",
            "tracker.gate=16",
        ],
    ));
    ok(isac_in(d, &["report", "c"]));
    let md = fs::read_to_string(d.join("c/report.md")).unwrap();
    assert!(!md.contains("p 0.000"), "{md}");
    assert!(md.contains("zero spread"), "{md}");
}

#[test]
fn works_from_an_empty_directory_outside_the_repository() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let o = ok(isac_in(d, &["scenarios"]));
    let list = String::from_utf8_lossy(&o.stdout).to_string();
    for n in [
        "paper-3uav",
        "paper-3uav-ideal",
        "single-target",
        "target-absent",
    ] {
        assert!(list.contains(n), "{list}");
    }
    let o = ok(isac_in(d, &["scenarios", "show", "paper-3uav"]));
    fs::write(d.join("mine.toml"), &o.stdout).unwrap();
    fails_with(&isac_in(d, &["scenarios", "show", "nope"]), "paper-3uav");
    ok(isac_in(
        d,
        &["run", "mine.toml", "--set", SHORT, "--out", "mine"],
    ));
    ok(isac_in(
        d,
        &["run", "paper-3uav", "--seed", "2", "--set", SHORT],
    ));
    assert!(d.join("mine/summary.json").exists());
    let runs = entries(&d.join("runs"));
    assert!(runs[0].starts_with("paper-3uav-seed2-set-"), "{runs:?}");
    assert!(d
        .join("runs")
        .join(&runs[0])
        .join("metrics_per_cpi.csv")
        .exists());
    // characterize with its default scenarios (were relative paths into the repository).
    ok(isac_in(
        d,
        &[
            "characterize",
            "--seeds",
            "1",
            "--rcs-dbsm",
            "0",
            "--set",
            "scene.duration_s=1.28",
        ],
    ));
    assert!(d.join("runs/characterize/characterization.json").exists());
    fails_with(&isac_in(d, &["run", "no-such-scene"]), "isac scenarios");
}

#[test]
fn logs_explain_a_run_and_bad_filters_or_keys_are_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let o = ok(isac_in(
        d,
        &[
            "run",
            "paper-3uav-ideal",
            "--c2",
            "none",
            "--set",
            "scene.duration_s=6.4",
            "--log",
            "isac_pipeline=info,isac_tracker=debug",
        ],
    ));
    let e = stderr(&o);
    for needle in ["run start", "run end", "track born", "tracker step"] {
        assert!(e.contains(needle), "`{needle}` in:\n{e}");
    }
    let o = ok(isac_in(
        d,
        &[
            "run",
            "paper-3uav-ideal",
            "--c2",
            "none",
            "--set",
            "scene.duration_s=6.4",
            "--out",
            "v",
            "-vv",
        ],
    ));
    assert!(stderr(&o).contains("track born"), "{}", text(&o));
    let o = ok(isac_in(
        d,
        &[
            "run",
            "paper-3uav-ideal",
            "--c2",
            "none",
            "--set",
            SHORT,
            "--out",
            "q",
            "-q",
        ],
    ));
    assert!(stderr(&o).is_empty(), "{}", text(&o));
    // Was ignored silently.
    for bad in ["isac_tracker=loud", "verbose", "a=b=c"] {
        let o = isac_in(d, &["scenarios", "--log", bad]);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", text(&o));
        assert!(stderr(&o).contains("--log"), "{}", text(&o));
    }
    // Was JSON without --json.
    let o = ok(isac_in(
        d,
        &["bench", "tracker", "--swarm", "3", "--cpis", "4"],
    ));
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(!out.trim_start().starts_with('{'), "{out}");
    assert!(out.contains("median us"), "{out}");
    let o = ok(isac_in(
        d,
        &["bench", "tracker", "--swarm", "3", "--cpis", "4", "--json"],
    ));
    serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap();
    // Was refused although errors print that syntax.
    let o = ok(isac_in(
        d,
        &[
            "design",
            "paper-3uav",
            "--json",
            "--set",
            "targets[2].rcs_dbsm=-25",
        ],
    ));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["targets"][2]["rcs_dbsm"], -25.0, "{v}");
    fails_with(
        &isac_in(
            d,
            &["design", "paper-3uav", "--set", "targets[9].rcs_dbsm=1"],
        ),
        "--set",
    );
    fails_with(
        &isac_in(
            d,
            &["design", "paper-3uav", "--set", "targets[1].speed_mps=-3"],
        ),
        "from --set targets[1].speed_mps=-3",
    );
}

/// `campaign compare A B`: two campaigns of one scene paired by seed. B is
/// A with every seed's coverage raised by 0.1 (as another build might), so
/// the exact sign-flip p of three equal positive differences is 2 / 8.
#[test]
fn campaign_compare_pairs_two_campaigns_by_seed_and_refuses_other_settings() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let run = |out: &str, set: &str| {
        ok(isac_in(
            d,
            &[
                "campaign",
                "paper-3uav",
                "--seeds",
                "3",
                "--jobs",
                "1",
                "--set",
                SHORT,
                "--set",
                set,
                "--out",
                out,
                "-q",
            ],
        ))
    };
    run("a", "tracker.preset=default");
    fs::create_dir_all(d.join("b")).unwrap();
    let cp = |from: &Path, to: &Path| {
        for e in walk(from) {
            let rel = e.strip_prefix(from).unwrap();
            fs::create_dir_all(to.join(rel).parent().unwrap()).unwrap();
            fs::copy(&e, to.join(rel)).unwrap();
        }
    };
    cp(&d.join("a"), &d.join("b"));
    for seed in 1..=3 {
        let p = d.join(format!("b/seeds/{seed}/summary.json"));
        let mut v: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(&p).unwrap()).unwrap();
        let c = v["coverage"].as_f64().expect("coverage in summary.json");
        v["coverage"] = serde_json::json!(c + 0.1);
        fs::write(&p, serde_json::to_string(&v).unwrap()).unwrap();
    }
    let o = ok(isac_in(d, &["campaign", "compare", "a", "b", "--json"]));
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let c = &s["comparison"]["coverage"];
    assert!(
        (c["diff_mean"].as_f64().unwrap() - 0.1).abs() < 1e-12,
        "{c}"
    );
    assert!((c["p_value"].as_f64().unwrap() - 0.25).abs() < 1e-12, "{c}");
    assert_eq!(c["b_greater"], 3, "{c}");
    assert_eq!(c["test"], "sign-flip exact", "{c}");
    // Metrics the copy left alone are equal on every seed: no p.
    assert!(s["comparison"]["idf1"]["p_value"].is_null());
    // Another --set is not the same campaign.
    run("c", "tracker.preset=paper");
    let o = isac_in(d, &["campaign", "compare", "a", "c"]);
    fails_with(&o, "--set");
    let o = isac_in(d, &["campaign", "compare", "a", "nowhere"]);
    fails_with(&o, "campaign.json");
}

/// Every file under `dir`.
fn walk(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for e in fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

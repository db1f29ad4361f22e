//! Drive the real `isac` binary in temp dirs (ripgrep style).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn isac(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_isac"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("spawn isac")
}

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "isac failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

#[test]
fn design_json_has_the_contract_keys() {
    let v = json(&isac(&[
        "design",
        "scenarios/paper-3uav-ideal.toml",
        "--json",
    ]));
    for k in [
        "range_resolution_m",
        "range_bin_m",
        "doppler_resolution_mps",
        "doppler_bin_mps",
        "notch_halfwidth_mps",
        "resolvable_fraction",
        "elevation_only_fraction",
    ] {
        assert!(v[k].is_number(), "missing {k}");
    }
    let t = &v["targets"][0];
    for k in [
        "name",
        "altitude_m",
        "rcs_dbsm",
        "elevation_median_deg",
        "excess_range_min_m",
        "excess_range_max_m",
        "notch_fraction",
        "azimuth_min_deg",
        "azimuth_max_deg",
        "altitude_observable",
    ] {
        assert!(!t[k].is_null(), "missing targets[].{k}");
    }
    let p = &v["pairs"][0];
    for k in [
        "a",
        "b",
        "azimuth_sep_median_deg",
        "elevation_sep_median_deg",
        "neither_separated_fraction",
        "nms_merged_fraction",
    ] {
        assert!(!p[k].is_null(), "missing pairs[].{k}");
    }
}

#[test]
fn malformed_scenario_is_one_line_and_nonzero() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    let text = std::fs::read_to_string(root().join("scenarios/paper-3uav-ideal.toml"))
        .unwrap()
        .replace("speed_mps = 3.0", "speed_mps = -3.0");
    std::fs::write(&bad, text).unwrap();
    let out = isac(&[
        "run",
        bad.to_str().unwrap(),
        "--out",
        dir.path().join("r").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("bad.toml") && err.contains("targets[1].speed_mps"),
        "{err}"
    );
}

#[test]
fn run_writes_the_run_directory() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("run");
    let out = isac(&[
        "run",
        "scenarios/paper-3uav-ideal.toml",
        "--seed",
        "3",
        "--set",
        "scene.duration_s=6.4",
        "--set",
        "tracker.range_bias_m=7.5",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "manifest.json",
        "truth.csv",
        "detections.jsonl",
        "tracks.csv",
        "summary.json",
    ] {
        assert!(out_dir.join(f).exists(), "missing {f}");
    }
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("manifest.json")).unwrap())
            .unwrap();
    assert_eq!(m["seed"], 3);
    // The range-bias constant reaches the estimator and is echoed as in force.
    assert_eq!(m["in_force"]["range_bias_m"], 7.5);
    assert_eq!(m["scenario"]["tracker"]["range_bias_m"], 7.5);
    let truth = std::fs::read_to_string(out_dir.join("truth.csv")).unwrap();
    assert_eq!(truth.lines().next().unwrap(), "t,target,x,y,z,vx,vy,vz");
    // 10 CPIs x 3 targets.
    assert_eq!(truth.lines().count(), 1 + 30);
    let dets = std::fs::read_to_string(out_dir.join("detections.jsonl")).unwrap();
    assert_eq!(dets.lines().count(), 10);
    let first: serde_json::Value = serde_json::from_str(dets.lines().next().unwrap()).unwrap();
    for k in ["cpi", "t", "detections", "crossers", "dropped"] {
        assert!(!first[k].is_null(), "detections.jsonl lacks {k}");
    }
    let tracks = std::fs::read_to_string(out_dir.join("tracks.csv")).unwrap();
    assert_eq!(
        tracks.lines().next().unwrap(),
        "t,track,x,y,z,vx,vy,vz,status,coasted,altitude_source"
    );
    // CPI times read as the grid's times (0.955, not 0.9550000000000001).
    let rows = std::fs::read_to_string(out_dir.join("metrics_per_cpi.csv")).unwrap();
    for line in rows.lines().skip(1) {
        let t = line.split(',').nth(1).unwrap();
        let decimals = t.split('.').nth(1).map_or(0, str::len);
        assert!(decimals <= 9, "CPI time {t} in {line}");
    }
}

#[test]
fn paths_and_link_budget() {
    let v = json(&isac(&[
        "paths",
        "scenarios/paper-3uav-ideal.toml",
        "--t",
        "10",
        "--json",
    ]));
    let paths = v["paths"].as_array().expect("paths[]");
    assert!(paths.iter().any(|p| p["kind"] == "los"));
    assert!(paths
        .iter()
        .any(|p| p["kind"] == "target" && p["target"] == "UAV-A"));
    let out = isac(&["paths", "scenarios/paper-3uav-ideal.toml", "--t", "1000"]);
    assert!(!out.status.success());
    let v = json(&isac(&[
        "link-budget",
        "scenarios/paper-3uav-ideal.toml",
        "--json",
    ]));
    let nf = v["noise_floor_dbm"].as_f64().unwrap();
    assert!((nf + 93.2).abs() <= 0.1, "{nf}");
    let v = json(&isac(&[
        "paths",
        "scenarios/target-absent.toml",
        "--t",
        "3",
        "--json",
    ]));
    assert!(v["paths"]
        .as_array()
        .unwrap()
        .iter()
        .all(|p| p["target"].is_null()));
}

#[test]
fn ctrl_c_stops_a_live_run_and_still_writes_a_marked_run_directory() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("live");
    let mut child = Command::new(env!("CARGO_BIN_EXE_isac"))
        .args(["run", "scenarios/paper-3uav.toml", "--live", "--speed", "4"])
        .args(["--out", out_dir.to_str().unwrap()])
        .current_dir(root())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn isac");
    // Wait until the recorder has written (its first buffer of detections,
    // in the staging directory the run is renamed from when it ends), then
    // interrupt as a terminal would.
    let rows = dir.path().join("live.incomplete").join("detections.jsonl");
    let t0 = std::time::Instant::now();
    while t0.elapsed() < std::time::Duration::from_secs(60) {
        let n = std::fs::read_to_string(&rows).map_or(0, |t| t.lines().count());
        if n >= 1 || child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    // Two more CPIs (0.16 s each at 4x), so the stop lands mid-run.
    std::thread::sleep(std::time::Duration::from_millis(400));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the live run ended before the interrupt"
    );
    let rc = unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) };
    assert_eq!(rc, 0);
    let out = child.wait_with_output().unwrap();
    // Written and marked, and the exit code still says it was interrupted.
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("interrupted at CPI"), "{stdout}");
    assert!(stdout.contains("real time"), "{stdout}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(v["interrupted"], true);
    let cpis = v["cpis"].as_u64().unwrap();
    assert!((1..65).contains(&cpis), "reached {cpis} CPIs");
    // Completed through the normal path: renamed, no marker left.
    assert!(!dir.path().join("live.incomplete").exists());
    assert!(!out_dir.join("INCOMPLETE").exists());
    assert_eq!(v["live"]["cpis_planned"], 65);
    let dets = std::fs::read_to_string(out_dir.join("detections.jsonl")).unwrap();
    assert_eq!(dets.lines().count() as u64, cpis);
    assert!(v["stage_ms_per_cpi"]["phy"].as_f64().unwrap() > 0.0);
    // The interrupted run replays over the CPIs it reached.
    let replay = dir.path().join("replay");
    let r = isac(&[
        "replay",
        out_dir.to_str().unwrap(),
        "--out",
        replay.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let truth = std::fs::read_to_string(replay.join("truth.csv")).unwrap();
    let last_t: f64 = truth
        .lines()
        .last()
        .and_then(|l| l.split(',').next())
        .and_then(|t| t.parse().ok())
        .unwrap();
    let last_det: serde_json::Value = serde_json::from_str(dets.lines().last().unwrap()).unwrap();
    let stop_t = last_det["t"].as_f64().unwrap();
    assert!(
        (last_t - stop_t).abs() < 1e-9,
        "truth ends where the run stopped: {last_t} vs {stop_t}"
    );
}

/// `-q` prints nothing on stdout; logs to a pipe carry no colour escapes;
/// `isac report` of the run names its tracker beside the paper's.
#[test]
fn quiet_runs_print_nothing_logs_stay_plain_and_the_report_names_the_tracker() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let short = "scene.duration_s=3.84";
    let out = isac(&[
        "-q",
        "run",
        "scenarios/paper-3uav.toml",
        "--set",
        short,
        "--c2",
        "none",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let loud = isac(&[
        "-v",
        "run",
        "scenarios/paper-3uav.toml",
        "--set",
        short,
        "--c2",
        "none",
        "--out",
        dir.path().join("loud").to_str().unwrap(),
    ]);
    assert!(loud.status.success());
    assert!(!loud.stderr.is_empty(), "-v logs something");
    assert!(
        !loud.stderr.contains(&0x1b),
        "no ANSI escapes off a terminal"
    );
    let rep = isac(&["report", run.to_str().unwrap()]);
    assert!(
        rep.status.success(),
        "{}",
        String::from_utf8_lossy(&rep.stderr)
    );
    let md = std::fs::read_to_string(run.join("report.md")).unwrap();
    assert!(
        md.contains("Our tracker (`tracker.preset` and overrides): `default`."),
        "{md}"
    );
    assert!(md.contains("compares trackers"), "{md}");
}

/// `isac paths` under the paper profile names the profile's effects and
/// lists the echo where it is synthesized.
#[test]
fn paths_name_the_profile_and_its_effects() {
    let out = isac(&["paths", "scenarios/paper-3uav.toml", "--t", "10", "--json"]);
    let v = json(&out);
    assert_eq!(v["profile"], "paper");
    let effects: Vec<&str> = v["effects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e.as_str().unwrap())
        .collect();
    assert!(
        effects
            .iter()
            .any(|e| e.starts_with("UAV-A: echo from the specular point")),
        "{effects:?}"
    );
    let text = isac(&["paths", "scenarios/paper-3uav.toml", "--t", "10"]);
    let t = String::from_utf8_lossy(&text.stdout);
    assert!(
        t.contains("profile paper") && t.contains("specular point"),
        "{t}"
    );
}

/// Small things a newcomer meets first: a directory given as the scenario,
/// a default list shown as it is typed, a missing scenario file replaced by
/// the embedded scene loudly and recorded as such, the swarms embedded.
#[test]
fn first_contact_messages_say_what_happened() {
    let d = isac(&["run", "crates"]);
    assert!(!d.status.success());
    let e = String::from_utf8_lossy(&d.stderr);
    assert!(e.contains("crates") && e.contains("is a directory"), "{e}");
    let help = isac(&["characterize", "--help"]);
    let h = String::from_utf8_lossy(&help.stdout);
    assert!(h.contains("20,10,0,-10,-20"), "{h}");
    let list = isac(&["scenarios"]);
    let l = String::from_utf8_lossy(&list.stdout);
    assert!(l.contains("swarm-20") && l.contains("swarm-50"), "{l}");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    // Outside the repository `scenarios/paper-3uav.toml` does not exist.
    let r = std::process::Command::new(env!("CARGO_BIN_EXE_isac"))
        .args([
            "run",
            "scenarios/paper-3uav.toml",
            "--set",
            "scene.duration_s=1.28",
        ])
        .args(["--c2", "none", "--out", out.to_str().unwrap()])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let w = String::from_utf8_lossy(&r.stderr);
    assert!(
        w.contains("does not exist") && w.contains("embedded"),
        "{w}"
    );
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(m["scenario_file"], "embedded:paper-3uav");
}

#[test]
fn several_ues_are_screened_by_design_and_run_pair_by_pair() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(root().join("scenarios/paper-3uav.toml")).unwrap();
    let ues = "[[ue]]\nposition_m = [55.0, 0.0, 1.5]\n\n\
               [[ue]]\nposition_m = [0.0, 55.0, 1.5]\ncomb_offset = 1\n";
    let text = base.replace("[ue]\nposition_m = [55.0, 0.0, 1.5]\n", ues);
    assert_ne!(text, base, "the paper scene's [ue] table moved");
    let file = dir.path().join("two.toml");
    std::fs::write(&file, text).unwrap();
    let f = file.to_str().unwrap();
    let v = json(&isac(&["design", f, "--json"]));
    let ues = v["multistatic"]["ues"].as_array().expect("per-UE screens");
    assert_eq!(ues.len(), 2);
    assert_eq!(ues[1]["resource"]["comb_offset"], 1);
    assert_eq!(
        v["multistatic"]["targets"].as_array().map(Vec::len),
        Some(3)
    );
    // The one-pair views take the UE they look at, and refuse to guess.
    let b2 = json(&isac(&["link-budget", f, "--ue", "2", "--json"]));
    let b1 = json(&isac(&["link-budget", f, "--ue", "1", "--json"]));
    assert_ne!(b1, b2, "UE 2's pair has its own budget");
    assert!(json(&isac(&["paths", f, "--t", "5", "--ue", "2", "--json"])).is_object());
    for args in [
        &["link-budget", f][..],
        &["paths", f, "--t", "5", "--ue", "3"][..],
    ] {
        let out = isac(args);
        assert!(!out.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--ue") && err.contains("1..2"), "{err}");
    }
    // A run synthesizes both pairs: two reports per CPI, pair order.
    let out_dir = dir.path().join("run");
    let out = isac(&[
        "run",
        f,
        "--set",
        "scene.duration_s=3.2",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let det = std::fs::read_to_string(out_dir.join("detections.jsonl")).unwrap();
    let pairs: Vec<u64> = det
        .lines()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()["pair"]
                .as_u64()
                .unwrap()
        })
        .collect();
    assert!(pairs.len() >= 4, "{pairs:?}");
    assert_eq!(pairs, [1, 2].repeat(pairs.len() / 2), "two pairs per CPI");
    // A one-pair bench would use pair 1 only: it is refused.
    let out = isac(&["bench", "channel", f]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("2 UEs") && err.contains("ue[1..]"), "{err}");
}

#[test]
fn hover_detections_keep_their_flag_over_the_e2_link() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec![
            "run",
            "scenarios/hover-1uav.toml",
            "--set",
            "detector.hover=true",
            "--set",
            "scene.duration_s=10",
            "-q",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = isac(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(out.join("detections.jsonl"))
            .unwrap()
            .lines()
            .map(|l| {
                let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
                v.as_object_mut().unwrap().remove("wall_s");
                v
            })
            .collect::<Vec<_>>()
    };
    let direct = run("direct", &[]);
    let tcp = run("tcp", &["--e2", "tcp"]);
    let hovers = |r: &[serde_json::Value]| {
        r.iter()
            .flat_map(|x| x["detections"].as_array().unwrap().clone())
            .filter(|d| d["hover"] == true)
            .count()
    };
    assert!(hovers(&direct) > 0, "no hover detection to carry");
    assert_eq!(hovers(&direct), hovers(&tcp));
    assert_eq!(direct, tcp, "the E2 link changed a report");
}

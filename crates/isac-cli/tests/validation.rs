//! Bad settings and bad records, through the real binary: absurd sizes and
//! wrong units are refused before anything runs, `isac score` refuses what
//! replay refuses, and no printed result is ever `NaN`.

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

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// `args` fails, and its stderr holds every one of `words`.
fn refused(args: &[&str], words: &[&str]) {
    let o = isac(args);
    let (_, err) = text(&o);
    assert!(!o.status.success(), "{args:?} was accepted");
    for w in words {
        assert!(err.contains(w), "{args:?}: `{w}` not in: {err}");
    }
}

#[test]
fn absurd_sizes_and_wrong_units_are_refused_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let out_s = out.to_str().unwrap();
    let cases: &[(&str, &[&str])] = &[
        (
            "gnb.rows=9223372036854775807",
            &["field `gnb.rows`", "more than the 16"],
        ),
        (
            "gnb.rows=4294967296",
            &["field `gnb.rows`", "more than the 16"],
        ),
        ("gnb.rows=100000", &["field `gnb.rows`", "more than the 16"]),
        ("gnb.rows=32", &["field `gnb.rows`", "more than the 16"]),
        (
            "waveform.carrier_hz=1e-320",
            &["field `waveform.carrier_hz`", "1e-320 Hz is outside NR FR1"],
        ),
        (
            "waveform.carrier_hz=3.31968",
            &["field `waveform.carrier_hz`", "carrier_hz = 3.31968e9"],
        ),
        (
            "waveform.scs_hz=30",
            &["field `waveform.scs_hz`", "scs_hz = 3e4"],
        ),
        (
            "waveform.doppler_fft_size=1048576",
            &["field `waveform.doppler_fft_size`", "GB limit"],
        ),
        (
            "targets.0.rcs_dbsm=1e300",
            &["field `targets[0].rcs_dbsm`", "outside the supported range"],
        ),
    ];
    for (set, words) in cases {
        refused(
            &[
                "run",
                "scenarios/paper-3uav.toml",
                "--out",
                out_s,
                "--set",
                set,
            ],
            words,
        );
        assert!(!out.exists(), "{set}: a refused run left {}", out.display());
    }
    // The design screens check the same way (they printed a Doppler
    // resolution of 1.4e8 m/s for a carrier in GHz).
    refused(
        &[
            "design",
            "scenarios/paper-3uav.toml",
            "--set",
            "waveform.carrier_hz=3.31968",
        ],
        &["field `waveform.carrier_hz`"],
    );
}

/// A short run of the paper scene, its files in `dir`.
fn short_run(dir: &Path) -> PathBuf {
    let run = dir.join("run");
    let o = isac(&[
        "run",
        "scenarios/paper-3uav.toml",
        "--out",
        run.to_str().unwrap(),
        "--set",
        "scene.duration_s=6.4",
        "-q",
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    run
}

fn lines(p: &Path) -> Vec<String> {
    std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect()
}

fn write_lines(p: &Path, l: &[String]) {
    std::fs::write(p, l.join("\n") + "\n").unwrap();
}

/// `isac score` on the run's truth with these tracks and detections.
fn score(run: &Path, tracks: &Path, detections: &Path) -> Output {
    isac(&[
        "score",
        "scenarios/paper-3uav.toml",
        "--set",
        "scene.duration_s=6.4",
        "--truth",
        run.join("truth.csv").to_str().unwrap(),
        "--tracks",
        tracks.to_str().unwrap(),
        "--detections",
        detections.to_str().unwrap(),
    ])
}

fn edit_json(line: &str, f: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut v: serde_json::Value = serde_json::from_str(line).unwrap();
    f(&mut v);
    serde_json::to_string(&v).unwrap()
}

#[test]
fn score_refuses_every_record_replay_refuses_naming_file_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let run = short_run(dir.path());
    let (det, trk) = (run.join("detections.jsonl"), run.join("tracks.jsonl"));
    let good = score(&run, &trk, &det);
    let (out, err) = text(&good);
    assert!(good.status.success(), "{err}");
    let scored: serde_json::Value = serde_json::from_str(&out).unwrap();
    let recorded: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    // Equal to the last bits: rescoring reads the run back from its text
    // files, so a sum may round one ulp apart (it did with the Box-Muller
    // channel noise: localisation 2.9149754816071836 against ...183).
    let (s, r) = (
        scored["gospa"].as_object().unwrap(),
        recorded["gospa"].as_object().unwrap(),
    );
    assert_eq!(
        s.keys().collect::<Vec<_>>(),
        r.keys().collect::<Vec<_>>(),
        "score disagrees with the run"
    );
    for (k, a) in s {
        let (a, b) = (a.as_f64().unwrap(), r[k].as_f64().unwrap());
        assert!(
            (a - b).abs() <= 1e-12 * b.abs().max(1.0),
            "score disagrees with the run on gospa.{k}: {a} vs {b}"
        );
    }

    // Detections: each corruption is refused by score and by replay.
    let d = lines(&det);
    let with_dets = d
        .iter()
        .position(|l| !l.contains("\"detections\":[]"))
        .expect("a CPI with detections");
    let mut cases: Vec<(Vec<String>, usize, &str)> = Vec::new();
    let mut missing = d.clone();
    missing.remove(3);
    cases.push((missing, 4, "is not CPI 3"));
    let mut empty = d.clone();
    empty[3] = String::new();
    cases.push((empty, 4, "empty line"));
    let mut renumbered = d.clone();
    renumbered[3] = edit_json(&d[3], |v| v["cpi"] = 9.into());
    cases.push((renumbered, 4, "cpi 9"));
    for (field, value) in [("excess_range_m", 1e308), ("azimuth_deg", 9999.0)] {
        let mut bad = d.clone();
        bad[with_dets] = edit_json(&d[with_dets], |v| {
            v["detections"][0][field] = serde_json::json!(value)
        });
        cases.push((bad, with_dets + 1, field));
    }
    let copy = dir.path().join("copy");
    std::fs::create_dir(&copy).unwrap();
    for e in std::fs::read_dir(&run).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), copy.join(e.file_name())).unwrap();
    }
    let bad_det = copy.join("detections.jsonl");
    for (bad, line, what) in &cases {
        write_lines(&bad_det, bad);
        let want = format!("{}: line {line}:", bad_det.display());
        let o = score(&run, &trk, &bad_det);
        let (_, err) = text(&o);
        assert!(!o.status.success(), "score accepted `{what}`");
        assert!(err.contains(&want) && err.contains(what), "score: {err}");
        let o = isac(&[
            "replay",
            copy.to_str().unwrap(),
            "--out",
            dir.path().join("replay").to_str().unwrap(),
            "--force",
        ]);
        let (_, err) = text(&o);
        assert!(!o.status.success(), "replay accepted `{what}`");
        assert!(err.contains(&want) && err.contains(what), "replay: {err}");
    }

    // Tracks: bad covariances, and a confirmed row off the grid or going
    // backwards, are refused, not dropped.
    let t = lines(&trk);
    let confirmed = t
        .iter()
        .rposition(|l| l.contains("\"status\":\"confirmed\""))
        .expect("a confirmed record");
    assert!(confirmed > 0);
    let t_of = |l: &str| serde_json::from_str::<serde_json::Value>(l).unwrap()["t"].clone();
    let first_t = t_of(&t[0]);
    type Edit = Box<dyn Fn(&mut serde_json::Value)>;
    let edits: Vec<(Edit, &str)> = vec![
        (
            Box::new(|v| v["covariance"][0][0] = serde_json::json!(-1.0)),
            "covariance[0][0]",
        ),
        (
            Box::new(|v| v["covariance"][2][2] = serde_json::json!(0.0)),
            "covariance[2][2]",
        ),
        (
            Box::new(|v| v["t"] = serde_json::json!(v["t"].as_f64().unwrap() + 0.1)),
            "not the time of any",
        ),
        (
            Box::new(move |v| v["t"] = first_t.clone()),
            "goes backwards",
        ),
    ];
    let bad_trk = copy.join("tracks.jsonl");
    for (edit, what) in edits {
        let mut bad = t.clone();
        bad[confirmed] = edit_json(&t[confirmed], edit);
        write_lines(&bad_trk, &bad);
        let o = score(&run, &bad_trk, &det);
        let (_, err) = text(&o);
        assert!(!o.status.success(), "score accepted `{what}`");
        let want = format!("{}: line {}:", bad_trk.display(), confirmed + 1);
        assert!(err.contains(&want) && err.contains(what), "{err}");
    }
}

#[test]
fn no_printed_result_is_nan_for_an_unobservable_target() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    // A 20 m range gate holds none of the targets: each is live but never
    // reportable, so its availability when reportable and its medians are
    // undefined.
    let o = isac(&[
        "run",
        "scenarios/paper-3uav.toml",
        "--out",
        run.to_str().unwrap(),
        "--set",
        "scene.duration_s=6.4",
        "--set",
        "detector.range_gate_max_m=20",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(!out.contains("NaN") && !err.contains("NaN"), "{out}");
    assert!(out.contains("n/a"), "{out}");
    assert!(
        out.contains("never reportable") && out.contains("no detection of its own"),
        "{out}"
    );
    let det = std::fs::read_to_string(run.join("detection_summary.json")).unwrap();
    assert!(!det.contains("null") && !det.contains("NaN"), "{det}");

    // A target that never flies during the run: the design screen says so.
    let o = isac(&[
        "design",
        "scenarios/paper-3uav.toml",
        "--set",
        "targets.2.start_time_s=100",
        "--set",
        "scene.duration_s=12.8",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(!out.contains("NaN"), "{out}");
    assert!(out.contains("never live in the run"), "{out}");
    assert!(out.contains("never live together"), "{out}");
    let o = isac(&[
        "design",
        "scenarios/paper-3uav.toml",
        "--set",
        "targets.2.start_time_s=100",
        "--set",
        "scene.duration_s=12.8",
        "--json",
    ]);
    let (out, _) = text(&o);
    assert!(o.status.success());
    assert!(!out.contains("null") && !out.contains("NaN"), "{out}");
}

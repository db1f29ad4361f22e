//! Drones as they fly, through the real binary: `isac scenarios draw`
//! writes valid manoeuvring scenes deterministically, `isac design` warns
//! when a target folds, walks or hovers in the notch, and `isac paths`
//! marks the echoes whose Doppler aliases.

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

fn ok(args: &[&str]) -> String {
    let o = isac(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{args:?} failed: {err}");
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn drawn_scenes_are_deterministic_valid_and_screened() {
    let dir = tempfile::tempdir().unwrap();
    let path = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    for kind in ["turns", "stop-and-go", "hover", "fast"] {
        let (a, b) = (
            path(&format!("{kind}-a.toml")),
            path(&format!("{kind}-b.toml")),
        );
        ok(&[
            "scenarios",
            "draw",
            "--seed",
            "5",
            "--kind",
            kind,
            "--out",
            &a,
        ]);
        ok(&[
            "scenarios",
            "draw",
            "--seed",
            "5",
            "--kind",
            kind,
            "--out",
            &b,
        ]);
        let (ta, tb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
        assert_eq!(ta, tb, "{kind}: same seed, different files");
        let design = ok(&["design", &a]);
        match kind {
            "hover" => assert!(
                design.contains("always in the notch") || design.contains("in the notch"),
                "{design}"
            ),
            "fast" => assert!(design.contains("folds"), "{design}"),
            _ => {}
        }
    }
    let o = isac(&[
        "scenarios",
        "draw",
        "--seed",
        "1",
        "--kind",
        "loop",
        "--out",
        &path("x.toml"),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("stop-and-go"));
    assert!(!dir.path().join("x.toml").exists());
}

#[test]
fn design_warns_when_a_fast_target_folds_and_walks() {
    let slow = ok(&["design", "single-target"]);
    assert!(slow.contains("SRS period 20 slots (10 ms)"), "{slow}");
    assert!(slow.contains("unambiguous range rate +-4.52 m/s"), "{slow}");
    assert!(!slow.contains("folds"), "{slow}");
    let fast = ok(&["design", "single-target", "--set", "targets.0.speed_mps=20"]);
    assert!(fast.contains("warning: UAV-A: folds"), "{fast}");
    assert!(fast.contains("warning: UAV-A: walks"), "{fast}");
    // A 1-slot period widens the interval to +-90 m/s: nothing folds.
    let short = ok(&[
        "design",
        "single-target",
        "--set",
        "targets.0.speed_mps=20",
        "--set",
        "waveform.srs_period_s=0.0005",
    ]);
    assert!(
        short.contains("SRS period 1 slots") && !short.contains("folds"),
        "{short}"
    );
}

#[test]
fn paths_mark_every_aliased_echo_and_only_those() {
    let mut aliased = 0;
    for t in ["1", "3", "6"] {
        let text = ok(&[
            "paths",
            "single-target-ideal",
            "--t",
            t,
            "--set",
            "targets.0.speed_mps=12",
            "--json",
        ]);
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let half = v["doppler_unambiguous_hz"].as_f64().unwrap();
        assert!((half - 50.0).abs() < 1e-9);
        for p in v["paths"].as_array().unwrap() {
            let f = p["doppler_hz"].as_f64().unwrap();
            let a = p["aliased"].as_bool().unwrap();
            assert_eq!(a, !(-half..half).contains(&f), "{p}");
            if a {
                aliased += 1;
                let g = p["doppler_aliased_hz"].as_f64().unwrap();
                assert!(
                    (-half..half).contains(&g) && {
                        let k = (f - g) / (2.0 * half);
                        (k - k.round()).abs() < 1e-9
                    }
                );
            }
        }
    }
    assert!(aliased > 0, "a 12 m/s transit never aliased");
    let text = ok(&[
        "paths",
        "single-target-ideal",
        "--t",
        "5",
        "--set",
        "targets.0.speed_mps=12",
    ]);
    assert!(
        text.contains("ALIASED to") && text.contains("unambiguous within +-50.0 Hz"),
        "{text}"
    );
}

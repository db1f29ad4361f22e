//! `isac plot` and `isac report` on a small run directory: the figures are
//! written where the command says, and the report links them.

use std::process::Command;

fn isac(args: &[&str]) -> std::process::Output {
    let o = Command::new(env!("CARGO_BIN_EXE_isac"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "isac {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

#[test]
fn plot_and_report_write_and_link_the_figures() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    let scenario = format!(
        "{}/../../scenarios/paper-3uav.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let run_s = run.to_str().unwrap();
    isac(&[
        "run",
        &scenario,
        "--set",
        "scene.duration_s=6.4",
        "--out",
        run_s,
    ]);

    let out = tmp.path().join("figs");
    let o = isac(&[
        "plot",
        run_s,
        "--out",
        out.to_str().unwrap(),
        "--cpi",
        "2",
        "--no-gif",
    ]);
    let text = String::from_utf8(o.stdout).unwrap();
    for f in [
        "track_overlay",
        "sapient_feed",
        "rd_map",
        "pd_curve",
        "metrics",
    ] {
        assert!(text.contains(&format!("{f}.png")), "{text}");
        assert!(out.join(format!("{f}.png")).is_file(), "{f}");
    }
    assert!(!out.join("transit.gif").exists());

    // --format svg: the same figures as SVG files; a bad format is refused.
    let svg = tmp.path().join("svg");
    let o = isac(&[
        "plot",
        run_s,
        "--out",
        svg.to_str().unwrap(),
        "--no-gif",
        "--format",
        "svg",
    ]);
    let text = String::from_utf8(o.stdout).unwrap();
    for f in ["track_overlay", "rd_map", "metrics"] {
        assert!(text.contains(&format!("{f}.svg")), "{text}");
        let body = std::fs::read_to_string(svg.join(format!("{f}.svg"))).unwrap();
        assert!(body.starts_with("<svg"), "{f}.svg");
    }
    let o = Command::new(env!("CARGO_BIN_EXE_isac"))
        .args(["plot", run_s, "--format", "jpeg"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("jpeg"));

    let o = isac(&["report", run_s]);
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("6 figures"), "{text}");
    let md = std::fs::read_to_string(run.join("report.md")).unwrap();
    assert!(md.contains("## Figures"));
    assert!(md.contains("](figures/track_overlay.png)"), "{md}");
    assert!(md.contains("](figures/transit.gif)"));
    assert!(run.join("figures/transit.gif").is_file());

    // A directory that is neither a run nor a campaign is refused by name.
    let o = Command::new(env!("CARGO_BIN_EXE_isac"))
        .args(["plot", tmp.path().to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("manifest.json"));
}

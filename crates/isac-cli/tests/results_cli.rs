//! `isac results --quick`: the generator of docs/results.md runs end to end
//! on its shortened configuration, so it cannot rot. The page must carry
//! every section, each table's regenerate stamp, the commit and FFT-floor
//! stamps, no NaN or infinity, and the figures it links must exist.

use std::process::Command;

#[test]
fn quick_results_write_every_section_stamp_and_figure() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("docs");
    let work = tmp.path().join("work");
    let scenarios = format!("{}/../../scenarios", env!("CARGO_MANIFEST_DIR"));
    let o = Command::new(env!("CARGO_BIN_EXE_isac"))
        .args(["results", "--quick", "--out"])
        .arg(&out)
        .arg("--work")
        .arg(&work)
        .args(["--scenarios", &scenarios, "--jobs", "2"])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "isac results --quick: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let page = std::fs::read_to_string(out.join("results.md")).unwrap();

    for section in [
        "## Speed",
        "## The paper's tables beside ours",
        "## Detector characterization",
        "## Tracker presets: default vs paper",
        "## Swarm-50",
        "## Several UEs",
        "## Oracle association",
        "## Wall-clock replay",
        "## Figures",
    ] {
        assert!(page.contains(section), "no `{section}` in:\n{page}");
    }
    // One regenerate stamp per section, each opening a command block.
    assert_eq!(
        page.matches("Regenerate this table alone:\n\n```\nisac ")
            .count(),
        9,
        "{page}"
    );
    assert!(page.contains("Regenerate these figures alone:\n\n```\nisac run "));
    for cmd in [
        "isac bench phy ",
        "isac bench kernels ",
        "isac run ",
        "--links real",
        "isac campaign ",
        "--set tracker.preset=paper --vs tracker.preset=default",
        "--vs eval.oracle=own",
        "isac campaign compare ",
        "scenarios/swarm-50-multistatic.toml --seeds 1 --set scene.duration_s=6.4",
        "isac characterize ",
        "--set channel.realism.timing_walk_step_s=0",
        "isac plot ",
        "--seeds 2",
    ] {
        assert!(page.contains(cmd), "no `{cmd}` in the stamps:\n{page}");
    }
    assert!(page.contains("Commit `"), "{page}");
    assert!(page.contains("isac results --out"), "{page}");
    assert!(page.contains(" --quick"), "{page}");
    // The FFT floor stamp is a measured, positive number of ms.
    let floor = page
        .split("FFT floor of this machine in this call: ")
        .nth(1)
        .and_then(|r| r.split(" ms").next())
        .and_then(|v| v.parse::<f64>().ok())
        .unwrap_or_else(|| panic!("no FFT floor stamp in:\n{page}"));
    assert!(floor > 0.0, "{floor}");
    // The per-kernel table: every criterion bench's case, each a finite,
    // positive multiple of the FFT floor.
    let kernels: Vec<&str> = page
        .lines()
        .skip_while(|l| !l.starts_with("| kernel | criterion bench |"))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .collect();
    assert_eq!(kernels.len(), 22, "{page}");
    for row in &kernels {
        let ratio = row
            .trim_end_matches(" |")
            .rsplit("| ")
            .next()
            .and_then(|v| v.strip_suffix('x'))
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or_else(|| panic!("no ratio in `{row}`"));
        assert!(ratio.is_finite() && ratio > 0.0, "{row}");
    }
    assert!(page.contains("| tracker step/jpda/50 |"), "{page}");
    // Ratios only: every stage cost of the speed table is `N.NNx`.
    assert!(page.contains("x |"), "{page}");
    let lower = page.to_lowercase();
    assert!(!lower.contains("nan"), "NaN in:\n{page}");
    assert!(
        !lower.contains("inf |") && !lower.contains(" inf"),
        "{page}"
    );
    // The paper's values sit beside ours.
    assert!(page.contains("41.5 ± 5.5"), "{page}");

    // Every figure the page links exists, and the README's one among them.
    let mut linked = 0;
    for part in page.split("](figures/").skip(1) {
        let name = part.split(')').next().unwrap();
        let path = out.join("figures").join(name);
        assert!(path.is_file(), "{} is linked but missing", path.display());
        linked += 1;
    }
    assert!(linked >= 5, "{linked} figures linked:\n{page}");
    assert!(out.join("figures/track_overlay.png").is_file());

    // A second call replaces its own scratch directory; a foreign one is refused.
    std::fs::write(tmp.path().join("foreign.txt"), "keep").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_isac"))
        .args(["results", "--quick", "--out"])
        .arg(&out)
        .arg("--work")
        .arg(tmp.path())
        .args(["--scenarios", &scenarios])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--work") && err.contains("not made by"),
        "{err}"
    );
    assert!(tmp.path().join("foreign.txt").is_file());
}

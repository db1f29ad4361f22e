//! One engine: no product code outside `isac_pipeline::engine` steps the
//! chain's stages CPI after CPI. Every call of a stage's per-CPI entry point
//! (the channel's synthesis, the PHY's `process`, the tracker's `step`) is
//! in the engine, in the stage's own crate, or in a place listed here with
//! the reason it is not a loop of its own.

use std::path::{Path, PathBuf};

/// A stage's per-CPI entry point, as it is called.
const CALLS: &[&str] = &[
    ".synthesize(",
    ".synthesize_configured(",
    "phy.process(",
    "tracker.step(",
    ".step_time(",
];

/// Where those calls may be (a path prefix under the repository), and why.
const ALLOWED: &[(&str, &str)] = &[
    ("crates/isac-pipeline/src/engine/", "the engine"),
    ("crates/isac-channel/src/", "the channel stage itself"),
    ("crates/isac-phy/src/", "the PHY stage itself"),
    ("crates/isac-tracker/src/", "the tracker itself"),
    (
        "crates/isac-experiment/src/oracle.rs",
        "a TrackStage (one tracker per target) the engine steps",
    ),
    (
        "crates/isac-experiment/src/wall.rs",
        "a TrackStage (the wall-clock polls between CPIs) the engine steps",
    ),
    (
        "crates/isac-cli/src/bench_cmd.rs",
        "one CPI synthesized for `isac bench phy`",
    ),
    (
        "python/src/stages.rs",
        "one CPI per call of the Python stage objects; the loop is the user's",
    ),
];

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The product part of a source file: up to its `#[cfg(test)]` module.
fn product(src: &str) -> &str {
    src.find("#[cfg(test)]").map_or(src, |k| &src[..k])
}

/// `(line, call)` of every stage call in `src`.
fn calls(src: &str) -> Vec<(usize, &'static str)> {
    let mut found = Vec::new();
    for (n, line) in product(src).lines().enumerate() {
        let code = line.split("//").next().unwrap_or("");
        for c in CALLS {
            if code.contains(c) {
                found.push((n + 1, *c));
            }
        }
    }
    found
}

#[test]
fn no_stage_is_stepped_outside_the_engine() {
    let root = repo();
    let mut files = Vec::new();
    for dir in ["crates", "python/src"] {
        sources(&root.join(dir), &mut files);
    }
    let mut strays = Vec::new();
    let mut seen_in_engine = 0;
    for f in &files {
        let rel = f.strip_prefix(&root).unwrap().to_string_lossy().to_string();
        if !rel.contains("/src/") {
            continue; // tests, benches, examples
        }
        let src = std::fs::read_to_string(f).unwrap();
        for (line, call) in calls(&src) {
            if rel.starts_with(ALLOWED[0].0) {
                seen_in_engine += 1;
            }
            if !ALLOWED.iter().any(|(p, _)| rel.starts_with(p)) {
                strays.push(format!("{rel}:{line}: `{call}`"));
            }
        }
    }
    assert!(
        seen_in_engine >= 3,
        "the engine's own stage calls were not found: the check is blind"
    );
    assert!(
        strays.is_empty(),
        "stages stepped outside the engine (drive isac_pipeline::engine::Chain instead):\n{}",
        strays.join("\n")
    );
}

#[test]
fn the_check_sees_a_call_and_skips_comments_and_tests() {
    let src = "fn f() {\n    let r = phy.process(&frame, t);\n    // tracker.step(t, r)\n}\n\
               #[cfg(test)]\nmod tests { fn g() { tracker.step(t, r); } }\n";
    assert_eq!(calls(src), vec![(2, "phy.process(")]);
}

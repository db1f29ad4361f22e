//! The reference scenarios, embedded in every binary that links this crate
//! so that `isac run paper-3uav` works from any directory: a scenario
//! argument is a file when one exists at that path, else the name of an
//! embedded scene (with or without `scenarios/` and `.toml`). [`load`] is
//! the one entry point that takes such an argument.

use crate::{Scenario, ScenarioError};
use std::path::Path;

/// One embedded scenario.
#[derive(Debug, Clone, Copy)]
pub struct Embedded {
    /// Its name (the file stem under `scenarios/`).
    pub name: &'static str,
    /// The TOML text, as in the repository when the binary was built.
    pub toml: &'static str,
}

macro_rules! scene {
    ($n:literal) => {
        Embedded {
            name: $n,
            toml: include_str!(concat!("../../../scenarios/", $n, ".toml")),
        }
    };
}

/// Every scenario of `scenarios/`.
pub const EMBEDDED: &[Embedded] = &[
    scene!("paper-3uav"),
    scene!("paper-3uav-ideal"),
    scene!("paper-3uav-diagonal"),
    scene!("paper-3uav-diagonal-ideal"),
    scene!("paper-3uav-multistatic"),
    scene!("single-target"),
    scene!("single-target-ideal"),
    scene!("target-absent"),
    scene!("swarm-20"),
    scene!("swarm-50"),
    scene!("swarm-50-multistatic"),
    scene!("manoeuvre-1uav"),
    scene!("manoeuvre-stopgo"),
    scene!("fast-2uav"),
    scene!("hover-1uav"),
    scene!("mirror-2uav"),
    scene!("mirror-2uav-multistatic"),
];

/// The embedded scenario `arg` names: `paper-3uav`, `paper-3uav.toml` or
/// `scenarios/paper-3uav.toml`.
pub fn embedded(arg: &str) -> Option<&'static Embedded> {
    let stem = arg.strip_prefix("scenarios/").unwrap_or(arg);
    let stem = stem.strip_suffix(".toml").unwrap_or(stem);
    EMBEDDED.iter().find(|e| e.name == stem)
}

/// The `description = "..."` line of an embedded scenario.
pub fn description(e: &Embedded) -> String {
    toml::from_str::<toml::Table>(e.toml)
        .ok()
        .and_then(|t| t.get("description")?.as_str().map(String::from))
        .unwrap_or_default()
}

/// The names of every embedded scenario, in [`EMBEDDED`] order.
pub fn names() -> Vec<&'static str> {
    EMBEDDED.iter().map(|e| e.name).collect()
}

/// The text of scenario `arg`: the file when it exists, else the embedded
/// scene of that name. Errors list the embedded names.
pub fn scenario_text(arg: &str) -> Result<String, ScenarioError> {
    if Path::new(arg).is_dir() {
        return Err(ScenarioError::Io {
            file: arg.to_string(),
            source: std::io::Error::other(
                "is a directory, not a scenario file (TOML); `isac scenarios` lists the embedded ones",
            ),
        });
    }
    if Path::new(arg).is_file() {
        return std::fs::read_to_string(arg).map_err(|source| ScenarioError::Io {
            file: arg.to_string(),
            source,
        });
    }
    match embedded(arg) {
        Some(e) => Ok(e.toml.to_string()),
        None => Err(ScenarioError::NotFound {
            arg: arg.to_string(),
            embedded: names().join(", "),
        }),
    }
}

/// Where scenario `arg` is read from: `arg` itself when it is a file,
/// `embedded:NAME` when the embedded scene is used (what a manifest records).
pub fn origin(arg: &str) -> String {
    match embedded(arg) {
        Some(e) if !Path::new(arg).is_file() => format!("embedded:{}", e.name),
        _ => arg.to_string(),
    }
}

/// Whether `arg` was written as a path (a directory part or `.toml`) that
/// does not exist, so that the embedded scene of its name stands in for it.
pub fn stands_in_for_missing_file(arg: &str) -> bool {
    (arg.contains('/') || arg.ends_with(".toml"))
        && !Path::new(arg).exists()
        && embedded(arg).is_some()
}

/// Load scenario `arg` (a file, or the name of an embedded one) with
/// `--set` overrides, returning it and its source text (`arg` names it in
/// errors and is the file name the scenario records).
pub fn load(arg: &str, overrides: &crate::Overrides) -> Result<(Scenario, String), ScenarioError> {
    if stands_in_for_missing_file(arg) {
        tracing::warn!(
            "{arg} does not exist: using the scenario of that name embedded in this binary \
             (the manifest records {})",
            origin(arg)
        );
    }
    let text = scenario_text(arg)?;
    let s = Scenario::from_toml_str(&text, arg, overrides)?;
    Ok((s, text))
}

/// [`load`], or, given `text`, that TOML text under the name `arg` (a
/// library caller's scenario, or a campaign's recorded source, that has no
/// file to read).
pub fn load_or_text(
    arg: &str,
    text: Option<&str>,
    overrides: &crate::Overrides,
) -> Result<(Scenario, String), ScenarioError> {
    match text {
        Some(t) => Ok((Scenario::from_toml_str(t, arg, overrides)?, t.to_string())),
        None => load(arg, overrides),
    }
}

/// What a manifest records as the origin of [`load_or_text`]'s scenario:
/// `text:ARG` for text, else [`origin`].
pub fn origin_or_text(arg: &str, text: Option<&str>) -> String {
    match text {
        Some(_) => format!("text:{arg}"),
        None => origin(arg),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_embedded_scene_validates_and_is_found_by_each_spelling() {
        for e in EMBEDDED {
            let (s, text) = load(e.name, &crate::Overrides::default()).unwrap();
            assert_eq!(text, e.toml);
            assert_eq!(s.name, e.name, "the file stem is the scenario name");
            assert!(!description(e).is_empty());
        }
        for a in ["paper-3uav", "paper-3uav.toml", "scenarios/paper-3uav.toml"] {
            assert_eq!(embedded(a).map(|e| e.name), Some("paper-3uav"));
        }
        assert_eq!(origin("paper-3uav"), "embedded:paper-3uav");
        // (The test runs in the crate's directory: no scenarios/ here.)
        assert!(stands_in_for_missing_file("scenarios/paper-3uav.toml"));
        assert!(!stands_in_for_missing_file("paper-3uav"));
        let d = scenario_text(env!("CARGO_MANIFEST_DIR"))
            .unwrap_err()
            .to_string();
        assert!(d.contains("is a directory"), "{d}");
        let e = scenario_text("no-such-scene").unwrap_err().to_string();
        assert!(
            e.contains("paper-3uav") && e.contains("isac scenarios"),
            "{e}"
        );
    }
}

//! The `testkit` features (this crate's throwaway servers, isac-e2's
//! vectors) are for dev-dependencies only: no member's normal or build
//! dependency, no workspace dependency and no other feature may enable one,
//! so harness code cannot slide back into the `isac` binary. `.ci/run`
//! checks the resolved tree (`cargo tree -e normal,build,features`); this
//! test reads the manifests so `cargo test` catches it first.

use std::path::{Path, PathBuf};
use toml::Value;

const FEATURE: &str = "testkit";

/// Whether one dependency entry (`"1"` or `{ features = [...] }`) turns the
/// feature on.
fn enables_testkit(dep: &Value) -> bool {
    dep.get("features")
        .and_then(Value::as_array)
        .is_some_and(|fs| fs.iter().any(|f| f.as_str() == Some(FEATURE)))
}

/// `table.section.<name>` entries that enable the feature, as messages.
fn offending_deps(origin: &str, table: &Value, section: &str, out: &mut Vec<String>) {
    if let Some(deps) = table.get(section).and_then(Value::as_table) {
        for (name, dep) in deps {
            if enables_testkit(dep) {
                out.push(format!("{origin}: [{section}] {name} enables {FEATURE}"));
            }
        }
    }
}

fn manifest(path: &Path) -> Value {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    text.parse::<toml::Table>()
        .map(Value::Table)
        .unwrap_or_else(|e| panic!("{} is not TOML: {e}", path.display()))
}

fn member_manifests() -> Vec<PathBuf> {
    let crates = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut out: Vec<PathBuf> = std::fs::read_dir(&crates)
        .unwrap()
        .flatten()
        .map(|e| e.path().join("Cargo.toml"))
        .filter(|p| p.is_file())
        .collect();
    out.sort();
    out
}

/// Everything in one member manifest that would put a harness in a
/// product build.
fn offences(origin: &str, m: &Value) -> Vec<String> {
    let mut out = Vec::new();
    offending_deps(origin, m, "dependencies", &mut out);
    offending_deps(origin, m, "build-dependencies", &mut out);
    if let Some(targets) = m.get("target").and_then(Value::as_table) {
        for (cfg, t) in targets {
            offending_deps(
                &format!("{origin} (target {cfg})"),
                t,
                "dependencies",
                &mut out,
            );
        }
    }
    if let Some(features) = m.get("features").and_then(Value::as_table) {
        for (name, list) in features {
            if name == FEATURE {
                continue;
            }
            let pulls = list.as_array().is_some_and(|l| {
                l.iter()
                    .filter_map(Value::as_str)
                    .any(|f| f == FEATURE || f.rsplit_once('/').is_some_and(|(_, x)| x == FEATURE))
            });
            if pulls {
                out.push(format!("{origin}: feature {name:?} enables {FEATURE}"));
            }
        }
    }
    out
}

#[test]
fn no_normal_dependency_enables_a_testkit() {
    let manifests = member_manifests();
    assert!(
        manifests.len() > 10,
        "found only {} member manifests",
        manifests.len()
    );
    let mut found = Vec::new();
    for p in &manifests {
        found.extend(offences(&p.display().to_string(), &manifest(p)));
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../Cargo.toml");
    if let Some(ws) = manifest(&root).get("workspace") {
        offending_deps("workspace", ws, "dependencies", &mut found);
    }
    assert!(found.is_empty(), "{}", found.join("\n"));
}

#[test]
fn the_check_sees_each_way_of_enabling_it() {
    let m: Value = Value::Table(
        r#"
        [dependencies]
        a = { path = "../a", features = ["testkit"] }
        ok = { path = "../ok", features = ["serde"] }
        [build-dependencies]
        b = { path = "../b", features = ["testkit"] }
        [target.'cfg(unix)'.dependencies]
        c = { path = "../c", features = ["testkit"] }
        [dev-dependencies]
        d = { path = "../d", features = ["testkit"] }
        [features]
        default = ["e/testkit"]
        testkit = ["f/testkit"]
        "#
        .parse::<toml::Table>()
        .unwrap(),
    );
    let found = offences("m", &m);
    assert_eq!(
        found,
        [
            "m: [dependencies] a enables testkit",
            "m: [build-dependencies] b enables testkit",
            "m (target cfg(unix)): [dependencies] c enables testkit",
            "m: feature \"default\" enables testkit",
        ],
        "dev-dependencies and the testkit feature itself may name it"
    );
}

//! A golden end-to-end run: 20 CPIs (12.8 s) of the paper scene, seed 1,
//! scored, compared with the checked-in `summary.json`. A refactor that
//! changes any result fails here. Tolerance: counts and strings exact,
//! numbers within 1e-9 relative (or 1e-9 absolute near zero), which admits
//! only last-bits floating-point reassociation.
//!
//! After an intended change of results, regenerate with
//! `ISAC_BLESS=1 cargo test -p isac-pipeline --test golden` and say why in
//! the commit.

use isac_pipeline::run::{run, RunOptions};
use serde_json::Value;

const GOLDEN: &str = "tests/data/golden-paper-3uav-12.8s-seed1.summary.json";

fn compare(path: &str, got: &Value, want: &Value, errors: &mut Vec<String>) {
    match (got, want) {
        (Value::Object(g), Value::Object(w)) => {
            for k in w.keys().chain(g.keys().filter(|k| !w.contains_key(*k))) {
                match (g.get(k), w.get(k)) {
                    (Some(a), Some(b)) => compare(&format!("{path}.{k}"), a, b, errors),
                    (None, _) => errors.push(format!("{path}.{k}: missing")),
                    (_, None) => errors.push(format!("{path}.{k}: not in the golden file")),
                }
            }
        }
        (Value::Array(g), Value::Array(w)) => {
            if g.len() != w.len() {
                errors.push(format!("{path}: {} entries, golden {}", g.len(), w.len()));
            }
            for (i, (a, b)) in g.iter().zip(w).enumerate() {
                compare(&format!("{path}[{i}]"), a, b, errors);
            }
        }
        (Value::Number(a), Value::Number(b)) => {
            let (a, b) = (
                a.as_f64().unwrap_or(f64::NAN),
                b.as_f64().unwrap_or(f64::NAN),
            );
            let tol = 1e-9 * b.abs().max(1.0);
            if (a - b).abs() > tol {
                errors.push(format!("{path}: {a} vs golden {b}"));
            }
        }
        (a, b) if a == b => {}
        (a, b) => errors.push(format!("{path}: {a} vs golden {b}")),
    }
}

#[test]
fn a_short_seeded_run_reproduces_its_golden_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = run(&RunOptions {
        scenario_file: format!(
            "{}/../../scenarios/paper-3uav.toml",
            env!("CARGO_MANIFEST_DIR")
        ),
        scenario_text: None,
        overrides: isac_scenario::Overrides::parse(&["scene.duration_s=12.8"]).unwrap(),
        seed: 1,
        out_dir: Some(dir.path().join("run")),
        progress: false,
        e2: Default::default(),
        c2: Default::default(),
        pd_curve: None,
        force: false,
        budget: Default::default(),
        threads: 1,
    })
    .unwrap();
    let text = std::fs::read_to_string(out.dir.join("summary.json")).unwrap();
    let golden_path = format!("{}/{GOLDEN}", env!("CARGO_MANIFEST_DIR"));
    let mut got: Value = serde_json::from_str(&text).unwrap();
    // The run's own speed is wall-clock, not a result.
    if let Some(o) = got.as_object_mut() {
        o.remove("realtime_factor");
        o.remove("stage_ms_per_cpi");
    }
    if std::env::var_os("ISAC_BLESS").is_some() {
        let blessed = serde_json::to_string_pretty(&got).unwrap() + "\n";
        std::fs::write(&golden_path, blessed).unwrap();
    }
    let want: Value = serde_json::from_str(
        &std::fs::read_to_string(&golden_path).expect("golden file (ISAC_BLESS=1 writes it)"),
    )
    .unwrap();
    let mut errors = Vec::new();
    compare("summary", &got, &want, &mut errors);
    assert!(
        errors.is_empty(),
        "{} differences:\n{}",
        errors.len(),
        errors.join("\n")
    );
}

#[test]
fn the_comparator_catches_a_changed_number_and_a_missing_key() {
    let want: Value = serde_json::json!({"a": 1.0, "b": {"c": [1, 2]}, "s": "x"});
    let mut errors = Vec::new();
    compare("s", &want, &want, &mut errors);
    assert!(errors.is_empty());
    let got: Value = serde_json::json!({"a": 1.0 + 1e-6, "b": {"c": [1]}, "s": "x"});
    compare("s", &got, &want, &mut errors);
    assert_eq!(errors.len(), 2, "{errors:?}");
}

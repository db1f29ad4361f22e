//! The run report (`summary.json`) is typed all the way down: no type it is
//! built from holds a `serde_json::Value` (or a JSON map) that a reader
//! would have to pick apart by key.

use std::path::Path;

/// Every type `RunReport` serializes, by the file that defines it.
const REPORT_TYPES: &[(&str, &[&str])] = &[
    ("isac-pipeline/src/report.rs", &["RunReport", "RunBlocks"]),
    (
        "isac-pipeline/src/engine/parts.rs",
        &["TrackerCounters", "RestartingCounters", "OracleCounts"],
    ),
    ("isac-eval/src/section.rs", &["Oracle"]),
    ("isac-record/src/speed.rs", &["StageMs", "Speed"]),
    ("isac-pipeline/src/report.rs", &["LiveReport"]),
    ("isac-pipeline/src/options.rs", &["Links"]),
    ("isac-pipeline/src/export.rs", &["StoreOut"]),
    ("isac-store/src/limits.rs", &["StoreClock"]),
    (
        "isac-eval/src/summary.rs",
        &[
            "Summary",
            "GospaSummary",
            "TargetSummary",
            "TrackQuality",
            "TrackQualitySummary",
            "Counts",
        ],
    ),
    ("isac-eval/src/consistency.rs", &["Consistency"]),
    (
        "isac-tracker/src/lifecycle.rs",
        &["TrackerStats", "StepCounts"],
    ),
    ("isac-e2/src/stats.rs", &["E2Summary"]),
    (
        "isac-sapient/src/report.rs",
        &["SapientReport", "SapientBlock"],
    ),
    (
        "isac-sapient/src/summary.rs",
        &["FusionSummary", "ValidationError"],
    ),
];

/// The body of `pub struct NAME` / `pub enum NAME` in `src`: from its
/// opening line to the first line that is a lone `}`.
fn body<'a>(src: &'a str, name: &str) -> Option<&'a str> {
    let start = [format!("pub struct {name} "), format!("pub enum {name} ")]
        .iter()
        .find_map(|h| src.find(h.as_str()))?;
    let end = src[start..].find("\n}\n")? + start;
    Some(&src[start..end])
}

#[test]
fn no_report_type_holds_a_json_value() {
    let crates = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    for (file, types) in REPORT_TYPES {
        let src =
            std::fs::read_to_string(crates.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        for name in *types {
            let b =
                body(&src, name).unwrap_or_else(|| panic!("{file}: no `pub struct/enum {name}`"));
            for bad in ["Value", "serde_json::Map", "serde_json::"] {
                assert!(
                    !b.contains(bad),
                    "{file}: `{name}` holds `{bad}`: the run report must be typed"
                );
            }
        }
    }
}

#[test]
fn the_check_sees_a_value_where_there_is_one() {
    let src = "pub struct Block {\n    pub extra: serde_json::Value,\n}\n";
    assert!(body(src, "Block").unwrap().contains("Value"));
    assert!(body(src, "Other").is_none());
}

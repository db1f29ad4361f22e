//! `isac report`: `report.md` of a run (or replay) directory or of a
//! campaign directory, with the tracker each arm ran.

use super::CampaignSpec;
use anyhow::{Context, Result};
use isac_eval::{report_markdown, CampaignSummary, ReportOptions, ReportSource, Summary};
use isac_scenario::Overrides;
use std::fs;
use std::path::{Path, PathBuf};

/// What `isac report` wrote.
#[derive(Debug, Clone)]
pub struct ReportOutput {
    /// `DIR/report.md`.
    pub path: PathBuf,
    /// `run` or `campaign`.
    pub kind: &'static str,
    /// The markdown.
    pub markdown: String,
}

/// `preset` and the `tracker.*` keys among `overrides` (the tracker a
/// report's arm ran), e.g. `paper + tracker.association.kind=jpda`.
fn tracker_label(preset: &str, overrides: &[String]) -> String {
    let keys: Vec<&str> = overrides
        .iter()
        .map(String::as_str)
        .filter(|o| o.starts_with("tracker.") && !o.starts_with("tracker.preset="))
        .collect();
    if keys.is_empty() {
        preset.to_string()
    } else {
        format!("{preset} + {}", keys.join(" "))
    }
}

/// The tracker of a campaign arm run with `overrides`: the scenario read
/// again from its recorded source (`None` if it no longer reads).
fn arm_tracker(spec: &CampaignSpec, overrides: &Overrides) -> Option<String> {
    // `eval.*` keys rescore a replay; the arm's tracker is the scene's.
    let scene = overrides.filter(|k| !k.starts_with("eval."));
    let s =
        isac_scenario::Scenario::from_toml_str(&spec.scenario_source, &spec.scenario_file, &scene)
            .ok()?;
    let preset = serde_json::to_value(s.tracker.preset).ok()?;
    Some(tracker_label(preset.as_str()?, &overrides.texts()))
}

/// Write `DIR/report.md` for a run (or replay) directory or a campaign directory.
pub fn write_report(dir: &Path) -> Result<ReportOutput> {
    isac_record::check_complete(dir)?;
    let sp = dir.join(isac_record::RunFile::Summary.name());
    let text = fs::read_to_string(&sp).with_context(|| format!("{}: cannot read", sp.display()))?;
    let value: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{}: line {}: {e}", sp.display(), e.line()))?;
    let is_campaign = value.get("metrics").is_some() && value.get("runs").is_some();
    let parse_err = |e: serde_json::Error| anyhow::anyhow!("{}: {e}", sp.display());
    let mut opts = ReportOptions {
        title: format!("isac-uav report: {}", dir.display()),
        arm_a: "ours".into(),
        // Paper values only once the scenario is known to be one of the paper's.
        paper_scenario: false,
        ..ReportOptions::default()
    };
    let (kind, markdown) = if is_campaign {
        let c: CampaignSummary = serde_json::from_value(value).map_err(parse_err)?;
        let cp = dir.join(isac_record::RunFile::Campaign.name());
        if let Ok(t) = fs::read_to_string(&cp) {
            let spec: CampaignSpec = serde_json::from_str(&t)
                .map_err(|e| anyhow::anyhow!("{}: line {}: {e}", cp.display(), e.line()))?;
            if !spec.targets.is_empty() {
                opts.targets = spec.targets.clone();
            }
            opts.paper_scenario = isac_eval::is_paper_scenario(&spec.scenario_name);
            opts.tracker_a = arm_tracker(&spec, &spec.overrides);
            if !spec.vs.is_empty() {
                opts.arm_b = format!("ours {}", spec.vs.texts().join(" "));
                let b = spec.overrides.then(&spec.vs);
                opts.tracker_b = arm_tracker(&spec, &b);
            }
        }
        (
            "campaign",
            report_markdown(ReportSource::Campaign(&c), &opts),
        )
    } else {
        let s: Summary = serde_json::from_value(value).map_err(parse_err)?;
        let mp = dir.join(isac_record::RunFile::Manifest.name());
        if let Ok(t) = fs::read_to_string(&mp) {
            let m: serde_json::Value = serde_json::from_str(&t)
                .map_err(|e| anyhow::anyhow!("{}: line {}: {e}", mp.display(), e.line()))?;
            opts.paper_scenario = m
                .pointer("/scenario/name")
                .and_then(|v| v.as_str())
                .is_some_and(isac_eval::is_paper_scenario);
            if let Some(ts) = m.pointer("/scenario/targets").and_then(|v| v.as_array()) {
                let names: Vec<String> = ts
                    .iter()
                    .filter_map(|t| t.get("name").and_then(|n| n.as_str()).map(String::from))
                    .collect();
                if !names.is_empty() {
                    opts.targets = names;
                }
            }
            let overrides: Vec<String> = m
                .get("overrides")
                .and_then(|o| serde_json::from_value(o.clone()).ok())
                .unwrap_or_default();
            opts.tracker_a = m
                .pointer("/stages/tracker/preset")
                .and_then(|p| p.as_str())
                .map(|p| tracker_label(p, &overrides));
            if let Some(tl) = m
                .pointer("/replay/settings/timeline")
                .and_then(|v| v.as_str())
            {
                opts.arm_a = format!("ours ({tl} replay)");
            }
        }
        ("run", report_markdown(ReportSource::Run(&s), &opts))
    };
    let path = dir.join(isac_record::RunFile::Report.name());
    fs::write(&path, &markdown).with_context(|| format!("{}: cannot write", path.display()))?;
    Ok(ReportOutput {
        path,
        kind,
        markdown,
    })
}

//! The printed end of a run: its metric table, its links' lines and what it
//! failed to deliver. Shared by `isac run`, `isac live` and the dashboard
//! commands, so none of them imports another's command module.

use isac_eval::Summary;
use isac_pipeline::report::RunBlocks;

/// What a run failed to deliver: its links' losses ([`link_failures`]) and
/// the sinks it gave up mid-run (`sinks_failed` in `summary.json`).
pub fn run_failures(o: &isac_pipeline::run::RunOutput) -> Option<String> {
    let mut out: Vec<String> = link_failures(&o.blocks).into_iter().collect();
    for f in &o.sinks_failed {
        out.push(format!(
            "{} failed at CPI {} and lost {} track writes",
            f.sink, f.at_cpi, f.writes_lost
        ));
    }
    (!out.is_empty()).then(|| out.join("; "))
}

fn opt(v: Option<f64>, unit: &str) -> String {
    match v {
        Some(x) if unit == "%" => format!("{:.1} %", 100.0 * x),
        // A ratio, printed as the paper and the summary line print it.
        Some(x) if unit.is_empty() => format!("{x:.3}"),
        Some(x) => format!("{x:.2} {unit}"),
        None => "-".into(),
    }
}

/// A short metric table of a run.
pub fn metric_table(s: &Summary) -> String {
    let rows = [
        ("GOSPA (mean)", opt(s.gospa.mean_m, "m")),
        ("coverage", opt(s.coverage, "%")),
        ("continuity", opt(s.continuity, "%")),
        ("IDF1", opt(s.idf1, "")),
        ("horizontal RMSE", opt(s.horizontal_rmse_m, "m")),
        ("altitude RMSE", opt(s.altitude_rmse_m, "m")),
        ("identity switches", s.identity_switches.to_string()),
        (
            "mostly tracked / partly / lost",
            format!(
                "{} / {} / {}",
                s.mostly_tracked, s.partly_tracked, s.mostly_lost
            ),
        ),
    ];
    let mut out = String::new();
    for (k, v) in rows {
        out.push_str(&format!("  {k:<32} {v:>12}\n"));
    }
    out
}

/// What a run's links failed to deliver, if anything: the C2's errors and
/// the reports it never got, CPIs the E2 link lost. The run directory is
/// written either way; the exit code says so.
pub fn link_failures(s: &RunBlocks) -> Option<String> {
    let mut out = Vec::new();
    let (errors, dropped) = s
        .sapient_finished()
        .map_or((0, 0), |b| (b.errors, b.dropped));
    if errors > 0 {
        out.push(format!("the C2 reported {errors} SAPIENT errors"));
    }
    if dropped > 0 {
        out.push(format!("{dropped} SAPIENT reports were never delivered"));
    }
    let lost = s.e2.as_ref().map_or(0, |e| e.lost_cpis);
    if lost > 0 {
        out.push(format!("the E2 link lost {lost} CPIs"));
    }
    (!out.is_empty()).then(|| out.join("; "))
}

/// The tracker, E2 and SAPIENT lines of a run's closing report (each
/// absent when its block is: a rescoring, a link that was off).
pub fn link_lines(s: &RunBlocks) -> String {
    let mut out = String::new();
    if let Some(t) = s
        .tracker
        .as_ref()
        .and_then(|t| t.tracker())
        .map(|t| t.tracks)
    {
        out += &format!(
            "tracker: born {}, confirmed {}, deleted {}, inexact associations {} (track-CPIs an associator approximated), MHT branch budget hits {}, search budget hits {}\n",
            t.born,
            t.confirmed,
            t.deleted,
            t.inexact_associations,
            t.mht_branch_limited,
            t.mht_search_limited
        );
    }
    if let Some(e2) = &s.e2 {
        let line = serde_json::to_string(e2).unwrap_or_default();
        out += &format!("e2: {line}\n");
    }
    if let Some(sp) = s.sapient_finished() {
        out += &format!(
            "sapient: registrations {}, detection reports {} of {} produced, status reports {}, errors {}, object ids {}, dropped {}; validation errors at the fusion node {}\n",
            sp.registrations,
            sp.detection_reports,
            sp.produced,
            sp.status_reports,
            sp.errors,
            sp.object_ids,
            sp.dropped,
            // An external C2's validation is its own: not known here.
            sp.fusion_node
                .as_ref()
                .map_or("null".to_string(), |f| f.validation_error_count.to_string())
        );
    }
    out
}

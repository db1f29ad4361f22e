//! The run's one-line track summary, rendered from a [`Summary`].

use crate::summary::Summary;

fn opt(v: Option<f64>, dp: usize) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.dp$}"),
        _ => "-".to_string(),
    }
}

/// One line naming the set-level numbers, every track swap (with the truths
/// the track moved between) and every target never tracked, e.g.
/// `tracks: GOSPA 14.14 m (loc 0.00, missed 14.14, false 0.00; with switching 14.14), IDF1 0.667,
/// identifiers/target 1.00, switches 0, coverage 50.0 %, swaps 1 (track 1: UAV-A -> UAV-C),
/// never tracked: UAV-B`. Undefined values print as `-`.
pub fn summary_line(s: &Summary) -> String {
    let g = &s.gospa;
    let mut line = format!(
        "tracks: GOSPA {} m (loc {}, missed {}, false {}; with switching {}), IDF1 {}, \
         identifiers/target {}, switches {}, coverage {}",
        opt(g.mean_m, 2),
        opt(g.localisation_m, 2),
        opt(g.missed_m, 2),
        opt(g.false_m, 2),
        opt(g.mean_with_switching_m, 2),
        opt(s.idf1, 3),
        opt(s.identifiers_per_target, 2),
        s.identity_switches,
        match s.coverage {
            // A fraction in %, as every table of the run prints it.
            Some(c) if c.is_finite() => format!("{:.1} %", 100.0 * c),
            _ => "-".to_string(),
        },
    );
    let q = &s.track_quality;
    let swapped: Vec<String> = q
        .tracks
        .iter()
        .filter(|t| t.swaps > 0)
        .map(|t| format!("track {}: {}", t.id, t.truths.join(" -> ")))
        .collect();
    line.push_str(&format!(", swaps {}", q.swaps));
    if !swapped.is_empty() {
        line.push_str(&format!(" ({})", swapped.join("; ")));
    }
    if !q.never_tracked.is_empty() {
        line.push_str(&format!(", never tracked: {}", q.never_tracked.join(", ")));
    }
    line
}

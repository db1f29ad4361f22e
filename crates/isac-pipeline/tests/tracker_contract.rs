//! Contract test (issue 5): the same recorded 3-UAV detections, from one run of
//! channel -> PHY on scenarios/paper-3uav-ideal.toml (seed 1; regenerate with
//! `isac run scenarios/paper-3uav-ideal.toml --out DIR` and copy detections.jsonl and
//! truth.csv), through every association. Each must accept every report,
//! publish well-formed records with monotonic identifiers, and track the
//! well-sited UAV-A.

use isac_pipeline::run::score_run;
use isac_record::read_reports;
use isac_record::read_truth_csv;
use isac_scenario::catalog::load;
use isac_scenario::Overrides;
use isac_tracker::Tracker;
use std::collections::BTreeSet;
use std::path::Path;

fn data(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

#[test]
fn gnn_pda_jpda_on_the_same_recorded_detections() {
    let scenario_file = format!(
        "{}/../../scenarios/paper-3uav-ideal.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let reports = read_reports(&data("paper-3uav-seed1.detections.jsonl")).unwrap();
    let truth = read_truth_csv(
        &std::fs::read_to_string(data("paper-3uav-seed1.truth.csv")).unwrap(),
        "truth.csv",
    )
    .unwrap();
    assert_eq!(reports.len(), 65);
    // Missing every target in every CPI costs sqrt(c^2/2 * 3) = 24.5 m of GOSPA.
    let all_missed = (20.0f64.powi(2) / 2.0 * 3.0).sqrt();
    for assoc in ["gnn", "pda", "jpda"] {
        let (s, _) = load(
            &scenario_file,
            &Overrides::parse(&[format!("tracker.association={assoc}")]).unwrap(),
        )
        .unwrap();
        let mut tracker = Tracker::new(&s.tracker).unwrap();
        let mut records = Vec::new();
        let mut seen: BTreeSet<u64> = BTreeSet::new();
        let mut retired: BTreeSet<u64> = BTreeSet::new();
        let mut prev: BTreeSet<u64> = BTreeSet::new();
        for r in &reports {
            let out = tracker.step(r.t, r).unwrap();
            let now: BTreeSet<u64> = out.iter().map(|t| t.id).collect();
            for id in &now {
                assert!(!retired.contains(id), "{assoc}: identifier {id} recycled");
                if !seen.contains(id) {
                    assert!(
                        seen.iter().all(|s| s < id),
                        "{assoc}: identifier {id} not monotonic"
                    );
                    seen.insert(*id);
                }
            }
            retired.extend(prev.difference(&now).copied());
            prev = now;
            for t in &out {
                assert!(
                    t.state.iter().all(|v| v.is_finite()),
                    "{assoc}: non-finite state"
                );
                for i in 0..6 {
                    assert!(t.covariance[i][i] > 0.0, "{assoc}: covariance diagonal");
                    for j in 0..6 {
                        let (a, b) = (t.covariance[i][j], t.covariance[j][i]);
                        assert!(
                            (a - b).abs() <= 1e-9 * (1.0 + a.abs()),
                            "{assoc}: asymmetric"
                        );
                    }
                }
            }
            records.extend(out);
        }
        let sum = score_run(&s, &truth, &records, &reports).unwrap();
        let v = serde_json::to_value(&sum).unwrap();
        let cov_a = v["targets"]["UAV-A"]["coverage"].as_f64().unwrap();
        let gospa = v["gospa"]["mean_m"].as_f64().unwrap();
        println!(
            "{assoc}: coverage A/B/C {:.2}/{:.2}/{:.2}, GOSPA {gospa:.2} m, identifiers {}",
            cov_a,
            v["targets"]["UAV-B"]["coverage"]
                .as_f64()
                .unwrap_or(f64::NAN),
            v["targets"]["UAV-C"]["coverage"]
                .as_f64()
                .unwrap_or(f64::NAN),
            seen.len()
        );
        assert!(cov_a > 0.5, "{assoc}: UAV-A coverage {cov_a}");
        assert!(
            gospa < all_missed,
            "{assoc}: GOSPA {gospa} no better than tracking nothing"
        );
    }
}

/// The recorded reports predate `operating.nms`. Stating a window in them
/// must act exactly as configuring that window: the tracker takes the
/// report's over its own `unresolved_range_bins` / `unresolved_range_rate_bins`
/// (the path of an `isac xapp` run without a scenario).
#[test]
fn a_window_stated_in_the_reports_replaces_the_configured_one() {
    let scenario_file = format!(
        "{}/../../scenarios/paper-3uav-ideal.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let reports = read_reports(&data("paper-3uav-seed1.detections.jsonl")).unwrap();
    assert!(reports.iter().all(|r| r.operating.nms.is_none()));
    let run = |cfg: &isac_tracker::TrackerConfig, reports: &[isac_types::DetectionReport]| {
        let mut t = Tracker::new(cfg).unwrap();
        let mut out = Vec::new();
        for r in reports {
            out.extend(t.step(r.t, r).unwrap());
        }
        out
    };
    let (s, _) = load(&scenario_file, &Overrides::default()).unwrap();
    let (narrow, _) = load(
        &scenario_file,
        &Overrides::parse(&["detector.nms_range_bins=3", "detector.nms_doppler_bins=1"]).unwrap(),
    )
    .unwrap();
    assert_eq!(narrow.tracker.unresolved_range_bins, 3.0);
    let stated: Vec<_> = reports
        .iter()
        .cloned()
        .map(|mut r| {
            r.operating.nms = Some(isac_types::NmsWindow {
                range_bins: 3,
                doppler_bins: 1,
                rule: isac_types::NmsMode::LocalMax,
                lobe_margin_db: 0.0,
            });
            r
        })
        .collect();
    let configured = run(&narrow.tracker, &reports);
    assert_eq!(run(&s.tracker, &stated), configured);
    // And the window matters on these detections, so the check is not void.
    assert_ne!(run(&s.tracker, &reports), configured);
}

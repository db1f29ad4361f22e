//! Track lifetime on synthetic detections: a target that vanishes at CPI k
//! (its flight ends inside the scene) or flies out of the surveillance
//! volume has no published confirmed track from CPI k + 3 on, under the
//! default preset; the withheld track keeps its identifier for a return.

use isac_scenario::TrackerConfig;
use isac_tracker::synth::{generate, single_target, SynthConfig, SynthTarget};
use isac_tracker::volume::VolumeBox;
use isac_types::{TrackRecord, TrackStatus, Vec3};

fn confirmed(recs: &[TrackRecord]) -> Vec<u64> {
    recs.iter()
        .filter(|r| r.status == TrackStatus::Confirmed)
        .map(|r| r.id)
        .collect()
}

/// UAV-A's transit cut at `end_s`, always detected while present (so the
/// last CPI with a detection is known), no false alarms.
fn cut_transit(end_s: f64) -> (SynthConfig, Vec<SynthTarget>) {
    let mut cfg = SynthConfig::paper(1.0, 0.0, 7);
    cfg.cpis = 50;
    let mut t = single_target();
    t[0].end_s = end_s;
    (cfg, t)
}

/// The last CPI at which target 0 is present.
fn last_present(times_s: &[f64], end_s: f64) -> usize {
    times_s.iter().rposition(|t| *t <= end_s).expect("present")
}

#[test]
fn a_vanished_target_has_no_confirmed_track_three_cpis_later() {
    let end_s = 20.0;
    let (cfg, targets) = cut_transit(end_s);
    let data = generate(&cfg, &targets);
    let out = data
        .run_tracker(&TrackerConfig::default())
        .expect("valid default");
    let k = last_present(&data.times_s, end_s);
    let ids = confirmed(&out[k]);
    assert_eq!(ids.len(), 1, "one confirmed track at the last CPI: {ids:?}");
    for (j, recs) in out.iter().enumerate().skip(k + 3) {
        assert!(
            confirmed(recs).is_empty(),
            "CPI {j} (target gone after CPI {k}): {:?}",
            confirmed(recs)
        );
    }
    // The old behaviour, kept by publish_existence = 0: the track coasts
    // on under the bridge (what the rule removes).
    let mut old = TrackerConfig::default();
    if let isac_scenario::ConfirmerConfig::Existence(e) = &mut old.confirmer {
        e.publish_existence = 0.0;
    }
    let coasting = data.run_tracker(&old).expect("valid");
    assert_eq!(confirmed(&coasting[k + 3]), ids);
}

#[test]
fn a_withheld_track_returns_under_its_identifier() {
    // Detected until 20 s, unseen for four CPIs, then detected again: the
    // same target, so the same identifier, withheld only in the gap.
    let (cfg, targets) = cut_transit(f64::INFINITY);
    let mut data = generate(&cfg, &targets);
    let gap = 32..36;
    for k in gap.clone() {
        data.reports[k].detections.clear();
    }
    let out = data
        .run_tracker(&TrackerConfig::default())
        .expect("valid default");
    let before = confirmed(&out[gap.start - 1]);
    assert_eq!(before.len(), 1);
    assert!(confirmed(&out[gap.end - 1]).is_empty(), "withheld by the 4th miss");
    assert_eq!(confirmed(&out[gap.end + 1]), before, "back under its id");
    let mut t = isac_tracker::Tracker::new(&TrackerConfig::default()).expect("valid");
    for (ts, r) in data.times_s.iter().zip(&data.reports).take(gap.end) {
        t.step(*ts, r).expect("monotonic");
    }
    let stats = t.stats();
    assert!(stats.tracks.withheld_low_existence >= 1, "counted: {stats:?}");
    assert_eq!(stats.tracks.deleted, 0, "withheld, not deleted");
}

#[test]
fn a_target_leaving_the_box_has_no_confirmed_track_three_cpis_later() {
    // A box whose north face (y = 20 m) a 5 m/s transit crosses; the
    // detector still reports it beyond the face: the rule is the tracker's.
    let mut tracker = TrackerConfig::default();
    tracker.volume.bounds = Some(VolumeBox {
        x_min_m: -100.0,
        x_max_m: 100.0,
        y_min_m: -60.0,
        y_max_m: 20.0,
        z_max_m: 120.0,
    });
    let mut cfg = SynthConfig::paper(1.0, 0.0, 3);
    cfg.cpis = 40;
    let targets = vec![SynthTarget::transit(
        "fast",
        Vec3::new(27.0, -40.0, 55.0),
        Vec3::new(27.0, 60.0, 55.0),
        5.0,
        26.0,
    )];
    let data = generate(&cfg, &targets);
    let out = data.run_tracker(&tracker).expect("valid");
    let leaves = data
        .truth
        .iter()
        .position(|t| t[0].is_some_and(|(p, _): (Vec3, Vec3)| p.y > 20.0))
        .expect("crosses y = 20");
    assert!(!confirmed(&out[leaves - 1]).is_empty(), "tracked inside");
    for (j, recs) in out.iter().enumerate().skip(leaves + 3) {
        assert!(confirmed(recs).is_empty(), "CPI {j} (left at CPI {leaves})");
    }
}

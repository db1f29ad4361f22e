//! Several UEs as illuminators: one report per bistatic pair per CPI, each
//! stamped with its pair and carrying its pair's geometry; pair 1 of a
//! several-UE scene is the one-UE scene's report bit for bit; one tracker
//! fuses every pair and publishes once per CPI; what the chain cannot
//! carry is refused, naming why.

use isac_pipeline::engine::{
    Chain, ChainError, CpiSink, Quiet, Sensing, Source, StageSeconds, Threading, Tracking,
};
use isac_scenario::Scenario;
use isac_types::{DetectionReport, TrackSet};

fn scenario_path(name: &str) -> String {
    format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn load(name: &str, over: &[&str]) -> Scenario {
    let o = isac_scenario::Overrides::parse(over).expect("overrides parse");
    Scenario::load(&scenario_path(name), &o).unwrap()
}

/// The report without the fields that differ by construction: its pair
/// stamp and the wall clock.
fn comparable(r: &DetectionReport) -> serde_json::Value {
    let mut r = r.clone();
    r.pair = None;
    r.wall_s = None;
    serde_json::to_value(&r).unwrap()
}

#[test]
fn each_cpi_makes_one_report_per_pair_with_its_geometry() {
    let s = load("paper-3uav-multistatic.toml", &["scene.duration_s=3.2"]);
    assert_eq!(s.pair_count(), 3);
    let mut sensing = Sensing::new(&s, 5).unwrap();
    assert_eq!(sensing.pair_count(), 3);
    let g = s.gnb.position_m;
    for cpi in 0..s.cpi_count {
        let first = sensing.step(cpi, &mut StageSeconds::default()).unwrap();
        let others = sensing.take_pair_reports();
        let all: Vec<&DetectionReport> = std::iter::once(&first).chain(&others).collect();
        assert_eq!(all.len(), 3, "cpi {cpi}");
        for (k, r) in all.iter().enumerate() {
            assert_eq!(r.pair, Some(k as u16 + 1), "cpi {cpi}");
            assert_eq!(
                (r.cpi, r.t, r.sequence),
                (first.cpi, first.t, first.sequence)
            );
            assert_eq!(r.geometry, s.pair(k).unwrap().geometry(), "pair {}", k + 1);
            // The pair's bistatic model in closed form, for every target
            // live at the CPI: excess range |p - g| + |p - u| - |g - u| and
            // its rate (u_G + u_U) . v, from the report's own geometry.
            let u = s.ues[k].position_m;
            assert_eq!(r.geometry.ue_m, u);
            for truth in s.truth_at_cpi(cpi) {
                let (p, v) = (truth.position_m, truth.velocity_mps);
                let excess = (p - g).norm() + (p - u).norm() - (g - u).norm();
                let rate = (p - g).dot(v) / (p - g).norm() + (p - u).dot(v) / (p - u).norm();
                assert!((r.geometry.excess_range_m(p) - excess).abs() < 1e-9);
                assert!((r.geometry.range_rate_mps(p, v) - rate).abs() < 1e-12);
            }
        }
        // Taken once: nothing is handed out twice.
        assert!(sensing.take_pair_reports().is_empty());
    }
    // The pairs see one UAV at different ranges and rates.
    let truth = s.truth_at_cpi(0);
    let p = truth[0].position_m;
    let r: Vec<f64> = (0..3)
        .map(|k| s.pair(k).unwrap().geometry().excess_range_m(p))
        .collect();
    assert!(
        (r[0] - r[1]).abs() > 5.0 && (r[1] - r[2]).abs() > 1.0,
        "{r:?}"
    );
}

#[test]
fn pair_one_of_several_ues_is_the_one_ue_scene_bit_for_bit() {
    let over = ["scene.duration_s=3.2"];
    let one = load("paper-3uav.toml", &over);
    let three = load("paper-3uav-multistatic.toml", &over);
    let mut a = Sensing::new(&one, 9).unwrap();
    let mut b = Sensing::new(&three, 9).unwrap();
    let mut detections = 0;
    for cpi in 0..one.cpi_count {
        let ra = a.step(cpi, &mut StageSeconds::default()).unwrap();
        let rb = b.step(cpi, &mut StageSeconds::default()).unwrap();
        assert_eq!((ra.pair, rb.pair), (None, Some(1)));
        assert_eq!(comparable(&ra), comparable(&rb), "cpi {cpi}");
        let others = b.take_pair_reports();
        // Pairs 2 and 3 draw noise of their own: never pair 1's detections.
        for o in &others {
            assert_ne!(comparable(o), comparable(&rb), "cpi {cpi}");
        }
        detections += ra.detections.len();
    }
    assert!(detections > 0, "the compared reports detect something");
}

/// What reaches the chain's sink: each CPI's pair 1 report with its
/// tracks, and the other pairs' reports of the same CPI.
#[derive(Default)]
struct Seen {
    /// (pair 1's report, the CPI's tracks).
    cpis: Vec<(DetectionReport, Option<TrackSet>)>,
    /// The other pairs' reports, each with the number of CPIs taken before it.
    pairs: Vec<(usize, DetectionReport)>,
}

impl CpiSink for Seen {
    fn cpi(&mut self, r: &DetectionReport, t: Option<&TrackSet>) -> Result<(), ChainError> {
        self.cpis.push((r.clone(), t.cloned()));
        Ok(())
    }
    fn cpi_pairs(
        &mut self,
        first: &DetectionReport,
        others: &[DetectionReport],
        t: Option<&TrackSet>,
    ) -> Result<(), ChainError> {
        self.cpi(first, t)?;
        for r in others {
            self.pairs.push((self.cpis.len(), r.clone()));
        }
        Ok(())
    }
}

#[test]
fn one_tracker_fuses_every_pair_and_publishes_once_per_cpi() {
    let s = load("paper-3uav-multistatic.toml", &["scene.duration_s=12.8"]);
    let mut chain = Chain::new(Source::Sensing(Box::new(Sensing::new(&s, 2).unwrap())));
    chain.scenario = Some(&s);
    chain.tracking = Some(Box::new(Tracking::new(&s).unwrap()));
    let mut seen = Seen::default();
    let stats = chain.run(&mut seen, &mut Quiet).unwrap();
    let n = s.cpi_count as usize;
    assert_eq!((stats.cpis as usize, seen.cpis.len()), (n, n));
    assert_eq!(seen.pairs.len(), 2 * n);
    for (k, (r, set)) in seen.cpis.iter().enumerate() {
        assert_eq!((r.cpi, r.pair), (k as u64, Some(1)));
        let set = set.as_ref().expect("tracks every CPI");
        assert_eq!((set.cpi, set.t), (r.cpi, r.t));
        // Pairs 2 and 3 follow their CPI's pair 1, in pair order.
        let after: Vec<(u64, Option<u16>)> = seen
            .pairs
            .iter()
            .filter(|(taken, _)| *taken == k + 1)
            .map(|(_, p)| (p.cpi, p.pair))
            .collect();
        assert_eq!(after, [(r.cpi, Some(2)), (r.cpi, Some(3))]);
    }
    // The tracker read every pair's report (3 per CPI) and confirmed tracks.
    let counters = stats.tracker.expect("a tracking stage counted");
    let t = counters.tracker().expect("the multi-target tracker");
    assert_eq!(t.reports, 3 * s.cpi_count);
    assert!(t.tracks.confirmed > 0, "{t:?}");
    // The recorded run replays to the same tracks: the recorded source
    // groups each CPI's pairs as the scenario's source did.
    let mut recorded = Vec::new();
    for (k, (r, _)) in seen.cpis.iter().enumerate() {
        recorded.push(r.clone());
        recorded.extend(
            seen.pairs
                .iter()
                .filter(|(taken, _)| *taken == k + 1)
                .map(|(_, p)| p.clone()),
        );
    }
    let mut replay = Chain::new(Source::Recorded(recorded));
    replay.scenario = Some(&s);
    replay.tracking = Some(Box::new(Tracking::new(&s).unwrap()));
    let mut again = Seen::default();
    replay.run(&mut again, &mut Quiet).unwrap();
    assert_eq!(again.cpis.len(), n);
    for ((_, a), (_, b)) in seen.cpis.iter().zip(&again.cpis) {
        assert_eq!(
            serde_json::to_value(a).unwrap(),
            serde_json::to_value(b).unwrap()
        );
    }
}

#[test]
fn a_threaded_or_e2_chain_over_several_pairs_is_refused() {
    let s = load("paper-3uav-multistatic.toml", &["scene.duration_s=1.28"]);
    let mut chain = Chain::new(Source::Sensing(Box::new(Sensing::new(&s, 2).unwrap())));
    chain.tracking = Some(Box::new(Tracking::new(&s).unwrap()));
    chain.threading = Threading::StagePerThread { queue_cpis: 2 };
    let e = chain.run(&mut Seen::default(), &mut Quiet).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("several UEs") && msg.contains("--live"),
        "{msg}"
    );
}

#[test]
fn ues_separated_by_cyclic_shift_only_are_refused_naming_both() {
    let text = std::fs::read_to_string(scenario_path("paper-3uav-multistatic.toml")).unwrap();
    // UE 3 back on pair 1's symbol and comb offset, on another cyclic shift:
    // the validator accepts it (its echoes fit the shift window), the chain
    // does not model the window's leakage and refuses it.
    let shifted = text.replace("symbol = 12\n", "cyclic_shift = 4\n");
    assert_ne!(shifted, text);
    let o = isac_scenario::Overrides::default();
    let s = Scenario::from_toml_str(&shifted, "shifted.toml", &o).unwrap();
    let e = match Sensing::new(&s, 1) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("a cyclic-shift-only pair must be refused"),
    };
    assert!(
        e.contains("ue[0]")
            && e.contains("ue[2]")
            && e.contains("ue[2].cyclic_shift")
            && e.contains("cyclic shift only"),
        "{e}"
    );
}

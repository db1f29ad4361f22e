//! The track-oriented MHT: hand-computed decisions of the core (crossing,
//! budgets) and the tracker with `association = "mht"` (GNN at one scan,
//! deterministic, the field named on a bad budget).

use isac_tracker::associate::mht::{Decision, Expansion, MhtConfig, TrackTree};
use isac_tracker::synth::{generate, paper_three_uav, SynthConfig};
use isac_tracker::{AssociationConfig, AssociationKind, MhtSettings, Tracker, TrackerConfig};

fn child(parent: usize, detection: Option<usize>, w: f64) -> Expansion {
    Expansion {
        parent,
        detection,
        log_weight: w.ln(),
        tag: detection.map_or(0, |d| d + 1),
    }
}

/// Scan 1 of the crossing: tracks A (0) and B (1), detections 0 and 1,
/// missed weight 0.01. The pair looks swapped: A-d1 and B-d0 weigh 2, the
/// true A-d0 and B-d1 weigh 1. Best single-scan hypothesis: the swap,
/// ln 2 + ln 2 = 1.386 against 0 for the truth.
fn scan1() -> Vec<Vec<Expansion>> {
    let per_track = |right: usize, wrong: usize| {
        vec![
            child(0, None, 0.01),
            child(0, Some(right), 1.0),
            child(0, Some(wrong), 2.0),
        ]
    };
    vec![per_track(0, 1), per_track(1, 0)]
}

/// Scan 2: a branch that took its own target's detection at scan 1 fits
/// its detection again (weight 10); a swapped branch fits neither (0.001,
/// below its missed 0.01). Track `i`'s own detection is `i` both scans.
fn scan2(trees: &[TrackTree<()>]) -> Vec<Vec<Expansion>> {
    trees
        .iter()
        .enumerate()
        .map(|(i, tree)| {
            let mut out = Vec::new();
            for (p, b) in tree.branches.iter().enumerate() {
                let last = b.history.last().copied().flatten();
                out.push(child(p, None, 0.01));
                for d in 0..2 {
                    let w = if last == Some(i) && d == i {
                        10.0
                    } else {
                        0.001
                    };
                    out.push(child(p, Some(d), w));
                }
            }
            out
        })
        .collect()
}

fn advance(
    cfg: &MhtConfig,
    trees: &[TrackTree<()>],
    ex: Vec<Vec<Expansion>>,
    scan: u64,
) -> (Decision, Vec<TrackTree<()>>) {
    let d = cfg.decide(trees, ex, scan);
    let next = (0..trees.len())
        .map(|i| cfg.rebuild(&trees[i], &d, i, vec![(); d.survivors[i].len()]))
        .collect();
    (d, next)
}

fn chosen_detection(d: &Decision, i: usize) -> Option<usize> {
    d.children[i][d.chosen[i]].detection
}

fn roots() -> Vec<TrackTree<()>> {
    vec![TrackTree::root((), 0), TrackTree::root((), 0)]
}

const ROOMY: MhtConfig = MhtConfig {
    scans: 2,
    max_branches: 100,
    max_search_nodes: 100_000,
};

#[test]
fn single_scan_keeps_the_swap_two_scans_undo_it() {
    // N = 1: scan 1 is decided at once for the swap; at scan 2 only the
    // swapped branches exist and their best continuation is a miss.
    let one = MhtConfig { scans: 1, ..ROOMY };
    let (d1, trees) = advance(&one, &roots(), scan1(), 0);
    assert_eq!(chosen_detection(&d1, 0), Some(1), "A takes B's detection");
    assert_eq!(chosen_detection(&d1, 1), Some(0));
    assert!(trees.iter().all(|t| t.branches.len() == 1));
    let (d2, _) = advance(&one, &trees, scan2(&trees), 1);
    assert_eq!(chosen_detection(&d2, 0), None);
    assert_eq!(chosen_detection(&d2, 1), None);

    // N = 2: scan 1 stays open (all 3 x 3 branch pairs minus the shared
    // ones), the swap is still the best after scan 1 ...
    let (d1, trees) = advance(&ROOMY, &roots(), scan1(), 0);
    assert_eq!(chosen_detection(&d1, 0), Some(1));
    assert_eq!(trees[0].branches.len(), 3, "no pruning inside the window");
    // ... and scan 2 revises it: truth-truth scores 0 + 2 ln 10 = 4.61,
    // the swap continued by misses 2 ln 2 + 2 ln 0.01 = -7.82.
    let (d2, trees) = advance(&ROOMY, &trees, scan2(&trees), 1);
    for (i, tree) in trees.iter().enumerate() {
        assert_eq!(
            chosen_detection(&d2, i),
            Some(i),
            "track {i} back on its target"
        );
        let parent = d2.children[i][d2.chosen[i]].parent;
        // The parent's score after scan 1 is ln 1 - ln 2 (normalized to
        // the swap's 0), plus ln 10.
        let expected = 1.0f64.ln() - 2.0f64.ln() + 10.0f64.ln();
        assert!(
            (d2.scores[i][d2.chosen[i]] - expected).abs() < 1e-12,
            "track {i}: parent {parent}"
        );
        // Scan 1 is now decided as the truth: every survivor took detection i.
        assert_eq!(tree.first_scan, 1);
        assert!(!tree.branches.is_empty());
        for s in &d2.survivors[i] {
            let p = d2.children[i][*s].parent;
            assert_eq!(p, parent, "survivors descend from the decided branch");
        }
        assert!(tree.branches.iter().all(|b| b.history.len() == 1));
        // Normalized: the best surviving branch scores 0.
        let top = tree
            .branches
            .iter()
            .map(|b| b.score)
            .fold(f64::MIN, f64::max);
        assert_eq!(top, 0.0);
    }
}

#[test]
fn the_branch_budget_binds_and_is_counted() {
    // Three children per track, two kept: each track counts once; the kept
    // ones are the best two (weights 2 and 1; the miss at 0.01 is dropped).
    let cfg = MhtConfig {
        max_branches: 2,
        ..ROOMY
    };
    let d = cfg.decide(&roots(), scan1(), 0);
    assert_eq!(d.counts.branch_limited_tracks, 2);
    for ch in &d.children {
        assert_eq!(ch.len(), 2);
        assert!(ch.iter().all(|c| c.detection.is_some()));
    }
    let roomy = ROOMY.decide(&roots(), scan1(), 0);
    assert_eq!(roomy.counts.branch_limited_tracks, 0);
}

#[test]
fn the_search_budget_binds_is_counted_and_keeps_the_greedy_hypothesis() {
    // One visited child. When the greedy start (each track's best
    // compatible child in order: A-d1, then B-d0) is already the optimum,
    // the bound closes the search at its first node: nothing is counted.
    let cfg = MhtConfig {
        max_search_nodes: 1,
        ..ROOMY
    };
    let d = cfg.decide(&roots(), scan1(), 0);
    assert_eq!(d.counts.search_limited_clusters, 0);
    assert_eq!(chosen_detection(&d, 0), Some(1));
    assert_eq!(chosen_detection(&d, 1), Some(0));
    // A greedy start that is not the optimum: A prefers d0 (3) over d1
    // (2.9), B has only d0 (3) or a miss (0.01). Greedy: A-d0, B missed,
    // ln 3 + ln 0.01 = -3.51; optimum A-d1, B-d0: ln 2.9 + ln 3 = 2.16.
    let ex = vec![
        vec![
            child(0, None, 0.01),
            child(0, Some(0), 3.0),
            child(0, Some(1), 2.9),
        ],
        vec![child(0, None, 0.01), child(0, Some(0), 3.0)],
    ];
    let full = ROOMY.decide(&roots(), ex.clone(), 0);
    assert_eq!(full.counts.search_limited_clusters, 0);
    assert_eq!(
        (chosen_detection(&full, 0), chosen_detection(&full, 1)),
        (Some(1), Some(0))
    );
    let cut = cfg.decide(&roots(), ex, 0);
    assert_eq!(cut.counts.search_limited_clusters, 1);
    assert_eq!(cut.counts.search_limited_tracks, 2);
    assert_eq!(
        (chosen_detection(&cut, 0), chosen_detection(&cut, 1)),
        (Some(0), None)
    );
}

#[test]
fn unlinked_tracks_are_separate_clusters_and_decide_alone() {
    // A gates only d0, B only d1: two clusters of one, each takes its detection.
    let ex = vec![
        vec![child(0, None, 0.01), child(0, Some(0), 1.0)],
        vec![child(0, None, 0.01), child(0, Some(1), 1.0)],
    ];
    let cfg = MhtConfig {
        max_search_nodes: 2,
        ..ROOMY
    };
    let d = cfg.decide(&roots(), ex, 0);
    assert_eq!(
        d.counts.search_limited_clusters, 0,
        "2 nodes per cluster suffice"
    );
    assert_eq!(
        (chosen_detection(&d, 0), chosen_detection(&d, 1)),
        (Some(0), Some(1))
    );
}

/// The default preset on its constant-velocity filter: the MHT keeps one
/// state per branch and refuses the default's IMM.
fn default_cv() -> TrackerConfig {
    TrackerConfig {
        motion: isac_tracker::MotionKind::Cv,
        ..TrackerConfig::default()
    }
}

fn records(
    cfg: &TrackerConfig,
    seed: u64,
) -> (Vec<isac_types::TrackRecord>, isac_tracker::TrackerStats) {
    let data = generate(&SynthConfig::paper(0.9, 3.0, seed), &paper_three_uav());
    let mut t = Tracker::new(cfg).unwrap();
    let mut out = Vec::new();
    for (time, r) in data.times_s.iter().zip(&data.reports) {
        out.extend(t.step(*time, r).unwrap());
    }
    (out, t.stats())
}

#[test]
fn one_scan_mht_is_gnn() {
    // Same weights, same one-to-one constraint, decided at once: GNN's
    // assignment, so the same tracks, bit for bit. Without fold
    // hypotheses: GNN associates a fold group's members each alone, the
    // MHT as ordinary tracks.
    let base = TrackerConfig {
        fold_max_range_rate_mps: 0.0,
        ..default_cv()
    };
    for seed in 1..=3 {
        let gnn = TrackerConfig {
            association: AssociationConfig::of_kind(AssociationKind::Gnn),
            ..base.clone()
        };
        let mht = TrackerConfig {
            association: AssociationConfig::Mht(MhtSettings {
                scans: 1,
                ..MhtSettings::default()
            }),
            ..base.clone()
        };
        let (a, _) = records(&gnn, seed);
        let (b, stats) = records(&mht, seed);
        assert!(!a.is_empty());
        assert_eq!(stats.tracks.mht_search_limited, 0);
        assert_eq!(a, b, "seed {seed}");
    }
}

#[test]
fn mht_is_deterministic_and_counts_its_budget() {
    let cfg = TrackerConfig {
        association: AssociationConfig::of_kind(AssociationKind::Mht),
        ..default_cv()
    };
    let (a, sa) = records(&cfg, 4);
    let (b, sb) = records(&cfg, 4);
    assert!(!a.is_empty());
    assert_eq!(a, b);
    assert_eq!(sa, sb);
    // One branch per track binds on every track with a gated detection.
    let tight = TrackerConfig {
        association: AssociationConfig::Mht(MhtSettings {
            max_branches: 1,
            ..MhtSettings::default()
        }),
        ..cfg
    };
    let (_, st) = records(&tight, 4);
    println!(
        "branch budget 1: {} track-CPIs limited",
        st.tracks.mht_branch_limited
    );
    assert!(st.tracks.mht_branch_limited > 0);
    assert_eq!(sa.tracks.mht_search_limited, 0);
}

#[test]
fn bad_mht_budgets_name_their_field() {
    for (cfg, key) in [
        (
            TrackerConfig {
                association: AssociationConfig::Mht(MhtSettings {
                    scans: 0,
                    ..MhtSettings::default()
                }),
                ..TrackerConfig::default()
            },
            "tracker.association.scans",
        ),
        (
            TrackerConfig {
                association: AssociationConfig::Mht(MhtSettings {
                    scans: 11,
                    ..MhtSettings::default()
                }),
                ..TrackerConfig::default()
            },
            "tracker.association.scans",
        ),
        (
            TrackerConfig {
                association: AssociationConfig::Mht(MhtSettings {
                    max_branches: 0,
                    ..MhtSettings::default()
                }),
                ..TrackerConfig::default()
            },
            "tracker.association.max_branches",
        ),
        (
            TrackerConfig {
                association: AssociationConfig::Mht(MhtSettings {
                    max_search_nodes: 0,
                    ..MhtSettings::default()
                }),
                ..TrackerConfig::default()
            },
            "tracker.association.max_search_nodes",
        ),
    ] {
        let e = Tracker::new(&cfg).err().expect("refused");
        assert!(e.to_string().contains(key), "{e}");
    }
    let ok: AssociationKind = serde_json::from_str("\"mht\"").unwrap();
    assert_eq!(ok, AssociationKind::Mht);
}

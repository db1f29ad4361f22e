//! Track-oriented multiple hypothesis tracking (TOMHT) with N-scan pruning:
//! the decision logic, independent of the filter (the payload `S` of a
//! branch is the tracker's Gaussian, `()` in the tests).
//!
//! Each track keeps a tree of *branches* (track hypotheses): one filter
//! state per sequence of assignments over the last `scans - 1` scans, with a
//! cumulative score `sum ln w` (the hypothesiser's weights, the same ones GNN
//! minimizes as `-ln w`). Per scan:
//!
//! 1. every branch spawns one child per hypothesis (missed, each gated
//!    detection); a track keeps its `max_branches` best children (the first
//!    budget; counted when it binds);
//! 2. tracks that share a (scan, detection) pair in any child's window form
//!    a cluster; per cluster the best *global hypothesis* (one child per
//!    track, no detection of any scan in the window used twice, maximum
//!    total score) is found by branch and bound from a greedy start, within
//!    `max_search_nodes` visited children (the second budget; counted, and
//!    the best hypothesis found so far is used);
//! 3. N-scan pruning: when a track's window is full, only the children
//!    that agree with the best global hypothesis on the oldest scan of the
//!    window survive, and that scan's assignment becomes final.
//!
//! With `scans = 1` every decision is final at once: the best global
//! hypothesis of one scan is GNN's assignment. With `scans >= 2` an
//! assignment that looked best can be revised up to `scans - 1` scans later,
//! when the following detections no longer fit it (two tracks crossing).

use std::collections::{HashMap, HashSet};

/// Window and budgets of the MHT.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MhtConfig {
    /// N of N-scan pruning: scans a decision stays open (1 = decided at
    /// once, GNN).
    pub scans: usize,
    /// Branches kept per track after expansion.
    pub max_branches: usize,
    /// Children visited per cluster by the global-hypothesis search.
    pub max_search_nodes: usize,
}

/// One track hypothesis.
#[derive(Debug, Clone, PartialEq)]
pub struct Branch<S> {
    /// The filter state under this hypothesis.
    pub payload: S,
    /// Cumulative `ln w` since the track's tree was last normalized.
    pub score: f64,
    /// Assignments of the open scans, oldest first (`None` = missed):
    /// entry `k` is scan `first_scan + k` of the tree.
    pub history: Vec<Option<usize>>,
}

/// The branches of one track; all share `first_scan`.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackTree<S> {
    /// Scan of every branch's `history[0]`.
    pub first_scan: u64,
    /// At least one branch.
    pub branches: Vec<Branch<S>>,
}

impl<S> TrackTree<S> {
    /// A tree of one branch with no open scan, starting at `scan`.
    pub fn root(payload: S, scan: u64) -> Self {
        TrackTree {
            first_scan: scan,
            branches: vec![Branch {
                payload,
                score: 0.0,
                history: Vec::new(),
            }],
        }
    }
}

/// A candidate child of one branch for the current scan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Expansion {
    /// Parent branch index.
    pub parent: usize,
    /// Detection of the current scan, `None` = missed.
    pub detection: Option<usize>,
    /// `ln w` of the hypothesis (added to the parent's score).
    pub log_weight: f64,
    /// The caller's tag (its hypothesis index within the parent's list).
    pub tag: usize,
}

/// Budget counters of one scan.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MhtCounts {
    /// Tracks whose children exceeded `max_branches`.
    pub branch_limited_tracks: u64,
    /// Clusters whose search reached `max_search_nodes`.
    pub search_limited_clusters: u64,
    /// Tracks in those clusters (their choice may not be the best).
    pub search_limited_tracks: u64,
    /// Tracks left with no child compatible with the others' (a conflict
    /// accepted: only possible after the branch budget cut every compatible one).
    pub conflicted_tracks: u64,
}

/// The decision of one scan.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// Per track: children kept under the branch budget, best score first.
    pub children: Vec<Vec<Expansion>>,
    /// Per track: their scores (parent score + `log_weight`).
    pub scores: Vec<Vec<f64>>,
    /// Per track: index into `children` of the best global hypothesis.
    pub chosen: Vec<usize>,
    /// Per track: indices into `children` surviving N-scan pruning, the
    /// chosen one included, best score first.
    pub survivors: Vec<Vec<usize>>,
    /// Budget counters.
    pub counts: MhtCounts,
}

type Key = (u64, usize);

impl MhtConfig {
    /// Decide one scan `scan` for `trees` given every branch's candidate
    /// children (`expansions[i]` for track `i`; each must include at least
    /// one child).
    pub fn decide<S>(
        &self,
        trees: &[TrackTree<S>],
        expansions: Vec<Vec<Expansion>>,
        scan: u64,
    ) -> Decision {
        let mut counts = MhtCounts::default();
        let mut children = Vec::with_capacity(trees.len());
        let mut scores = Vec::with_capacity(trees.len());
        for (tree, mut ex) in trees.iter().zip(expansions) {
            let score = |e: &Expansion| tree.branches[e.parent].score + e.log_weight;
            // Best first; ties by (parent, tag) so the order is deterministic.
            ex.sort_by(|a, b| {
                score(b)
                    .total_cmp(&score(a))
                    .then(a.parent.cmp(&b.parent))
                    .then(a.tag.cmp(&b.tag))
            });
            if ex.len() > self.max_branches {
                counts.branch_limited_tracks += 1;
                ex.truncate(self.max_branches);
            }
            scores.push(ex.iter().map(score).collect::<Vec<f64>>());
            children.push(ex);
        }
        // The (scan, detection) pairs each child's window uses.
        let keys: Vec<Vec<Vec<Key>>> = trees
            .iter()
            .zip(&children)
            .map(|(tree, ch)| {
                ch.iter()
                    .map(|c| window_keys(tree, c, scan))
                    .collect::<Vec<Vec<Key>>>()
            })
            .collect();
        let mut chosen = vec![0; trees.len()];
        for members in clusters(&keys) {
            let mut search = Search {
                members: &members,
                keys: &keys,
                scores: &scores,
                used: HashSet::new(),
                pick: vec![0; members.len()],
                best: None,
                nodes: 0,
                budget: self.max_search_nodes,
                suffix_best: suffix_best(&members, &scores),
            };
            search.greedy(&mut counts);
            let complete = search.branch_and_bound(0, 0.0);
            if !complete {
                counts.search_limited_clusters += 1;
                counts.search_limited_tracks += members.len() as u64;
            }
            let (_, pick) = search.best.expect("greedy sets a hypothesis");
            for (&i, p) in members.iter().zip(pick) {
                chosen[i] = p;
            }
        }
        let survivors = trees
            .iter()
            .zip(&children)
            .zip(&chosen)
            .map(|((tree, ch), &c)| {
                let open = tree.branches[0].history.len() + 1;
                if open < self.scans {
                    return (0..ch.len()).collect();
                }
                // The window is full: its oldest scan is decided.
                let oldest = |e: &Expansion| match tree.branches[e.parent].history.first() {
                    Some(d) => *d,
                    None => e.detection,
                };
                let decided = oldest(&ch[c]);
                (0..ch.len())
                    .filter(|&k| oldest(&ch[k]) == decided)
                    .collect()
            })
            .collect();
        Decision {
            children,
            scores,
            chosen,
            survivors,
            counts,
        }
    }

    /// The tree of track `i` after `decision`: one branch per survivor with
    /// `payloads` (aligned with `decision.survivors[i]`), the oldest scan
    /// dropped once decided, scores normalized to a best of 0.
    pub fn rebuild<S>(
        &self,
        tree: &TrackTree<S>,
        decision: &Decision,
        i: usize,
        payloads: Vec<S>,
    ) -> TrackTree<S> {
        let ch = &decision.children[i];
        let sc = &decision.scores[i];
        let open = tree.branches[0].history.len() + 1;
        let close = open >= self.scans;
        let top = decision.survivors[i]
            .iter()
            .map(|&k| sc[k])
            .fold(f64::NEG_INFINITY, f64::max);
        let branches = decision.survivors[i]
            .iter()
            .zip(payloads)
            .map(|(&k, payload)| {
                let e = &ch[k];
                let mut history = tree.branches[e.parent].history.clone();
                history.push(e.detection);
                if close {
                    history.remove(0);
                }
                Branch {
                    payload,
                    score: if top.is_finite() { sc[k] - top } else { 0.0 },
                    history,
                }
            })
            .collect();
        TrackTree {
            first_scan: tree.first_scan + u64::from(close),
            branches,
        }
    }
}

fn window_keys<S>(tree: &TrackTree<S>, c: &Expansion, scan: u64) -> Vec<Key> {
    let mut k: Vec<Key> = tree.branches[c.parent]
        .history
        .iter()
        .enumerate()
        .filter_map(|(s, d)| d.map(|d| (tree.first_scan + s as u64, d)))
        .collect();
    if let Some(d) = c.detection {
        k.push((scan, d));
    }
    k
}

/// Tracks linked through a shared (scan, detection) in any child's window.
fn clusters(keys: &[Vec<Vec<Key>>]) -> Vec<Vec<usize>> {
    let mut parent: Vec<usize> = (0..keys.len()).collect();
    let mut owner: HashMap<Key, usize> = HashMap::new();
    for (i, track) in keys.iter().enumerate() {
        for k in track.iter().flatten() {
            match owner.get(k) {
                None => {
                    owner.insert(*k, i);
                }
                Some(&o) => {
                    let (a, b) = (super::root(&mut parent, o), super::root(&mut parent, i));
                    parent[a] = b;
                }
            }
        }
    }
    super::groups(&mut parent)
}

/// `suffix[d]` = sum of the best child score of members `d..`.
fn suffix_best(members: &[usize], scores: &[Vec<f64>]) -> Vec<f64> {
    let mut s = vec![0.0; members.len() + 1];
    for d in (0..members.len()).rev() {
        let best = scores[members[d]]
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        s[d] = s[d + 1] + best;
    }
    s
}

struct Search<'a> {
    members: &'a [usize],
    keys: &'a [Vec<Vec<Key>>],
    scores: &'a [Vec<f64>],
    used: HashSet<Key>,
    pick: Vec<usize>,
    best: Option<(f64, Vec<usize>)>,
    nodes: usize,
    budget: usize,
    suffix_best: Vec<f64>,
}

impl Search<'_> {
    fn fits(&self, i: usize, c: usize) -> bool {
        self.keys[i][c].iter().all(|k| !self.used.contains(k))
    }

    /// The first hypothesis: each member's best child compatible with the
    /// members before it (a conflict is accepted, counted and scored -inf,
    /// when none is).
    fn greedy(&mut self, counts: &mut MhtCounts) {
        let mut total = 0.0;
        let mut pick = Vec::with_capacity(self.members.len());
        for &i in self.members {
            let c = (0..self.scores[i].len()).find(|&c| self.fits(i, c));
            let c = match c {
                Some(c) => {
                    total += self.scores[i][c];
                    c
                }
                None => {
                    counts.conflicted_tracks += 1;
                    total = f64::NEG_INFINITY;
                    0
                }
            };
            self.used.extend(self.keys[i][c].iter().copied());
            pick.push(c);
        }
        self.used.clear();
        self.best = Some((total, pick));
    }

    /// Depth-first over members, children best first, cut by the bound;
    /// false when the node budget ran out.
    fn branch_and_bound(&mut self, depth: usize, score: f64) -> bool {
        let best = self.best.as_ref().map_or(f64::NEG_INFINITY, |b| b.0);
        if score + self.suffix_best[depth] <= best {
            return true;
        }
        if depth == self.members.len() {
            self.best = Some((score, self.pick.clone()));
            return true;
        }
        let i = self.members[depth];
        for c in 0..self.scores[i].len() {
            self.nodes += 1;
            if self.nodes > self.budget {
                return false;
            }
            if !self.fits(i, c) {
                continue;
            }
            let best = self.best.as_ref().map_or(f64::NEG_INFINITY, |b| b.0);
            let s = score + self.scores[i][c];
            // Children are sorted: no later child of this member can beat the bound.
            if s + self.suffix_best[depth + 1] <= best {
                break;
            }
            for k in &self.keys[i][c] {
                self.used.insert(*k);
            }
            self.pick[depth] = c;
            let ok = self.branch_and_bound(depth + 1, s);
            for k in &self.keys[i][c] {
                self.used.remove(k);
            }
            if !ok {
                return false;
            }
        }
        true
    }
}

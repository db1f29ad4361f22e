//! Exact two-dimensional OS-CFAR over a range gate, with a cyclic Doppler axis.
//!
//! The map is `rows x cols` f32 power, row-major: a row is one Doppler bin
//! (rows wrap around: Doppler is periodic), a column one range bin. For a cell
//! under test (CUT) at `(d, r)` the training set `W` is the rectangle
//! `|dd| <= gd + td`, `|dr| <= gr + tr` minus the guard rectangle
//! `|dd| <= gd`, `|dr| <= gr` (which contains the CUT). With `X_(k)` the
//! `k`-th smallest training value and `alpha` the multiplier, the CUT
//! **crosses** iff `cut > alpha * X_(k)`.
//!
//! # Exact, without a per-cell sort
//!
//! Only the decision and, for the few reported cells, `X_(k)` are needed, so:
//!
//! 1. **Screen.** Let `R` be the full rectangle (`W` plus guard). Each
//!    scaled value `alpha * x` has a coarse level (two per octave, monotone in
//!    the value), and `b_k` is the level of the `k`-th smallest over `R`. A
//!    cut whose level is below `b_k` has fewer than `k` values of `R` below
//!    it, and `W` is a subset of `R`, so it cannot cross. The levels come from
//!    sliding histograms ([`crate::rectbound`]), so `b_k` of every tested cell
//!    costs a vector add, not a sort; only cuts within a level of their
//!    threshold, or above it, reach step 2.
//! 2. **Exact count.** For the remaining cells, because `x -> alpha * x` is
//!    monotone in floating point, `alpha X_(k) < cut` iff at least `k` training
//!    values satisfy `alpha * x < cut`: a branch-free count over contiguous
//!    row segments.
//!
//! Both steps give exactly the brute-force decision (the tests compare them on
//! every cell). Maps must be NaN-free for exactness; a NaN never panics.

use crate::rectbound::RectBound;
use std::ops::Range;

/// Guard and training half-widths of the 2-D window, in cells each side.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CfarWindow {
    /// Guard cells each side in range (columns).
    pub guard_range: usize,
    /// Guard cells each side in Doppler (rows).
    pub guard_doppler: usize,
    /// Training cells each side in range, outside the guard.
    pub train_range: usize,
    /// Training cells each side in Doppler, outside the guard.
    pub train_doppler: usize,
}

impl CfarWindow {
    /// Outer half-width in range, `guard + train`.
    pub fn half_range(&self) -> usize {
        self.guard_range + self.train_range
    }

    /// Outer half-width in Doppler, `guard + train`.
    pub fn half_doppler(&self) -> usize {
        self.guard_doppler + self.train_doppler
    }

    /// Number of training cells `N` (outer rectangle minus guard rectangle).
    pub fn training_cells(&self) -> usize {
        (2 * self.half_range() + 1) * (2 * self.half_doppler() + 1)
            - (2 * self.guard_range + 1) * (2 * self.guard_doppler + 1)
    }
}

/// One CFAR threshold crossing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crosser {
    /// Row (Doppler bin).
    pub row: u32,
    /// Column (range bin of the map).
    pub col: u32,
    /// Cell power.
    pub power: f32,
}

/// Counters of one [`OsCfar::detect`] call.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CfarStats {
    /// Cells under test (enabled rows x gate columns).
    pub cells_tested: usize,
    /// Cells the screen could not reject, decided by an exact count.
    pub exact_checks: usize,
    /// Threshold crossings.
    pub crossers: usize,
}

/// Plan and working memory of an exact OS-CFAR on `rows x cols` maps, testing
/// the columns `cut_cols`.
pub struct OsCfar {
    window: CfarWindow,
    k: usize,
    alpha: f32,
    rows: usize,
    cols: usize,
    cut: Range<usize>,
    /// The screen's working memory.
    screen: RectBound,
    /// `b_k` of every tested cell, `rows x ncut` (the screen's output).
    kth: Vec<u8>,
    gather: Vec<f32>,
}

crate::multiversion! {
    /// How many training values `x` of `xs` have `alpha * x < cut`.
    fn count_below / count_below_baseline(xs: &[f32], alpha: f32, cut: f32) -> u32 {
        xs.iter().map(|&x| (alpha * x < cut) as u32).sum()
    }
}

impl OsCfar {
    /// Plan a CFAR with order `k` (1-based, of `window.training_cells()`) and
    /// threshold multiplier `alpha` on `rows x cols` maps, testing columns `cut_cols`.
    ///
    /// # Panics
    /// If `k` is not in `1..=N`, `alpha` is not positive and finite, the
    /// Doppler window is taller than the map (`2(gd+td)+1 > rows`), or a tested
    /// column lacks full range support (`cut_cols.start < gr+tr` or
    /// `cut_cols.end + gr + tr > cols`), or `cut_cols` is empty.
    pub fn new(
        window: CfarWindow,
        k: usize,
        alpha: f32,
        rows: usize,
        cols: usize,
        cut_cols: Range<usize>,
    ) -> Self {
        let n = window.training_cells();
        assert!(k >= 1 && k <= n, "OsCfar: k = {k} must be in 1..={n}");
        assert!(alpha.is_finite() && alpha > 0.0, "OsCfar: alpha = {alpha}");
        let (hr, hd) = (window.half_range(), window.half_doppler());
        assert!(
            2 * hd < rows,
            "OsCfar: Doppler window {} taller than {rows} rows",
            2 * hd + 1
        );
        assert!(
            !cut_cols.is_empty() && cut_cols.start >= hr && cut_cols.end + hr <= cols,
            "OsCfar: tested columns {cut_cols:?} need {hr} columns of support inside 0..{cols}"
        );
        let ncut = cut_cols.len();
        OsCfar {
            window,
            k,
            alpha,
            rows,
            cols,
            cut: cut_cols,
            screen: RectBound::new(),
            kth: vec![0; rows * ncut],
            gather: vec![0.0; n],
        }
    }

    /// The window.
    pub fn window(&self) -> CfarWindow {
        self.window
    }

    /// Order statistic `k` (1-based).
    pub fn k(&self) -> usize {
        self.k
    }

    /// Threshold multiplier `alpha`.
    pub fn alpha(&self) -> f32 {
        self.alpha
    }

    /// Tested columns.
    pub fn cut_cols(&self) -> Range<usize> {
        self.cut.clone()
    }

    fn check_map(&self, map: &[f32]) {
        assert_eq!(
            map.len(),
            self.rows * self.cols,
            "OsCfar: map is not {} x {}",
            self.rows,
            self.cols
        );
    }

    /// The screen's `b_k` of every tested cell into `self.kth`; a window
    /// too large for it ([`crate::rectbound::fits`]) screens nothing, and
    /// every cell takes the exact count.
    fn screen(&mut self, map: &[f32], row_enabled: &[bool]) {
        let w = self.window;
        if !crate::rectbound::fits(w.half_doppler(), w.half_range()) {
            self.kth.fill(0);
            return;
        }
        self.screen.run(
            map,
            (self.rows, self.cols),
            (w.half_doppler(), w.half_range()),
            self.alpha,
            self.k,
            self.cut.start,
            row_enabled,
            &mut self.kth,
        );
    }

    /// Exact decision for CUT `(d, c)`: do at least `k` training values satisfy
    /// `alpha * x < cut`? Counts row segment by row segment and stops as soon as
    /// the answer is certain (`k` reached, or too few cells left to reach it).
    fn crosses(&self, map: &[f32], d: usize, c: usize, cut: f32) -> bool {
        let w = self.window;
        let (hr, hd) = (w.half_range(), w.half_doppler());
        let k = self.k as u32;
        let mut below = 0u32;
        let mut left = w.training_cells() as u32;
        for dd in 0..=2 * hd {
            let row = (d + self.rows + dd - hd) % self.rows;
            let base = row * self.cols;
            let seg = &map[base + c - hr..=base + c + hr];
            let (n, len) = if dd.abs_diff(hd) <= w.guard_doppler {
                let a = &seg[..hr - w.guard_range];
                let b = &seg[hr + w.guard_range + 1..];
                (
                    count_below(a, self.alpha, cut) + count_below(b, self.alpha, cut),
                    (a.len() + b.len()) as u32,
                )
            } else {
                (count_below(seg, self.alpha, cut), seg.len() as u32)
            };
            below += n;
            left -= len;
            if below >= k {
                return true;
            }
            if below + left < k {
                return false;
            }
        }
        below >= k
    }

    /// Run the CFAR on `map`, testing only rows with `row_enabled[row]` (the
    /// zero-Doppler notch is a disabled row: still training, never tested), and
    /// append crossers to `out` in row-major order.
    ///
    /// # Panics
    /// If `map` is not `rows x cols` or `row_enabled` is not `rows` long.
    pub fn detect(
        &mut self,
        map: &[f32],
        row_enabled: &[bool],
        out: &mut Vec<Crosser>,
    ) -> CfarStats {
        self.check_map(map);
        assert_eq!(
            row_enabled.len(),
            self.rows,
            "OsCfar::detect: row mask length"
        );
        self.screen(map, row_enabled);
        let ncut = self.cut.len();
        let mut stats = CfarStats::default();
        for d in 0..self.rows {
            if !row_enabled[d] {
                continue;
            }
            stats.cells_tested += ncut;
            let row = &map[d * self.cols..(d + 1) * self.cols];
            let kth = &self.kth[d * ncut..(d + 1) * ncut];
            for (i, &b_k) in kth.iter().enumerate() {
                let c = self.cut.start + i;
                let cut = row[c];
                if self.screen.level(cut) < b_k {
                    continue;
                }
                self.test_exactly(map, d, c, cut, &mut stats, out);
            }
        }
        stats
    }

    /// The exact decision on cell `(d, c)` whose statistic `cut` passed the
    /// screen: counted, and pushed to `out` when it crosses.
    fn test_exactly(
        &self,
        map: &[f32],
        d: usize,
        c: usize,
        cut: f32,
        stats: &mut CfarStats,
        out: &mut Vec<Crosser>,
    ) {
        stats.exact_checks += 1;
        if self.crosses(map, d, c, cut) {
            stats.crossers += 1;
            out.push(Crosser {
                row: d as u32,
                col: c as u32,
                power: cut,
            });
        }
    }

    /// As [`OsCfar::detect`], with the statistic under test of cell `(d, c)`
    /// given by `cut(d, c, map value)` instead of the map value, the
    /// training set still from `map`. `cut` is called only for cells whose
    /// map value passes the screen, and it must never exceed the map value (e.g. a cell's best beam power against its port
    /// power sum, by Cauchy-Schwarz): then the decisions are exactly
    /// `cut > alpha X_(k)` on every cell. `cut` is called column by column
    /// (rows ascending within a column), so that a statistic read from a
    /// column-major cube stays in cache; the crossers come in that order
    /// and carry `cut`.
    ///
    /// # Panics
    /// As [`OsCfar::detect`].
    pub fn detect_by(
        &mut self,
        map: &[f32],
        row_enabled: &[bool],
        out: &mut Vec<Crosser>,
        mut cut_of: impl FnMut(usize, usize, f32) -> f32,
    ) -> CfarStats {
        self.check_map(map);
        assert_eq!(
            row_enabled.len(),
            self.rows,
            "OsCfar::detect: row mask length"
        );
        // Every tested cell's screen first, then the cells column by column.
        self.screen(map, row_enabled);
        let ncut = self.cut.len();
        let mut stats = CfarStats {
            cells_tested: ncut * row_enabled.iter().filter(|&&e| e).count(),
            ..CfarStats::default()
        };
        for i in 0..ncut {
            let c = self.cut.start + i;
            for d in 0..self.rows {
                if !row_enabled[d] {
                    continue;
                }
                let kth = self.kth[d * ncut + i];
                let v = map[d * self.cols + c];
                if self.screen.level(v) < kth {
                    continue;
                }
                let cut = cut_of(d, c, v);
                if self.screen.level(cut) < kth {
                    continue;
                }
                self.test_exactly(map, d, c, cut, &mut stats, out);
            }
        }
        stats
    }

    /// Whether `cut` crosses cell `(row, col)`'s threshold on `map`:
    /// `cut > alpha X_(k)`, decided by the early-stopping count of
    /// [`OsCfar::detect`] rather than a selection, so a statistic far from its
    /// threshold costs a fraction of [`OsCfar::order_statistic`] (successive
    /// cancellation asks this of every residual crossing).
    ///
    /// # Panics
    /// As [`OsCfar::order_statistic`].
    pub fn crosses_at(&self, map: &[f32], row: usize, col: usize, cut: f32) -> bool {
        self.check_map(map);
        assert!(row < self.rows, "OsCfar::crosses_at: row {row}");
        let hr = self.window.half_range();
        assert!(
            col >= hr && col + hr < self.cols,
            "OsCfar::crosses_at: column {col} lacks support"
        );
        self.crosses(map, row, col, cut)
    }

    /// The exact `k`-th smallest training value of the cell `(row, col)`: the
    /// CFAR's noise statistic (threshold = `alpha` times it).
    ///
    /// # Panics
    /// If `map` is not `rows x cols`, `row >= rows`, or `col` lacks full range support.
    pub fn order_statistic(&mut self, map: &[f32], row: usize, col: usize) -> f32 {
        self.check_map(map);
        assert!(row < self.rows, "OsCfar::order_statistic: row {row}");
        let w = self.window;
        let hr = w.half_range();
        assert!(
            col >= hr && col + hr < self.cols,
            "OsCfar::order_statistic: column {col} lacks support"
        );
        gather_training(map, self.rows, self.cols, w, row, col, &mut self.gather);
        let (_, v, _) = self
            .gather
            .select_nth_unstable_by(self.k - 1, f32::total_cmp);
        *v
    }
}

/// Copy the training values of CUT `(row, col)` into `out` (`N` long), in a
/// fixed order. Public so that tests and tools can build a brute-force reference.
///
/// # Panics
/// If `out` is not `window.training_cells()` long or the window leaves the map in range.
pub fn gather_training(
    map: &[f32],
    rows: usize,
    cols: usize,
    w: CfarWindow,
    row: usize,
    col: usize,
    out: &mut [f32],
) {
    assert_eq!(
        out.len(),
        w.training_cells(),
        "gather_training: output length"
    );
    let (hr, hd) = (w.half_range(), w.half_doppler());
    let mut i = 0;
    for dd in 0..=2 * hd {
        let r = (row + rows + dd - hd) % rows;
        for dc in 0..=2 * hr {
            if dd.abs_diff(hd) <= w.guard_doppler && dc.abs_diff(hr) <= w.guard_range {
                continue;
            }
            out[i] = map[r * cols + col + dc - hr];
            i += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Exp1};

    #[allow(clippy::too_many_arguments)]
    fn brute(
        map: &[f32],
        rows: usize,
        cols: usize,
        w: CfarWindow,
        k: usize,
        alpha: f32,
        cut: Range<usize>,
        en: &[bool],
    ) -> Vec<Crosser> {
        let mut out = Vec::new();
        let mut buf = vec![0.0; w.training_cells()];
        for d in 0..rows {
            if !en[d] {
                continue;
            }
            for c in cut.clone() {
                gather_training(map, rows, cols, w, d, c, &mut buf);
                buf.sort_by(f32::total_cmp);
                let v = map[d * cols + c];
                if v > alpha * buf[k - 1] {
                    out.push(Crosser {
                        row: d as u32,
                        col: c as u32,
                        power: v,
                    });
                }
            }
        }
        out
    }

    fn scene(rows: usize, cols: usize, seed: u64) -> Vec<f32> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut map: Vec<f32> = (0..rows * cols)
            .map(|_| (0..8).map(|_| -> f32 { Exp1.sample(&mut rng) }).sum())
            .collect();
        // Targets with sidelobes, a clutter ridge at row 0, repeated values (ties).
        for _ in 0..6 {
            let (d, c) = (rng.gen_range(0..rows), rng.gen_range(0..cols));
            let amp = 10f32.powf(rng.gen_range(0.3..4.0));
            for dd in 0..5 {
                for dc in 0..9 {
                    let r = (d + dd + rows - 2) % rows;
                    let cc = (c + dc).saturating_sub(4).min(cols - 1);
                    map[r * cols + cc] +=
                        amp / (1.0 + (dd as f32 - 2.0).powi(2) + (dc as f32 - 4.0).powi(2));
                }
            }
        }
        for c in 0..cols {
            map[c] += 500.0;
            if c % 7 == 0 {
                map[cols + c] = 3.0;
            }
        }
        map
    }

    #[test]
    fn count_below_builds_agree_and_count() {
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        let xs: Vec<f32> = (0..601).map(|_| -> f32 { Exp1.sample(&mut rng) }).collect();
        for (alpha, cut) in [(2.0, 3.0), (2.9, 0.5), (1.0, 1e9)] {
            let want = xs.iter().filter(|&&x| alpha * x < cut).count() as u32;
            assert_eq!(count_below(&xs, alpha, cut), want);
            assert_eq!(count_below_baseline(&xs, alpha, cut), want);
        }
    }

    #[test]
    fn equals_brute_force_per_cell_sort() {
        for (seed, w, rows, cols, k, alpha) in [
            (
                1u64,
                CfarWindow {
                    guard_range: 14,
                    guard_doppler: 5,
                    train_range: 28,
                    train_doppler: 8,
                },
                128usize,
                180usize,
                1482usize,
                2.9f32,
            ),
            (
                2,
                CfarWindow {
                    guard_range: 2,
                    guard_doppler: 1,
                    train_range: 4,
                    train_doppler: 2,
                },
                16,
                40,
                40,
                1.6,
            ),
            (
                3,
                CfarWindow {
                    guard_range: 0,
                    guard_doppler: 0,
                    train_range: 3,
                    train_doppler: 1,
                },
                5,
                20,
                1,
                3.0,
            ),
            (
                4,
                CfarWindow {
                    guard_range: 1,
                    guard_doppler: 2,
                    train_range: 2,
                    train_doppler: 1,
                },
                7,
                30,
                30,
                1.2,
            ),
        ] {
            let map = scene(rows, cols, seed);
            let hr = w.half_range();
            let cut = hr..cols - hr;
            let en: Vec<bool> = (0..rows).map(|d| d % 11 != 3).collect();
            let mut cfar = OsCfar::new(w, k, alpha, rows, cols, cut.clone());
            let mut got = Vec::new();
            let stats = cfar.detect(&map, &en, &mut got);
            let want = brute(&map, rows, cols, w, k, alpha, cut.clone(), &en);
            assert!(
                !want.is_empty(),
                "seed {seed}: the scene must have crossers"
            );
            assert_eq!(got, want, "seed {seed}");
            assert_eq!(stats.crossers, want.len());
            assert_eq!(
                stats.cells_tested,
                en.iter().filter(|&&e| e).count() * cut.len()
            );
            // The order statistic equals the sorted reference.
            let mut buf = vec![0.0; w.training_cells()];
            for &(d, c) in &[
                (0usize, cut.start),
                (rows - 1, cut.end - 1),
                (rows / 2, (cut.start + cut.end) / 2),
            ] {
                gather_training(&map, rows, cols, w, d, c, &mut buf);
                buf.sort_by(f32::total_cmp);
                assert_eq!(cfar.order_statistic(&map, d, c), buf[k - 1]);
                // The early-stopping decision equals the threshold on it,
                // just above and just below.
                let t = alpha * buf[k - 1];
                assert!(cfar.crosses_at(&map, d, c, t * 1.001), "seed {seed}");
                assert!(!cfar.crosses_at(&map, d, c, t * 0.999), "seed {seed}");
            }
        }
    }

    #[test]
    fn detect_by_equals_brute_force_on_a_statistic_below_the_map() {
        // A cell's statistic under test is its map value times a factor in
        // (0.3, 1] (as a best beam is at most the power sum).
        let w = CfarWindow {
            guard_range: 14,
            guard_doppler: 5,
            train_range: 28,
            train_doppler: 8,
        };
        let (rows, cols, k, alpha) = (128usize, 180usize, 1482usize, 1.3f32);
        let map = scene(rows, cols, 5);
        let factor = |d: usize, c: usize| 0.3 + 0.7 * (((d * 31 + c * 17) % 97) as f32 / 96.0);
        let hr = w.half_range();
        let cut = hr..cols - hr;
        let en: Vec<bool> = (0..rows).map(|d| d % 11 != 3).collect();
        let mut cfar = OsCfar::new(w, k, alpha, rows, cols, cut.clone());
        let mut got = Vec::new();
        let stats = cfar.detect_by(&map, &en, &mut got, |d, c, v| v * factor(d, c));
        let mut want = Vec::new();
        let mut buf = vec![0.0; w.training_cells()];
        for c in cut.clone() {
            for d in (0..rows).filter(|&d| en[d]) {
                gather_training(&map, rows, cols, w, d, c, &mut buf);
                buf.sort_by(f32::total_cmp);
                let v = map[d * cols + c] * factor(d, c);
                if v > alpha * buf[k - 1] {
                    want.push(Crosser {
                        row: d as u32,
                        col: c as u32,
                        power: v,
                    });
                }
            }
        }
        assert!(want.len() > 10, "{}", want.len());
        assert_eq!(got, want);
        assert_eq!(stats.crossers, want.len());
    }

    #[test]
    fn the_screen_rejects_most_noise_cells() {
        let w = CfarWindow {
            guard_range: 14,
            guard_doppler: 5,
            train_range: 28,
            train_doppler: 8,
        };
        let (rows, cols) = (128, 300);
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let map: Vec<f32> = (0..rows * cols)
            .map(|_| (0..8).map(|_| -> f32 { Exp1.sample(&mut rng) }).sum())
            .collect();
        let mut cfar = OsCfar::new(w, 1482, 2.9, rows, cols, 42..258);
        let mut out = Vec::new();
        let s = cfar.detect(&map, &vec![true; rows], &mut out);
        assert!(s.exact_checks * 100 < s.cells_tested, "{s:?}");
    }

    /// A window taller than the screen's byte counts: no screen, the same
    /// decisions as a per-cell sort.
    #[test]
    fn a_window_too_tall_for_the_screen_is_decided_exactly() {
        let w = CfarWindow {
            guard_range: 0,
            guard_doppler: 2,
            train_range: 1,
            train_doppler: 128,
        };
        assert!(!crate::rectbound::fits(w.half_doppler(), w.half_range()));
        let (rows, cols) = (270, 8);
        let mut map = scene(rows, cols, 17);
        map[40 * cols + 4] *= 400.0;
        let k = w.training_cells() * 3 / 4;
        let en = vec![true; rows];
        let mut cfar = OsCfar::new(w, k, 3.0, rows, cols, 1..7);
        let mut out = Vec::new();
        let stats = cfar.detect(&map, &en, &mut out);
        assert_eq!(stats.exact_checks, stats.cells_tested);
        assert_eq!(out, brute(&map, rows, cols, w, k, 3.0, 1..7, &en));
        assert!(out.iter().any(|c| (c.row, c.col) == (40, 4)));
    }

    #[test]
    fn training_cell_count_of_the_paper_window() {
        let w = CfarWindow {
            guard_range: 14,
            guard_doppler: 5,
            train_range: 28,
            train_doppler: 8,
        };
        assert_eq!(w.training_cells(), 85 * 27 - 29 * 11);
        assert_eq!(w.training_cells(), 1976);
    }
}

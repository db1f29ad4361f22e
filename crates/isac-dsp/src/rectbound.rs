//! A lower bound on every tested cell's OS-CFAR threshold `alpha X_(k)`,
//! from coarse histograms of the window's full rectangle (the CFAR's screen).
//!
//! Each scaled training value `y = alpha * x` goes to a **level**: the top 10
//! bits of its order-preserving float key (sign, exponent and one mantissa
//! bit: two levels per octave), less a base, clamped to `0..LEVELS`. The
//! level is monotone non-decreasing in `y` over all floats, so
//! `level(y) > level(cut)` implies `y > cut`: a value above the cut's level is
//! never one of the `y < cut` the exact test counts. With `h` the histogram
//! of levels over the full rectangle `R` (training cells plus guard) and `b_k`
//! the level of its `k`-th smallest value, a cut with `level(cut) < b_k`
//! has fewer than `k` values of `R`, hence of `W`, below it: it cannot cross.
//!
//! The rectangle's counts slide: per column a cumulative histogram of the
//! window's Doppler rows (`u8`: how many of its values lie on each level or
//! below, updated by one value in and one out as the row advances), and per
//! tested cell the rectangle's (`u16`) gains the column entering and loses
//! the one leaving, a vector add of [`LEVELS`] lanes. The cumulative counts
//! do not decrease, so `b_k` is the number of levels whose count is below
//! `k`: a compare and a count, with no search.
//!
//! The base puts the map's largest scaled value on the top level, so the
//! levels span 96 dB below it; a map with a wider spread puts its faintest
//! values on level 0, which only lets more cells through to the exact count.

/// Levels of the histograms: two per octave, 96 dB in all.
pub const LEVELS: usize = 64;

/// `0, 1, .., LEVELS - 1` as bytes.
const LEVEL_NUMBERS: [u8; LEVELS] = {
    let mut a = [0u8; LEVELS];
    let mut i = 0;
    while i < LEVELS {
        a[i] = i as u8;
        i += 1;
    }
    a
};

/// Order-preserving key of `x` (IEEE-754 total order).
#[inline(always)]
fn key(x: f32) -> u32 {
    let b = x.to_bits();
    if b >> 31 == 0 {
        b | 0x8000_0000
    } else {
        !b
    }
}

/// The raw level of `y`: sign, exponent and the first mantissa bit.
#[inline(always)]
fn raw(y: f32) -> u32 {
    key(y) >> 22
}

/// Level of `y` above `base`, clamped to `0..LEVELS`.
#[inline(always)]
fn level_of(y: f32, base: u32) -> u8 {
    raw(y).saturating_sub(base).min(LEVELS as u32 - 1) as u8
}

crate::multiversion! {
    /// `out[i] = level(alpha * xs[i])` above `base`.
    fn levels / levels_baseline(xs: &[f32], alpha: f32, base: u32, out: &mut [u8]) {
        for (o, &x) in out.iter_mut().zip(xs) {
            *o = level_of(alpha * x, base);
        }
    }
}

crate::multiversion! {
    /// One row's values into the column counts and another's out: for the
    /// levels `l_in`, `l_out` of column `c`'s two values, `colc[c][l_in..] += 1`
    /// and `colc[c][l_out..] -= 1`, in one pass over the counts.
    fn step_columns / step_columns_baseline(colc: &mut [u8], l_in: &[u8], l_out: &[u8]) {
        for ((col, &a), &b) in colc.chunks_exact_mut(LEVELS).zip(l_in).zip(l_out) {
            // Byte compares against the level numbers (a `usize` index would
            // be compared in 64-bit lanes).
            for (x, &j) in col.iter_mut().zip(&LEVEL_NUMBERS) {
                let up = (j >= a) as u8;
                let down = (j >= b) as u8;
                *x = x.wrapping_add(up).wrapping_sub(down);
            }
        }
    }
}

crate::multiversion! {
    /// For the `out.len()` centres `c0, c0 + 1, ..` of one row, the level
    /// `b_k` of the `k`-th smallest (1-based) of the rectangle of columns
    /// `c - hr ..= c + hr` whose cumulative column counts are `colc`
    /// (`cols x LEVELS`).
    fn row_kth / row_kth_baseline(colc: &[u8], c0: usize, hr: usize, k: u16, out: &mut [u8]) {
        let col = |c: usize| &colc[c * LEVELS..(c + 1) * LEVELS];
        let mut h = [0u16; LEVELS];
        for c in c0 - hr..=c0 + hr {
            for (a, &v) in h.iter_mut().zip(col(c)) {
                *a = a.wrapping_add(v as u16);
            }
        }
        for (i, o) in out.iter_mut().enumerate() {
            if i > 0 {
                let c = c0 + i;
                for ((a, &vi), &vo) in h.iter_mut().zip(col(c + hr)).zip(col(c - 1 - hr)) {
                    *a = a.wrapping_add(vi as u16).wrapping_sub(vo as u16);
                }
            }
            *o = h.iter().map(|&x| (x < k) as u8).sum();
        }
    }
}

/// Working memory of the screen: the map's levels and the column counts.
#[derive(Default)]
pub struct RectBound {
    base: u32,
    levels: Vec<u8>,
    colc: Vec<u8>,
    /// A row of levels past the top: what is taken out while the first
    /// window fills.
    none: Vec<u8>,
}

/// Whether [`RectBound::run`] takes a window of `(2 hd + 1) x (2 hr + 1)`:
/// at most 255 rows (its column counts are bytes) and 65 535 cells.
pub fn fits(hd: usize, hr: usize) -> bool {
    let rows = 2 * hd as u128 + 1;
    rows <= 255 && rows * (2 * hr as u128 + 1) <= u16::MAX as u128
}

impl RectBound {
    /// Empty working memory (grown on first use).
    pub fn new() -> Self {
        Self::default()
    }

    /// The level of a cut on the map of the last [`RectBound::run`]: a cell
    /// whose cut has a level below its `b_k` cannot cross.
    #[inline]
    pub fn level(&self, cut: f32) -> u8 {
        level_of(cut, self.base)
    }

    /// `b_k` of every tested cell of the `rows x cols` power `map` (rows
    /// circular, as the CFAR's Doppler axis): for each row `d` with
    /// `enabled[d]`, `out[d * ncut + i]` for the gate column `c0 + i`, over the
    /// rectangle `|dd| <= hd`, `|dc| <= hr` of `alpha * map` (`ncut =
    /// out.len() / rows`; rows not enabled are left as they were).
    ///
    /// # Panics
    /// If `map` is not `rows x cols`, a rectangle leaves the columns, the
    /// window is taller than the map or does not [`fits`], `k` is 0 or
    /// above the rectangle's cell count, or `out` or `enabled` does not
    /// match `rows`.
    #[allow(clippy::too_many_arguments)]
    pub fn run(
        &mut self,
        map: &[f32],
        (rows, cols): (usize, usize),
        (hd, hr): (usize, usize),
        alpha: f32,
        k: usize,
        c0: usize,
        enabled: &[bool],
        out: &mut [u8],
    ) {
        assert_eq!(
            map.len(),
            rows * cols,
            "RectBound: map is not {rows} x {cols}"
        );
        assert!(2 * hd < rows, "RectBound: window taller than the map");
        assert!(
            fits(hd, hr),
            "RectBound: a {hd} x {hr} half-window is too large"
        );
        let cells = (2 * hd + 1) * (2 * hr + 1);
        assert!(
            k >= 1 && k <= cells,
            "RectBound: rank {k} outside the rectangle"
        );
        assert_eq!(enabled.len(), rows, "RectBound: row mask length");
        assert_eq!(out.len() % rows, 0, "RectBound: out is not rows long");
        let ncut = out.len() / rows;
        assert!(
            ncut == 0 || (c0 >= hr && c0 + ncut + hr <= cols),
            "RectBound: a rectangle leaves the map"
        );
        let top = map.iter().fold(f32::NEG_INFINITY, |m, &x| m.max(alpha * x));
        self.base = raw(top).saturating_sub(LEVELS as u32 - 1);
        self.levels.resize(map.len(), 0);
        levels(map, alpha, self.base, &mut self.levels);
        self.colc.clear();
        self.colc.resize(cols * LEVELS, 0);
        self.none.clear();
        self.none.resize(cols, LEVELS as u8);
        let row = |r: usize| &self.levels[r * cols..(r + 1) * cols];
        // Rows d - hd ..= d + hd (circular) for d = 0 (each in, against a
        // level past the top, which takes nothing out), then one in, one out.
        for dd in 0..=2 * hd {
            step_columns(&mut self.colc, row((rows + dd - hd) % rows), &self.none);
        }
        for d in 0..rows {
            if d > 0 {
                let (i, o) = ((d + hd) % rows, (d + rows - 1 - hd) % rows);
                step_columns(&mut self.colc, row(i), row(o));
            }
            if enabled[d] && ncut > 0 {
                row_kth(
                    &self.colc,
                    c0,
                    hr,
                    k as u16,
                    &mut out[d * ncut..(d + 1) * ncut],
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Exp1};

    #[test]
    fn levels_follow_the_float_order_two_per_octave() {
        let xs = [
            f32::NEG_INFINITY,
            -1.0,
            -0.0,
            0.0,
            1e-30,
            0.5,
            1.0,
            1.4,
            1.5,
            2.0,
            7.0e30,
            f32::INFINITY,
        ];
        for w in xs.windows(2) {
            assert!(raw(w[0]) <= raw(w[1]), "{} {}", w[0], w[1]);
        }
        assert_eq!(raw(1.5) - raw(1.0), 1);
        assert_eq!(raw(2.0) - raw(1.0), 2);
        assert_eq!(raw(1.4), raw(1.0));
        assert_eq!(level_of(0.0, raw(1.0)), 0);
        assert_eq!(level_of(f32::INFINITY, raw(1.0)), LEVELS as u8 - 1);
        let mut a = vec![0u8; xs.len()];
        let mut b = vec![0u8; xs.len()];
        levels(&xs, 3.0, raw(1.0), &mut a);
        levels_baseline(&xs, 3.0, raw(1.0), &mut b);
        assert_eq!(a, b);
    }

    /// Every tested cell's `b_k` against sorting its rectangle's levels, on a
    /// map with ties, zeros, a strong echo and a spread wider than the levels
    /// (its faintest values clamp to level 0), rows wrapping.
    #[test]
    fn kth_level_is_the_rectangles_by_sorting() {
        let (rows, cols) = (24, 60);
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut map: Vec<f32> = (0..rows * cols)
            .map(|i| {
                let x: f64 = Exp1.sample(&mut rng);
                match i % 11 {
                    0 => (x * 2.0).floor() as f32,
                    5 => (x * 1e-14) as f32,
                    _ => x as f32,
                }
            })
            .collect();
        map[7 * cols + 30] = 1e6;
        let enabled: Vec<bool> = (0..rows).map(|d| d % 5 != 2).collect();
        for (hd, hr, k, alpha) in [(3, 6, 60, 5.0f32), (0, 4, 1, 1.0), (2, 2, 25, 0.3)] {
            let c0 = hr;
            let ncut = cols - 2 * hr;
            let mut out = vec![255u8; rows * ncut];
            let mut rb = RectBound::new();
            rb.run(
                &map,
                (rows, cols),
                (hd, hr),
                alpha,
                k,
                c0,
                &enabled,
                &mut out,
            );
            for d in 0..rows {
                for i in 0..ncut {
                    let got = out[d * ncut + i];
                    if !enabled[d] {
                        assert_eq!(got, 255, "row {d} is not tested");
                        continue;
                    }
                    let mut ls = Vec::new();
                    for dd in 0..=2 * hd {
                        let r = (d + rows + dd - hd) % rows;
                        for c in c0 + i - hr..=c0 + i + hr {
                            ls.push(rb.level(alpha * map[r * cols + c]));
                        }
                    }
                    ls.sort_unstable();
                    assert_eq!(got, ls[k - 1], "hd {hd} hr {hr} k {k}: row {d} col {i}");
                }
            }
        }
    }

    #[test]
    fn the_simd_builds_agree_with_the_baseline() {
        let cols = 40;
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let lv: Vec<u8> = (0..cols)
            .map(|_| {
                let x: f64 = Exp1.sample(&mut rng);
                ((x * 20.0) as usize).min(LEVELS - 1) as u8
            })
            .collect();
        let (mut ca, mut cb) = (vec![0u8; cols * LEVELS], vec![0u8; cols * LEVELS]);
        let none = vec![LEVELS as u8; cols];
        let lw: Vec<u8> = lv.iter().map(|&l| l / 2).collect();
        for (a, b) in [(&lv, &none), (&lv, &none), (&lw, &lv), (&lv, &none)] {
            step_columns(&mut ca, a, b);
            step_columns_baseline(&mut cb, a, b);
        }
        assert_eq!(ca, cb);
        // Column 0: three values in, one out, on or below the top level.
        assert_eq!(ca[LEVELS - 1], 3);
        let (mut a, mut b) = (vec![0u8; 30], vec![0u8; 30]);
        row_kth(&ca, 5, 5, 13, &mut a);
        row_kth_baseline(&cb, 5, 5, 13, &mut b);
        assert_eq!(a, b);
    }
}

//! Local-maximum non-maximum suppression: a CFAR crossing survives only when
//! no cell of the power map inside its NMS window (crossing or not) is larger.
//!
//! This is what "NMS-merged" means for two echoes closer than the window: the
//! weaker one's flank crossings are never reported, because the stronger
//! echo's main lobe is inside their window even when it did not itself cross
//! (or was cut by the raw list). The greedy rule of [`crate::nms::suppress`]
//! compares crossings only, so a crossing just past the suppression radius of
//! the strongest one survives. Range sidelobes of a strong peak in the same
//! Doppler row are removed too: the peak's own main lobe lies inside the
//! sidelobe's window. Ties are broken towards the lower `(row, col)`.

use crate::cfar::Crosser;

/// The map the window looks into: `power[row * cols + col]`, `rows x cols`,
/// Doppler (rows) cyclic, range (columns) clipped at the edges.
#[derive(Clone, Copy)]
pub struct PowerMap<'a> {
    /// Row-major power values.
    pub power: &'a [f32],
    /// Doppler rows.
    pub rows: u32,
    /// Range columns.
    pub cols: u32,
}

/// True when `c` is the largest cell of its `(2 range_bins + 1) x
/// (2 doppler_bins + 1)` window of `map` (ties: the lower `(row, col)` wins).
///
/// # Panics
/// If the map is smaller than `rows * cols` or `c` lies outside it.
pub fn is_local_maximum(c: &Crosser, map: &PowerMap, range_bins: u32, doppler_bins: u32) -> bool {
    let v0 = map.power[(c.row * map.cols + c.col) as usize];
    all_in_window(c, map, range_bins, doppler_bins, |_, r, col, v| {
        !outranks(v, (r, col), v0, (c.row, c.col))
    })
}

/// Visit the cells of `c`'s `(2 range_bins + 1) x (2 doppler_bins + 1)`
/// window, Doppler row by row (cyclic) and range column by column (clipped),
/// as `f(i, row, col, power)` with `i` the window row (0 = `doppler_bins`
/// rows below `c`); stop at the first `false`. True when every visit was.
///
/// # Panics
/// If the map is smaller than `rows * cols` or `c` lies outside it.
#[inline]
fn all_in_window(
    c: &Crosser,
    map: &PowerMap,
    range_bins: u32,
    doppler_bins: u32,
    mut f: impl FnMut(u32, u32, u32, f32) -> bool,
) -> bool {
    let (rows, cols) = (map.rows, map.cols);
    assert!(
        c.row < rows && c.col < cols,
        "localmax: cell outside the map"
    );
    let c_lo = c.col.saturating_sub(range_bins);
    let c_hi = (c.col + range_bins).min(cols - 1);
    let span = (2 * doppler_bins + 1).min(rows);
    for i in 0..span {
        let r = (c.row + rows - (doppler_bins % rows) + i) % rows;
        let line = &map.power[(r * cols) as usize..((r + 1) * cols) as usize];
        for col in c_lo..=c_hi {
            if !f(i, r, col, line[col as usize]) {
                return false;
            }
        }
    }
    true
}

/// Append to `kept` every cell of `cells` (any order) that is a local maximum
/// of `map`, preserving the order of `cells`. Returns the number kept.
pub fn suppress_local(
    cells: &[Crosser],
    map: &PowerMap,
    range_bins: u32,
    doppler_bins: u32,
    kept: &mut Vec<Crosser>,
) -> usize {
    let start = kept.len();
    kept.extend(
        cells
            .iter()
            .filter(|c| is_local_maximum(c, map, range_bins, doppler_bins)),
    );
    kept.len() - start
}

/// The lobe rule of [`is_lobe_resolved`]: a weaker peak inside a stronger
/// peak's NMS window is a second echo, and kept, when its power exceeds what
/// the stronger peak's taper response predicts at that offset by `margin`.
#[derive(Clone, Copy, Debug)]
pub struct LobeRule {
    /// Range bins per resolution cell (the zero-padding factor).
    pub range_bins_per_cell: f64,
    /// Doppler bins per resolution cell.
    pub doppler_bins_per_cell: f64,
    /// Linear power ratio (> 1) by which a second echo must exceed the
    /// stronger peak's predicted response.
    pub margin: f64,
    /// Power response of the taper `x` resolution cells from a peak,
    /// relative to the peak (1 at 0).
    pub response: fn(f64) -> f64,
}

/// True when `v` at `at` outranks `v0` at `at0` (ties: the lower
/// `(row, col)` wins), the order of [`is_local_maximum`].
fn outranks(v: f32, at: (u32, u32), v0: f32, at0: (u32, u32)) -> bool {
    v > v0 || (v == v0 && at < at0)
}

/// True when `(row, col)` is the largest cell of its 3 x 3 neighbourhood.
fn is_peak(map: &PowerMap, row: u32, col: u32) -> bool {
    let c = Crosser {
        row,
        col,
        power: map.power[(row * map.cols + col) as usize],
    };
    is_local_maximum(&c, map, 1, 1)
}

/// From `(row, col)`, step to the largest cell of the 3 x 3 neighbourhood
/// until a peak: that peak and the signed Doppler rows walked (the map is
/// cyclic in Doppler). At most `rows + cols` steps (every step strictly rises
/// in the tie order, so a peak is reached well before).
fn climb(map: &PowerMap, mut row: u32, mut col: u32) -> (u32, u32, i64) {
    let (rows, cols) = (map.rows, map.cols);
    let mut walked = 0i64;
    for _ in 0..(rows + cols) {
        let here = map.power[(row * cols + col) as usize];
        let mut best = (here, row, col, 0i64);
        for dr in [-1i64, 0, 1] {
            let r = ((row as i64 + dr).rem_euclid(rows as i64)) as u32;
            for dc in [-1i64, 0, 1] {
                let cc = col as i64 + dc;
                if cc < 0 || cc >= cols as i64 {
                    continue;
                }
                let v = map.power[(r * cols + cc as u32) as usize];
                if outranks(v, (r, cc as u32), best.0, (best.1, best.2)) {
                    best = (v, r, cc as u32, dr);
                }
            }
        }
        if (best.1, best.2) == (row, col) {
            break;
        }
        walked += best.3;
        row = best.1;
        col = best.2;
    }
    (row, col, walked)
}

/// True when `c` is a peak of its own 3 x 3 neighbourhood and no stronger
/// echo explains it: every cell inside its `(2 range_bins + 1) x
/// (2 doppler_bins + 1)` window that outranks it is followed uphill to its
/// peak `P` (which may lie outside the window), and `c` is kept only if
/// `v0 > margin P response(dr / range_bins_per_cell) response(dd /
/// doppler_bins_per_cell)` for every such `P` at `(dr, dd)` bins from `c`.
/// A stronger echo's own flank or sidelobe is what the rule predicts, so it
/// is not split off; a second echo that stands above the prediction is kept
/// (two echoes closer than the window, e.g. diagonal neighbours in range and
/// Doppler, which [`is_local_maximum`] merges).
///
/// # Panics
/// If the map is smaller than `rows * cols` or `c` lies outside it.
pub fn is_lobe_resolved(
    c: &Crosser,
    map: &PowerMap,
    range_bins: u32,
    doppler_bins: u32,
    rule: &LobeRule,
) -> bool {
    assert!(
        c.row < map.rows && c.col < map.cols,
        "localmax: cell outside the map"
    );
    if !is_peak(map, c.row, c.col) {
        return false;
    }
    let cols = map.cols;
    let v0 = map.power[(c.row * cols + c.col) as usize];
    let mut explained_by: Vec<(u32, u32)> = Vec::new();
    all_in_window(c, map, range_bins, doppler_bins, |i, r, col, v| {
        if !outranks(v, (r, col), v0, (c.row, c.col)) {
            return true;
        }
        let (pr, pc, walked) = climb(map, r, col);
        if explained_by.contains(&(pr, pc)) {
            return true;
        }
        explained_by.push((pr, pc));
        let peak = f64::from(map.power[(pr * cols + pc) as usize]);
        let dd = f64::from(i) - f64::from(doppler_bins) + walked as f64;
        let dr = f64::from(pc) - f64::from(c.col);
        let predicted = peak
            * (rule.response)(dr / rule.range_bins_per_cell)
            * (rule.response)(dd / rule.doppler_bins_per_cell);
        f64::from(v0) > rule.margin * predicted
    })
}

/// Append to `kept` every cell of `cells` that [`is_lobe_resolved`] keeps,
/// preserving the order of `cells`. Returns the number kept.
pub fn suppress_lobe(
    cells: &[Crosser],
    map: &PowerMap,
    range_bins: u32,
    doppler_bins: u32,
    rule: &LobeRule,
    kept: &mut Vec<Crosser>,
) -> usize {
    let start = kept.len();
    kept.extend(
        cells
            .iter()
            .filter(|c| is_lobe_resolved(c, map, range_bins, doppler_bins, rule)),
    );
    kept.len() - start
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(row: u32, col: u32, power: f32) -> Crosser {
        Crosser { row, col, power }
    }

    #[test]
    fn a_flank_crossing_past_the_radius_is_hidden_by_a_non_crossing_peak() {
        // 8 rows x 40 cols; a strong peak at (2, 10), a weaker one's flank at (2, 26).
        let (rows, cols) = (8u32, 40u32);
        let mut p = vec![1.0f32; (rows * cols) as usize];
        p[(2 * cols + 10) as usize] = 100.0;
        p[(2 * cols + 13) as usize] = 60.0; // main-lobe flank of the peak, not a crosser
        p[(2 * cols + 26) as usize] = 20.0;
        p[(6 * cols + 30) as usize] = 5.0; // isolated: a true local maximum
        let map = PowerMap {
            power: &p,
            rows,
            cols,
        };
        let cells = [c(2, 10, 100.0), c(2, 26, 20.0), c(6, 30, 5.0)];
        let mut kept = Vec::new();
        // Greedy with radius 14 keeps (2, 26) (16 bins from the peak); local-max does not:
        // (2, 13) is inside its window and larger.
        assert_eq!(suppress_local(&cells, &map, 14, 2, &mut kept), 2);
        assert_eq!(kept, vec![c(2, 10, 100.0), c(6, 30, 5.0)]);
    }

    #[test]
    fn doppler_wraps_and_ties_go_to_the_lower_cell() {
        let (rows, cols) = (8u32, 10u32);
        let mut p = vec![0.0f32; (rows * cols) as usize];
        p[(7 * cols + 5) as usize] = 9.0;
        p[(cols + 5) as usize] = 9.0; // two rows away through the wrap, same power
        let map = PowerMap {
            power: &p,
            rows,
            cols,
        };
        assert!(is_local_maximum(&c(1, 5, 9.0), &map, 1, 2));
        assert!(!is_local_maximum(&c(7, 5, 9.0), &map, 1, 2));
        // Outside the Doppler window both survive.
        assert!(is_local_maximum(&c(7, 5, 9.0), &map, 1, 1));
    }

    const RULE: LobeRule = LobeRule {
        range_bins_per_cell: 6.5,
        doppler_bins_per_cell: 2.0,
        margin: 2.0,
        response: isac_types::special::hann_power_response,
    };

    /// Ideal echoes `(row, col, power)` on a 32 x 120 map, each the
    /// separable Hann response in bins, plus a floor of 1e-9.
    fn echoes(list: &[(f64, f64, f64)]) -> Vec<f32> {
        let (rows, cols) = (32usize, 120usize);
        let mut p = vec![1e-9f32; rows * cols];
        for r in 0..rows {
            for c in 0..cols {
                for &(er, ec, ep) in list {
                    let v = ep
                        * (RULE.response)((c as f64 - ec) / RULE.range_bins_per_cell)
                        * (RULE.response)((r as f64 - er) / RULE.doppler_bins_per_cell);
                    p[r * cols + c] += v as f32;
                }
            }
        }
        p
    }

    fn map_of(p: &[f32]) -> PowerMap<'_> {
        PowerMap {
            power: p,
            rows: 32,
            cols: 120,
        }
    }

    fn crossings(p: &[f32], cols: u32, above: f32) -> Vec<Crosser> {
        p.iter()
            .enumerate()
            .filter(|(_, &v)| v > above)
            .map(|(i, &v)| c(i as u32 / cols, i as u32 % cols, v))
            .collect()
    }

    #[test]
    fn lobe_rule_keeps_a_second_echo_the_window_merges() {
        // Echoes 1.5 cells apart in range (9.75 bins) and 1.5 in Doppler
        // (3 bins), 6 dB apart: both stand as peaks, the window keeps only
        // the stronger. (In range alone the Hann main lobe, two cells to its
        // null, leaves no second peak this close.)
        let p = echoes(&[(16.0, 40.0, 1.0), (19.0, 49.75, 0.25)]);
        let map = map_of(&p);
        let cells = crossings(&p, 120, 1e-3);
        let (mut window, mut lobe) = (Vec::new(), Vec::new());
        assert_eq!(suppress_local(&cells, &map, 14, 5, &mut window), 1);
        assert_eq!(suppress_lobe(&cells, &map, 14, 5, &RULE, &mut lobe), 2);
        assert_eq!((lobe[0].row, lobe[0].col), (16, 40));
        assert_eq!((lobe[1].row, lobe[1].col), (19, 50));
    }

    #[test]
    fn lobe_rule_does_not_split_one_echo() {
        // One echo off the bin grid: its flanks and sidelobes are exactly
        // what the rule predicts, so only the peak survives, even with every
        // cell above -60 dB a crossing.
        let p = echoes(&[(16.3, 40.4, 1.0)]);
        let map = map_of(&p);
        let cells = crossings(&p, 120, 1e-6);
        let mut kept = Vec::new();
        let n = suppress_lobe(&cells, &map, 14, 5, &RULE, &mut kept);
        // Range sidelobes beyond the 14-bin radius (2.36 cells = 15.3 bins)
        // are outside every window, as for the window rule.
        let mut window = Vec::new();
        let w = suppress_local(&cells, &map, 14, 5, &mut window);
        assert_eq!(n, w, "lobe {kept:?} vs window {window:?}");
        assert!(kept.iter().any(|k| (k.row, k.col) == (16, 40)));
        assert!(kept
            .iter()
            .all(|k| (k.col as i64 - 40).abs() > 14 || (k.row, k.col) == (16, 40)));
    }

    #[test]
    fn lobe_rule_drops_an_echo_buried_in_the_main_lobe() {
        // 20 dB weaker, one cell away: no peak of its own, nothing to keep.
        let p = echoes(&[(16.0, 40.0, 1.0), (16.0, 46.5, 0.01)]);
        let map = map_of(&p);
        let cells = crossings(&p, 120, 1e-3);
        let mut kept = Vec::new();
        assert_eq!(suppress_lobe(&cells, &map, 14, 5, &RULE, &mut kept), 1);
    }
}

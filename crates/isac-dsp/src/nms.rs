//! Greedy non-maximum suppression on a range-Doppler grid whose Doppler axis
//! is cyclic: the strongest remaining cell is kept and suppresses every weaker
//! cell within `range_bins` columns **and** `doppler_bins` rows of it, so one
//! physical target yields one detection per CPI.

use crate::cfar::Crosser;

/// Cyclic distance between two rows of an `rows`-row axis.
#[inline]
pub fn cyclic_distance(a: u32, b: u32, rows: u32) -> u32 {
    let d = a.abs_diff(b) % rows;
    d.min(rows - d)
}

/// Sort `cells` strongest first (ties: lower row, then lower column, so the
/// order is deterministic).
pub fn sort_strongest_first(cells: &mut [Crosser]) {
    cells.sort_unstable_by(|a, b| {
        b.power
            .total_cmp(&a.power)
            .then(a.row.cmp(&b.row))
            .then(a.col.cmp(&b.col))
    });
}

/// Greedy NMS over `cells` already sorted strongest first: appends the kept
/// cells to `kept` (strongest first). Returns the number kept.
///
/// # Panics
/// If `rows == 0`.
pub fn suppress(
    cells: &[Crosser],
    range_bins: u32,
    doppler_bins: u32,
    rows: u32,
    kept: &mut Vec<Crosser>,
) -> usize {
    assert!(rows > 0, "nms::suppress: zero rows");
    let start = kept.len();
    for c in cells {
        let hidden = kept[start..].iter().any(|k| {
            k.col.abs_diff(c.col) <= range_bins
                && cyclic_distance(k.row, c.row, rows) <= doppler_bins
        });
        if !hidden {
            kept.push(*c);
        }
    }
    kept.len() - start
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(row: u32, col: u32, power: f32) -> Crosser {
        Crosser { row, col, power }
    }

    #[test]
    fn keeps_local_maxima_and_wraps_doppler() {
        let mut cells = vec![
            c(10, 100, 5.0),
            c(11, 104, 9.0), // the peak
            c(12, 118, 4.0), // 14 bins away: suppressed
            c(11, 119, 3.0), // 15 bins away: kept
            c(127, 50, 8.0), // near the wrap
            c(2, 52, 6.0),   // 3 rows away through the wrap: suppressed
            c(9, 50, 1.0),   // 10 rows away: kept
        ];
        sort_strongest_first(&mut cells);
        let mut kept = Vec::new();
        let n = suppress(&cells, 14, 5, 128, &mut kept);
        assert_eq!(n, 4);
        assert_eq!(
            kept,
            vec![
                c(11, 104, 9.0),
                c(127, 50, 8.0),
                c(11, 119, 3.0),
                c(9, 50, 1.0)
            ]
        );
        assert_eq!(cyclic_distance(127, 2, 128), 3);
    }
}

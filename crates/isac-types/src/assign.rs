//! Optimal one-to-one assignment (Kuhn-Munkres with potentials, O(n^2 m)).
//!
//! Shared by the tracker's GNN associator and by every matcher of the
//! evaluation, which is one of two calls: [`min_cost`] (every row
//! of the smaller side is assigned; GOSPA, IDF1) and [`gated_min_cost`] (only
//! feasible pairs, as many of them as possible, then the cheapest; track
//! attribution and detection availability).

/// Minimum-cost assignment of a `rows x cols` cost matrix (row-major, finite
/// values). Returns, per row, the assigned column; exactly `min(rows, cols)`
/// rows are assigned.
///
/// # Panics
/// When `cost.len() != rows * cols` (a caller bug, not user input).
pub fn min_cost(cost: &[f64], rows: usize, cols: usize) -> Vec<Option<usize>> {
    assert_eq!(cost.len(), rows * cols, "cost matrix shape");
    if rows == 0 || cols == 0 {
        return vec![None; rows];
    }
    if rows <= cols {
        solve(rows, cols, |i, j| cost[i * cols + j])
    } else {
        // Solve the transpose and invert the answer.
        let by_col = solve(cols, rows, |j, i| cost[i * cols + j]);
        let mut out = vec![None; rows];
        for (j, i) in by_col.into_iter().enumerate() {
            if let Some(i) = i {
                out[i] = Some(j);
            }
        }
        out
    }
}

/// Assignment restricted to feasible pairs (`feasible[i * cols + j]`): it
/// maximises the number of feasible pairs first, then minimises their total
/// cost. Infeasible pairs are never returned.
///
/// # Panics
/// When a slice length is not `rows * cols`.
pub fn gated_min_cost(
    cost: &[f64],
    feasible: &[bool],
    rows: usize,
    cols: usize,
) -> Vec<Option<usize>> {
    assert_eq!(cost.len(), rows * cols, "cost matrix shape");
    assert_eq!(feasible.len(), rows * cols, "feasibility shape");
    // An infeasible pair costs more than every feasible pair together, so one
    // more feasible pair always beats any saving in cost.
    let total: f64 = cost
        .iter()
        .zip(feasible)
        .filter(|(_, &f)| f)
        .map(|(c, _)| c.abs())
        .sum();
    let big = 2.0 * total + 1.0;
    let padded: Vec<f64> = cost
        .iter()
        .zip(feasible)
        .map(|(&c, &f)| if f { c } else { big })
        .collect();
    let mut out = min_cost(&padded, rows, cols);
    for (i, slot) in out.iter_mut().enumerate() {
        if let Some(j) = *slot {
            if !feasible[i * cols + j] {
                *slot = None;
            }
        }
    }
    out
}

/// Shortest-augmenting-path Hungarian method for `n <= m`.
fn solve(n: usize, m: usize, a: impl Fn(usize, usize) -> f64) -> Vec<Option<usize>> {
    // 1-based potentials; column 0 is the virtual start column.
    let mut u = vec![0.0f64; n + 1];
    let mut v = vec![0.0f64; m + 1];
    let mut owner = vec![0usize; m + 1]; // row owning column j (0 = none)
    let mut way = vec![0usize; m + 1];
    for i in 1..=n {
        owner[0] = i;
        let mut j0 = 0usize;
        let mut minv = vec![f64::INFINITY; m + 1];
        let mut used = vec![false; m + 1];
        loop {
            used[j0] = true;
            let i0 = owner[j0];
            let mut delta = f64::INFINITY;
            let mut j1 = 0usize;
            for j in 1..=m {
                if !used[j] {
                    let cur = a(i0 - 1, j - 1) - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=m {
                if used[j] {
                    u[owner[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if owner[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            owner[j0] = owner[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut out = vec![None; n];
    for j in 1..=m {
        if owner[j] != 0 {
            out[owner[j] - 1] = Some(j - 1);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Cost of the best assignment of min(rows, cols) pairs, by enumeration.
    fn brute(cost: &[f64], rows: usize, cols: usize) -> f64 {
        fn rec(
            i: usize,
            rows: usize,
            cols: usize,
            used: &mut Vec<bool>,
            c: &[f64],
            left: usize,
        ) -> f64 {
            if left == 0 {
                return 0.0;
            }
            if i == rows {
                return f64::INFINITY;
            }
            let mut best = if rows - i > left {
                rec(i + 1, rows, cols, used, c, left)
            } else {
                f64::INFINITY
            };
            for j in 0..cols {
                if !used[j] {
                    used[j] = true;
                    best = best.min(c[i * cols + j] + rec(i + 1, rows, cols, used, c, left - 1));
                    used[j] = false;
                }
            }
            best
        }
        rec(0, rows, cols, &mut vec![false; cols], cost, rows.min(cols))
    }

    #[test]
    fn hand_case() {
        // row0 -> 0 plus row1 -> 1 costs 1 + 2 = 3; the swap costs 4 + 1 = 5.
        let c = [1.0, 4.0, 1.0, 2.0];
        assert_eq!(min_cost(&c, 2, 2), vec![Some(0), Some(1)]);
        // Both rows want column 1 or 2 cheaply: 1 + 1 = 2 is the unique optimum.
        let c = [5.0, 1.0, 2.0, 9.0, 9.0, 1.0];
        assert_eq!(min_cost(&c, 2, 3), vec![Some(1), Some(2)]);
        assert_eq!(min_cost(&[], 0, 3), Vec::<Option<usize>>::new());
        assert_eq!(min_cost(&[], 2, 0), vec![None, None]);
    }

    #[test]
    fn matches_brute_force_on_random_rectangles() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..400 {
            let rows = rng.gen_range(1..=5);
            let cols = rng.gen_range(1..=5);
            let c: Vec<f64> = (0..rows * cols).map(|_| rng.gen_range(0.0..10.0)).collect();
            let a = min_cost(&c, rows, cols);
            assert_eq!(a.iter().flatten().count(), rows.min(cols));
            let mut seen = vec![false; cols];
            let mut total = 0.0;
            for (i, j) in a.iter().enumerate() {
                if let Some(j) = *j {
                    assert!(!seen[j]);
                    seen[j] = true;
                    total += c[i * cols + j];
                }
            }
            assert!((total - brute(&c, rows, cols)).abs() < 1e-9);
        }
    }

    #[test]
    fn gated_prefers_more_pairs_then_cost() {
        // Row 0 can take col 0 (cost 1) or col 1 (cost 5); row 1 only col 0 (cost 1).
        // Two feasible pairs (row0->1, row1->0) beat one cheap pair.
        let cost = [1.0, 5.0, 1.0, 0.0];
        let feas = [true, true, true, false];
        assert_eq!(gated_min_cost(&cost, &feas, 2, 2), vec![Some(1), Some(0)]);
        // Nothing feasible: nothing assigned.
        assert_eq!(gated_min_cost(&cost, &[false; 4], 2, 2), vec![None, None]);
    }
}

//! Minimum-cost assignment (Kuhn-Munkres with potentials, O(n^2 m)).

/// Assign each of the `n` rows of an `n x m` cost matrix (`n <= m`, row
/// major) to a distinct column minimizing the total cost. Returns the column
/// of each row.
///
/// # Panics
/// When `costs.len() != n * m`, `n > m`, or a cost is not finite.
pub fn hungarian(costs: &[f64], n: usize, m: usize) -> Vec<usize> {
    assert_eq!(costs.len(), n * m, "cost matrix must be n x m");
    assert!(n <= m, "hungarian needs rows <= columns");
    assert!(costs.iter().all(|c| c.is_finite()), "costs must be finite");
    if n == 0 {
        return Vec::new();
    }
    // 1-based potentials u (rows), v (columns); way[j] = previous column on the
    // augmenting path; p[j] = row matched to column j (0 = none).
    let mut u = vec![0.0; n + 1];
    let mut v = vec![0.0; m + 1];
    let mut p = vec![0usize; m + 1];
    let mut way = vec![0usize; m + 1];
    for i in 1..=n {
        p[0] = i;
        let mut j0 = 0usize;
        let mut minv = vec![f64::INFINITY; m + 1];
        let mut used = vec![false; m + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = f64::INFINITY;
            let mut j1 = 0usize;
            for j in 1..=m {
                if used[j] {
                    continue;
                }
                let cur = costs[(i0 - 1) * m + (j - 1)] - u[i0] - v[j];
                if cur < minv[j] {
                    minv[j] = cur;
                    way[j] = j0;
                }
                if minv[j] < delta {
                    delta = minv[j];
                    j1 = j;
                }
            }
            for j in 0..=m {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut assignment = vec![0usize; n];
    for j in 1..=m {
        if p[j] != 0 {
            assignment[p[j] - 1] = j - 1;
        }
    }
    assignment
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn brute(costs: &[f64], n: usize, m: usize) -> f64 {
        fn rec(costs: &[f64], n: usize, m: usize, i: usize, used: &mut Vec<bool>) -> f64 {
            if i == n {
                return 0.0;
            }
            let mut best = f64::INFINITY;
            for j in 0..m {
                if !used[j] {
                    used[j] = true;
                    best = best.min(costs[i * m + j] + rec(costs, n, m, i + 1, used));
                    used[j] = false;
                }
            }
            best
        }
        rec(costs, n, m, 0, &mut vec![false; m])
    }

    #[test]
    fn matches_brute_force_on_random_rectangles() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for _ in 0..300 {
            let n = rng.gen_range(1..=5);
            let m = rng.gen_range(n..=7);
            let costs: Vec<f64> = (0..n * m).map(|_| rng.gen_range(-5.0..20.0)).collect();
            let a = hungarian(&costs, n, m);
            let mut seen = vec![false; m];
            let mut total = 0.0;
            for (i, &j) in a.iter().enumerate() {
                assert!(!seen[j], "column used twice");
                seen[j] = true;
                total += costs[i * m + j];
            }
            assert!((total - brute(&costs, n, m)).abs() < 1e-9);
        }
    }

    #[test]
    fn hand_computed_three_by_three() {
        // Optimal: row0->col1 (1), row1->col0 (2), row2->col2 (2) = 5.
        let c = [4.0, 1.0, 3.0, 2.0, 0.0, 5.0, 3.0, 2.0, 2.0];
        assert_eq!(hungarian(&c, 3, 3), vec![1, 0, 2]);
    }
}

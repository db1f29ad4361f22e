//! Gaussian sums: the birth split on a velocity grid, a position split, and
//! moment-matched reduction.

use super::*;

/// A Gaussian sum of the birth state carried (never reduced) through the
/// transit: the velocity prior split on an `n x n` grid along its two
/// largest eigenvectors (weights the spread's density at the grid), every component updated by `u`, weights by
/// their likelihoods. The reported state is the moment-matched mixture.
pub(crate) fn birth_mixture(est: &GaussianState<6>, n: usize) -> Vec<(f64, GaussianState<6>)> {
    let pv = est.covariance.fixed_view::<3, 3>(3, 3).into_owned();
    let eig = nalgebra::SymmetricEigen::new(pv);
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|a, b| eig.eigenvalues[*b].total_cmp(&eig.eigenvalues[*a]));
    // Component sigma `shrink`, grid step 1.5 of it, the grid out to 2.5
    // sigma of the spread; positions rescaled so the mixture's variance is
    // the prior's exactly.
    let h = (n as f64 - 1.0) / 2.0;
    let shrink = 2.5 / ((1.5 * h).powi(2) + 6.25).sqrt();
    let spread2 = 1.0 - shrink * shrink;
    let grid: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            let a = (i as f64 - h) * 1.5 * shrink;
            (a, (-0.5 * a * a / spread2).exp())
        })
        .collect();
    let wsum: f64 = grid.iter().map(|g| g.1).sum();
    let var: f64 = grid.iter().map(|g| g.1 * g.0 * g.0).sum::<f64>() / wsum;
    let scale = (spread2 / var).sqrt();
    let mut comps = Vec::new();
    let mut cov = est.covariance;
    let dirs: Vec<(Vector<6>, f64)> = idx[..2]
        .iter()
        .map(|i| {
            let u = eig.eigenvectors.column(*i).into_owned();
            let mut d = Vector::<6>::zeros();
            d.fixed_rows_mut::<3>(3).copy_from(&u);
            (d, eig.eigenvalues[*i].sqrt())
        })
        .collect();
    for (d, sd) in &dirs {
        cov -= d * d.transpose() * (sd * sd * (1.0 - shrink * shrink));
    }
    for (a, wa) in &grid {
        for (b, wb) in &grid {
            let m = est.mean
                + dirs[0].0 * (a * scale * dirs[0].1)
                + dirs[1].0 * (b * scale * dirs[1].1);
            comps.push((wa * wb, GaussianState::new(m, cov, est.t_s)));
        }
    }
    let tot: f64 = comps.iter().map(|c| c.0).sum();
    comps.iter_mut().for_each(|c| c.0 /= tot);
    comps
}

/// Each component split three ways (Huber) along its largest position
/// eigenvector.
pub(crate) fn split_position(comps: Vec<(f64, GaussianState<6>)>) -> Vec<(f64, GaussianState<6>)> {
    let (w3, off, shrink) = (
        [0.2252246249, 0.5495507502, 0.2252246249],
        [-1.0575154615, 0.0, 1.0575154615],
        0.6715662887,
    );
    let mut out = Vec::new();
    for (w, c) in comps {
        let pp = c.covariance.fixed_view::<3, 3>(0, 0).into_owned();
        let eig = nalgebra::SymmetricEigen::new(pp);
        let i = eig.eigenvalues.imax();
        let mut u = Vector::<6>::zeros();
        u.fixed_rows_mut::<3>(0)
            .copy_from(&eig.eigenvectors.column(i).into_owned());
        let sd = eig.eigenvalues[i].sqrt();
        let cov = c.covariance - u * u.transpose() * (sd * sd * (1.0 - shrink * shrink));
        for k in 0..3 {
            out.push((
                w * w3[k],
                GaussianState::new(c.mean + u * (off[k] * sd), cov, c.t_s),
            ));
        }
    }
    out
}

pub(crate) fn reduce(comps: &[(f64, GaussianState<6>)]) -> GaussianState<6> {
    let mean = comps
        .iter()
        .fold(Vector::<6>::zeros(), |a, (w, c)| a + c.mean * *w);
    let cov = comps.iter().fold(Matrix::<6, 6>::zeros(), |a, (w, c)| {
        let d = c.mean - mean;
        a + (c.covariance + d * d.transpose()) * *w
    });
    GaussianState::new(mean, (cov + cov.transpose()) * 0.5, comps[0].1.t_s)
}

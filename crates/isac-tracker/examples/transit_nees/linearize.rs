//! Linearization rules beyond the EKF: iterated posterior linearization
//! (Taylor and cubature SLR), the Gaussian-sum split, the cubature rules.

use super::*;

/// Iterated posterior linearization (Taylor form): relinearize at the
/// current posterior with its second-order terms, update the prior again.
pub(crate) fn iplf(
    pred: &GaussianState<6>,
    z: &Vector<4>,
    model: &Bistatic3d,
    iters: usize,
) -> GaussianState<6> {
    let r = model.noise_covariance();
    let (xp, p) = (pred.mean, pred.covariance);
    let (mut m, mut pj) = (xp, p);
    for _ in 0..iters.max(1) {
        let h = model.jacobian(&m);
        let (bias, omega) = isac_tracker::updater::second_order_terms(&pj, model, &m);
        let zhat = model.function(&m) + bias + h * (xp - m);
        let nu = model.residual(z, &zhat);
        let s = h * p * h.transpose() + r + omega;
        let k = p * h.transpose() * s.try_inverse().unwrap();
        m = xp + k * nu;
        let a = Matrix::<6, 6>::identity() - k * h;
        pj = a * p * a.transpose() + k * (r + omega) * k.transpose();
        pj = (pj + pj.transpose()) * 0.5;
    }
    GaussianState::new(m, pj, pred.t_s)
}

/// Huber's 3-component split of `N(m, P)` along each of the `dirs` largest
/// eigenvectors of `P`, each component updated by the second-order EKF,
/// the posterior mixture reduced to one Gaussian.
pub(crate) fn split_update(
    pred: &GaussianState<6>,
    z: &Vector<4>,
    model: &Bistatic3d,
    dirs: usize,
) -> GaussianState<6> {
    let so = ExtendedKalmanUpdater {
        second_order: true,
        ..ExtendedKalmanUpdater::plain(true)
    };
    let mut comps = vec![(1.0, pred.clone())];
    let (w3, off, shrink) = (
        [0.2252246249, 0.5495507502, 0.2252246249],
        [-1.0575154615, 0.0, 1.0575154615],
        0.6715662887,
    );
    for _ in 0..dirs {
        let mut next = Vec::new();
        for (w, c) in &comps {
            let eig = nalgebra::SymmetricEigen::new(c.covariance);
            let (mut bi, mut bv) = (0, 0.0);
            for i in 0..6 {
                if eig.eigenvalues[i] > bv {
                    bv = eig.eigenvalues[i];
                    bi = i;
                }
            }
            let u = eig.eigenvectors.column(bi).into_owned();
            let sd = bv.sqrt();
            let cov = c.covariance - u * u.transpose() * bv * (1.0 - shrink * shrink);
            for k in 0..3 {
                next.push((
                    w * w3[k],
                    GaussianState::new(c.mean + u * (off[k] * sd), cov, c.t_s),
                ));
            }
        }
        comps = next;
    }
    let mut post = Vec::new();
    let mut tot = 0.0;
    for (w, c) in &comps {
        let mp = Updater::<6, 4>::predict_measurement(&so, c, model).expect("PD");
        let nu = model.residual(z, &mp.mean);
        let l = w * mp.likelihood(&nu);
        tot += l;
        post.push((l, so.update(c, &mp, &nu, model)));
    }
    let mean = post
        .iter()
        .fold(Vector::<6>::zeros(), |a, (l, c)| a + c.mean * (l / tot));
    let cov = post.iter().fold(Matrix::<6, 6>::zeros(), |a, (l, c)| {
        let d = c.mean - mean;
        a + (c.covariance + d * d.transpose()) * (l / tot)
    });
    GaussianState::new(mean, (cov + cov.transpose()) * 0.5, pred.t_s)
}

/// Cubature points and weights of `N(m, p)`: the third-degree rule (2N
/// points) or, with `fifth`, the fifth-degree rule (2N^2 + 1 points).
pub(crate) fn rule(m: &Vector<6>, p: &Matrix<6, 6>, fifth: bool) -> Vec<(f64, Vector<6>)> {
    let l = nalgebra::Cholesky::new(*p).expect("PD").l();
    let n: f64 = 6.0;
    let mut out = Vec::new();
    if !fifth {
        for i in 0..6 {
            let c = l.column(i).into_owned() * n.sqrt();
            out.push((1.0 / 12.0, m + c));
            out.push((1.0 / 12.0, m - c));
        }
        return out;
    }
    let (w0, w1, w2) = (
        2.0 / (n + 2.0),
        (4.0 - n) / (2.0 * (n + 2.0).powi(2)),
        1.0 / (n + 2.0).powi(2),
    );
    out.push((w0, *m));
    let a = (n + 2.0).sqrt();
    let b = ((n + 2.0) / 2.0).sqrt();
    for i in 0..6 {
        let c = l.column(i).into_owned();
        out.push((w1, m + c * a));
        out.push((w1, m - c * a));
        for j in (i + 1)..6 {
            let d = l.column(j).into_owned();
            for (si, sj) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                out.push((w2, m + (c * si + d * sj) * b));
            }
        }
    }
    out
}

/// Statistical linear regression of `h` about `N(m, p)`: `z ~ A x + b + e`,
/// `e ~ N(0, omega)`.
pub(crate) fn slr<M: MeasurementModel<6, 4>>(
    model: &M,
    m: &Vector<6>,
    p: &Matrix<6, 6>,
    fifth: bool,
) -> (Matrix<4, 6>, Vector<4>, Matrix<4, 4>) {
    let pts = rule(m, p, fifth);
    let c = model.function(m);
    let dz: Vec<Vector<4>> = pts
        .iter()
        .map(|(_, x)| model.residual(&model.function(x), &c))
        .collect();
    let zb = pts
        .iter()
        .zip(&dz)
        .fold(Vector::<4>::zeros(), |a, ((w, _), d)| a + d * *w);
    let mut pzz = Matrix::<4, 4>::zeros();
    let mut pxz = Matrix::<6, 4>::zeros();
    for ((w, x), d) in pts.iter().zip(&dz) {
        let e = d - zb;
        pzz += e * e.transpose() * *w;
        pxz += (x - m) * e.transpose() * *w;
    }
    let a = pxz.transpose() * p.try_inverse().unwrap();
    let omega = pzz - a * p * a.transpose();
    (a, c + zb - a * m, (omega + omega.transpose()) * 0.5)
}

/// Iterated posterior linearization with sigma-point SLR (Garcia-Fernandez
/// et al. 2015): regress `h` about the current posterior, update the prior.
pub(crate) fn iplf_slr(
    pred: &GaussianState<6>,
    z: &Vector<4>,
    model: &Bistatic3d,
    iters: usize,
    fifth: bool,
) -> GaussianState<6> {
    let (m, pj) = y_update(
        &pred.mean,
        &pred.covariance,
        z,
        model,
        &model.noise_covariance(),
        iters,
        fifth,
    );
    GaussianState::new(m, pj, pred.t_s)
}

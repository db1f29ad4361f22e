//! Where the default filter's transit inconsistency comes from: per-CPI
//! ANEES (and its position / velocity parts, 3 dof each) of UAV-A's whole
//! transit (64 CPIs) over Monte Carlo runs, truth from the default's process
//! noise, measurements from the default's floor `R`, each run started from
//! the initiator's birth covariance with its initial error drawn from it
//! (the set-up of `tests/transit.rs`).
//!
//! `cargo run --release -p isac-tracker --example transit_nees -- ARM [runs]`
//! with ARM one of `ekf`, `so` (second-order EKF), `ckf` (cubature), `iplfN`
//! (iterated posterior linearization, second-order Taylor terms at the
//! current posterior, N iterations), `truthlin` (the EKF linearized at the
//! true state: what the filter would report with no linearization error),
//! `norr` (the EKF told the range rate is worthless, sigma 100 m/s),
//! `truthlin_norr` and `splitN` (Huber's 3-way Gaussian-sum split of the
//! prior along its N largest eigenvectors, second-order EKF per component,
//! reduced to one Gaussian after each update), `slrN` / `slr5_N` (iterated
//! posterior linearization by statistical linear regression with the third-
//! or fifth-degree cubature rule, N iterations), `seq` / `seqso` (range and
//! angles first, then the range rate, cubature / second-order EKF),
//! `flat` / `flat5` (the cubature update done in flat coordinates
//! `(p, v . g(p), v . b, v . c)`, in which the range rate is a state
//! component: prior mapped in and posterior mapped back by the third- /
//! fifth-degree rule), `flat5iN` / `flatiterN` (the same with N posterior
//! relinearizations), `flatseq` (range and angles in Cartesian first),
//! `carry` / `carry5` (the Gaussian kept in flat coordinates from CPI to
//! CPI, the frame `b, c` re-anchored at each predicted mean, the prediction
//! by the cubature rule over state and process noise; `carryy` / `carry5y`
//! score it in its own flat coordinates) and `coloured` (the second-order
//! EKF with the range rate's linearization error carried as an AR(1) noise
//! state, its variance and lag-one covariance from the filter's own `P`:
//! see `Coloured`), `mixN` / `mixsoN` (a Gaussian sum of the birth on an
//! `N x N` grid over the two unobserved velocity axes, carried, cubature /
//! second-order EKF per component), `mixcolN` (the same sum, `coloured` per
//! component) and `mixcolpN` (also split three ways along each component's
//! largest position axis). An optional third argument is the seed (default 21):
//! independent 400-run batches measure how often even a consistent filter
//! leaves the per-CPI band somewhere. Each run prints the count of CPIs
//! outside the per-CPI 95 % band and outside the simultaneous band (each
//! CPI at `1 - 0.05 / 64`). Results: docs/tracker.md, "Transit consistency".
use isac_tracker::synth::paper_geometry;
use isac_tracker::{
    Bistatic3d, BistaticModel, ConstantVelocity, CubatureKalmanUpdater, ExtendedKalmanUpdater,
    GaussianState, Matrix, MeasurementModel, Predictor, Sigmas, TrackerConfig, Updater, Vector,
};
use isac_types::MeasurementSigmas;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn gaussian<const D: usize>(rng: &mut ChaCha8Rng, cov: &Matrix<D, D>) -> Vector<D> {
    isac_tracker::synth::draw_gaussian(rng, cov).expect("PD")
}

/// Iterated posterior linearization (Taylor form): relinearize at the
/// current posterior with its second-order terms, update the prior again.
fn iplf(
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
fn split_update(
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
fn rule(m: &Vector<6>, p: &Matrix<6, 6>, fifth: bool) -> Vec<(f64, Vector<6>)> {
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
fn slr<M: MeasurementModel<6, 4>>(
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
fn iplf_slr(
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

type V3 = nalgebra::Vector3<f64>;

/// The range-rate gradient `g(p) = u_G + u_U` of the pair.
fn grad(model: &Bistatic3d, p: &V3) -> V3 {
    let gnb = model.geometry.gnb_m.to_array();
    let ue = model.geometry.ue_m.to_array();
    let (a, b) = (p - V3::from(gnb), p - V3::from(ue));
    a / a.norm() + b / b.norm()
}

/// Flat coordinates `y = (p, v . g(p), v . b, v . c)`: the range rate is a
/// state component.
#[derive(Clone, Copy)]
struct Flat {
    model: Bistatic3d,
    b: V3,
    c: V3,
}

impl Flat {
    fn at(model: &Bistatic3d, x: &Vector<6>) -> Flat {
        let g = grad(model, &V3::new(x[0], x[1], x[2])).normalize();
        let t = if g.z.abs() < 0.9 { V3::z() } else { V3::x() };
        let b = (t - g * g.dot(&t)).normalize();
        Flat {
            model: *model,
            b,
            c: g.cross(&b),
        }
    }
    fn flat_of(&self, x: &Vector<6>) -> Vector<6> {
        let p = V3::new(x[0], x[1], x[2]);
        let v = V3::new(x[3], x[4], x[5]);
        let g = grad(&self.model, &p);
        Vector::<6>::from_column_slice(&[
            x[0],
            x[1],
            x[2],
            v.dot(&g),
            v.dot(&self.b),
            v.dot(&self.c),
        ])
    }
    fn cartesian_of(&self, y: &Vector<6>) -> Vector<6> {
        let p = V3::new(y[0], y[1], y[2]);
        let g = grad(&self.model, &p);
        let a =
            nalgebra::Matrix3::from_rows(&[g.transpose(), self.b.transpose(), self.c.transpose()]);
        let v = a.try_inverse().unwrap() * V3::new(y[3], y[4], y[5]);
        Vector::<6>::from_column_slice(&[y[0], y[1], y[2], v.x, v.y, v.z])
    }
}

impl MeasurementModel<6, 4> for Flat {
    fn function(&self, y: &Vector<6>) -> Vector<4> {
        self.model.function(&self.cartesian_of(y))
    }
    fn jacobian(&self, y: &Vector<6>) -> Matrix<4, 6> {
        let mut j = Matrix::<4, 6>::zeros();
        for k in 0..6 {
            let mut d = Vector::<6>::zeros();
            d[k] = 1e-6;
            let col = (self.function(&(y + d)) - self.function(&(y - d))) / 2e-6;
            j.set_column(k, &col);
        }
        j
    }
    fn residual(&self, z: &Vector<4>, p: &Vector<4>) -> Vector<4> {
        self.model.residual(z, p)
    }
    fn noise_covariance(&self) -> Matrix<4, 4> {
        self.model.noise_covariance()
    }
}

/// Moments of `f(x)`, `x ~ N(m, p)`, by the cubature rule.
fn transform(
    m: &Vector<6>,
    p: &Matrix<6, 6>,
    f: impl Fn(&Vector<6>) -> Vector<6>,
    fifth: bool,
) -> (Vector<6>, Matrix<6, 6>) {
    let pts = rule(m, p, fifth);
    let ys: Vec<Vector<6>> = pts.iter().map(|(_, x)| f(x)).collect();
    let mean = pts
        .iter()
        .zip(&ys)
        .fold(Vector::<6>::zeros(), |a, ((w, _), y)| a + y * *w);
    let cov = pts
        .iter()
        .zip(&ys)
        .fold(Matrix::<6, 6>::zeros(), |a, ((w, _), y)| {
            let d = y - mean;
            a + d * d.transpose() * *w
        });
    (mean, (cov + cov.transpose()) * 0.5)
}

/// Cubature update in flat coordinates: prior to `y`, update, back.
fn flat_update(
    pred: &GaussianState<6>,
    z: &Vector<4>,
    model: &Bistatic3d,
    fifth: bool,
) -> GaussianState<6> {
    let fl = Flat::at(model, &pred.mean);
    let (my, py) = transform(&pred.mean, &pred.covariance, |x| fl.flat_of(x), fifth);
    let gy = GaussianState::new(my, py, pred.t_s);
    let u = CubatureKalmanUpdater;
    let mp = Updater::<6, 4>::predict_measurement(&u, &gy, &fl).expect("PD");
    let post = u.update(&gy, &mp, &fl.residual(z, &mp.mean), &fl);
    let (mx, px) = transform(&post.mean, &post.covariance, |y| fl.cartesian_of(y), fifth);
    GaussianState::new(mx, px, pred.t_s)
}

/// Prediction of a flat-coordinate Gaussian: `y -> x -> F x + w -> y` by
/// the cubature rule over the augmented `(y, w)`, `w ~ N(0, q)`.
fn flat_predict(
    fl: &Flat,
    to: &Flat,
    y: &GaussianState<6>,
    f: &Matrix<6, 6>,
    q: &Matrix<6, 6>,
    t_s: f64,
) -> GaussianState<6> {
    let mut pa = nalgebra::SMatrix::<f64, 12, 12>::zeros();
    pa.fixed_view_mut::<6, 6>(0, 0).copy_from(&y.covariance);
    pa.fixed_view_mut::<6, 6>(6, 6).copy_from(q);
    let l = nalgebra::Cholesky::new(pa).expect("PD").l() * 12f64.sqrt();
    let mut ys = Vec::new();
    for i in 0..12 {
        for sgn in [1.0, -1.0] {
            let d = l.column(i).into_owned() * sgn;
            let yy = y.mean + d.fixed_rows::<6>(0).into_owned();
            let w = d.fixed_rows::<6>(6).into_owned();
            ys.push(to.flat_of(&(f * fl.cartesian_of(&yy) + w)));
        }
    }
    let w = 1.0 / 24.0;
    let mean = ys.iter().fold(Vector::<6>::zeros(), |a, v| a + v * w);
    let cov = ys.iter().fold(Matrix::<6, 6>::zeros(), |a, v| {
        a + (v - mean) * (v - mean).transpose() * w
    });
    GaussianState::new(mean, (cov + cov.transpose()) * 0.5, t_s)
}

/// IPLF in flat coordinates: SLR of `h o to_x` about the current flat posterior.
fn flat_iter(
    pred: &GaussianState<6>,
    z: &Vector<4>,
    model: &Bistatic3d,
    iters: usize,
    fifth: bool,
) -> GaussianState<6> {
    let fl = Flat::at(model, &pred.mean);
    let (yp, p) = transform(&pred.mean, &pred.covariance, |x| fl.flat_of(x), fifth);
    let (m, pj) = y_update(&yp, &p, z, &fl, &fl.model.noise_covariance(), iters, fifth);
    let (mx, px) = transform(&m, &pj, |y| fl.cartesian_of(y), fifth);
    GaussianState::new(mx, px, pred.t_s)
}

/// Posterior-linearized update (`iters` SLR passes) of a Gaussian `(yp, p)`
/// through `model` (Cartesian or flat coordinates) with noise covariance `r`.
fn y_update<M: MeasurementModel<6, 4>>(
    yp: &Vector<6>,
    p: &Matrix<6, 6>,
    z: &Vector<4>,
    model: &M,
    r: &Matrix<4, 4>,
    iters: usize,
    fifth: bool,
) -> (Vector<6>, Matrix<6, 6>) {
    let (yp, p) = (*yp, *p);
    let (mut m, mut pj) = (yp, p);
    for _ in 0..iters.max(1) {
        let (a, b, omega) = slr(model, &m, &pj, fifth);
        let nu = model.residual(z, &(a * yp + b));
        let s = a * p * a.transpose() + r + omega;
        let k = p * a.transpose() * s.try_inverse().unwrap();
        m = yp + k * nu;
        pj = p - k * s * k.transpose();
        pj = (pj + pj.transpose()) * 0.5;
    }
    (m, pj)
}

type M7 = nalgebra::SMatrix<f64, 7, 7>;

/// The range-rate linearization error carried as a coloured noise state:
/// `eps_k = phi_k eps_{k-1} + xi_k`, its variance `C_k = 1/2 tr(A P A P)`
/// (`A` the range-rate Hessian, `P` the prior) and its lag-one covariance
/// `1/2 tr(A_k S A_{k-1} S^T)` from the filter's own cross covariance
/// `S = E[e_k e_{k-1}^T] = F [(I - K H) P]_{xx}` of successive prior errors.
struct Coloured {
    mean: nalgebra::SVector<f64, 7>,
    cov: M7,
    /// `(A_{k-1}, [(I - K H) P^a]_{xx}, C_{k-1})`.
    prev: Option<(Matrix<6, 6>, Matrix<6, 6>, f64)>,
    t_s: f64,
}

impl Coloured {
    fn new(x: &GaussianState<6>) -> Self {
        let mut mean = nalgebra::SVector::<f64, 7>::zeros();
        mean.fixed_rows_mut::<6>(0).copy_from(&x.mean);
        let mut cov = M7::zeros();
        cov.fixed_view_mut::<6, 6>(0, 0).copy_from(&x.covariance);
        Coloured {
            mean,
            cov,
            prev: None,
            t_s: x.t_s,
        }
    }
    fn state(&self) -> GaussianState<6> {
        GaussianState::new(
            self.mean.fixed_rows::<6>(0).into_owned(),
            self.cov.fixed_view::<6, 6>(0, 0).into_owned(),
            self.t_s,
        )
    }
    /// One CPI: predict, update; the measurement's likelihood.
    fn step(
        &mut self,
        model: &Bistatic3d,
        f: &Matrix<6, 6>,
        q: &Matrix<6, 6>,
        z: &Vector<4>,
        t_s: f64,
    ) -> f64 {
        let x = f * self.mean.fixed_rows::<6>(0).into_owned();
        let pxx = f * self.cov.fixed_view::<6, 6>(0, 0).into_owned() * f.transpose() + q;
        let pxe = f * self.cov.fixed_view::<6, 1>(0, 6).into_owned();
        let a = model.hessians(&x)[1];
        let c = 0.5 * (a * pxx * a * pxx).trace();
        let phi = match &self.prev {
            Some((ap, g, cp)) if *cp > 0.0 => {
                let sg = f * g;
                0.5 * (a * sg * ap * sg.transpose()).trace() / cp
            }
            _ => 0.0,
        };
        let cp = self.prev.as_ref().map_or(0.0, |p| p.2);
        let xi = (c - phi * phi * cp).max(0.0);
        let mut pa = M7::zeros();
        pa.fixed_view_mut::<6, 6>(0, 0).copy_from(&pxx);
        pa.fixed_view_mut::<6, 1>(0, 6).copy_from(&(pxe * phi));
        pa.fixed_view_mut::<1, 6>(6, 0)
            .copy_from(&(pxe * phi).transpose());
        pa[(6, 6)] = phi * phi * self.cov[(6, 6)] + xi;
        let mut ma = nalgebra::SVector::<f64, 7>::zeros();
        ma.fixed_rows_mut::<6>(0).copy_from(&x);
        ma[6] = phi * self.mean[6];
        let (bias, mut omega) = isac_tracker::updater::second_order_terms(&pxx, model, &x);
        for j in 0..4 {
            omega[(1, j)] = 0.0;
            omega[(j, 1)] = 0.0;
        }
        let mut ha = nalgebra::SMatrix::<f64, 4, 7>::zeros();
        ha.fixed_view_mut::<4, 6>(0, 0)
            .copy_from(&model.jacobian(&x));
        ha[(1, 6)] = 1.0;
        let rr = model.noise_covariance() + omega;
        let zhat = model.function(&x) + bias + Vector::<4>::new(0.0, ma[6], 0.0, 0.0);
        let nu = model.residual(z, &zhat);
        let s = ha * pa * ha.transpose() + rr;
        let si = s.try_inverse().unwrap();
        let like = (-0.5 * (nu.transpose() * si * nu)[(0, 0)]).exp()
            / ((2.0 * std::f64::consts::PI).powi(4) * s.determinant()).sqrt();
        let k = pa * ha.transpose() * si;
        let ikh = M7::identity() - k * ha;
        let g = (ikh * pa).fixed_view::<6, 6>(0, 0).into_owned();
        self.mean = ma + k * nu;
        let post = ikh * pa * ikh.transpose() + k * rr * k.transpose();
        self.cov = (post + post.transpose()) * 0.5;
        self.prev = Some((a, g, c));
        self.t_s = t_s;
        like
    }
}

/// A Gaussian sum of the birth state carried (never reduced) through the
/// transit: the velocity prior split on an `n x n` grid along its two
/// largest eigenvectors (weights the spread's density at the grid), every component updated by `u`, weights by
/// their likelihoods. The reported state is the moment-matched mixture.
fn birth_mixture(est: &GaussianState<6>, n: usize) -> Vec<(f64, GaussianState<6>)> {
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
fn split_position(comps: Vec<(f64, GaussianState<6>)>) -> Vec<(f64, GaussianState<6>)> {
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

fn reduce(comps: &[(f64, GaussianState<6>)]) -> GaussianState<6> {
    let mean = comps
        .iter()
        .fold(Vector::<6>::zeros(), |a, (w, c)| a + c.mean * *w);
    let cov = comps.iter().fold(Matrix::<6, 6>::zeros(), |a, (w, c)| {
        let d = c.mean - mean;
        a + (c.covariance + d * d.transpose()) * *w
    });
    GaussianState::new(mean, (cov + cov.transpose()) * 0.5, comps[0].1.t_s)
}

/// The model split for a sequential update: `m1` without the range rate,
/// `m2` with the range rate alone (the other sigmas made uninformative).
fn split_models(model: &Bistatic3d) -> (Bistatic3d, Bistatic3d) {
    let big = 1e6;
    let m1 = model.with_sigmas(Sigmas {
        range_rate_mps: big,
        ..model.sigmas
    });
    let m2 = model.with_sigmas(Sigmas {
        range_m: big,
        azimuth_rad: big,
        elevation_rad: big,
        ..model.sigmas
    });
    (m1, m2)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arm = args.first().cloned().unwrap_or("ekf".into());
    let known = ["ekf", "so", "ckf", "norr", "truthlin", "truthlin_norr"];
    let iplf_ok = arm
        .strip_prefix("iplf")
        .is_some_and(|n| n.parse::<usize>().is_ok_and(|n| n > 0));
    if !known.contains(&arm.as_str())
        && !iplf_ok
        && !arm.starts_with("split")
        && !arm.starts_with("slr")
        && !arm.starts_with("seq")
        && !arm.starts_with("flat")
        && !arm.starts_with("carry")
        && arm != "coloured"
        && !arm.starts_with("mix")
    {
        eprintln!("unknown arm {arm:?}: one of {known:?} or iplfN (N >= 1)");
        std::process::exit(2);
    }
    let runs: usize = match args.get(1).map(|a| a.parse::<usize>()) {
        None => 400,
        Some(Ok(n)) if n > 0 => n,
        Some(_) => {
            eprintln!("runs must be a positive integer");
            std::process::exit(2);
        }
    };
    let cfg = TrackerConfig::default();
    let f = cfg.sensor_floor_scale;
    let floor = MeasurementSigmas {
        range_m: 3.4 * f,
        range_rate_mps: 0.031 * f,
        azimuth_deg: 1.6 * f,
        elevation_deg: 4.1 * f,
    };
    let model = Bistatic3d::new(paper_geometry(), &cfg).with_sigmas(Sigmas::from(floor));
    let cv = ConstantVelocity {
        sigma_accel_mps2: cfg.sigma_accel_mps2,
    };
    let so = ExtendedKalmanUpdater {
        second_order: true,
        ..ExtendedKalmanUpdater::plain(true)
    };
    let ekf = ExtendedKalmanUpdater::plain(true);
    let u: &dyn Updater<6, 4> = match arm.as_str() {
        "so" => &so,
        "ckf" => &CubatureKalmanUpdater,
        _ => &ekf,
    };
    let dt = 0.64;
    let (fm, q, r) = (
        cv.transition::<6>(dt),
        cv.process_noise::<6>(dt),
        model.noise_covariance(),
    );
    let seed: u64 = match args.get(2).map(|a| a.parse::<u64>()) {
        None => 21,
        Some(Ok(s)) => s,
        Some(Err(_)) => {
            eprintln!("seed must be a non-negative integer");
            std::process::exit(2);
        }
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let cpis = 64;
    let mut per = vec![[0.0f64; 3]; cpis + 1];
    for _ in 0..runs {
        let mut truth = Vector::<6>::from_column_slice(&[27.0, -40.0, 55.0, 0.0, 2.0, 0.0]);
        let z0 = model.function(&truth);
        let (_, p0) = model
            .invert(&z0, cfg.birth_velocity_sigma_mps)
            .expect("inv");
        let mut est = GaussianState::new(truth + gaussian(&mut rng, &p0), p0, 0.0);
        let rec = |k: usize, est: &GaussianState<6>, truth: &Vector<6>, per: &mut Vec<[f64; 3]>| {
            let e = truth - est.mean;
            let pi = est.covariance.try_inverse().unwrap();
            per[k][0] += (e.transpose() * pi * e)[(0, 0)];
            let pp = est
                .covariance
                .fixed_view::<3, 3>(0, 0)
                .into_owned()
                .try_inverse()
                .unwrap();
            let vv = est
                .covariance
                .fixed_view::<3, 3>(3, 3)
                .into_owned()
                .try_inverse()
                .unwrap();
            let ep = e.fixed_rows::<3>(0).into_owned();
            let ev = e.fixed_rows::<3>(3).into_owned();
            per[k][1] += (ep.transpose() * pp * ep)[(0, 0)];
            per[k][2] += (ev.transpose() * vv * ev)[(0, 0)];
        };
        rec(0, &est, &truth, &mut per);
        if let Some(n) = arm.strip_prefix("mixcol") {
            // Birth mixture, each component the coloured-error filter;
            // `mixcolpN` also splits position three ways.
            let (pos, n) = match n.strip_prefix('p') {
                Some(m) => (true, m),
                None => (false, n),
            };
            let mut birth = birth_mixture(&est, n.parse().unwrap_or(5));
            if pos {
                birth = split_position(birth);
            }
            let mut comps: Vec<(f64, Coloured)> = birth
                .into_iter()
                .map(|(w, c)| (w, Coloured::new(&c)))
                .collect();
            for k in 1..=cpis {
                truth = fm * truth + gaussian(&mut rng, &q);
                let z = model.function(&truth) + gaussian(&mut rng, &r);
                let mut tot = 0.0;
                for (w, c) in comps.iter_mut() {
                    *w *= c.step(&model, &fm, &q, &z, k as f64 * dt);
                    tot += *w;
                }
                comps.iter_mut().for_each(|c| c.0 /= tot);
                let states: Vec<(f64, GaussianState<6>)> =
                    comps.iter().map(|(w, c)| (*w, c.state())).collect();
                rec(k, &reduce(&states), &truth, &mut per);
            }
            continue;
        }
        if let Some(n) = arm.strip_prefix("mix") {
            // `mixN` (cubature per component) or `mixsoN` (second order).
            let (uu, n): (&dyn Updater<6, 4>, usize) = match n.strip_prefix("so") {
                Some(m) => (&so, m.parse().unwrap_or(5)),
                None => (&CubatureKalmanUpdater, n.parse().unwrap_or(5)),
            };
            let mut comps = birth_mixture(&est, n);
            for k in 1..=cpis {
                truth = fm * truth + gaussian(&mut rng, &q);
                let z = model.function(&truth) + gaussian(&mut rng, &r);
                let mut tot = 0.0;
                for (w, c) in comps.iter_mut() {
                    let pred = cv.predict(c, k as f64 * dt);
                    let mp = uu.predict_measurement(&pred, &model).expect("PD");
                    let nu = model.residual(&z, &mp.mean);
                    *w *= mp.likelihood(&nu);
                    tot += *w;
                    *c = uu.update(&pred, &mp, &nu, &model);
                }
                comps.iter_mut().for_each(|c| c.0 /= tot);
                rec(k, &reduce(&comps), &truth, &mut per);
            }
            continue;
        }
        if arm == "coloured" {
            let mut c = Coloured::new(&est);
            for k in 1..=cpis {
                truth = fm * truth + gaussian(&mut rng, &q);
                let z = model.function(&truth) + gaussian(&mut rng, &r);
                c.step(&model, &fm, &q, &z, k as f64 * dt);
                rec(k, &c.state(), &truth, &mut per);
            }
            continue;
        }
        if arm.starts_with("carry") {
            let fifth = arm.starts_with("carry5");
            let mut fl = Flat::at(&model, &est.mean);
            let (my, py) = transform(&est.mean, &est.covariance, |x| fl.flat_of(x), false);
            let mut ey = GaussianState::new(my, py, 0.0);
            for k in 1..=cpis {
                truth = fm * truth + gaussian(&mut rng, &q);
                let z = model.function(&truth) + gaussian(&mut rng, &r);
                // Re-anchor the frame at the predicted mean.
                let to = Flat::at(&model, &(fm * fl.cartesian_of(&ey.mean)));
                let pred = flat_predict(&fl, &to, &ey, &fm, &q, k as f64 * dt);
                fl = to;
                let r = fl.model.noise_covariance();
                let (my, py) = y_update(&pred.mean, &pred.covariance, &z, &fl, &r, 1, fifth);
                ey = GaussianState::new(my, py, pred.t_s);
                if arm.ends_with('y') {
                    // Scored in its own (flat) coordinates.
                    rec(k, &ey, &fl.flat_of(&truth), &mut per);
                    continue;
                }
                let (mx, px) = transform(&ey.mean, &ey.covariance, |y| fl.cartesian_of(y), fifth);
                rec(k, &GaussianState::new(mx, px, ey.t_s), &truth, &mut per);
            }
            continue;
        }
        for k in 1..=cpis {
            truth = fm * truth + gaussian(&mut rng, &q);
            let z = model.function(&truth) + gaussian(&mut rng, &r);
            let pred = cv.predict(&est, k as f64 * dt);
            if arm == "truthlin" || arm == "truthlin_norr" {
                let fm2 = if arm == "truthlin" {
                    model
                } else {
                    model.with_sigmas(Sigmas {
                        range_rate_mps: 100.0,
                        ..model.sigmas
                    })
                };
                let h = fm2.jacobian(&truth);
                let zhat = fm2.function(&truth) + h * (pred.mean - truth);
                let nu = fm2.residual(&z, &zhat);
                let rr = fm2.noise_covariance();
                let s = h * pred.covariance * h.transpose() + rr;
                let k = pred.covariance * h.transpose() * s.try_inverse().unwrap();
                let a = Matrix::<6, 6>::identity() - k * h;
                let pc = a * pred.covariance * a.transpose() + k * rr * k.transpose();
                est = GaussianState::new(pred.mean + k * nu, (pc + pc.transpose()) * 0.5, pred.t_s);
            } else if arm == "norr" {
                let m2 = model.with_sigmas(Sigmas {
                    range_rate_mps: 100.0,
                    ..model.sigmas
                });
                let mp = u.predict_measurement(&pred, &m2).expect("PD");
                est = u.update(&pred, &mp, &m2.residual(&z, &mp.mean), &m2);
            } else if arm == "flatseq" {
                let (m1, m2) = split_models(&model);
                let uu = CubatureKalmanUpdater;
                let mp = Updater::<6, 4>::predict_measurement(&uu, &pred, &m1).expect("PD");
                let mid = uu.update(&pred, &mp, &m1.residual(&z, &mp.mean), &m1);
                est = flat_update(&mid, &z, &m2, false);
            } else if let Some(d) = arm.strip_prefix("flat5i") {
                est = flat_iter(&pred, &z, &model, d.parse().unwrap_or(1), true);
            } else if let Some(d) = arm.strip_prefix("flatiter") {
                est = flat_iter(&pred, &z, &model, d.parse().unwrap_or(1), false);
            } else if arm.starts_with("flat") {
                est = flat_update(&pred, &z, &model, arm == "flat5");
            } else if let Some(d) = arm.strip_prefix("slr5_") {
                est = iplf_slr(&pred, &z, &model, d.parse().unwrap_or(1), true);
            } else if let Some(d) = arm.strip_prefix("slr") {
                est = iplf_slr(&pred, &z, &model, d.parse().unwrap_or(1), false);
            } else if arm.starts_with("seq") {
                let (m1, m2) = split_models(&model);
                let uu: &dyn Updater<6, 4> = if arm == "seqso" {
                    &so
                } else {
                    &CubatureKalmanUpdater
                };
                let mp = uu.predict_measurement(&pred, &m1).expect("PD");
                let mid = uu.update(&pred, &mp, &m1.residual(&z, &mp.mean), &m1);
                let mp = uu.predict_measurement(&mid, &m2).expect("PD");
                est = uu.update(&mid, &mp, &m2.residual(&z, &mp.mean), &m2);
            } else if let Some(d) = arm.strip_prefix("split") {
                est = split_update(&pred, &z, &model, d.parse().unwrap_or(1));
            } else if let Some(iters) = arm
                .strip_prefix("iplf")
                .map(|n| n.parse::<usize>().unwrap_or(5))
            {
                est = iplf(&pred, &z, &model, iters);
            } else {
                let mp = u.predict_measurement(&pred, &model).expect("PD");
                est = u.update(&pred, &mp, &model.residual(&z, &mp.mean), &model);
            }
            rec(k, &est, &truth, &mut per);
        }
    }
    let (lo, hi) = isac_types::special::average_band_95(6, runs);
    let mut out = 0;
    for (k, a) in per.iter().enumerate() {
        let v = a[0] / runs as f64;
        if k > 0 && (v < lo || v > hi) {
            out += 1;
        }
        if k < 12 || k % 4 == 0 {
            println!(
                "cpi {k:3} ANEES {:.2} pos {:.2} vel {:.2}",
                v,
                a[1] / runs as f64,
                a[2] / runs as f64
            );
        }
    }
    // The simultaneous band: each CPI at 1 - 0.05 / cpis (Bonferroni), so
    // a consistent filter is outside at any of the CPIs with probability
    // at most 0.05.
    let (slo, shi) = isac_types::special::average_band(6, runs, 0.05 / cpis as f64);
    let sim_out = per
        .iter()
        .skip(1)
        .map(|a| a[0] / runs as f64)
        .filter(|v| *v > shi || *v < slo)
        .count();
    println!(
        "{arm}: band [{lo:.2}, {hi:.2}], {out} of {cpis} outside; simultaneous band [{slo:.2}, {shi:.2}], {sim_out} outside"
    );
}

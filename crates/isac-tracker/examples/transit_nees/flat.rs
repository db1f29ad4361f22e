//! The flat coordinates `(p, v . g(p), v . b, v . c)`, in which the range
//! rate is a state component, and the updates and prediction done in them.

use super::*;

pub(crate) type V3 = nalgebra::Vector3<f64>;

/// The range-rate gradient `g(p) = u_G + u_U` of the pair.
pub(crate) fn grad(model: &Bistatic3d, p: &V3) -> V3 {
    let gnb = model.geometry.gnb_m.to_array();
    let ue = model.geometry.ue_m.to_array();
    let (a, b) = (p - V3::from(gnb), p - V3::from(ue));
    a / a.norm() + b / b.norm()
}

/// Flat coordinates `y = (p, v . g(p), v . b, v . c)`: the range rate is a
/// state component.
#[derive(Clone, Copy)]
pub(crate) struct Flat {
    pub(crate) model: Bistatic3d,
    b: V3,
    c: V3,
}

impl Flat {
    pub(crate) fn at(model: &Bistatic3d, x: &Vector<6>) -> Flat {
        let g = grad(model, &V3::new(x[0], x[1], x[2])).normalize();
        let t = if g.z.abs() < 0.9 { V3::z() } else { V3::x() };
        let b = (t - g * g.dot(&t)).normalize();
        Flat {
            model: *model,
            b,
            c: g.cross(&b),
        }
    }
    pub(crate) fn flat_of(&self, x: &Vector<6>) -> Vector<6> {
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
    pub(crate) fn cartesian_of(&self, y: &Vector<6>) -> Vector<6> {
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
pub(crate) fn transform(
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
pub(crate) fn flat_update(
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
pub(crate) fn flat_predict(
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
pub(crate) fn flat_iter(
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
pub(crate) fn y_update<M: MeasurementModel<6, 4>>(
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

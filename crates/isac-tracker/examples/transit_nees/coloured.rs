//! The range rate's linearization error carried as an AR(1) noise state.

use super::*;

pub(crate) type M7 = nalgebra::SMatrix<f64, 7, 7>;

/// The range-rate linearization error carried as a coloured noise state:
/// `eps_k = phi_k eps_{k-1} + xi_k`, its variance `C_k = 1/2 tr(A P A P)`
/// (`A` the range-rate Hessian, `P` the prior) and its lag-one covariance
/// `1/2 tr(A_k S A_{k-1} S^T)` from the filter's own cross covariance
/// `S = E[e_k e_{k-1}^T] = F [(I - K H) P]_{xx}` of successive prior errors.
pub(crate) struct Coloured {
    mean: nalgebra::SVector<f64, 7>,
    cov: M7,
    /// `(A_{k-1}, [(I - K H) P^a]_{xx}, C_{k-1})`.
    prev: Option<(Matrix<6, 6>, Matrix<6, 6>, f64)>,
    t_s: f64,
}

impl Coloured {
    pub(crate) fn new(x: &GaussianState<6>) -> Self {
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
    pub(crate) fn state(&self) -> GaussianState<6> {
        GaussianState::new(
            self.mean.fixed_rows::<6>(0).into_owned(),
            self.cov.fixed_view::<6, 6>(0, 0).into_owned(),
            self.t_s,
        )
    }
    /// One CPI: predict, update; the measurement's likelihood.
    pub(crate) fn step(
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

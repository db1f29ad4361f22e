//! Measurement models. The model owns its observation function, its analytic
//! Jacobian and its residual (angles wrapped to `(-pi, pi]`), as in the
//! paper's appendix (eqs. app:range .. app:el):
//!
//! * `h_R  = |d_G| + |d_U|` (total bistatic path; the detector's excess range
//!   plus the baseline `L`),
//! * `h_v  = v . (d_G/|d_G| + d_U/|d_U|)`,
//! * `h_az = asin(d_G . c / |d_G|)` (cone angle along the column axis `c`),
//! * `h_el = asin(d_G . up / |d_G|)`,
//!
//! with `d_G = p - p_G`, `d_U = p - p_U`. The 3-D model observes all four of
//! `[x y z vx vy vz]`; the 2-D control arm observes the first three of
//! `[x y vx vy]` at a fixed height prior.

use crate::config::TrackerConfig;
use crate::state::{GaussianState, Matrix, Vector};
use isac_types::{BistaticGeometry, Measurement, Vec3};
use std::f64::consts::PI;

/// Row of the range rate in every bistatic measurement vector (`[R v ...]`).
pub const RANGE_RATE_ROW: usize = 1;

/// Role: the observation function of one sensor, with its Jacobian, residual
/// and noise.
pub trait MeasurementModel<const N: usize, const M: usize>: Send + Sync {
    /// Noise-free measurement `h(x)`.
    fn function(&self, x: &Vector<N>) -> Vector<M>;
    /// Analytic Jacobian `dh/dx` at `x`.
    fn jacobian(&self, x: &Vector<N>) -> Matrix<M, N>;
    /// Residual `z - z_pred`, wrapping angular components (and, for a
    /// bistatic model whose report states an unambiguous interval, the
    /// folded range rate into `[-I/2, I/2)`).
    fn residual(&self, z: &Vector<M>, predicted: &Vector<M>) -> Vector<M>;
    /// Difference of two predicted measurements (`h(a) - h(b)`, e.g. sigma
    /// points about their centre): angles wrapped, nothing folded. Default:
    /// the residual.
    fn difference(&self, a: &Vector<M>, b: &Vector<M>) -> Vector<M> {
        self.residual(a, b)
    }
    /// Measurement noise covariance `R`.
    fn noise_covariance(&self) -> Matrix<M, M>;
    /// The noise covariance of one detection with its own sigmas (the
    /// sensor noise model). Default: the constant `R`.
    fn noise_covariance_with(&self, _sigmas: &Sigmas) -> Matrix<M, M> {
        self.noise_covariance()
    }
    /// Hessians `d^2 h_i / dx^2` at `x`, one `N x N` matrix per measurement
    /// row. The default differentiates the analytic Jacobian centrally (step
    /// `1e-4 (1 + |x_c|)`, error `O(step^2)` times the third derivative).
    fn hessians(&self, x: &Vector<N>) -> [Matrix<N, N>; M] {
        let mut out = [Matrix::<N, N>::zeros(); M];
        for c in 0..N {
            let step = 1e-4 * (1.0 + x[c].abs());
            let (mut xp, mut xm) = (*x, *x);
            xp[c] += step;
            xm[c] -= step;
            let dj = (self.jacobian(&xp) - self.jacobian(&xm)) / (2.0 * step);
            for (i, hess) in out.iter_mut().enumerate() {
                for j in 0..N {
                    hess[(j, c)] = dj[(i, j)];
                }
            }
        }
        for hess in out.iter_mut() {
            *hess = crate::state::symmetrized(hess);
        }
        out
    }
}

/// Wrap an angle difference to `(-pi, pi]`.
pub fn wrap_angle_rad(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(2.0 * PI) - PI;
    if w == -PI {
        PI
    } else {
        w
    }
}

/// The tracker's internal, radian form of [`isac_types::MeasurementSigmas`]
/// (the workspace's one sigma type, in the detector's degrees), converted
/// once so the hot path never converts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sigmas {
    /// Total range, m.
    pub range_m: f64,
    /// Range rate, m/s.
    pub range_rate_mps: f64,
    /// Cone-angle azimuth, rad.
    pub azimuth_rad: f64,
    /// Elevation, rad.
    pub elevation_rad: f64,
}

impl Sigmas {
    /// From the tracker config (degrees converted to radians).
    pub fn from_config(cfg: &TrackerConfig) -> Self {
        Sigmas::from(cfg.measurement_sigmas())
    }
}

impl From<isac_types::MeasurementSigmas> for Sigmas {
    fn from(s: isac_types::MeasurementSigmas) -> Sigmas {
        Sigmas {
            range_m: s.range_m,
            range_rate_mps: s.range_rate_mps,
            azimuth_rad: s.azimuth_deg.to_radians(),
            elevation_rad: s.elevation_deg.to_radians(),
        }
    }
}

/// Analytic gradients of the four observables w.r.t. position and velocity:
/// rows R, v, az, el; each row `(d/dp, d/dv)`.
fn bistatic_gradients(g: &BistaticGeometry, p: Vec3, v: Vec3) -> [(Vec3, Vec3); 4] {
    let dg = p - g.gnb_m;
    let du = p - g.ue_m;
    let (rg, ru) = (dg.norm(), du.norm());
    let (ug, uu) = (dg * (1.0 / rg), du * (1.0 / ru));
    let sum = ug + uu;
    // d(v . u)/dp = (v - (v . u) u) / r for u = d / |d|.
    let drate_dp = (v - ug * v.dot(ug)) * (1.0 / rg) + (v - uu * v.dot(uu)) * (1.0 / ru);
    let angle = |axis: Vec3| {
        let s = dg.dot(axis) / rg;
        let ds = (axis - ug * s) * (1.0 / rg);
        ds * (1.0 / (1.0 - s * s).sqrt())
    };
    [
        (sum, Vec3::ZERO),
        (drate_dp, sum),
        (angle(g.array.column_axis), Vec3::ZERO),
        (angle(g.array.row_axis), Vec3::ZERO),
    ]
}

/// Minimum-norm velocity consistent with one range rate, and its covariance:
/// the range rate fixes the component along `g = u_G + u_U`; the rest is
/// unknown with sigma `free_sigma`.
fn birth_velocity(
    g: Vec3,
    range_rate_mps: f64,
    sigma_rate: f64,
    free_sigma: f64,
) -> (Vec3, [[f64; 3]; 3]) {
    let n = g.norm();
    let mut cov = [[0.0; 3]; 3];
    let free = free_sigma * free_sigma;
    if n < 0.2 {
        for (i, row) in cov.iter_mut().enumerate() {
            row[i] = free;
        }
        return (Vec3::ZERO, cov);
    }
    let gh = g * (1.0 / n);
    let along = (sigma_rate / n).powi(2);
    let ga = gh.to_array();
    for i in 0..3 {
        for j in 0..3 {
            let outer = ga[i] * ga[j];
            let eye = if i == j { 1.0 } else { 0.0 };
            cov[i][j] = along * outer + free * (eye - outer);
        }
    }
    (gh * (range_rate_mps / n), cov)
}

/// The tracker-facing side of a bistatic measurement model: built per report
/// from the report's own geometry, it converts detections, inverts them for
/// birth and maps states to published records.
pub trait BistaticModel<const N: usize, const M: usize>: MeasurementModel<N, M> + Sized {
    /// Model for one bistatic pair with the sigmas (and height prior) of `cfg`.
    fn new(geometry: BistaticGeometry, cfg: &TrackerConfig) -> Self;
    /// The measurement vector of a detection already in total-range convention.
    fn measurement(&self, m: &Measurement) -> Vector<M>;
    /// Invert one measurement to a state and covariance (birth): position on
    /// the bistatic ellipsoid along the measured direction, velocity along
    /// the range-rate gradient, `velocity_sigma_mps` in the unobserved axes.
    fn invert(&self, z: &Vector<M>, velocity_sigma_mps: f64) -> Option<(Vector<N>, Matrix<N, N>)>;
    /// Position part of a state, ENU m.
    fn position(&self, x: &Vector<N>) -> Vec3;
    /// Predicted elevation of a state, rad (`None` in 2-D).
    fn elevation_rad(&self, x: &Vector<N>) -> Option<f64>;
    /// Floor on the altitude variance that one elevation look supports,
    /// m^2 (`None` when there is no altitude state).
    fn altitude_variance_floor_m2(&self, x: &Vector<N>) -> Option<f64>;
    /// One elevation look at the state's own total range and azimuth: the
    /// unit direction (ENU) in which the elevation moves the position with
    /// those held, and the look's variance along it, m^2 (`None` without an
    /// altitude state or where the angles name no direction).
    fn elevation_look(&self, x: &Vector<N>) -> Option<([f64; 3], f64)>;
    /// State and covariance as the 6-D published record.
    fn publish(&self, s: &GaussianState<N>) -> ([f64; 6], [[f64; 6]; 6]);
    /// True for the 3-D model (altitude estimated), false for the height prior.
    fn estimates_altitude(&self) -> bool;
    /// The same model with other sigmas (a birth from one detection with
    /// its own noise).
    fn with_sigmas(&self, sigmas: Sigmas) -> Self;
    /// The same model with the report's unambiguous range-rate interval
    /// `I = lambda / T_SRS` (`None` = range rate not folded): the
    /// range-rate residual is then wrapped into `[-I/2, I/2)`.
    fn with_range_rate_interval(&self, interval_mps: Option<f64>) -> Self;
    /// The unambiguous range-rate interval in force, m/s.
    fn range_rate_interval_mps(&self) -> Option<f64>;
}

/// Wrap the range-rate row of a residual into the interval (bit for bit
/// unchanged when already inside, see [`isac_types::wrap_into_interval`]).
fn fold_rate<const M: usize>(r: &mut Vector<M>, interval_mps: Option<f64>) {
    if let Some(i) = interval_mps {
        r[RANGE_RATE_ROW] = isac_types::wrap_into_interval(r[RANGE_RATE_ROW], i);
    }
}

/// 3-D model: state `[x y z vx vy vz]`, measurement `[R v az el]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bistatic3d {
    /// The bistatic pair.
    pub geometry: BistaticGeometry,
    /// Measurement sigmas.
    pub sigmas: Sigmas,
    /// Unambiguous range-rate interval, m/s (`None` = not folded).
    pub range_rate_interval_mps: Option<f64>,
}

impl Bistatic3d {
    /// Jacobian of `(R, az, el)` w.r.t. position (rows R, az, el).
    fn position_jacobian(&self, p: Vec3) -> Matrix<3, 3> {
        let gr = bistatic_gradients(&self.geometry, p, Vec3::ZERO);
        let mut h = Matrix::<3, 3>::zeros();
        for (row, k) in [0usize, 2, 3].iter().enumerate() {
            let a = gr[*k].0.to_array();
            for c in 0..3 {
                h[(row, c)] = a[c];
            }
        }
        h
    }

    /// Floor variance for altitude given the elevation sigma:
    /// `sigma_z = sigma_el |d_G|^2 / r_ground` (see docs/tracker.md).
    pub fn single_look_altitude_variance_m2(&self, p: Vec3) -> Option<f64> {
        let d = p - self.geometry.gnb_m;
        let rg = d.norm_xy();
        if rg < 1.0 {
            return None;
        }
        let s = self.sigmas.elevation_rad * d.dot(d) / rg;
        Some(s * s)
    }
}

fn split6(x: &Vector<6>) -> (Vec3, Vec3) {
    (Vec3::new(x[0], x[1], x[2]), Vec3::new(x[3], x[4], x[5]))
}

impl MeasurementModel<6, 4> for Bistatic3d {
    fn function(&self, x: &Vector<6>) -> Vector<4> {
        let (p, v) = split6(x);
        let m = self.geometry.measure(p, v);
        Vector::<4>::new(
            m.total_range_m,
            m.range_rate_mps,
            m.azimuth_rad,
            m.elevation_rad,
        )
    }

    fn jacobian(&self, x: &Vector<6>) -> Matrix<4, 6> {
        let (p, v) = split6(x);
        let gr = bistatic_gradients(&self.geometry, p, v);
        let mut h = Matrix::<4, 6>::zeros();
        for (r, (dp, dv)) in gr.iter().enumerate() {
            let (a, b) = (dp.to_array(), dv.to_array());
            for c in 0..3 {
                h[(r, c)] = a[c];
                h[(r, c + 3)] = b[c];
            }
        }
        h
    }

    fn residual(&self, z: &Vector<4>, predicted: &Vector<4>) -> Vector<4> {
        let mut r = self.difference(z, predicted);
        fold_rate(&mut r, self.range_rate_interval_mps);
        r
    }

    fn difference(&self, a: &Vector<4>, b: &Vector<4>) -> Vector<4> {
        let mut r = a - b;
        r[2] = wrap_angle_rad(r[2]);
        r[3] = wrap_angle_rad(r[3]);
        r
    }

    fn noise_covariance(&self) -> Matrix<4, 4> {
        self.noise_covariance_with(&self.sigmas)
    }

    fn noise_covariance_with(&self, s: &Sigmas) -> Matrix<4, 4> {
        Matrix::<4, 4>::from_diagonal(&Vector::<4>::new(
            s.range_m.powi(2),
            s.range_rate_mps.powi(2),
            s.azimuth_rad.powi(2),
            s.elevation_rad.powi(2),
        ))
    }
}

impl BistaticModel<6, 4> for Bistatic3d {
    fn new(geometry: BistaticGeometry, cfg: &TrackerConfig) -> Self {
        Bistatic3d {
            geometry,
            sigmas: Sigmas::from_config(cfg),
            range_rate_interval_mps: None,
        }
    }

    fn measurement(&self, m: &Measurement) -> Vector<4> {
        Vector::<4>::new(
            m.total_range_m,
            m.range_rate_mps,
            m.azimuth_rad,
            m.elevation_rad,
        )
    }

    fn invert(&self, z: &Vector<4>, velocity_sigma_mps: f64) -> Option<(Vector<6>, Matrix<6, 6>)> {
        let p = self.geometry.position_from(z[0], z[2], z[3])?;
        let j = self.position_jacobian(p).try_inverse()?;
        let s = &self.sigmas;
        let rp = Matrix::<3, 3>::from_diagonal(&Vector::<3>::new(
            s.range_m.powi(2),
            s.azimuth_rad.powi(2),
            s.elevation_rad.powi(2),
        ));
        let pp = j * rp * j.transpose();
        let g = (p - self.geometry.gnb_m).unit() + (p - self.geometry.ue_m).unit();
        let (v, pv) = birth_velocity(g, z[1], s.range_rate_mps, velocity_sigma_mps);
        let mut x = Vector::<6>::zeros();
        let mut cov = Matrix::<6, 6>::zeros();
        let (pa, va) = (p.to_array(), v.to_array());
        for i in 0..3 {
            x[i] = pa[i];
            x[i + 3] = va[i];
            for k in 0..3 {
                cov[(i, k)] = pp[(i, k)];
                cov[(i + 3, k + 3)] = pv[i][k];
            }
        }
        (x.iter().all(|a| a.is_finite()) && cov.iter().all(|a| a.is_finite())).then_some((x, cov))
    }

    fn position(&self, x: &Vector<6>) -> Vec3 {
        split6(x).0
    }

    fn elevation_rad(&self, x: &Vector<6>) -> Option<f64> {
        Some(self.geometry.elevation_rad(split6(x).0))
    }

    fn altitude_variance_floor_m2(&self, x: &Vector<6>) -> Option<f64> {
        self.single_look_altitude_variance_m2(split6(x).0)
    }

    fn elevation_look(&self, x: &Vector<6>) -> Option<([f64; 3], f64)> {
        let z = self.function(x);
        // Central difference of the inverse (total range, azimuth, elevation)
        // -> position in elevation: exact to O(h^2) on a smooth map.
        let h = 1e-5;
        let up = self.geometry.position_from(z[0], z[2], z[3] + h)?;
        let down = self.geometry.position_from(z[0], z[2], z[3] - h)?;
        let d = (up - down) * (0.5 / h);
        let norm = d.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        let u = (d * (1.0 / norm)).to_array();
        let s = self.sigmas.elevation_rad * norm;
        Some((u, s * s))
    }

    fn publish(&self, s: &GaussianState<6>) -> ([f64; 6], [[f64; 6]; 6]) {
        let mut state = [0.0; 6];
        let mut cov = [[0.0; 6]; 6];
        for (i, row) in cov.iter_mut().enumerate() {
            state[i] = s.mean[i];
            for (k, c) in row.iter_mut().enumerate() {
                *c = s.covariance[(i, k)];
            }
        }
        (state, cov)
    }

    fn estimates_altitude(&self) -> bool {
        true
    }

    fn with_sigmas(&self, sigmas: Sigmas) -> Self {
        Bistatic3d { sigmas, ..*self }
    }

    fn with_range_rate_interval(&self, interval_mps: Option<f64>) -> Self {
        Bistatic3d {
            range_rate_interval_mps: interval_mps,
            ..*self
        }
    }

    fn range_rate_interval_mps(&self) -> Option<f64> {
        self.range_rate_interval_mps
    }
}

/// 2-D control arm: state `[x y vx vy]` at a fixed height prior, measurement
/// `[R v az]` (no elevation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bistatic2d {
    /// The bistatic pair.
    pub geometry: BistaticGeometry,
    /// Measurement sigmas (elevation unused).
    pub sigmas: Sigmas,
    /// Fixed target height, ENU z, m.
    pub height_m: f64,
    /// Unambiguous range-rate interval, m/s (`None` = not folded).
    pub range_rate_interval_mps: Option<f64>,
}

impl Bistatic2d {
    fn split(&self, x: &Vector<4>) -> (Vec3, Vec3) {
        (
            Vec3::new(x[0], x[1], self.height_m),
            Vec3::new(x[2], x[3], 0.0),
        )
    }

    /// Position on the bistatic ellipsoid of total range `r_m` along cone
    /// angle `az_rad` at the height prior. Along one cone the ellipsoid's
    /// height first rises then falls with elevation, so two points can share
    /// the height: this returns the lower-elevation (farther) one, found by
    /// scanning elevation upward for the first crossing and bisecting it.
    pub fn position_at_height(&self, r_m: f64, az_rad: f64) -> Option<Vec3> {
        let lim = PI / 2.0 - az_rad.abs() - 1e-9;
        if lim <= 0.0 {
            return None;
        }
        let f = |el: f64| {
            self.geometry
                .position_from(r_m, az_rad, el)
                .map(|p| p.z - self.height_m)
        };
        const STEPS: usize = 360;
        let step = 2.0 * lim / STEPS as f64;
        let mut lo = -lim;
        let mut flo = f(lo);
        for i in 1..=STEPS {
            let hi = -lim + step * i as f64;
            let fhi = f(hi);
            if let (Some(a), Some(b)) = (flo, fhi) {
                if a < 0.0 && b >= 0.0 {
                    return self.bisect(r_m, az_rad, lo, hi);
                }
            }
            lo = hi;
            flo = fhi;
        }
        None
    }

    fn bisect(&self, r_m: f64, az_rad: f64, mut lo: f64, mut hi: f64) -> Option<Vec3> {
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            match self.geometry.position_from(r_m, az_rad, mid) {
                Some(p) if p.z < self.height_m => lo = mid,
                Some(_) => hi = mid,
                None => return None,
            }
        }
        self.geometry.position_from(r_m, az_rad, 0.5 * (lo + hi))
    }
}

impl MeasurementModel<4, 3> for Bistatic2d {
    fn function(&self, x: &Vector<4>) -> Vector<3> {
        let (p, v) = self.split(x);
        let m = self.geometry.measure(p, v);
        Vector::<3>::new(m.total_range_m, m.range_rate_mps, m.azimuth_rad)
    }

    fn jacobian(&self, x: &Vector<4>) -> Matrix<3, 4> {
        let (p, v) = self.split(x);
        let gr = bistatic_gradients(&self.geometry, p, v);
        let mut h = Matrix::<3, 4>::zeros();
        for (r, (dp, dv)) in gr.iter().take(3).enumerate() {
            h[(r, 0)] = dp.x;
            h[(r, 1)] = dp.y;
            h[(r, 2)] = dv.x;
            h[(r, 3)] = dv.y;
        }
        h
    }

    fn residual(&self, z: &Vector<3>, predicted: &Vector<3>) -> Vector<3> {
        let mut r = self.difference(z, predicted);
        fold_rate(&mut r, self.range_rate_interval_mps);
        r
    }

    fn difference(&self, a: &Vector<3>, b: &Vector<3>) -> Vector<3> {
        let mut r = a - b;
        r[2] = wrap_angle_rad(r[2]);
        r
    }

    fn noise_covariance(&self) -> Matrix<3, 3> {
        self.noise_covariance_with(&self.sigmas)
    }

    fn noise_covariance_with(&self, s: &Sigmas) -> Matrix<3, 3> {
        Matrix::<3, 3>::from_diagonal(&Vector::<3>::new(
            s.range_m.powi(2),
            s.range_rate_mps.powi(2),
            s.azimuth_rad.powi(2),
        ))
    }
}

impl BistaticModel<4, 3> for Bistatic2d {
    fn new(geometry: BistaticGeometry, cfg: &TrackerConfig) -> Self {
        Bistatic2d {
            geometry,
            sigmas: Sigmas::from_config(cfg),
            height_m: cfg.height_prior_m,
            range_rate_interval_mps: None,
        }
    }

    fn measurement(&self, m: &Measurement) -> Vector<3> {
        Vector::<3>::new(m.total_range_m, m.range_rate_mps, m.azimuth_rad)
    }

    fn invert(&self, z: &Vector<3>, velocity_sigma_mps: f64) -> Option<(Vector<4>, Matrix<4, 4>)> {
        let p = self.position_at_height(z[0], z[2])?;
        let gr = bistatic_gradients(&self.geometry, p, Vec3::ZERO);
        let hp = Matrix::<2, 2>::new(gr[0].0.x, gr[0].0.y, gr[2].0.x, gr[2].0.y);
        let j = hp.try_inverse()?;
        let s = &self.sigmas;
        let rp = Matrix::<2, 2>::new(s.range_m.powi(2), 0.0, 0.0, s.azimuth_rad.powi(2));
        let pp = j * rp * j.transpose();
        let g = gr[0].0;
        let (v, pv) = birth_velocity(
            Vec3::new(g.x, g.y, 0.0),
            z[1],
            s.range_rate_mps,
            velocity_sigma_mps,
        );
        let x = Vector::<4>::new(p.x, p.y, v.x, v.y);
        let cov = Matrix::<4, 4>::new(
            pp[(0, 0)],
            pp[(0, 1)],
            0.0,
            0.0,
            pp[(1, 0)],
            pp[(1, 1)],
            0.0,
            0.0,
            0.0,
            0.0,
            pv[0][0],
            pv[0][1],
            0.0,
            0.0,
            pv[1][0],
            pv[1][1],
        );
        (x.iter().all(|a| a.is_finite()) && cov.iter().all(|a| a.is_finite())).then_some((x, cov))
    }

    fn position(&self, x: &Vector<4>) -> Vec3 {
        self.split(x).0
    }

    fn elevation_rad(&self, _x: &Vector<4>) -> Option<f64> {
        None
    }

    fn altitude_variance_floor_m2(&self, _x: &Vector<4>) -> Option<f64> {
        None
    }

    fn elevation_look(&self, _x: &Vector<4>) -> Option<([f64; 3], f64)> {
        None
    }

    fn publish(&self, s: &GaussianState<4>) -> ([f64; 6], [[f64; 6]; 6]) {
        // Map [x y vx vy] into [x y z vx vy vz]; the height prior has no variance.
        const MAP: [usize; 4] = [0, 1, 3, 4];
        let mut state = [0.0; 6];
        let mut cov = [[0.0; 6]; 6];
        state[2] = self.height_m;
        for i in 0..4 {
            state[MAP[i]] = s.mean[i];
            for k in 0..4 {
                cov[MAP[i]][MAP[k]] = s.covariance[(i, k)];
            }
        }
        (state, cov)
    }

    fn estimates_altitude(&self) -> bool {
        false
    }

    fn with_sigmas(&self, sigmas: Sigmas) -> Self {
        Bistatic2d { sigmas, ..*self }
    }

    fn with_range_rate_interval(&self, interval_mps: Option<f64>) -> Self {
        Bistatic2d {
            range_rate_interval_mps: interval_mps,
            ..*self
        }
    }

    fn range_rate_interval_mps(&self) -> Option<f64> {
        self.range_rate_interval_mps
    }
}

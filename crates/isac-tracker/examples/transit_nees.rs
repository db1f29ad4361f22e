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
//! reduced to one Gaussian after each update). Results: docs/tracker.md,
//! "Transit consistency".
use isac_tracker::synth::paper_geometry;
use isac_tracker::{
    Bistatic3d, BistaticModel, ConstantVelocity, CubatureKalmanUpdater, ExtendedKalmanUpdater,
    GaussianState, Matrix, MeasurementModel, Predictor, Sigmas, TrackerConfig, Updater, Vector,
};
use isac_types::MeasurementSigmas;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

fn gaussian<const D: usize>(rng: &mut ChaCha8Rng, cov: &Matrix<D, D>) -> Vector<D> {
    let l = nalgebra::Cholesky::new(*cov).expect("PD").l();
    l * Vector::<D>::from_fn(|_, _| StandardNormal.sample(rng))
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

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arm = args.first().cloned().unwrap_or("ekf".into());
    let known = ["ekf", "so", "ckf", "norr", "truthlin", "truthlin_norr"];
    let iplf_ok = arm
        .strip_prefix("iplf")
        .is_some_and(|n| n.parse::<usize>().is_ok_and(|n| n > 0));
    if !known.contains(&arm.as_str()) && !iplf_ok && !arm.starts_with("split") {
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
    let mut rng = ChaCha8Rng::seed_from_u64(21);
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
        if k < 12 || k % 8 == 0 {
            println!(
                "cpi {k:3} ANEES {:.2} pos {:.2} vel {:.2}",
                v,
                a[1] / runs as f64,
                a[2] / runs as f64
            );
        }
    }
    println!("{arm}: band [{lo:.2}, {hi:.2}], {out} of {cpis} outside");
}

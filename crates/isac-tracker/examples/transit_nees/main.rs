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
//! `truthlin_norr`, `consider` (range and angles first, then the range rate
//! with its gain on the velocity only, its position columns considered in
//! the innovation variance) and `splitN` (Huber's 3-way Gaussian-sum split of the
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

mod coloured;
mod flat;
mod linearize;
mod mixture;

use coloured::*;
use flat::*;
use linearize::*;
use mixture::*;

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

/// The range-rate row alone, with its gain on the velocity only: the
/// position columns of its Jacobian enter the innovation variance and the
/// Joseph-form covariance, but the range rate no longer moves the position.
fn consider_range_rate(
    prior: &GaussianState<6>,
    z: &Vector<4>,
    model: &Bistatic3d,
) -> GaussianState<6> {
    use isac_tracker::RANGE_RATE_ROW as RR;
    let h = model.jacobian(&prior.mean).row(RR).into_owned();
    let r = model.noise_covariance()[(RR, RR)];
    let p = &prior.covariance;
    let s = (h * p * h.transpose())[(0, 0)] + r;
    let nu = model.residual(z, &model.function(&prior.mean))[RR];
    let mut k = p * h.transpose() / s;
    for i in 0..3 {
        k[i] = 0.0;
    }
    let a = Matrix::<6, 6>::identity() - k * h;
    let pc = a * p * a.transpose() + k * k.transpose() * r;
    GaussianState::new(prior.mean + k * nu, (pc + pc.transpose()) * 0.5, prior.t_s)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arm = args.first().cloned().unwrap_or("ekf".into());
    let known = [
        "ekf",
        "so",
        "ckf",
        "norr",
        "truthlin",
        "truthlin_norr",
        "consider",
    ];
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
    let f = isac_tracker::SensorNoise::from_config(&cfg).floor_scale;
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
            } else if arm == "consider" {
                // Range and angles first; then the range rate updates the
                // velocity only, its position columns "considered" (in the
                // innovation variance, not the gain).
                let (m1, _) = split_models(&model);
                let mp = ekf.predict_measurement(&pred, &m1).expect("PD");
                let mid = ekf.update(&pred, &mp, &m1.residual(&z, &mp.mean), &m1);
                est = consider_range_rate(&mid, &z, &model);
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
